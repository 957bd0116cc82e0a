"""The Blender extension: one command builds the zip; Blender 5.2 and 5.0 install and run it.

The zip is built once per session by scripts/build_extension.py (wheel downloads cached under
.cache/). Each install happens in a child process whose HOME and BLENDER_USER_RESOURCES point
at a temporary folder, so nothing touches a real user configuration, and whose imports of
our packages must resolve to the extension's site-packages, not to this checkout.

Then two later Blender sessions in the same user folder (RESTART) enable the extension again
and import pydantic and its dependencies, which the bridge validates requests with: they
must come from the extension's site-packages too, although .venv has pydantic installed.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path
from typing import Any

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name, parse_wheel_filename

from tests.conftest import require_blender

pytestmark = pytest.mark.blender

REPO = Path(__file__).resolve().parents[2]
CHILD = Path(__file__).with_name("blender_child.py")
BUILD = REPO / "scripts" / "build_extension.py"
VENV311 = Path(os.environ.get("BP_VENV311", REPO / ".venv311"))
PACKAGE = "bl_ext.user_default.blender_procedural"
RESULT = "result.json"
#: What the extension bundles for pydantic (scipy is checked on its own).
PYDANTIC = (
    "pydantic",
    "pydantic_core",
    "annotated_types",
    "typing_extensions",
    "typing_inspection",
)

#: A later Blender session in the user folder install() used, run twice. Blender itself puts
#: the extensions' site-packages ahead of the Python's own at startup (the installing session
#: only appends it); enabling the extension syncs its wheels there, and pydantic must then
#: import from there. The first session starts without the wheels (install() ends by
#: disabling the extension, which removes them) and leaves them there, so the second one
#: starts with them in place, as a user's Blender with the extension enabled does (bpy runs
#: with factory settings, so "enabled" cannot come from saved preferences). For Python 3.11
#: as well.
RESTART = r"""
import json, os, sys, traceback
from pathlib import Path

out = {"completed": False}


def origin(module):  # where it was loaded from (a namespace package: its first folder)
    return str(Path(module.__file__ or next(iter(module.__path__))).resolve())


try:
    import bpy

    package = sys.argv[2]
    out["blender"] = bpy.app.version_string
    out["python"] = "{}.{}".format(*sys.version_info[:2])
    local = Path(bpy.utils.user_resource("EXTENSIONS", path=".local")).resolve()
    site = local / "lib" / "python{}.{}".format(*sys.version_info[:2]) / "site-packages"
    out["site_packages"] = str(site)
    out["wheels_at_start"] = (site / "pydantic" / "__init__.py").is_file()
    where = [Path(p).resolve() if p else None for p in sys.path]
    own = [i for i, p in enumerate(where) if p and p != site and p.name == "site-packages"]
    out["site_first"] = site in where and bool(own) and where.index(site) < min(own)
    names = ("pydantic", "pydantic_core", "annotated_types", "typing_extensions",
             "typing_inspection")
    out["preloaded"] = {
        n: origin(sys.modules[n]) for n in names if n in sys.modules
    }
    out["enable"] = sorted(bpy.ops.preferences.addon_enable(module=package))

    import annotated_types, pydantic, pydantic_core, typing_extensions, typing_inspection
    from pydantic_core import _pydantic_core

    mods = (pydantic, pydantic_core, _pydantic_core, annotated_types, typing_extensions,
            typing_inspection)
    out["files"] = {m.__name__: origin(m) for m in mods}
    out["versions"] = {"pydantic": pydantic.VERSION, "pydantic_core": pydantic_core.__version__}

    class Request(pydantic.BaseModel):
        model_config = pydantic.ConfigDict(extra="forbid")
        radius: float = pydantic.Field(gt=0)
        segments: int = 16

    out["validated"] = Request.model_validate({"radius": "0.5"}).model_dump()
    try:
        Request.model_validate({"radius": -1, "colour": "red"})
    except pydantic.ValidationError as exc:
        out["rejected"] = sorted(e["type"] for e in exc.errors())
    try:  # the bridge's own contracts, where this checkout has them
        import blender_bridge.contracts as contracts
    except ModuleNotFoundError as exc:
        out["contracts"] = None if exc.name == "blender_bridge.contracts" else repr(exc)
    else:
        out["contracts"] = origin(contracts)
    out["completed"] = True
except Exception:
    out["traceback"] = traceback.format_exc()
