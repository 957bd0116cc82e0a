"""Build the Blender extension zip: `python scripts/build_extension.py --out dist/`.

What goes in (Blender installs each listed wheel into its extensions site-packages):

- `__init__.py` (from blender_bridge/extension/) whose register() imports blender_bridge.ui;
- blender_manifest.toml, from the template next to it, with this project's version and the
  wheels below;
- our own code as a pure-Python wheel (`pip wheel . --no-deps`: recipes, blender_bridge,
  server), built from a clean copy of the sources so stale build files never leak in; it
  carries the compiled kernels (recipes/native: plain C with no Python ABI, so one library
  serves cp311 and cp313), cross-compiled here with zig for each platform the manifest lists
  (recipes/native/targets.py: glibc 2.17 for linux-x64, the Universal CRT for both Windows,
  macOS 11 for both Macs) and checked before they go in, in place of this machine's own
  build, which needs this machine's glibc;
- the third-party wheels in BUNDLED, each pinned to one exact version, downloaded with
  `--no-deps` (so BUNDLED itself must be closed under their requirements):
  - scipy, which the recipes need (Blender ships numpy but no scipy);
  - pydantic with pydantic_core, annotated_types, typing_extensions and typing_inspection:
    the bridge validates every request with the same pydantic contracts as the MCP server
    (blender_bridge.contracts), so Blender must have pydantic too. The pins are the versions
    the development venv runs, so the server and the bridge validate with the same code;
    pydantic 2.14.4 itself requires pydantic_core==2.50.5 exactly.
  Binary wheels (scipy, pydantic_core) come once per Blender Python and platform: cp311
  (Blender 4.2 to 5.0, numpy 1.26) and cp313 (Blender 5.1 and later, numpy 2); pure ones once.
  numpy is not bundled: Blender ships its own. Blender 5.2 also has its own typing_extensions
  (its extensions add-on imports cattrs at startup; 5.0 does not): in the session where our
  wheels arrive after startup (the one that installs or enables the extension) pydantic runs
  on that copy; from the next start on the extensions' site-packages come first, ours wins.

Downloads are cached under .cache/extension-wheels/, so a second build needs no network.
The zip is made and checked by Blender's own extension CLI (blender_ext.py, found in the
bpy wheel, or named with --blender-ext), the same code as `blender --command extension build`.
"""

from __future__ import annotations

import argparse
import importlib.util
import logging
import os
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
from dataclasses import dataclass
from pathlib import Path

log = logging.getLogger("build_extension")

REPO = Path(__file__).resolve().parent.parent
TEMPLATE_DIR = REPO / "blender_bridge" / "extension"
DEFAULT_CACHE = REPO / ".cache" / "extension-wheels"


@dataclass(frozen=True)
class Pin:
    """A third-party distribution bundled at one exact version.

    name is spelled as in its wheel filenames (lower case, underscores). binary: one wheel
    per Blender Python and platform (cpXY-cpXY-<platform>); otherwise one py3-none-any wheel.
    """

    name: str
    version: str
    binary: bool = False


#: What the extension bundles (see the module docstring for why).
BUNDLED = (
    # scipy 1.16.3: wheels for cp311 and cp313 on every platform below, on manylinux2014
    # (glibc 2.17); requires numpy >=1.25.2,<2.6, i.e. both Blender 5.0's numpy 1.26 and
    # Blender 5.2's numpy 2.x. (1.17 needs glibc 2.28 and numpy >= 1.26.4.)
    Pin("scipy", "1.16.3", binary=True),
    # pydantic 2.14.4 requires pydantic-core==2.50.5, annotated-types>=0.6.0,
    # typing-extensions>=4.16.0 and typing-inspection>=0.4.4; all need Python >= 3.10.
    Pin("pydantic", "2.14.4"),
    # pydantic_core 2.50.5 has cp311 and cp313 wheels for every platform below:
    # manylinux2014 (glibc 2.17) x86_64, win_amd64, win_arm64, macosx_11_0_arm64,
    # macosx_10_12_x86_64.
    Pin("pydantic_core", "2.50.5", binary=True),
    Pin("annotated_types", "0.8.0"),
    Pin("typing_extensions", "4.16.0"),
    Pin("typing_inspection", "0.4.5"),
)

#: Blender's Python versions: 3.11 for Blender 4.2-5.0, 3.13 for 5.1 and later.
PYTHONS = ("3.11", "3.13")
#: Blender platform -> (pip --platform tag, how a wheel filename for it starts/ends).
PLATFORMS = {
    "linux-x64": ("manylinux2014_x86_64", "manylinux", "x86_64"),
    "windows-x64": ("win_amd64", "win_amd64", "win_amd64"),
    "windows-arm64": ("win_arm64", "win_arm64", "win_arm64"),
    "macos-arm64": ("macosx_12_0_arm64", "macosx", "arm64"),
    "macos-x64": ("macosx_10_14_x86_64", "macosx", "x86_64"),
}
SOURCES = ("recipes", "blender_bridge", "server")
#: Left out of the wheel's sources: caches, and this machine's own kernel builds (the wheel
#: carries the cross-built ones instead).
IGNORE = shutil.ignore_patterns(
    "__pycache__", "*.pyc", "*.egg-info", "libbp_kernels.so", "bp_kernels.dll", "platforms"
)


