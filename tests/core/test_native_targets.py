"""The kernel library cross-built for every platform the extension can list (recipes/native/
targets.py, zig cc): each build checked from its file (format, machine, every kernel exported,
nothing needed that its platform may lack), and the Linux one, built against glibc 2.17,
loaded and run through every kernel test again.

The first build for a Windows target also builds zig's MinGW pieces for it (~140 s, cached in
zig's global cache after that); the others take seconds. So the builds run side by side, and
begin as soon as the tests are collected (tests/conftest.py calls start_builds): they overlap
the tests that run before these.
"""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
import tempfile
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import pytest

from recipes import native
from recipes.native import binaries, targets

ROOT = Path(__file__).resolve().parents[2]
#: Every kernel test (test_native*.py) but this file's.
KERNEL_TESTS = [
    str(p.relative_to(ROOT))
    for p in sorted((ROOT / "tests" / "core").glob("test_native*.py"))
    if p.name != Path(__file__).name
]


@pytest.fixture(scope="module", autouse=True)
def _zig() -> None:
    if targets.zig() is None:
        if os.environ.get("BP_REQUIRE_BLENDER") == "1":
            pytest.fail("zig (the dev extra's ziglang) is required in CI but not installed")
        pytest.skip("no zig (pip install ziglang): the cross builds cannot be made here")


_BUILDS: dict[str, Future[Path]] = {}
_OUT: list[tempfile.TemporaryDirectory[str]] = []


def start_builds() -> dict[str, Future[Path]]:
    """Every target's build, begun once per session, each on a thread of its own (zig builds
    one target on about one core: side by side, the five take the time of the slowest)."""
    if not _BUILDS and targets.zig() is not None:
        _OUT.append(tempfile.TemporaryDirectory(prefix="bp_platforms_"))
        out = Path(_OUT[0].name)
        pool = ThreadPoolExecutor(len(targets.TARGETS), thread_name_prefix="bp-cross-build")
        for p in targets.TARGETS:
            _BUILDS[p] = pool.submit(targets.cross_build, p, out, native.sources(), native.FLAGS)
        pool.shutdown(wait=False)
    return _BUILDS


@pytest.fixture(scope="module")
def built() -> dict[str, Path]:
    return {p: build.result() for p, build in start_builds().items()}


def test_every_platform_the_extension_can_list_has_a_target() -> None:
    spec = importlib.util.spec_from_file_location("_bx", ROOT / "scripts" / "build_extension.py")
    assert spec is not None and spec.loader is not None
    build_extension = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = build_extension  # its dataclasses look their module up
    spec.loader.exec_module(build_extension)
    assert set(build_extension.PLATFORMS) == set(targets.TARGETS)


def test_each_build_is_its_platforms_library(built: dict[str, Path]) -> None:
    kernels = targets.kernel_names(native.sources())
    assert len(kernels) >= 30 and "bp_mesh_topology" in kernels
    seen = {p: binaries.read(path) for p, path in built.items()}
    for platform, lib in seen.items():
        assert (lib.format, lib.machine) == (
            targets.TARGETS[platform].format,
            targets.TARGETS[platform].machine,
        )
        assert kernels <= lib.exports, platform
    linux = seen["linux-x64"]
    assert () < binaries.glibc_floor(linux.versions) <= (2, 17)
    for windows in ("windows-x64", "windows-arm64"):
        needs = seen[windows].needs
        assert "KERNEL32.dll" in needs
        assert all(
            re.fullmatch(r"(?i)kernel32\.dll|api-ms-win-crt-\w+-l1-1-0\.dll", n) for n in needs
        )
    for mac in ("macos-arm64", "macos-x64"):
        assert seen[mac].needs == {"/usr/lib/libSystem.B.dylib"} and seen[mac].min_os == (11, 0)
    assert seen["macos-arm64"].signed  # ad-hoc, by zig's linker


def test_a_build_that_misses_a_kernel_or_its_platform_is_refused(built: dict[str, Path]) -> None:
    kernels = targets.kernel_names(native.sources())
    with pytest.raises(targets.CrossBuildError, match="does not export bp_not_a_kernel"):
        targets.check("linux-x64", built["linux-x64"], kernels | {"bp_not_a_kernel"})
    with pytest.raises(targets.CrossBuildError, match="is elf x86_64, not pe x86_64"):
        targets.check("windows-x64", built["linux-x64"], kernels)
    with pytest.raises(targets.CrossBuildError, match="is macho x86_64, not macho arm64"):
        targets.check("macos-arm64", built["macos-x64"], kernels)
    not_a_library = built["linux-x64"].parent / "notes.txt"
    not_a_library.write_text("plain text")
    with pytest.raises(targets.CrossBuildError, match="not an ELF, PE or 64-bit Mach-O"):
        targets.check("linux-x64", not_a_library, kernels)


def test_the_linux_build_passes_every_kernel_test(built: dict[str, Path]) -> None:
    """Every kernel test (each compares a kernel with the numpy code it mirrors), again, with
    the glibc 2.17 build loaded in place of the local one."""
    if targets.host_platform() != "linux-x64":
        pytest.skip("the Linux x64 build runs on Linux x64 only")
    env = {**os.environ, "BP_NATIVE_LIBRARY": str(built["linux-x64"])}
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rs", *KERNEL_TESTS],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    tail = proc.stdout[-3000:] + proc.stderr[-2000:]
    assert proc.returncode == 0, tail
    passed = re.search(r"(\d+) passed", proc.stdout)
    assert passed is not None and int(passed.group(1)) >= 300, tail
    assert "kernel" not in " ".join(ln for ln in proc.stdout.splitlines() if "SKIPPED" in ln), tail
