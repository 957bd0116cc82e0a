"""What an agent waits for: `build_vessel` over MCP stdio against the build in one process,
with the split of the call.

In this process (the bpy wheel), each stage of the bridge's build_vessel run apart, best of
`--repeat`: the contract's validation of the spine; the frames (recipes/frames.py); the
build (the default Geometry Nodes layout into a mesh object); the read-back of the evaluated
mesh (views of Blender's arrays, meshes.mesh_view) and its statistics (the report every
geometry tool returns); the journal's record and flush (change_log.py); the reply's
encoding. "In-process build" = frames + build: what
`bench_tube.py` times, and the issue's yardstick (a call over MCP at most 2x of it).

Over MCP: `python -m server serve` as a client launches it, the SDK's stdio client calling
`build_vessel` with the spine as a JSON list, the object deleted between calls; best and p50.
What the in-process stages do not cover (the server's own validation, JSON-RPC, the socket
transfer, the result model) is the rest. Beside each JSON call, in turn: the same request
refused by the server's validation (the floor of any call carrying that spine) and the
spine sent as a .npy file, each with its ratio to the in-process build.

    .venv/bin/python benchmarks/bench_call.py [--rings 2000 20000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import anyio
import numpy as np
from mcp import ClientSession, StdioServerParameters
from mcp.client.stdio import stdio_client

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

SEGMENTS = 32
#: The three ways over_stdio calls build_vessel, as the report names them.
WAYS = {"json": "over MCP stdio", "refused": "refused (floor)", "file": "spine as .npy"}


def helix(n: int) -> np.ndarray:
    t = np.linspace(0, 20 * np.pi, n)
    return np.column_stack([np.cos(t), np.sin(t), 0.05 * t])


def best(fn: Callable[[], Any], repeat: int, undo: Callable[[], None] | None = None) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
        if undo is not None:
            undo()
    return min(times)


def in_process(rings: int, repeat: int, out: Path) -> dict[str, float]:
    """Seconds of each stage of the bridge's build_vessel, in this process."""
    import bpy

    from blender_bridge import change_log, dispatch, protocol
    from blender_bridge.contracts.vessel import BuildVesselArgs
    from blender_bridge.meshes import mesh_object, mesh_view, tube_mesh
    from blender_bridge.scene import object_report
    from recipes import sections
    from recipes.frames import rotation_minimizing_frames
    from recipes.measure import mesh_stats

    bpy.ops.wm.read_factory_settings(use_empty=True)
    spine = helix(rings)
    raw = {"spine": spine, "segments": SEGMENTS, "name": "V"}
    ctx = {"roots": [out]}
    params = BuildVesselArgs.model_validate(raw, context=ctx)
    section = sections.circle(SEGMENTS)
    r = np.full(rings, 0.1)
    frames = rotation_minimizing_frames(params.spine)

    def build() -> Any:
        me = tube_mesh(
            "V", frames.points, frames.normals, frames.binormals, r, r, section, False, True
        )
        return mesh_object("V", me, recipe={"tool": "build_vessel"}, smooth=True)

    def remove() -> None:
        for o in list(bpy.data.objects):
            bpy.data.objects.remove(o)
        for m in list(bpy.data.meshes):
            bpy.data.meshes.remove(m)

    t: dict[str, float] = {}
    t["validate"] = best(lambda: BuildVesselArgs.model_validate(raw, context=ctx), repeat)
    t["frames"] = best(lambda: rotation_minimizing_frames(params.spine), repeat)
    t["build"] = best(build, repeat, remove)
    obj = build()

    def view() -> None:
        with mesh_view(obj):
            pass

    t["read back"] = best(view, repeat)  # object_report measures the mesh in place
    with mesh_view(obj) as arrays:
        t["statistics"] = best(lambda: mesh_stats(arrays), repeat)
    report = object_report(obj)
    out.mkdir(parents=True, exist_ok=True)
    log = change_log.ChangeLog(out / "bench.blend", "bench")

    def journal() -> None:
        log.append([change_log.record_of("build_vessel", params, raw, {})])

    t["journal"] = best(journal, repeat)
    log.close()
    t["reply"] = best(
        lambda: b"".join(
            bytes(p) for p in protocol.encode({"id": 1, "ok": True, "result": report})
        ),
        repeat,
    )
    dispatch.load_operations()
    settings = dispatch.Settings(out_dir=out, max_vertices=50_000_000, version="bench")

    def handle() -> None:
        header = {"id": 1, "op": "build_vessel", "args": {**raw, "spine": spine.tolist()}}
        reply, _ = dispatch.handle(header, {}, settings)
        assert reply["ok"], reply

    t["dispatch, whole"] = best(handle, repeat, remove)
    return t