class BuildError(Exception):
    """A step of the build failed; the message says which and why."""


def run(cmd: list[str], what: str) -> str:
    """Run a command; its stdout, or BuildError with its output."""
    log.debug("running %s", " ".join(cmd))
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise BuildError(f"{what} failed (exit {proc.returncode}):\n{proc.stdout}{proc.stderr}")
    return proc.stdout


def project_version() -> str:
    with open(REPO / "pyproject.toml", "rb") as f:
        return str(tomllib.load(f)["project"]["version"])


def find_blender_ext(explicit: str | None) -> Path:
    """Blender's extension CLI: --blender-ext, $BP_BLENDER_EXT, or the one in the bpy wheel."""
    for given in (explicit, os.environ.get("BP_BLENDER_EXT")):
        if given:
            path = Path(given)
            if not path.is_file():
                raise BuildError(f"--blender-ext: {path} is not a file")
            return path
    spec = importlib.util.find_spec("bpy")  # locates the wheel without importing Blender
    if spec is not None and spec.origin:
        found = sorted(
            Path(spec.origin).parent.glob("*/scripts/addons_core/bl_pkg/cli/blender_ext.py")
        )
        if found:
            return found[-1]
    raise BuildError(
        "Blender's extension CLI (blender_ext.py) was not found: install the bpy wheel "
        "(make setup) or pass --blender-ext <Blender>/<version>/scripts/addons_core/bl_pkg/"
        "cli/blender_ext.py"
    )


def _cached(cache: Path, pattern: str, platform: str | None = None) -> Path | None:
    for path in sorted(cache.glob(pattern)):
        if platform is None:
            return path
        _, head, tail = PLATFORMS[platform]
        plat_tags = path.stem.split("-")[-1].split(".")
        if any(t.startswith(head) and t.endswith(tail) for t in plat_tags):
            return path
    return None


def fetch_wheel(cache: Path, pin: Pin, python: str, platform: str) -> Path:
    """pin's wheel for one Blender Python and platform, from the cache or downloaded into it.

    A pure pin has one wheel for every Python and platform: the same file whatever is asked.
    """
    abi = "cp" + python.replace(".", "")
    if pin.binary:
        pattern, where = f"{pin.name}-{pin.version}-{abi}-{abi}-*.whl", platform
        what = f"{pin.name} {pin.version} for {abi} {platform}"
    else:
        pattern, where = f"{pin.name}-{pin.version}-*-none-any.whl", None
        what = f"{pin.name} {pin.version} (pure Python)"
    hit = _cached(cache, pattern, where)
    if hit is not None:
        return hit
    log.info("downloading %s", what)
    run(
        [
            sys.executable,
            "-m",
            "pip",
            "download",
            f"{pin.name}=={pin.version}",
            "--only-binary=:all:",
            "--no-deps",
            "--python-version",
            python,
            "--implementation",
            "cp",
            "--abi",
            abi,
            "--platform",
            PLATFORMS[platform][0],
            "--dest",
            str(cache),
            "--quiet",
        ],
        f"downloading {what}",
    )
    hit = _cached(cache, pattern, where)
    if hit is None:
        kind = f"{abi}-{abi}" if pin.binary else "pure-Python (none-any)"
        raise BuildError(f"pip downloaded no {kind} wheel of {what} into {cache}")
    return hit


def bundled_wheels(cache: Path, platforms: list[str]) -> list[Path]:
    """Every BUNDLED wheel the platforms need: binary ones per Python and platform, pure once."""
    wheels: dict[Path, None] = {}
    for pin in BUNDLED:
        for platform in platforms:
            for python in PYTHONS:
                wheels[fetch_wheel(cache, pin, python, platform)] = None
    return list(wheels)


