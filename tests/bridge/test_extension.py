"""The Blender extension: one command builds the zip; Blender 5.2 and 5.0 install and run it.

The zip is built once per session by scripts/build_extension.py (wheel downloads cached under
.cache/). Each install happens in a child process whose HOME and BLENDER_USER_RESOURCES point
at a temporary folder, so nothing touches a real user configuration, and whose imports of
our packages must resolve to the extension's site-packages, not to this checkout.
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

from tests.conftest import require_blender

pytestmark = pytest.mark.blender

REPO = Path(__file__).resolve().parents[2]
CHILD = Path(__file__).with_name("blender_child.py")
BUILD = REPO / "scripts" / "build_extension.py"
VENV311 = Path(os.environ.get("BP_VENV311", REPO / ".venv311"))
PACKAGE = "bl_ext.user_default.blender_procedural"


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


def install(python: Path | str, zip_path: Path, home: Path) -> dict[str, Any]:
    """Install zip_path into a fresh user folder with that Python's bpy; what the child saw."""
    result = home / "result.json"
    env = dict(os.environ, HOME=str(home), BLENDER_USER_RESOURCES=str(home / "blender"))
    env.pop("PYTHONPATH", None)  # our packages must come from the extension
    proc = subprocess.run(
        [str(python), str(CHILD), "extension", str(result), str(zip_path)],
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


@pytest.fixture(scope="module")
def in_52(extension_zip: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    return install(sys.executable, extension_zip, tmp_path_factory.mktemp("home52"))


def test_zip_holds_the_manifest_our_wheel_and_scipy_for_both_pythons(extension_zip) -> None:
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
    scipy = sorted(w for w in wheels if "/scipy-" in w)
    assert [w.split("-")[2] for w in scipy] == ["cp311", "cp313"]
    assert not any("/numpy-" in w for w in wheels)  # Blender brings its own numpy
    assert {"blender_bridge/gui.py", "recipes/frames.py", "server/bridge_client.py"} <= inside
    assert not any("__pycache__" in n for n in inside)


def test_installing_in_blender_52_runs_register(in_52) -> None:
    assert in_52["blender"].startswith("5.2") and in_52["install"] == ["FINISHED"]
    assert in_52["enabled"] and in_52["panel_registered"] and in_52["start_operator"]


def test_code_and_scipy_come_from_the_extension_site_packages(in_52) -> None:
    assert all(in_52["from_extension"].values()), in_52["from_extension"]
    assert in_52["scipy"] == "1.16.3" and in_52["numpy"].startswith("2.")
    assert in_52["kdtree"] == 0 and in_52["frames"] == [60, 3]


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
    seen = install(ensure_venv311(), extension_zip, tmp_path)
    assert seen["blender"].startswith("5.0") and seen["python"] == "3.11"
    assert seen["install"] == ["FINISHED"] and seen["enabled"] and seen["panel_registered"]
    assert all(seen["from_extension"].values()), seen["from_extension"]
    assert seen["numpy"].startswith("1.26") and seen["scipy"] == "1.16.3"
    assert seen["kdtree"] == 0 and seen["frames"] == [60, 3]
    s = seen["stats"]
    assert s["vertices"] == 60 * 16 and s["watertight"] and seen["objects"] == ["Ext"]
    assert seen["stopped"] and not seen["panel_after_disable"]
