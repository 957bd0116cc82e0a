"""A 512 px Workbench preview of a 64k-vertex object, warm: the bridge's render_views against
Blender's own render of the same object in the same process.

Both in this process (the bpy wheel): a 2,000-ring x 32 tube (64,000 vertices), then
- baseline: `bpy.ops.render.render(write_still=True)` of a scene with that object, a camera
  and Workbench at 512 px with the preview's anti-aliasing (FXAA, one sample; Blender's
  default is 8 samples, ~8x the time), written to PNG (what any script would do);
- ours: `render_views` through the bridge's dispatch (the preview scene set up around the
  object, the render, the PNG read back into the reply, the temporary scene removed).
Each warmed by one render first; best and median of `--repeat`.

    .venv/bin/python benchmarks/bench_preview.py [--repeat 10]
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


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeat", type=int, default=10)
    p.add_argument("--size", type=int, default=512)
    a = p.parse_args()
    import bpy

    from blender_bridge import dispatch

    bpy.ops.wm.read_factory_settings(use_empty=True)
    dispatch.load_operations()
    with tempfile.TemporaryDirectory(prefix="bp_preview_") as tmp:
        out = Path(tmp)
        settings = dispatch.Settings(out_dir=out, max_vertices=5_000_000, version="bench")
        t = np.linspace(0, 20 * np.pi, 2000)
        spine = np.column_stack([np.cos(t), np.sin(t), 0.05 * t]).tolist()
        reply, _ = dispatch.handle(
            {"id": 0, "op": "build_vessel", "args": {"spine": spine, "segments": 32, "name": "V"}},
            {},
            settings,
        )
        assert reply["ok"] and reply["result"]["stats"]["vertices"] == 64_000, reply

        def ours() -> None:
            header = {"id": 1, "op": "render_views", "args": {"size": a.size}}
            r, att = dispatch.handle(header, {}, settings)
            assert r["ok"] and att, r

        scene = bpy.context.scene
        cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
        scene.collection.objects.link(cam)
        cam.location = (6, -6, 5)
        cam.rotation_euler = (1.0, 0, 0.785)
        scene.camera = cam
        scene.render.engine = "BLENDER_WORKBENCH"
        scene.display.render_aa = "FXAA"
        scene.render.resolution_x = scene.render.resolution_y = a.size
        scene.render.resolution_percentage = 100
        scene.render.filepath = str(out / "baseline.png")

        def blender() -> None:
            bpy.ops.render.render(write_still=True)

        results = {}
        for name, fn in (("Blender's own render + PNG (baseline)", blender), ("ours", ours)):
            fn()  # warm
            times = []
            for _ in range(a.repeat):
                t0 = time.perf_counter()
                fn()
                times.append(time.perf_counter() - t0)
            results[name] = times
    print(f"load average {os.getloadavg()[0]:.2f}; {a.size} px Workbench, 64,000 vertices")
    for name, times in results.items():
        print(
            f"  {name:40} best {min(times) * 1e3:7.1f} ms, "
            f"median {statistics.median(times) * 1e3:7.1f} ms"
        )
    base, ours_t = (statistics.median(v) for v in results.values())
    print(f"  ours / baseline (median): {ours_t / base:.2f}x; goal: ours <= 300 ms warm")
    return 0


if __name__ == "__main__":
    sys.exit(main())
