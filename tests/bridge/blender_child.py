"""Blender-side halves of the GUI-host and extension tests, run as a child process.

    python tests/bridge/blender_child.py timer RESULT.json          (the checkout's code)
    python tests/bridge/blender_child.py extension RESULT.json ZIP  (the installed extension)

Each scenario imports bpy (which the pytest process never does), drives the timer host's
`poll` on this main thread exactly as the bpy timer would (timers never fire in module mode),
while a real client works from a thread, and writes what it observed to RESULT.json for the
test functions to check. A crash shows up as a missing result plus the child's stderr.
Written for Python 3.11 as well: the extension scenario also runs under Blender 5.0.
"""

from __future__ import annotations

import json
import logging
import os
import socket
import sys
import threading
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

log = logging.getLogger("blender_child")

PACKAGE = "bl_ext.user_default.blender_procedural"


def drive(host: Any, client: Callable[[], Any], limit: float = 120.0) -> Any:
    """Run client() in a thread while this (main) thread polls the host; client's result."""
    box: dict[str, Any] = {}

    def target() -> None:
        try:
            box["value"] = client()
        except BaseException as exc:  # handed to the main thread, which re-raises it
            box["error"] = exc
            box["trace"] = traceback.format_exc()

    thread = threading.Thread(target=target, name="client", daemon=True)
    thread.start()
    deadline = time.monotonic() + limit
    while thread.is_alive():
        if time.monotonic() > deadline:
            raise TimeoutError(f"client still running after {limit} s")
        interval = host.poll()
        assert interval is not None, "poll unregistered itself while the host runs"
        time.sleep(min(interval, 0.005))
    if "error" in box:
        raise RuntimeError(f"client failed:\n{box['trace']}")
    return box.get("value")


def helix(n: int = 60) -> list[list[float]]:
    import math

    return [[math.cos(t), math.sin(t), 0.2 * t] for t in (6.0 * i / (n - 1) for i in range(n))]


