"""The GUI host's timer loop, driven by hand in a child Blender (bpy timers never fire there).

The child (blender_child.py, scenario "timer") runs the checkout's `TimerHost.poll` on its
main thread, exactly as bpy.app.timers would in the interface, while a real BridgeClient and
raw sockets work from a thread. The tests below check what it observed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import require_blender

pytestmark = pytest.mark.blender

REPO = Path(__file__).resolve().parents[2]
CHILD = Path(__file__).with_name("blender_child.py")


@pytest.fixture(scope="module")
def seen(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    require_blender()
    home = tmp_path_factory.mktemp("timer_home")
    result = home / "result.json"
    env = dict(
        os.environ,
        PYTHONPATH=str(REPO),
        HOME=str(home),
        BLENDER_USER_RESOURCES=str(home / "blender"),
        BP_TEST_OUT=str(home / "out"),
    )
    proc = subprocess.run(
        [sys.executable, str(CHILD), "timer", str(result)],
        cwd=home,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    if not result.exists():
        pytest.fail(f"the Blender child died (exit {proc.returncode}):\n{proc.stderr[-4000:]}")
    out = json.loads(result.read_text())
    if not out.get("completed"):
        pytest.fail(f"the Blender child failed:\n{out.get('traceback')}\n{proc.stderr[-2000:]}")
    return out


def test_a_wrong_token_or_an_operation_before_hello_is_refused(seen) -> None:
    assert seen["wrong_token"] == "unauthorized"
    assert seen["op_before_hello"] == "unauthorized"


def test_garbage_gets_an_error_frame_or_a_close_and_never_stops_the_host(seen) -> None:
    # Bad magic, oversized header, oversized payload, non-JSON header: an error frame.
    # A truncated prefix or header followed by EOF: just a close (nothing to answer).
    # A hello declaring a payload: refused from the prefix, before allocating it.
    assert seen["garbage"] == [
        "protocol_error",
        "protocol_error",
        "protocol_error",
        "protocol_error",
        None,
        None,
        "protocol_error",
    ]
    assert seen["garbage_after_hello"] == 1
    assert seen["ping"] is True and seen["ping_after"] is True


def test_a_client_that_never_says_hello_is_dropped(seen) -> None:
    # The child shortens the handshake limit to 0.5 s.
    assert seen["silent_closed"] and 0.4 < seen["silent_seconds"] < 5


def test_frames_in_pieces_or_back_to_back_are_each_answered_in_order(seen) -> None:
    assert seen["dribbled"] == [7, True, True]
    assert seen["pipelined"] == [11, 12, 13]


def test_build_vessel_through_the_timer_host_and_its_errors_as_values(seen) -> None:
    assert seen["first"] == {"name": "First", "watertight": True}
    assert seen["bad_build"] == ["invalid_input", "radius"]


def test_a_reply_far_larger_than_the_socket_buffers_arrives_whole(seen) -> None:
    # 2000 rings x 64 segments.
    assert seen["big_vertices"] == [2000 * 64, 2000 * 64]
    assert seen["big_bytes"] > 4 << 20


def test_each_successful_mutating_call_is_one_undo_step(seen) -> None:
    # The hook runs for the two builds that succeeded, not for reads or the failed build.
    assert seen["hooks"] == ["build_vessel", "build_vessel"]
    assert seen["before_undo"] == ["Big", "First"]
    assert seen["after_one_undo"] == ["First"]
    assert seen["after_two_undos"] == []


def test_changes_are_refused_outside_object_mode_but_reads_still_work(seen) -> None:
    assert seen["mode"] == "EDIT_MESH"
    assert seen["edit_mode"] == {"build": ["unsupported", True], "scene_info_count": 1}


def test_the_gui_host_refuses_shutdown_and_headless_viewport_screenshots(seen) -> None:
    assert seen["shutdown"] == "unsupported"
    etype, message = seen["viewport"]
    assert etype == "unsupported" and "render_preview" in message


def test_clients_are_counted_and_closing_unregisters_the_timer(seen) -> None:
    assert seen["clients_while_connected"] == 1 and seen["clients_after"] == 0
    assert seen["poll_after_close"] is None and seen["timer_registered_after_close"] is False


def test_progress_frames_and_a_cancel_frame_work_in_the_timer_host(seen) -> None:
    p = seen["progress"]
    done = [d for d, _ in p["frames"]]
    assert len(done) >= 2 and done == sorted(done) and p["frames"][-1] == [60, 60]
    assert p["cancel"] == ["cancelled", True] and p["cancel_seconds"] < 4.0
    assert p["unchanged"] and p["ping"] is True
    assert any("sample" in m for m in p["render_messages"]), p["render_messages"]
