"""Compiled kernels for the loops numpy cannot vectorize (sequential recurrences, hash walks).

Issue 14 asks for a compiled kernel where it wins, shipped for both hosts (the headless venv
and the GUI extension), with a pure numpy/scipy fallback tested beside it. This package is
that kernel: plain C (`src/*.c`, C99, no Python or numpy headers), compiled into one shared
library and called through ctypes with pointers to contiguous numpy arrays. Having no Python
ABI, one library serves Python 3.11 (Blender 5.0) and 3.13 (Blender 5.2) alike.

- `python -m recipes.native` builds it for this machine (scripts/setup.sh runs it; with the
  machine's `cc`, else zig's). `python -m recipes.native --target windows-x64 --out DIR`
  cross-compiles it for a platform the extension ships for (`targets.py`: zig cc).
  Flags: -O2, -ffp-contract=off and no -ffast-math, so each float operation is the IEEE one
  written, in the order written: a kernel that mirrors a Python float loop gives its bits;
  -pthread for the kernels that split work over threads (growth's pair walk: the same
  output in the same order on any number of threads).
- `lib()` is the loaded library, or None where it was not built or `BP_NATIVE=0`: each caller
  then takes its numpy path. Tests run both (`tests/core/test_native.py`). It loads, first
  found: the file `BP_NATIVE_LIBRARY` names (the tests run the kernel tests again on each
  cross-built Linux library), the local build, or the one a package ships for this platform
  (`platforms/<name>/`, which the extension's wheel carries instead of a local build).

Each kernel's C file says which Python function it mirrors; each caller declares its own
ctypes signature (`function`).
"""

from __future__ import annotations

import argparse
import ctypes
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

from . import targets

HERE = Path(__file__).resolve().parent
SRC = HERE / "src"
LIBRARY = HERE / ("bp_kernels.dll" if sys.platform == "win32" else "libbp_kernels.so")
FLAGS = ["-O2", "-std=c99", "-fPIC", "-shared", "-pthread", "-ffp-contract=off", "-fno-fast-math"]

_lib: ctypes.CDLL | None = None
_tried = False


def enabled() -> bool:
    """False when BP_NATIVE=0 asks for the numpy paths (tests compare the two)."""
    return os.environ.get("BP_NATIVE", "1") != "0"


def candidate() -> Path | None:
    """The library file lib() loads: BP_NATIVE_LIBRARY, the local build, or the one shipped
    for this platform; None where none exists."""
    named = os.environ.get("BP_NATIVE_LIBRARY")
    if named:
        return Path(named)
    if LIBRARY.exists():
        return LIBRARY
    platform = targets.host_platform()
    if platform is not None and targets.shipped(platform).exists():
        return targets.shipped(platform)
    return None


def lib() -> ctypes.CDLL | None:
    """The loaded kernel library, or None (not built, not loadable, or disabled)."""
    global _lib, _tried
    if not enabled():
        return None
    if not _tried:
        _tried = True
        path = candidate()
        if path is not None:
            try:
                _lib = ctypes.CDLL(str(path))
            except OSError:  # e.g. built against a newer C library than this machine's
                _lib = None
    return _lib


def function(name: str, restype: Any, *argtypes: Any) -> Any | None:
    """The kernel `name` with its ctypes signature set, or None without the library."""
    library = lib()
    if library is None:
        return None
    fn = getattr(library, name, None)
    if fn is None:  # a library built before this kernel existed: numpy path until rebuilt
        return None
    fn.restype, fn.argtypes = restype, list(argtypes)
    return fn


def ptr(array: np.ndarray, dtype: Any) -> Any:
    """A pointer to array's data, checked to be C-contiguous of dtype (no silent copy: the
    kernel may write into it)."""
    if array.dtype != np.dtype(dtype) or not array.flags.c_contiguous:
        raise TypeError(f"kernel argument must be C-contiguous {np.dtype(dtype)}")
    return array.ctypes.data


#: ctypes argument types for pointers (arrays are passed as raw addresses).
P = ctypes.c_void_p
I64 = ctypes.c_int64
F64 = ctypes.c_double


def sources() -> list[Path]:
    return sorted(SRC.glob("*.c"))


def up_to_date() -> bool:
    """Whether the library is newer than every source and header."""
    if not LIBRARY.exists():
        return False
    built = LIBRARY.stat().st_mtime
    return all(p.stat().st_mtime <= built for p in [*sources(), *SRC.glob("*.h")])


def build(compiler: str | None = None, force: bool = False) -> Path | None:
    """Compile src/*.c into LIBRARY (targets.compile_library) with the machine's C compiler,
    else zig's (targets.zig). Returns the library's path, or None when no compiler is found;
    subprocess.CalledProcessError when it fails."""
    if not force and up_to_date():
        return LIBRARY
    cc = compiler or os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    command = [cc] if cc else None
    if command is None:
        zig = targets.zig()
        command = [*zig, "cc"] if zig else None
    if command is None:
        return None
    targets.compile_library(command, LIBRARY, sources(), FLAGS)
    return LIBRARY


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m recipes.native", description="Build the compiled kernel library."
    )
    parser.add_argument("--force", action="store_true", help="rebuild even if up to date")
    parser.add_argument(
        "--target",
        action="append",
        choices=sorted(targets.TARGETS),
        help="cross-compile for this Blender platform with zig (repeatable) instead of "
        "building for this machine",
    )
    parser.add_argument(
        "--out", default=str(targets.SHIPPED), help="folder for --target builds (<out>/<platform>/)"
    )
    args = parser.parse_args(argv)
    if args.target:
        try:
            for platform in dict.fromkeys(args.target):
                built = targets.cross_build(platform, Path(args.out), sources(), FLAGS)
                print(f"native: {platform}: {built} ({built.stat().st_size // 1024} KiB)")
        except targets.CrossBuildError as e:
            print(f"native: {e}", file=sys.stderr)
            return 1
        return 0
    try:
        path = build(force=args.force)
    except subprocess.CalledProcessError as e:
        print(f"native: the build failed:\n{e.stderr}", file=sys.stderr)
        return 1
    if path is None:
        print("native: no C compiler (cc, nor zig): the numpy paths will be used", file=sys.stderr)
        return 0
    print(f"native: {path.name} ({path.stat().st_size // 1024} KiB)")
    return 0