def project_wheel(cache: Path, dest: Path, platforms: list[str]) -> Path:
    """Our pure-Python wheel, built from a clean copy of the sources (offline once cached),
    with the kernel library cross-built for each platform (recipes/native/platforms/)."""
    if _cached(cache, "setuptools-*.whl") is None:
        log.info("downloading setuptools (the build backend) into the cache")
        run(
            [
                sys.executable,
                "-m",
                "pip",
                "download",
                "setuptools>=77",
                "--only-binary=:all:",
                "--no-deps",
                "--dest",
                str(cache),
                "--quiet",
            ],
            "downloading setuptools",
        )
    sys.path.insert(0, str(REPO))
    from recipes import native
    from recipes.native import targets

    with tempfile.TemporaryDirectory(prefix="bp_wheel_src_") as tmp:
        src = Path(tmp)
        for name in ("pyproject.toml", "README.md"):
            shutil.copy2(REPO / name, src / name)
        for pkg in SOURCES:
            shutil.copytree(REPO / pkg, src / pkg, ignore=IGNORE)
        for platform in platforms:
            try:
                built = targets.cross_build(
                    platform,
                    src / "recipes" / "native" / "platforms",
                    native.sources(),
                    native.FLAGS,
                )
            except targets.CrossBuildError as e:
                raise BuildError(str(e)) from None
            log.info(
                "kernels for %s: %s (%d KiB)", platform, built.name, built.stat().st_size >> 10
            )
        run(
            [
                sys.executable,
                "-m",
                "pip",
                "wheel",
                str(src),
                "--no-deps",
                "--no-index",
                "--find-links",
                str(cache),
                "--wheel-dir",
                str(dest),
                "--quiet",
            ],
            "building the project wheel",
        )
    wheels = sorted(dest.glob("blender_procedural-*-py3-none-any.whl"))
    if len(wheels) != 1:
        raise BuildError(f"expected one blender_procedural wheel, found {wheels}")
    return wheels[0]


def write_manifest(dest: Path, version: str, platforms: list[str], wheels: list[str]) -> None:
    """The template with version, platforms and wheels filled in (the rest kept verbatim)."""
    text = (TEMPLATE_DIR / "blender_manifest.toml").read_text(encoding="utf-8")
    fills = {
        "version": f'"{version}"',
        "platforms": "[" + ", ".join(f'"{p}"' for p in platforms) + "]",
        "wheels": "[\n" + "".join(f'    "./wheels/{w}",\n' for w in wheels) + "]",
    }
    for key, value in fills.items():
        text, n = re.subn(
            rf"^{key} = .*$", lambda _m, k=key, v=value: f"{k} = {v}", text, flags=re.M
        )
        if n != 1:
            raise BuildError(f"the manifest template must have exactly one '{key} = ' line")
    # The template's opening comment is about the template; say where this file came from.
    body = text.split("\n")
    while body and body[0].startswith("#"):
        body.pop(0)
    text = "# Generated by scripts/build_extension.py from blender_bridge/extension/.\n"
    text += "\n".join(body)
    tomllib.loads(text)  # fail here, not in Blender, if the result is not TOML
    (dest / "blender_manifest.toml").write_text(text, encoding="utf-8")


def build(out: Path, cache: Path, platforms: list[str], blender_ext: str | None) -> list[Path]:
    """Build (and validate) the extension zip(s) into out; return their paths."""
    cli = find_blender_ext(blender_ext)
    version = project_version()
    cache.mkdir(parents=True, exist_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="bp_extension_") as tmp:
        stage = Path(tmp) / "blender_procedural"
        wheel_dir = stage / "wheels"
        wheel_dir.mkdir(parents=True)
        shutil.copy2(TEMPLATE_DIR / "__init__.py", stage / "__init__.py")
        wheels = [project_wheel(cache, wheel_dir, platforms)]
        for wheel in bundled_wheels(cache, platforms):
            shutil.copy2(wheel, wheel_dir / wheel.name)
            wheels.append(wheel_dir / wheel.name)
        write_manifest(stage, version, platforms, [w.name for w in wheels])
        before = {p.name for p in out.glob("*.zip")}
        cmd = [sys.executable, str(cli), "build", "--source-dir", str(stage)]
        if len(platforms) > 1:
            cmd += ["--output-dir", str(out), "--split-platforms"]
        else:
            cmd += ["--output-filepath", str(out / f"blender_procedural-{version}.zip")]
        run(cmd, "Blender's extension build")
    if len(platforms) > 1:
        zips = sorted(out.glob(f"blender_procedural-{version}-*.zip"))
    else:
        zips = [out / f"blender_procedural-{version}.zip"]
    zips = [z for z in zips if z.exists()]
    if not zips:
        raise BuildError(f"Blender's extension build wrote no zip into {out} (had {before})")
    for z in zips:
        run([sys.executable, str(cli), "validate", str(z)], f"validating {z.name}")
        log.info("built %s (%.1f MB)", z, z.stat().st_size / 1e6)
    return zips


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--out", default="dist", help="output folder for the zip (default dist/)")
    p.add_argument("--cache", default=str(DEFAULT_CACHE), help="wheel download cache")
    p.add_argument(
        "--platform",
        action="append",
        choices=sorted(PLATFORMS),
        help="Blender platform to bundle binary wheels for (repeatable; default linux-x64). "
        "Several give one zip per platform.",
    )
    p.add_argument("--blender-ext", help="path to Blender's blender_ext.py (default: bpy's)")
    p.add_argument("-v", "--verbose", action="store_true")
    args = p.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(name)s: %(message)s",
        stream=sys.stderr,
    )
    platforms = list(dict.fromkeys(args.platform or ["linux-x64"]))
    try:
        build(Path(args.out).resolve(), Path(args.cache).resolve(), platforms, args.blender_ext)
    except BuildError as exc:
        log.error("%s", exc)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
