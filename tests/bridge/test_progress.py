"""Progress frames and cancellation of long bridge operations, against a real headless Blender.

Each long operation (differential growth, space colonization, a Cycles render) sends progress
frames while it runs; a cancel stops it, leaves the scene and its datablocks as they were, and
the bridge answers the next call at once. A render cannot be stopped midway (channel.py): the
server replaces the headless Blender, restoring the scene from the journal.
"""

from __future__ import annotations

import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pytest

from blender_bridge import protocol
from server.bridge_client import BridgeError

pytestmark = pytest.mark.blender

LONG_GROWTH = {"preset": "disc", "iterations": 10_000, "max_seconds": 600}


def _state(bridge: Any) -> tuple[list[str], Any]:
    names = [o["name"] for o in bridge.call("scene_info")[0]["objects"]]
    return names, bridge.call("memory_stats")[0]["datablocks"]


def _after(seconds: float) -> Any:
    t0 = time.monotonic()
    return lambda: time.monotonic() - t0 > seconds


@contextmanager
def _raw_client(bridge: Any) -> Iterator[socket.socket]:
    """A bare authenticated connection to the session's bridge, to send frames by hand."""
    proc = bridge.process
    raw = socket.create_connection(("127.0.0.1", proc.port), timeout=10)
    try:
        protocol.send(raw, {"id": 0, "op": "hello", "args": {"token": proc.token}})
        assert protocol.recv(raw).header["ok"]
        yield raw
    finally:
        raw.close()


def _check_progress(frames: list[dict[str, Any]], total: float) -> None:
    done = [f["done"] for f in frames]
    assert done == sorted(done), "progress must not go backwards"
    assert all(f["total"] == total for f in frames)
    assert all(isinstance(f["message"], str) and f["message"] for f in frames)


def test_growth_reports_every_iteration_span_and_ends_at_the_total(clean) -> None:
    frames: list[dict[str, Any]] = []
    res, _ = clean.call(
        "differential_growth", {"preset": "disc", "iterations": 120}, on_progress=frames.append
    )
    assert res["growth"]["iterations"] == 120
    _check_progress(frames, 120)
    # Throttled to a few frames a second, and the last iteration always goes out.
    assert len(frames) >= 2 and frames[-1]["done"] == 120
    assert "vertices" in frames[-1]["message"]


def test_cancelling_growth_stops_it_at_once_and_changes_nothing(clean) -> None:
    clean.call("build_vessel", {"spine": [[0, 0, 0], [0, 0, 1]], "name": "Kept"})
    before = _state(clean)
    starts = clean.process.starts
    frames: list[dict[str, Any]] = []
    t0 = time.monotonic()
    with pytest.raises(BridgeError) as err:
        clean.call(
            "differential_growth", LONG_GROWTH, on_progress=frames.append, cancelled=_after(1.0)
        )
    took = time.monotonic() - t0
    assert err.value.etype == protocol.CANCELLED and err.value.stopped
    assert "nothing was changed" in err.value.message
    assert took < 4.0, f"stopping took {took:.1f} s"
    assert frames and frames[-1]["done"] < LONG_GROWTH["iterations"]
    assert _state(clean) == before
    assert clean.process.starts == starts, "a cooperative stop needs no restart"


def test_a_passed_time_limit_stops_the_operation_without_a_restart(clean) -> None:
    before = _state(clean)
    starts = clean.process.starts
    t0 = time.monotonic()
    with pytest.raises(BridgeError) as err:
        clean.call("differential_growth", LONG_GROWTH, timeout=1.0)
    assert err.value.etype == protocol.TIMEOUT and "nothing was changed" in err.value.message
    assert time.monotonic() - t0 < 4.0
    assert _state(clean) == before and clean.process.starts == starts