def over_stdio(rings: int, repeat: int, out: Path) -> dict[str, list[float]]:
    """Seconds of each call over MCP stdio, three ways: the spine as a JSON list (what the
    split above accounts for); the same request refused by the server's own validation
    (segments=2), the floor of any call carrying that spine before Blender does anything;
    and the spine as a .npy file in the output directory, which travels by name."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("BP_")}
    params = StdioServerParameters(
        command=sys.executable, args=["-m", "server", "serve", "--out-dir", str(out)], env=env
    )
    spine = helix(rings)
    out.mkdir(parents=True, exist_ok=True)
    np.save(out / "spine.npy", spine)
    ways = {
        "json": {"spine": spine.tolist(), "segments": SEGMENTS, "name": "V"},
        "refused": {"spine": spine.tolist(), "segments": 2, "name": "V"},
        "file": {"spine": "spine.npy", "segments": SEGMENTS, "name": "V"},
    }

    async def go() -> dict[str, list[float]]:
        async with stdio_client(params) as (read, write), ClientSession(read, write) as c:
            await c.initialize()
            times: dict[str, list[float]] = {way: [] for way in ways}
            for i in range(repeat + 1):
                for way, args in ways.items():
                    t0 = time.perf_counter()
                    r = await c.call_tool("build_vessel", args)
                    if i:  # the first round warms up (Blender's start, the node group)
                        times[way].append(time.perf_counter() - t0)
                    assert r.is_error == (way == "refused"), r.content
                    if not r.is_error:
                        d = await c.call_tool("delete_objects", {"names": ["V"]})
                        assert not d.is_error, d.content
            return times

    return anyio.run(go)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--rings", type=int, nargs="+", default=[2000, 20000])
    p.add_argument("--repeat", type=int, default=5)
    a = p.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}; best of {a.repeat}; ms")
    with tempfile.TemporaryDirectory(prefix="bp_call_") as tmp:
        for rings in a.rings:
            stages = in_process(rings, a.repeat, Path(tmp) / f"in{rings}")
            mcp = over_stdio(rings, a.repeat, Path(tmp) / f"mcp{rings}")
            build = stages["frames"] + stages["build"]
            covered = sum(v for k, v in stages.items() if k != "dispatch, whole")
            print(f"\n{rings} rings x {SEGMENTS} ({rings * SEGMENTS:,} vertices)")
            for k, v in stages.items():
                print(f"  {k:18} {v * 1e3:9.1f}")
            print(f"  {'stages summed':18} {covered * 1e3:9.1f}")
            ms = {way: (min(t) * 1e3, statistics.median(t) * 1e3) for way, t in mcp.items()}
            rest = ms["json"][0] - covered * 1e3
            for way, label in WAYS.items():
                best_ms, p50 = ms[way]
                print(
                    f"  {label:18} {best_ms:9.1f} best, {p50:.1f} p50, {best_ms / (build * 1e3):.2f}x"
                )
                if way == "json":
                    print(f"  {'the rest':18} {rest:9.1f} (server, JSON-RPC, socket)")
            print("  (x: over the in-process build; the goal: the JSON call <= 2x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
