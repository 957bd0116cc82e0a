"""The compiled kernels' library (recipes/native): built, loadable, and switched off by
BP_NATIVE=0 (each kernel's own test compares its result with the numpy path's)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

from recipes import native


def test_the_library_builds_and_loads_where_a_compiler_exists() -> None:
    if shutil.which("cc") is None and shutil.which("gcc") is None:
        pytest.skip("no C compiler: the numpy paths are the only ones")
    assert native.build() == native.LIBRARY
    version = native.function("bp_kernels_version", native.I64)
    assert version is not None and version() >= 1


def test_bp_native_0_selects_the_numpy_paths() -> None:
    code = "from recipes import native; print(native.lib() is None)"
    env = {**os.environ, "BP_NATIVE": "0"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "True"


def test_a_missing_kernel_is_none_not_an_error() -> None:
    assert native.function("bp_no_such_kernel", native.I64) is None