def test_colonization_reports_progress_and_can_be_cancelled(clean) -> None:
    args = {
        "attractor_count": 60_000,
        "attractor_radii": [1.0, 1.0, 1.0],
        "roots": [[0.0, 0.0, -1.2]],
        "step": 0.004,
        "max_iterations": 20_000,
    }
    before = _state(clean)
    frames: list[dict[str, Any]] = []
    with pytest.raises(BridgeError) as err:
        clean.call("space_colonization", args, on_progress=frames.append, cancelled=_after(1.5))
    assert err.value.etype == protocol.CANCELLED and err.value.stopped
    _check_progress(frames, 20_000)
    assert len(frames) >= 2 and "nodes" in frames[-1]["message"]
    assert _state(clean) == before


def test_a_client_that_drops_its_connection_cancels_its_request(clean) -> None:
    # A raw client starts a long growth, then vanishes: the bridge must not keep growing for
    # nobody, so the next call (on the server's own connection) is answered within seconds.
    with _raw_client(clean) as raw:
        protocol.send(raw, {"id": 1, "op": "differential_growth", "args": LONG_GROWTH})
        first = protocol.recv(raw)  # a progress frame: the growth is running
        assert first.header["id"] == 1 and "progress" in first.header
    t0 = time.monotonic()
    clean.call("ping")
    assert time.monotonic() - t0 < 4.0
    assert clean.call("scene_info")[0]["objects"] == []


def test_a_cancel_frame_for_an_answered_request_is_ignored(clean) -> None:
    with _raw_client(clean) as raw:
        protocol.send(raw, {"id": 1, "op": "ping"})
        assert protocol.recv(raw).header["ok"]
        protocol.send(raw, {"id": 1, "op": protocol.CANCEL_OP})  # late: no reply, no effect
        protocol.send(raw, {"id": 2, "op": "ping"})
        reply = protocol.recv(raw).header
        assert reply["id"] == 2 and reply["ok"]


def test_a_cycles_render_reports_samples_and_a_cancel_replaces_the_bridge(clean) -> None:
    clean.call("build_vessel", {"spine": [[0, 0, 0], [0, 0, 1]], "name": "Kept"})
    before = _state(clean)
    frames: list[dict[str, Any]] = []
    clean.call(
        "render_views",
        {"engine": "cycles", "samples": 8, "size": 96, "views": ["front", "side"]},
        on_progress=frames.append,
    )
    _check_progress(frames, 2)
    assert any("sample" in f["message"] for f in frames)
    assert any(f["stoppable"] is False for f in frames) and frames[-1]["done"] == 2

    starts = clean.process.starts
    t0 = time.monotonic()
    with pytest.raises(BridgeError) as err:
        clean.call(
            "render_views",
            {"engine": "cycles", "samples": 4096, "size": 1024},
            cancelled=_after(1.5),
        )
    took = time.monotonic() - t0
    assert err.value.etype == protocol.CANCELLED
    assert "cannot stop midway" in err.value.message and "restored" in err.value.message
    assert took < 30.0, f"stopping took {took:.1f} s"
    assert clean.process.starts == starts + 1
    assert _state(clean)[0] == before[0]  # the scene came back from the journal
    _, att = clean.call("render_views", {"size": 64})
    assert att["view_three_quarter"].startswith(b"\x89PNG")


def test_requests_pipelined_behind_a_running_one_are_answered_in_order(clean) -> None:
    with _raw_client(clean) as raw:
        protocol.send(raw, {"id": 1, "op": "differential_growth", "args": LONG_GROWTH})
        protocol.send(raw, {"id": 2, "op": "ping"})
        time.sleep(0.5)
        protocol.send(raw, {"id": 1, "op": protocol.CANCEL_OP})
        replies = []
        while len(replies) < 2:
            h = protocol.recv(raw).header
            if "ok" in h:
                replies.append((h["id"], h["ok"], (h.get("error") or {}).get("type")))
        assert replies == [(1, False, protocol.CANCELLED), (2, True, None)]
