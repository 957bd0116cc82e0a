"""The platforms the kernel library ships for, and the cross-compiler that builds it there.

The GUI extension lists Blender platforms (scripts/build_extension.py); for each one it
carries a library built here with `zig cc` (the `ziglang` package on PyPI, a dev
dependency), a clang that cross-compiles to each target with its own C library headers and
stubs, so one Linux machine builds them all:

- linux-x64 against glibc 2.17, the floor of the manylinux2014 wheels the extension bundles
  (scipy, pydantic_core). The machine's own `cc` links against its own glibc: on Debian 12
  that library needs GLIBC_2.34 (pthread_create moved into libc there) and fails to load on
  an older distribution, where every recipe would quietly take its numpy path;
- windows-x64 and windows-arm64 against the Universal CRT (api-ms-win-crt-*, part of
  Windows 10 and later): no MinGW runtime DLL to carry; the kernels that split work start
  Win32 threads there (threads.h);
- macos-arm64 and macos-x64 for macOS 11, below what Blender 4.2 and later require.

Each is built with the same flags as the local build (`FLAGS` in the package), so the same
IEEE operations in the same order. A library's layout in a package: `platforms/<name>/<file>`
beside this module, found by `recipes.native.lib()` where no local build exists.
"""

from __future__ import annotations

import importlib.util
import os
import platform as _platform
import re
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from . import binaries

HERE = Path(__file__).resolve().parent
SHIPPED = HERE / "platforms"


@dataclass(frozen=True)
class Target:
    """One platform's build: Blender's name for it, zig's target triple, the file's name,
    and what the file must be (binaries.Library's format and machine)."""

    platform: str
    triple: str
    filename: str
    format: str
    machine: str


#: Every platform the extension can list (scripts/build_extension.py PLATFORMS).
TARGETS: dict[str, Target] = {
    t.platform: t
    for t in (
        Target("linux-x64", "x86_64-linux-gnu.2.17", "libbp_kernels.so", "elf", "x86_64"),
        Target("windows-x64", "x86_64-windows-gnu", "bp_kernels.dll", "pe", "x86_64"),
        Target("windows-arm64", "aarch64-windows-gnu", "bp_kernels.dll", "pe", "arm64"),
        Target("macos-arm64", "aarch64-macos.11.0", "libbp_kernels.dylib", "macho", "arm64"),
        Target("macos-x64", "x86_64-macos.11.0", "libbp_kernels.dylib", "macho", "x86_64"),
    )
}
#: The newest glibc a Linux build may require (the triple's floor, as the wheels' tag).
GLIBC_FLOOR = (2, 17)
#: What a Windows build may import: the Universal CRT's API sets and KERNEL32 (no MinGW DLL).
WINDOWS_DLLS = re.compile(r"(?i)(kernel32\.dll|api-ms-win-crt-[a-z]+-l1-1-0\.dll)")
#: What a macOS build may link: the system library alone.
MACOS_DYLIBS = frozenset({"/usr/lib/libSystem.B.dylib"})
#: A kernel's definition in the C sources: external linkage, named bp_*.
KERNEL = re.compile(r"^(?!static\b)[A-Za-z_][\w \t*]*?\b(bp_\w+)\s*\([^;{]*\)\s*\{", re.M)


class CrossBuildError(Exception):
    """No cross-compiler, or it failed; the message says which and how to get one."""


def host_platform() -> str | None:
    """This machine as a Blender platform name (a key of TARGETS), or None for another."""
    machine = _platform.machine().lower()
    arch = {"x86_64": "x64", "amd64": "x64", "arm64": "arm64", "aarch64": "arm64"}.get(machine)
    system = {"linux": "linux", "win32": "windows", "darwin": "macos"}.get(sys.platform)
    name = f"{system}-{arch}"
    return name if name in TARGETS else None


def shipped(platform: str) -> Path:
    """Where a package carries the library built for platform."""
    return SHIPPED / platform / TARGETS[platform].filename


def kernel_names(sources: list[Path]) -> frozenset[str]:
    """Every kernel the sources define (what each build must export)."""
    return frozenset(n for p in sources for n in KERNEL.findall(p.read_text(encoding="utf-8")))


