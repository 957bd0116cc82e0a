"""What the journal costs a call that changes the scene: before, a save of the whole scene;
now, one flushed record in the change log (blender_bridge/change_log.py), in the same process.

Scene: grids of about 200 MB as a .blend (`--mb`), built in this process with the bpy wheel,
then a small change (build_vessel along a 200-point spine, 6,400 vertices) run through the
bridge's dispatch as the headless host runs it. For each of `--calls` calls, timed apart from
the call itself:
- before (baseline): `journal.save`, the full save the host made after every change
  (write, fsync, shift the generations, rename);
- now: the record made from the call's validated arguments (`JournalKeeper.note`) and its
  append + fsync (`commit`): what the reply waits for.
The checkpoint the host takes when idle (the same full save, nobody waiting) is timed too.

    .venv/bin/python benchmarks/bench_journal.py [--mb 200] [--calls 20]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def big_scene(mb: float) -> None:
    """Grids until the scene's .blend is about `mb` MB (~96 bytes per grid vertex)."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    per_vertex = 96.0
    side = 1000
    count = max(1, round(mb * 1e6 / per_vertex / side**2))
    for i in range(count):
        bpy.ops.mesh.primitive_grid_add(
            x_subdivisions=side, y_subdivisions=side, size=2, location=(3 * i, 0, 0)
        )


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--mb", type=float, default=200.0)
    p.add_argument("--calls", type=int, default=20)
    args = p.parse_args()

    from blender_bridge import dispatch, journal
    from blender_bridge.journal_keeper import JournalKeeper

    big_scene(args.mb)
    dispatch.load_operations()
    with tempfile.TemporaryDirectory(prefix="bp_bench_journal_") as tmp:
        out = Path(tmp)
        settings = dispatch.Settings(out_dir=out, max_vertices=50_000_000, version="bench")
        path = out / "journal" / "session-bench.blend"
        keeper = JournalKeeper(path)
        t0 = time.perf_counter()
        keeper.checkpoint(link=False)
        first = time.perf_counter() - t0
        size_mb = path.stat().st_size / 1e6
        t = np.linspace(0, 8 * np.pi, 200)
        spine = np.column_stack([np.cos(t), np.sin(t), 0.05 * t]).tolist()
        full, logged, calls = [], [], []
        for i in range(args.calls):
            header = {"id": i, "op": "build_vessel", "args": {"spine": spine, "name": f"V{i}"}}
            t0 = time.perf_counter()
            reply, _ = dispatch.handle(header, {}, settings, on_change=keeper.note)
            calls.append(time.perf_counter() - t0)
            assert reply["ok"], reply
            t0 = time.perf_counter()
            keeper.commit()
            logged.append(time.perf_counter() - t0)
            if i < 3:  # the baseline: the whole scene saved after the change (3 are plenty)
                t0 = time.perf_counter()
                journal.save(out / "journal" / "baseline.blend")
                full.append(time.perf_counter() - t0)
        log_bytes = keeper.log.bytes if keeper.log else 0
        t0 = time.perf_counter()
        keeper.checkpoint(link=True)
        idle = time.perf_counter() - t0
        keeper.close()

    def ms(xs: list[float]) -> str:
        return f"p50 {statistics.median(xs) * 1e3:.1f} ms, best {min(xs) * 1e3:.1f} ms"

    print(f"scene .blend: {size_mb:.0f} MB; load average {os.getloadavg()[0]:.1f}")
    print(f"the call itself (build_vessel, 6,400 vertices): {ms(calls)}")
    print(f"before: full save after the change (baseline), {len(full)} calls: {ms(full)}")
    print(f"now: record + append + fsync, {len(logged)} calls: {ms(logged)}")
    print(f"ratio (p50): {statistics.median(full) / statistics.median(logged):.0f}x")
    print(
        f"checkpoint when idle (nobody waits): {idle * 1e3:.0f} ms; the start's: "
        f"{first * 1e3:.0f} ms; log after {args.calls} calls: {log_bytes / 1e3:.0f} kB"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