Path(sys.argv[1]).write_text(json.dumps(out, indent=1))
sys.stdout.flush()
sys.stderr.flush()
os._exit(0)
"""


@pytest.fixture(scope="session")
def extension_zip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    require_blender()
    out = tmp_path_factory.mktemp("dist")
    proc = subprocess.run(
        [sys.executable, str(BUILD), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    zips = sorted(out.glob("*.zip"))
    assert len(zips) == 1, zips
    return zips[0]


def run_child(python: Path | str, args: list[str], home: Path) -> dict[str, Any]:
    """Run a Blender child in home (args name home / RESULT, which it writes); what it saw."""
    result = home / RESULT
    result.unlink(missing_ok=True)
    env = dict(os.environ, HOME=str(home), BLENDER_USER_RESOURCES=str(home / "blender"))
    env.pop("PYTHONPATH", None)  # our packages must come from the extension
    proc = subprocess.run(
        [str(python), *args],
        cwd=home,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    if not result.exists():
        pytest.fail(f"the Blender child died (exit {proc.returncode}):\n{proc.stderr[-4000:]}")
    seen = json.loads(result.read_text())
    if not seen.get("completed"):
        pytest.fail(f"the Blender child failed:\n{seen.get('traceback')}\n{proc.stderr[-2000:]}")
    return seen


def install(python: Path | str, zip_path: Path, home: Path) -> dict[str, Any]:
    """Install zip_path into a fresh user folder with that Python's bpy; what the child saw."""
    return run_child(python, [str(CHILD), "extension", str(home / RESULT), str(zip_path)], home)


def restart(python: Path | str, home: Path) -> list[dict[str, Any]]:
    """Two later Blender sessions in the user folder install() used (RESTART); what they saw."""
    return [run_child(python, ["-c", RESTART, str(home / RESULT), PACKAGE], home) for _ in range(2)]


def assert_pydantic_from_the_extension(sessions: list[dict[str, Any]], python: str) -> None:
    """RESTART's sessions: the bundled pydantic, imported from the extension's site-packages."""
    first, second = sessions
    assert not first["wheels_at_start"] and second["wheels_at_start"]
    for seen in sessions:
        assert seen["python"] == python and seen["enable"] == ["FINISHED"]
        assert seen["site_first"]
        site = Path(seen["site_packages"])
        outside = {m: f for m, f in seen["files"].items() if not Path(f).is_relative_to(site)}
        if not seen["wheels_at_start"]:
            # Blender 5.2's bl_pkg imports cattrs, hence typing_extensions, at startup, before
            # enabling syncs our wheels: such a session keeps Blender's own typing_extensions.
            te = seen["preloaded"].get("typing_extensions")
            if te is not None and outside.get("typing_extensions") == te:
                del outside["typing_extensions"]
        assert not outside, f"imported from outside {site}: {outside}"
        # The compiled core is the wheel for this Blender's Python.
        abi = "cpython-{}{}".format(*python.split("."))
        assert abi in Path(seen["files"]["pydantic_core._pydantic_core"]).name
        assert seen["versions"] == {"pydantic": "2.14.4", "pydantic_core": "2.50.5"}
        assert seen["validated"] == {"radius": 0.5, "segments": 16}
        assert seen["rejected"] == ["extra_forbidden", "greater_than"]
        if seen["contracts"] is not None:
            assert Path(seen["contracts"]).is_relative_to(site), seen["contracts"]


def assert_kernels_from_the_extension(seen: dict[str, Any]) -> None:
    """The compiled kernels loaded, and they are the glibc 2.17 build the wheel carries
    (recipes/native/platforms/linux-x64/), not this checkout's local one."""
    assert seen["kernels"] is not None, "the extension's kernel library did not load"
    kernels = Path(seen["kernels"])
    assert kernels.parts[-3:] == ("platforms", "linux-x64", "libbp_kernels.so"), kernels
    assert not kernels.is_relative_to(REPO), kernels


