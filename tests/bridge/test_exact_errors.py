"""Exact errors against a real headless bridge (issue 11): bridge_crashed only when the bridge
died, read-only calls retried once after a restart, and the field the caller really has."""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from blender_bridge import protocol
from server.bridge import Bridge
from server.bridge_client import BridgeError
from server.config import Settings
from server.images import path_problem, png_path_in
from tests.conftest import require_blender
from tests.mcp_helpers import call_tools

pytestmark = pytest.mark.blender

SPINE = [[float(np.cos(t)), float(np.sin(t)), 0.1 * t] for t in np.linspace(0, 4, 40)]


@pytest.fixture
def own_bridge(tmp_path: Path) -> Iterator[Bridge]:
    """A bridge of the test's own, with code execution (tests here kill it from inside)."""
    require_blender()
    b = Bridge(
        Settings(
            out_dir=tmp_path, bridge_port=None, bridge_token=None, call_timeout=60, allow_code=True
        )
    )
    b.start()
    yield b
    b.stop()


def _pid(bridge: Bridge) -> int:
    return bridge.call("ping")[0]["pid"]


def _kill_and_reap(bridge: Bridge) -> int:
    """SIGKILL the bridge and wait until it is gone (so the next call finds it dead)."""
    pid = _pid(bridge)
    os.kill(pid, signal.SIGKILL)
    assert bridge.process is not None and bridge.process.proc is not None
    bridge.process.proc.wait(timeout=10)
    return pid


# -- a) a request the client refuses to send is not a crash -----------------------------------


def test_a_request_over_the_header_limit_is_limit_exceeded_and_the_bridge_stays(clean) -> None:
    pid, restarts = _pid(clean), clean.restarts
    n = protocol.MAX_HEADER_BYTES // 20  # points of > 20 bytes of JSON each
    spine = [[0.123456789, 0.123456789, i * 1e-3] for i in range(n)]
    with pytest.raises(BridgeError) as exc:
        clean.call("build_vessel", {"spine": spine, "name": "Big"})
    assert exc.value.etype == protocol.LIMIT_EXCEEDED, exc.value
    assert exc.value.field == "spine"
    assert f"{protocol.MAX_HEADER_BYTES:,}" in exc.value.message
    assert "crash" not in exc.value.message and "lost" not in exc.value.message
    # Same process, nothing restarted, and the connection still works.
    assert _pid(clean) == pid and clean.restarts == restarts
    assert clean.call("scene_info")[0]["count"] == 0


def test_an_attachment_over_the_payload_limit_is_limit_exceeded(clean) -> None:
    pid, restarts = _pid(clean), clean.restarts
    # np.zeros maps untouched zero pages: 512 MiB + 1 byte of address space, not of memory.
    blob = np.zeros(protocol.MAX_PAYLOAD_BYTES + 1, dtype=np.uint8)
    with pytest.raises(BridgeError) as exc:
        clean.call("scene_info", {}, attachments={"blob": blob})
    assert exc.value.etype == protocol.LIMIT_EXCEEDED and exc.value.field == "blob"
    assert _pid(clean) == pid and clean.restarts == restarts


def test_a_non_finite_argument_is_invalid_input_naming_where(clean) -> None:
    pid = _pid(clean)
    with pytest.raises(BridgeError) as exc:
        clean.call("build_vessel", {"spine": [[0, 0, 0], [0, 0, float("nan")]]})
    assert exc.value.etype == protocol.INVALID_INPUT and exc.value.field == "spine[1][2]"
    assert _pid(clean) == pid


# -- b) read-only calls are retried once on the fresh bridge ----------------------------------


def test_a_retryable_call_after_a_kill_succeeds_on_the_fresh_bridge(own_bridge) -> None:
    own_bridge.call("build_vessel", {"spine": SPINE, "name": "Kept"})
    before = own_bridge.call("scene_info")[0]["objects"]
    pid = _kill_and_reap(own_bridge)
    res, _ = own_bridge.call("scene_info", {}, retry=True)
    assert res["objects"] == before  # restored from the journal, and answered
    assert own_bridge.restarts == 1 and _pid(own_bridge) != pid


def test_without_retry_the_call_after_a_kill_reports_the_restart(own_bridge) -> None:
    pid = _kill_and_reap(own_bridge)
    with pytest.raises(BridgeError) as exc:
        own_bridge.call("scene_info", {})
    assert exc.value.etype == protocol.BRIDGE_CRASHED
    assert "restarted" in exc.value.message and "Retry" in exc.value.message
    assert own_bridge.call("scene_info")[0]["count"] == 0 and _pid(own_bridge) != pid