def check(platform: str, path: Path, kernels: frozenset[str]) -> binaries.Library:
    """The library at path, read (binaries.read); CrossBuildError unless it is platform's
    format and machine, exports every kernel and needs nothing its platform may lack."""
    target = TARGETS[platform]
    try:
        found = binaries.read(path)
    except binaries.FormatError as e:
        raise CrossBuildError(f"{platform}: {e}") from None
    problems = []
    if (found.format, found.machine) != (target.format, target.machine):
        problems.append(f"is {found.format} {found.machine}, not {target.format} {target.machine}")
    if missing := sorted(kernels - found.exports):
        problems.append(f"does not export {', '.join(missing)}")
    if found.format == "elf" and binaries.glibc_floor(found.versions) > GLIBC_FLOOR:
        problems.append(f"needs {max(v for v in found.versions if v.startswith('GLIBC_'))}")
    if found.format == "pe" and (
        extra := sorted(n for n in found.needs if not WINDOWS_DLLS.fullmatch(n))
    ):
        problems.append(f"imports {', '.join(extra)}")
    if found.format == "macho" and (extra := sorted(found.needs - MACOS_DYLIBS)):
        problems.append(f"links {', '.join(extra)}")
    if (found.format, found.machine) == ("macho", "arm64") and not found.signed:
        problems.append("has no code signature (macOS on arm64 loads no unsigned code)")
    if problems:
        raise CrossBuildError(f"the {platform} build {path} " + "; ".join(problems))
    return found


def zig() -> list[str] | None:
    """The command that runs zig: the `ziglang` package's binary, else `zig` on PATH."""
    spec = importlib.util.find_spec("ziglang")
    if spec is not None and spec.origin:
        binary = Path(spec.origin).parent / ("zig.exe" if sys.platform == "win32" else "zig")
        if binary.is_file():
            if not os.access(binary, os.X_OK):  # a wheel unpacked by hand keeps no mode bits
                binary.chmod(0o755)
            return [str(binary)]
    found = shutil.which("zig")
    return [found] if found else None


def compile_library(
    command: list[str],
    dest: Path,
    sources: list[Path],
    flags: list[str],
    verify: Callable[[Path], object] | None = None,
) -> Path:
    """`command flags -o dest sources -lm`, built in a folder of its own beside dest (a
    Windows build also writes an import library and a .pdb, left there), made executable,
    verified (verify raises to refuse it), then renamed over dest: a reader never loads half
    a file. subprocess.CalledProcessError, with the compiler's output, when it fails."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=dest.parent, prefix=".build-") as tmp:
        built = Path(tmp) / dest.name
        cmd = [*command, *flags, "-o", str(built), *map(str, sources), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False, cwd=tmp)
        if proc.returncode != 0:
            raise subprocess.CalledProcessError(proc.returncode, cmd, proc.stdout, proc.stderr)
        built.chmod(0o755)
        if verify is not None:
            verify(built)
        os.replace(built, dest)
    return dest


def cross_build(platform: str, out: Path, sources: list[Path], flags: list[str]) -> Path:
    """Compile sources with flags for platform into out/<platform>/<file> (compile_library),
    checked (check) before it takes that place. The first build for a target also builds
    zig's C library pieces for it (cached in zig's global cache: ~140 s for windows-x64 and
    ~100 s for windows-arm64 on two cores, ~10 s for the others, then well under a second)."""
    target = TARGETS[platform]
    command = zig()
    if command is None:
        raise CrossBuildError(
            f"building the kernels for {platform} needs zig: pip install ziglang "
            "(the dev extra has it)"
        )
    kernels = kernel_names(sources)
    # -g0: no debug sections (zig cc adds them by default); -s would also drop the symbol
    # table a Mach-O reader lists the exports from.
    try:
        return compile_library(
            [*command, "cc", "-target", target.triple],
            out / platform / target.filename,
            sources,
            [*flags, "-g0"],
            verify=lambda built: check(platform, built, kernels),
        )
    except subprocess.CalledProcessError as e:
        raise CrossBuildError(f"zig cc for {platform} failed:\n{e.stderr[-4000:]}") from None