def raw_exchange(port: int, data: bytes, shut: bool = True, timeout: float = 10.0) -> bytes:
    """Send raw bytes, half-close, and read everything until the bridge closes."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
        try:
            s.sendall(data)
            if shut:
                s.shutdown(socket.SHUT_WR)
        except OSError:
            pass  # the bridge may already have answered and closed
        chunks = []
        try:
            while chunk := s.recv(65536):
                chunks.append(chunk)
        except OSError:
            pass
        return b"".join(chunks)


def first_error_type(raw: bytes) -> str | None:
    """The error type in the first reply frame of raw bytes (None: no complete frame)."""
    from blender_bridge import protocol

    if len(raw) < protocol.PREFIX.size:
        return None
    _, head_len, _payload_len = protocol.PREFIX.unpack(raw[: protocol.PREFIX.size])
    head = raw[protocol.PREFIX.size : protocol.PREFIX.size + head_len]
    frame = protocol.decode(head, b"")
    return (frame.header.get("error") or {}).get("type")


def timer_scenario(out: dict[str, Any]) -> None:
    """The checkout's TimerHost: auth, garbage, partial and pipelined frames, hook, undo."""
    import bpy

    from blender_bridge import dispatch, protocol, timer_host
    from server.bridge_client import BridgeClient, BridgeError

    bpy.ops.wm.read_factory_settings(use_empty=True)
    # The interface always has a first undo step; module mode starts without one.
    bpy.ops.ed.undo_push(message="initial")
    dispatch.load_operations()
    timer_host.HANDSHAKE_TIMEOUT = 0.5  # the silent-client check below need not wait 10 s
    hooks: list[str] = []

    def hook(name: str) -> None:
        hooks.append(name)
        timer_host.push_undo_step(name)

    token = "t0ken-for-the-timer-test"
    out_dir = Path(os.environ.get("BP_TEST_OUT", ".")).resolve()
    host = timer_host.TimerHost(
        token, dispatch.Settings(out_dir=out_dir), port=0, after_mutation=hook
    )
    port = host.port

    def hello_bytes() -> bytes:
        return b"".join(
            bytes(p) for p in protocol.encode({"id": 0, "op": "hello", "args": {"token": token}})
        )

    def client() -> dict[str, Any]:
        r: dict[str, Any] = {}
        try:
            BridgeClient("127.0.0.1", port, "wrong-token").call("ping")
            r["wrong_token"] = "accepted"
        except BridgeError as exc:
            r["wrong_token"] = exc.etype
        op_first = b"".join(
            bytes(p) for p in protocol.encode({"id": 1, "op": "clear_scene", "args": {}})
        )
        r["op_before_hello"] = first_error_type(raw_exchange(port, op_first))
        garbage = [
            b"GET / HTTP/1.1\r\n\r\n",
            protocol.PREFIX.pack(protocol.MAGIC, 1 << 30, 0),
            protocol.PREFIX.pack(protocol.MAGIC, 5, 1 << 50) + b"hello",
            protocol.PREFIX.pack(protocol.MAGIC, 4, 0) + b"\xff\xff\xff\xff",
            b"\x00" * 3,
            protocol.PREFIX.pack(protocol.MAGIC, 20, 0) + b'{"op": "hello"',
            # A hello may not carry a payload: refused before 1 MiB is allocated.
            protocol.PREFIX.pack(protocol.MAGIC, 2, 1 << 20) + b"{}",
        ]
        r["garbage"] = [first_error_type(raw_exchange(port, g)) for g in garbage]
        # After authenticating, a broken frame is answered and the connection closed.
        r["garbage_after_hello"] = raw_exchange(port, hello_bytes() + b"BPR2" + b"\x00" * 12)[
            -200:
        ].count(b"protocol_error")

        # A silent client is dropped after the handshake time limit.
        with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
            t0 = time.monotonic()
            r["silent_closed"] = s.recv(16) == b""
            r["silent_seconds"] = time.monotonic() - t0

        # One frame dribbled in pieces, and three requests in one write, each answered in order.
        with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
            s.sendall(hello_bytes())
            assert protocol.recv(s).header["ok"]
            ping = b"".join(bytes(p) for p in protocol.encode({"id": 7, "op": "ping", "args": {}}))
            for i in range(0, len(ping), 5):
                s.sendall(ping[i : i + 5])
                time.sleep(0.002)
            reply = protocol.recv(s).header
            r["dribbled"] = [reply["id"], reply["ok"], reply["result"]["pong"]]
            three = b"".join(
                bytes(p)
                for i in (11, 12, 13)
                for p in protocol.encode({"id": i, "op": "ping", "args": {}})
            )
            s.sendall(three)
            r["pipelined"] = [protocol.recv(s).header["id"] for _ in range(3)]

        c = BridgeClient("127.0.0.1", port, token)
        r["ping"] = c.call("ping")[0]["pong"]
        res, _ = c.call("build_vessel", {"spine": helix(), "radius": 0.1, "name": "First"})
        r["first"] = {"name": res["name"], "watertight": res["stats"]["watertight"]}
        try:
            c.call("build_vessel", {"spine": helix(), "radius": -1.0})
            r["bad_build"] = "accepted"
        except BridgeError as exc:
            r["bad_build"] = [exc.etype, exc.field]
        # A reply far larger than the socket buffers: written across many polls.
        big = [[0.0, 0.0, 0.01 * i] for i in range(2000)]
        res, _ = c.call(
            "build_vessel", {"spine": big, "radius": 0.1, "segments": 64, "name": "Big"}
        )
        _, att = c.call("mesh_arrays", {"name": res["name"]})
        r["big_vertices"] = [int(att["vertices"].shape[0]), res["stats"]["vertices"]]
        r["big_bytes"] = int(sum(a.nbytes for a in att.values()))
        try:
            c.call("shutdown")
            r["shutdown"] = "accepted"
        except BridgeError as exc:
            r["shutdown"] = exc.etype
        try:
            c.call("viewport_screenshot")
            r["viewport"] = "accepted"
        except BridgeError as exc:
            r["viewport"] = [exc.etype, exc.message]
        r["ping_after"] = c.call("ping")[0]["pong"]
        r["clients_while_connected"] = host.clients
        c.close()
        return r

    out.update(drive(host, client))
    out["hooks"] = list(hooks)
    out["requests"] = host.requests
    # Let the host notice the closed connection.
    for _ in range(20):
        host.poll()
        time.sleep(0.005)
    out["clients_after"] = host.clients
    names = lambda: sorted(o.name for o in bpy.context.scene.objects)  # noqa: E731
    out["before_undo"] = names()
    bpy.ops.ed.undo()
    out["after_one_undo"] = names()
    bpy.ops.ed.undo()
    out["after_two_undos"] = names()

    # Outside Object Mode the GUI host refuses changes (reads still work).
    mesh = bpy.data.meshes.new("EditMe")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new("EditMe", mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    out["mode"] = bpy.context.mode

    def in_edit_mode() -> dict[str, Any]:
        c = BridgeClient("127.0.0.1", port, token)
        try:
            c.call("build_vessel", {"spine": helix(), "name": "InEdit"})
            refused: Any = "accepted"
        except BridgeError as exc:
            refused = [exc.etype, "Object Mode" in exc.message]
        read = c.call("scene_info")[0]["count"]
        c.close()
        return {"build": refused, "scene_info_count": read}

    out["edit_mode"] = drive(host, in_edit_mode)
    bpy.ops.object.mode_set(mode="OBJECT")

    def progress_and_cancel() -> dict[str, Any]:
        # The timer host has no thread of its own: the operation itself writes its progress
        # frames and reads the cancel frame between iterations (timer_host.ConnChannel).
        c = BridgeClient("127.0.0.1", port, token)
        frames: list[dict[str, Any]] = []
        c.call("differential_growth", {"preset": "disc", "iterations": 60, "name": "Grown"},
               on_progress=frames.append)  # fmt: skip
        r: dict[str, Any] = {"frames": [[f["done"], f["total"]] for f in frames]}
        shots: list[dict[str, Any]] = []  # Cycles samples come from Blender's render threads
        c.call("render_views", {"engine": "cycles", "samples": 16, "size": 96},
               on_progress=shots.append)  # fmt: skip
        r["render_messages"] = [f["message"] for f in shots]
        before = sorted(o.name for o in bpy.context.scene.objects)
        t0 = time.monotonic()
        try:
            c.call("differential_growth",
                   {"preset": "disc", "iterations": 10_000, "max_seconds": 600},
                   cancelled=lambda: time.monotonic() - t0 > 1.0)  # fmt: skip
            r["cancel"] = "finished"
        except BridgeError as exc:
            r["cancel"] = [exc.etype, exc.stopped]
        r["cancel_seconds"] = time.monotonic() - t0
        r["unchanged"] = before == sorted(o.name for o in bpy.context.scene.objects)
        r["ping"] = c.call("ping")[0]["pong"]
        c.close()
        return r

    out["progress"] = drive(host, progress_and_cancel)
    host.close()
    out["poll_after_close"] = host.poll()
    out["timer_registered_after_close"] = host.timer_registered()


def strip_editable_finders() -> None:
    """Hide an editable install of this project, so imports resolve to the extension's wheel."""
    sys.meta_path[:] = [
        f for f in sys.meta_path if not str(getattr(f, "__module__", "")).startswith("__editable__")
    ]
    sys.path_hooks[:] = [
        h
        for h in sys.path_hooks
        if not str(getattr(h, "__module__", "")).startswith("__editable__")
    ]
    sys.path_importer_cache.clear()


def extension_scenario(out: dict[str, Any], zip_path: str) -> None:
    """Install the built zip into a fresh user folder; register, imports, one real call."""
    strip_editable_finders()
    import bpy

    out["blender"] = bpy.app.version_string
    out["python"] = "{}.{}".format(*sys.version_info[:2])
    bpy.ops.wm.read_factory_settings(use_empty=True)
    t0 = time.perf_counter()
    status = bpy.ops.extensions.package_install_files(
        filepath=zip_path, repo="user_default", enable_on_install=True
    )
    out["install"] = sorted(status)
    out["install_seconds"] = round(time.perf_counter() - t0, 2)
    out["enabled"] = PACKAGE in bpy.context.preferences.addons
    out["panel_registered"] = hasattr(bpy.types, "PROCEDURAL_PT_bridge")
    out["start_operator"] = hasattr(bpy.types, "PROCEDURAL_OT_bridge_start")

    # Blender's own Python has no scipy; this venv's would mask the extension's, so look
    # there first, as Blender effectively does (numpy still comes from "Blender", the venv).
    local = Path(bpy.utils.user_resource("EXTENSIONS", path=".local")).resolve()
    site = local / "lib" / "python{}.{}".format(*sys.version_info[:2]) / "site-packages"
    sys.path.insert(0, str(site))
    out["site_packages"] = str(site)

    import numpy
    import scipy
    import scipy.spatial

    import blender_bridge
    import recipes
    import recipes.frames
    from blender_bridge import timer_host, ui
    from blender_bridge.ui import lifecycle, state
    from server.bridge_client import BridgeClient

    out["from_extension"] = {
        m.__name__: Path(m.__file__).resolve().is_relative_to(site)
        for m in (blender_bridge, recipes, scipy, timer_host, ui)
    }
    out["numpy"] = numpy.__version__
    out["scipy"] = scipy.__version__
    out["kdtree"] = int(scipy.spatial.cKDTree(numpy.eye(3)).query([1.0, 0.0, 0.0])[1])
    frames = recipes.frames.rotation_minimizing_frames(numpy.array(helix()))
    out["frames"] = [int(x) for x in frames.tangents.shape]
    from recipes import native

    # The kernels the extension ships for this platform, loaded from its site-packages.
    out["kernels"] = str(native.candidate()) if native.lib() is not None else None

    prefs = bpy.context.preferences.addons[PACKAGE].preferences
    prefs.port = 0  # any free port: a fixed one could be taken on a CI machine
    out["start"] = sorted(bpy.ops.procedural.bridge_start())
    host = lifecycle.current_host()
    out["timer_registered"] = host.timer_registered()
    token = state.load_token()
    token_file = Path(bpy.utils.extension_path_user(PACKAGE)) / state.TOKEN_FILE
    out["token_file_mode"] = oct(token_file.stat().st_mode & 0o777)
    out["token_in_settings"] = (
        token in lifecycle.mcp_settings() and str(host.port) in lifecycle.mcp_settings()
    )

    def client() -> dict[str, Any]:
        c = BridgeClient("127.0.0.1", host.port, token)
        ping, _ = c.call("ping")
        res, _ = c.call("build_vessel", {"spine": helix(), "radius": 0.1, "name": "Ext"})
        c.close()
        return {"ping_blender": ping["blender"], "stats": res["stats"], "name": res["name"]}

    out.update(drive(host, client))
    out["objects"] = sorted(o.name for o in bpy.context.scene.objects)

    # Opening another file keeps the bridge: its timer is persistent.
    bpy.ops.wm.read_homefile(use_empty=True)
    out["after_new_file"] = {
        "same_host": lifecycle.current_host() is host,
        "timer_registered": host.timer_registered(),
        "ping": drive(
            host, lambda: BridgeClient("127.0.0.1", host.port, token).call("ping")[0]["pong"]
        ),
    }
    bpy.ops.procedural.bridge_stop()
    out["stopped"] = lifecycle.current_host() is None

    # "Start with Blender": the load_post handler (and the startup timer) start it.
    prefs.start_with_blender = True
    lifecycle.on_load_post()
    started = lifecycle.current_host()
    out["autostarted"] = started is not None and started.running and started.timer_registered()
    prefs.start_with_blender = False
    bpy.ops.preferences.addon_disable(module=PACKAGE)
    out["panel_after_disable"] = hasattr(bpy.types, "PROCEDURAL_PT_bridge")
    out["running_after_disable"] = lifecycle.current_host() is not None


def main() -> int:
    logging.basicConfig(level=logging.WARNING, stream=sys.stderr)
    scenario, result_path = sys.argv[1], Path(sys.argv[2])
    out: dict[str, Any] = {"scenario": scenario}
    try:
        if scenario == "timer":
            timer_scenario(out)
        elif scenario == "extension":
            extension_scenario(out, sys.argv[3])
        else:
            raise SystemExit(f"unknown scenario {scenario!r}")
        out["completed"] = True
    except Exception:
        out["completed"] = False
        out["traceback"] = traceback.format_exc()
    result_path.write_text(json.dumps(out, indent=1, default=str))
    # bpy's atexit work can take long or print noise; the result is written.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0 if out["completed"] else 1)


if __name__ == "__main__":
    main()
