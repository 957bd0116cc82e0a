"""Faults injected into a real headless bridge: kills, timeouts, concurrent clients, load."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from server.bridge import Bridge
from server.bridge_client import BridgeClient, BridgeError
from server.config import Settings
from tests.conftest import require_blender

pytestmark = pytest.mark.blender

SPINE = [[float(np.cos(t)), float(np.sin(t)), 0.1 * t] for t in np.linspace(0, 4, 40)]


@pytest.fixture
def own_bridge(tmp_path: Path):
    """A bridge of the test's own, since these tests kill it."""
    require_blender()
    b = Bridge(Settings(out_dir=tmp_path, bridge_port=None, bridge_token=None, call_timeout=60))
    b.start()
    yield b
    b.stop()


def test_sigkill_during_a_long_operation_keeps_completed_objects(own_bridge) -> None:
    own_bridge.call("build_vessel", {"spine": SPINE, "name": "Done"})
    stats = own_bridge.call("object_info", {"name": "Done"})[0]["stats"]
    pid = own_bridge.call("ping")[0]["pid"]
    errors: list[BridgeError] = []

    def long_render() -> None:
        try:
            own_bridge.call("render_views", {"engine": "cycles", "samples": 4096, "size": 1024})
        except BridgeError as exc:
            errors.append(exc)

    t = threading.Thread(target=long_render)
    t.start()
    time.sleep(1.5)  # the render is under way (it takes far longer than this)
    os.kill(pid, signal.SIGKILL)
    t.join(60)
    assert errors and errors[0].etype == "bridge_crashed"
    assert "restored" in errors[0].message
    info = own_bridge.call("object_info", {"name": "Done"})[0]
    assert info["stats"] == stats
    assert own_bridge.call("ping")[0]["pid"] != pid


def test_sigkill_right_after_a_build_keeps_it(own_bridge) -> None:
    for i in range(3):
        own_bridge.call("build_vessel", {"spine": SPINE, "radius": 0.05 * (i + 1), "name": f"V{i}"})
    before = {o["name"]: o for o in own_bridge.call("scene_info")[0]["objects"]}
    os.kill(own_bridge.call("ping")[0]["pid"], signal.SIGKILL)
    time.sleep(0.3)
    with pytest.raises(BridgeError) as exc:
        own_bridge.call("scene_info")
    assert exc.value.etype == "bridge_crashed"
    after = {o["name"]: o for o in own_bridge.call("scene_info")[0]["objects"]}
    assert after == before


def test_timeout_gives_a_clear_error_and_a_working_bridge(own_bridge) -> None:
    own_bridge.call("build_vessel", {"spine": SPINE, "name": "Kept"})
    with pytest.raises(BridgeError) as exc:
        own_bridge.call(
            "render_views", {"engine": "cycles", "samples": 4096, "size": 1024}, timeout=1.0
        )
    assert exc.value.etype == "timeout" and "restarted" in exc.value.message
    names = [o["name"] for o in own_bridge.call("scene_info", timeout=30)[0]["objects"]]
    assert names == ["Kept"]


@pytest.mark.slow
def test_8_concurrent_clients_x_100_calls_are_serialized_and_replies_never_cross(
    own_bridge,
) -> None:
    port, token = own_bridge.process.port, own_bridge.process.token
    n_clients, n_calls = 8, 100
    failures: list[str] = []

    def client(c: int) -> None:
        cl = BridgeClient("127.0.0.1", port, token, timeout=60)
        try:
            for i in range(n_calls):
                name = f"C{c}_{i}"
                res, _ = cl.call("build_vessel", {"spine": SPINE, "name": name, "segments": 3 + c})
                if res["name"] != name or res["stats"]["vertices"] != 40 * (3 + c):
                    failures.append(f"{name}: got {res['name']} {res['stats']['vertices']}")
        except Exception as exc:  # collected and asserted below
            failures.append(repr(exc))
        finally:
            cl.close()

    threads = [threading.Thread(target=client, args=(c,)) for c in range(n_clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(300)
    assert not failures
    assert own_bridge.call("scene_info")[0]["count"] == n_clients * n_calls


@pytest.mark.slow
def test_1000_build_stats_delete_cycles_return_to_baseline(own_bridge) -> None:
    own_bridge.call("build_vessel", {"spine": SPINE, "name": "Warm"})
    own_bridge.call("delete_objects", {"names": ["Warm"]})
    base = own_bridge.call("memory_stats")[0]
    for i in range(1000):
        res, _ = own_bridge.call(
            "build_vessel", {"spine": SPINE, "name": "Tmp", "radius": 0.01 + i * 1e-5}
        )
        own_bridge.call("object_info", {"name": res["name"]})
        own_bridge.call("delete_objects", {"names": [res["name"]]})
    end = own_bridge.call("memory_stats")[0]
    assert end["datablocks"] == base["datablocks"]
    # Memory may wobble with the allocator; a leak of one tube per cycle would be ~20 MB.
    assert end["rss_mb"] - base["rss_mb"] < 15
