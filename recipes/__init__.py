"""The procedural core: pure numpy/scipy geometry, never imports bpy.

Every technique is a function from typed parameters to plain arrays (vertices float32 (n, 3),
faces as corner indices plus offsets, frames, graphs). Runs in any Python >= 3.11 with
numpy >= 1.26 (Blender 5.0) or numpy 2 (Blender 5.2).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    # Declared once, in pyproject.toml; installed (editable, the wheel, the GUI extension's
    # wheel) it is in the package metadata.
    __version__ = version("blender-procedural")
except PackageNotFoundError:  # a bare source tree on sys.path, never installed
    __version__ = "0+unknown"
