"""Blender Procedural as a Blender extension: the MCP bridge inside the Blender you use.

This file becomes the extension's `__init__.py` (scripts/build_extension.py copies it next to
blender_manifest.toml). The code itself comes from the wheels the manifest lists, which
Blender installs into its extensions site-packages: `blender_bridge`, `recipes` and `server`
from our own pure-Python wheel; scipy, and pydantic with its dependencies (the bridge
validates requests with the same pydantic contracts as the MCP server), for Blender's Python
(numpy comes with Blender).
Everything is imported inside register(), never at import time; the interface itself is
`blender_bridge.ui`.
"""


def register() -> None:
    """Register preferences, operators and the View3D > Sidebar > Procedural panel."""
    from blender_bridge import ui

    ui.register(__package__)


def unregister() -> None:
    """Stop the bridge if it runs and remove what register() added."""
    from blender_bridge import ui

    ui.unregister()