def test_over_mcp_read_only_tools_are_retried_and_building_ones_are_not(own_bridge) -> None:
    own_bridge.call("build_vessel", {"spine": SPINE, "name": "Kept"})
    _kill_and_reap(own_bridge)
    (info,) = call_tools(own_bridge, [("scene_info", {})])  # read-only, idempotent: retried
    assert not info.is_error and [o["name"] for o in info.structured_content["objects"]] == ["Kept"]
    _kill_and_reap(own_bridge)
    (built,) = call_tools(own_bridge, [("build_vessel", {"spine": SPINE, "name": "Again"})])
    err = built.structured_content["error"]  # a change is never re-sent on its own
    assert (
        built.is_error and err["type"] == protocol.BRIDGE_CRASHED and "restarted" in err["message"]
    )


def _suicide_once(marker: Path) -> str:
    """A snippet that kills its bridge the first time it runs (marker absent), then works."""
    return (
        "import os, signal, pathlib\n"
        f"m = pathlib.Path({str(marker)!r})\n"
        "if not m.exists():\n"
        "    m.write_text('x')\n"
        "    os.kill(os.getpid(), signal.SIGKILL)\n"
        "result = os.getpid()\n"
    )


def test_a_retryable_call_whose_bridge_dies_under_it_is_sent_once_more(
    own_bridge, tmp_path: Path
) -> None:
    pid = _pid(own_bridge)
    res, _ = own_bridge.call("execute_code", {"code": _suicide_once(tmp_path / "once")}, retry=True)
    assert res["result"] != pid and own_bridge.restarts == 1


def test_a_call_whose_bridge_dies_under_it_still_reports_the_crash(
    own_bridge, tmp_path: Path
) -> None:
    with pytest.raises(BridgeError) as exc:
        own_bridge.call("execute_code", {"code": _suicide_once(tmp_path / "once")})
    assert exc.value.etype == protocol.BRIDGE_CRASHED and "crashed during" in exc.value.message
    assert own_bridge.restarts == 1


def test_retry_is_once_only(own_bridge) -> None:
    always = "import os, signal\nos.kill(os.getpid(), signal.SIGKILL)\n"
    with pytest.raises(BridgeError) as exc:
        own_bridge.call("execute_code", {"code": always}, retry=True)
    assert exc.value.etype == protocol.BRIDGE_CRASHED and "crashed during" in exc.value.message
    assert own_bridge.restarts == 2  # the first crash, and the one retry's
    assert own_bridge.call("ping")[0]["pid"] > 0


# -- d) the field the tool has ----------------------------------------------------------------


def test_build_vessel_with_a_huge_coordinate_names_the_spine(clean) -> None:
    spine = [[0, 0, 0], [0, 0, 1], [1e300, 1, 2]]
    with pytest.raises(BridgeError) as exc:
        clean.call("build_vessel", {"spine": spine})
    assert exc.value.etype == protocol.INVALID_INPUT
    assert exc.value.field is not None and exc.value.field.startswith("spine")
    assert "initial_normal" not in str(exc.value) and "magnitude" in exc.value.message


# -- e) paths that cannot name a file ---------------------------------------------------------


def test_export_to_a_path_with_a_nul_byte_is_invalid_input(clean) -> None:
    clean.call("build_vessel", {"spine": SPINE, "name": "V"})
    with pytest.raises(BridgeError) as exc:
        clean.call("export_scene", {"format": "glb", "path": "a\x00b.glb"})
    assert exc.value.etype == protocol.INVALID_INPUT and exc.value.field == "path"


def test_a_preview_save_path_with_a_nul_byte_is_invalid_input(clean) -> None:
    (r,) = call_tools(clean, [("render_preview", {"size": 64, "save_path": "a\x00b.png"})])
    assert r.is_error
    err = r.structured_content["error"]
    assert err["type"] == protocol.INVALID_INPUT and err["field"] == "save_path", err
    assert "NUL" in err["message"]


@pytest.mark.parametrize(
    ("rel", "windows", "word"),
    [
        ("a\x00b.png", False, "NUL"),
        ("a\nb.png", False, "control character"),
        ("\ud800.png", False, "no file name"),
        ("x" * 300 + ".png", False, "255 bytes"),
        ("ok/a<b.png", True, "Windows does not allow"),
        ("dir/CON.png", True, "device name"),
    ],
)
def test_path_problems_are_named_before_the_os_sees_them(
    tmp_path: Path, rel: str, windows: bool, word: str
) -> None:
    problem = path_problem(rel, windows=windows)
    assert problem is not None and word in problem
    if not windows:
        with pytest.raises(BridgeError) as exc:
            png_path_in(tmp_path, rel)
        assert exc.value.etype == protocol.INVALID_INPUT and exc.value.field == "save_path"


def test_ordinary_paths_have_no_problem(tmp_path: Path) -> None:
    for rel in ("a.png", "sub/dir/b.png", "ünïcödé.png"):
        assert path_problem(rel) is None and path_problem(rel, windows=True) is None
    assert png_path_in(tmp_path, "sub/x") == tmp_path.resolve() / "sub" / "x.png"