@pytest.fixture(scope="module")
def home_52(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("home52")


@pytest.fixture(scope="module")
def in_52(extension_zip: Path, home_52: Path) -> dict[str, Any]:
    return install(sys.executable, extension_zip, home_52)


@pytest.fixture(scope="module")
def restarted_52(in_52, home_52: Path) -> list[dict[str, Any]]:
    return restart(sys.executable, home_52)


def test_zip_holds_the_manifest_our_wheel_scipy_and_pydantic(extension_zip) -> None:
    with zipfile.ZipFile(extension_zip) as z:
        manifest = tomllib.loads(z.read("blender_manifest.toml").decode())
        names = set(z.namelist())
        ours = next(n for n in names if n.startswith("wheels/blender_procedural-"))
        with z.open(ours) as f, zipfile.ZipFile(f) as wheel:
            inside = set(wheel.namelist())
    assert manifest["schema_version"] == "1.0.0" and manifest["id"] == "blender_procedural"
    assert manifest["blender_version_min"] == "4.2.0"
    assert manifest["type"] == "add-on" and "network" in manifest["permissions"]
    with open(REPO / "pyproject.toml", "rb") as f:
        assert manifest["version"] == tomllib.load(f)["project"]["version"]
    wheels = [w.removeprefix("./") for w in manifest["wheels"]]
    assert set(wheels) <= names and "__init__.py" in names
    # Binary wheels once per Blender Python, pure ones once.
    for binary in ("scipy", "pydantic_core"):
        found = sorted(w for w in wheels if w.startswith(f"wheels/{binary}-"))
        assert [w.split("-")[2] for w in found] == ["cp311", "cp313"], found
    for pure in set(PYDANTIC) - {"pydantic_core"}:
        found = [w for w in wheels if w.startswith(f"wheels/{pure}-")]
        assert len(found) == 1 and found[0].endswith("-py3-none-any.whl"), found
    assert not any("/numpy-" in w for w in wheels)  # Blender brings its own numpy
    assert {
        "blender_bridge/timer_host.py",
        "blender_bridge/ui/__init__.py",
        "recipes/frames.py",
        "server/bridge_client.py",
    } <= inside
    assert not any("__pycache__" in n for n in inside)
    # The kernels: the cross-built library for the zip's platform, not this machine's build.
    native = {n for n in inside if n.startswith("recipes/native/") and "/src/" not in n}
    assert {n for n in native if not n.endswith(".py")} == {
        "recipes/native/platforms/linux-x64/libbp_kernels.so"
    }


def bundled_metadata(zip_path: Path) -> dict[str, tuple[str, list[str]]]:
    """The zip's third-party wheels: name -> (version, Requires-Dist lines)."""
    found: dict[str, tuple[str, list[str]]] = {}
    with zipfile.ZipFile(zip_path) as z:
        for entry in z.namelist():
            if not entry.startswith("wheels/") or "/blender_procedural-" in entry:
                continue
            name, version, _, _ = parse_wheel_filename(entry.removeprefix("wheels/"))
            with z.open(entry) as f, zipfile.ZipFile(f) as wheel:
                meta = next(n for n in wheel.namelist() if n.endswith(".dist-info/METADATA"))
                lines = wheel.read(meta).decode().splitlines()
            requires = [
                ln.partition(":")[2].strip() for ln in lines if ln.startswith("Requires-Dist:")
            ]
            found[name] = (str(version), requires)
    return found


def test_the_bundled_wheels_satisfy_each_other(extension_zip) -> None:
    """Downloaded with --no-deps: each one's requirements are bundled at a fitting version."""
    bundled = bundled_metadata(extension_zip)
    assert {canonicalize_name(n) for n in PYDANTIC} | {"scipy"} <= set(bundled)
    for python in ("3.11", "3.13"):
        for name, (_, requires) in bundled.items():
            for line in requires:
                req = Requirement(line)
                env = {"python_version": python, "extra": ""}
                if req.marker is not None and not req.marker.evaluate(env):
                    continue  # an extra, or not for this Python
                dep = canonicalize_name(req.name)
                if dep == "numpy":
                    continue  # Blender's own
                assert dep in bundled, f"{name} needs {line}, which is not bundled"
                assert req.specifier.contains(bundled[dep][0]), f"{name} needs {line}"


def test_the_bundled_pydantic_is_the_one_the_server_runs(extension_zip) -> None:
    """The bridge and the MCP server validate with the same pydantic (this venv's)."""
    from importlib.metadata import version

    bundled = bundled_metadata(extension_zip)
    for name in ("pydantic", "pydantic_core"):
        assert bundled[canonicalize_name(name)][0] == version(name), (
            f"bump {name} in scripts/build_extension.py BUNDLED to this venv's {version(name)}"
        )


def test_installing_in_blender_52_runs_register(in_52) -> None:
    assert in_52["blender"].startswith("5.2") and in_52["install"] == ["FINISHED"]
    assert in_52["enabled"] and in_52["panel_registered"] and in_52["start_operator"]


def test_code_scipy_and_pydantic_come_from_the_extension_site_packages(in_52, restarted_52) -> None:
    assert all(in_52["from_extension"].values()), in_52["from_extension"]
    assert in_52["scipy"] == "1.16.3" and in_52["numpy"].startswith("2.")
    assert in_52["kdtree"] == 0 and in_52["frames"] == [60, 3]
    assert_kernels_from_the_extension(in_52)
    # .venv has pydantic too (the same version): only the path tells them apart.
    assert all(seen["blender"].startswith("5.2") for seen in restarted_52)
    assert_pydantic_from_the_extension(restarted_52, "3.13")


def test_the_panel_start_button_serves_a_real_client(in_52) -> None:
    assert in_52["start"] == ["FINISHED"] and in_52["timer_registered"]
    assert in_52["token_file_mode"] == "0o600" and in_52["token_in_settings"]
    assert in_52["ping_blender"] == in_52["blender"]
    s = in_52["stats"]
    # 60 rings of 16 (the default segments), capped: a closed tube.
    assert s["vertices"] == 60 * 16 and s["watertight"] and s["parts"] == 1
    assert in_52["objects"] == ["Ext"]


def test_the_bridge_survives_opening_another_file(in_52) -> None:
    assert in_52["after_new_file"] == {"same_host": True, "timer_registered": True, "ping": True}


def test_start_with_blender_starts_the_bridge_from_the_load_handler(in_52) -> None:
    assert in_52["autostarted"]


def test_disabling_the_extension_stops_the_bridge_and_unregisters(in_52) -> None:
    assert in_52["stopped"] and not in_52["panel_after_disable"]
    assert in_52["running_after_disable"] is False


# -- Blender 5.0 (Python 3.11, numpy 1.26): the same zip --------------------------------------


def _python311() -> str | None:
    """A real Python 3.11 executable (pyenv shims resolved), or None."""
    for cand in ("python3.11", "python3"):
        exe = shutil.which(cand)
        if exe is None:
            continue
        proc = subprocess.run(
            [exe, "-c", "import sys, venv; print(sys.version_info[:2] == (3, 11), sys.executable)"],
            capture_output=True,
            text=True,
            check=False,
        )
        ok, _, real = proc.stdout.strip().partition(" ")
        if proc.returncode == 0 and ok == "True":
            return real
    return None


def ensure_venv311() -> Path:
    """.venv311 with bpy 5.0.1 and numpy < 2, made on first use (pip caches the ~400 MB)."""
    py = VENV311 / "bin" / "python"
    ready = VENV311 / ".bp-ready-bpy-5.0.1"
    if ready.exists() and py.exists():
        return py
    base = _python311()
    if base is None:
        pytest.skip("Blender 5.0 check needs Python 3.11 (bpy 5.0.1 exists for 3.11 only)")
    subprocess.run([base, "-m", "venv", "--clear", str(VENV311)], check=True, timeout=300)
    proc = subprocess.run(
        [str(py), "-m", "pip", "install", "-q", "bpy==5.0.1", "numpy>=1.26,<2"],
        capture_output=True,
        text=True,
        timeout=1500,
        check=False,
    )
    if proc.returncode != 0:
        tail = (proc.stdout + proc.stderr)[-1500:]
        if "No matching distribution" in tail or "Could not find a version" in tail:
            pytest.skip(f"the bpy 5.0.1 wheel is not available from the package index:\n{tail}")
        pytest.fail(f"installing bpy 5.0.1 into {VENV311} failed:\n{tail}")
    ready.touch()
    return py


@pytest.mark.slow
def test_the_same_zip_installs_and_builds_in_blender_50(extension_zip, tmp_path) -> None:
    python = ensure_venv311()
    seen = install(python, extension_zip, tmp_path)
    assert seen["blender"].startswith("5.0") and seen["python"] == "3.11"
    assert seen["install"] == ["FINISHED"] and seen["enabled"] and seen["panel_registered"]
    assert all(seen["from_extension"].values()), seen["from_extension"]
    assert seen["numpy"].startswith("1.26") and seen["scipy"] == "1.16.3"
    assert seen["kdtree"] == 0 and seen["frames"] == [60, 3]
    assert_kernels_from_the_extension(seen)
    s = seen["stats"]
    assert s["vertices"] == 60 * 16 and s["watertight"] and seen["objects"] == ["Ext"]
    assert seen["stopped"] and not seen["panel_after_disable"]
    # pydantic, in two later sessions: .venv311 has none of its own (bpy 5.0.1 needs none),
    # so it can only come from the extension, which the paths confirm.
    again = restart(python, tmp_path)
    assert all(seen["blender"].startswith("5.0") for seen in again)
    assert_pydantic_from_the_extension(again, "3.11")
