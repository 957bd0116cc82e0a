"""The compiled kernels' library (recipes/native): built, loadable, and switched off by
BP_NATIVE=0 (each kernel's own test compares its result with the numpy path's)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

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


def test_bp_native_library_names_the_file_loaded(tmp_path) -> None:
    """The file BP_NATIVE_LIBRARY names is the one loaded, ahead of the local build (the
    cross-built libraries' tests run every kernel test on them this way)."""
    if native.lib() is None:
        pytest.skip("no kernel library here to copy")
    named = tmp_path / native.candidate().name  # type: ignore[union-attr]
    shutil.copy2(native.candidate(), named)  # type: ignore[arg-type]
    code = "from recipes import native; print(native.candidate(), native.lib() is not None)"
    env = {**os.environ, "BP_NATIVE_LIBRARY": str(named)}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.split() == [str(named), "True"]
    if os.environ.get("BP_NATIVE_LIBRARY"):  # run under a named library: it is the one loaded
        assert native.candidate() == Path(os.environ["BP_NATIVE_LIBRARY"])
        assert native.lib() is not None


def test_without_a_local_build_the_platforms_shipped_library_loads(monkeypatch, tmp_path) -> None:
    """Where no local build exists (the extension's wheel carries none), lib() takes the one
    shipped for this platform (platforms/<name>/), and none where that is missing too."""
    from recipes.native import targets

    if native.lib() is None or targets.host_platform() is None:
        pytest.skip("no kernel library here, or a platform the extension does not ship")
    platform = targets.host_platform()
    assert platform is not None
    shipped = tmp_path / platform / targets.TARGETS[platform].filename
    shipped.parent.mkdir()
    shutil.copy2(native.candidate(), shipped)  # type: ignore[arg-type]
    monkeypatch.delenv("BP_NATIVE_LIBRARY", raising=False)
    monkeypatch.setattr(native, "LIBRARY", tmp_path / "absent" / "libbp_kernels.so")
    monkeypatch.setattr(targets, "SHIPPED", tmp_path)
    assert native.candidate() == shipped
    shipped.unlink()
    assert native.candidate() is None
