"""Kinematic tools over the real headless bridge: wall time per call (client round trip,
validation, the recipe, Blender data creation, statistics) and the bridge's own elapsed_ms.

Run: .venv/bin/python benchmarks/bench_kinematic.py  (needs the bpy wheel)
"""

from __future__ import annotations

import os
import platform
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from server.app import load_tools
from server.bridge import Bridge
from server.config import Settings
from server.tools.base import TOOLS

NOISE = [{"type": "noise", "frequency": 3.0, "seed": 42}]
CASES = [
    (
        "grow_path",
        "propagate, 1,000,000 steps, curve only",
        {"steps": 999_999, "alpha_deg": 0.3, "beta_deg": 0.2, "step_length": 0.001},
    ),
    (
        "grow_path",
        "propagate, 100,000 steps + tube (12 sides)",
        {
            "steps": 100_000,
            "alpha_deg": 0.3,
            "beta_deg": 0.2,
            "step_length": 0.001,
            "sweep_radius": 0.002,
        },
    ),
    (
        "grow_path",
        "tropism noise, 100,000 steps (W 0.25)",
        {"mode": "tropism", "steps": 100_000, "W": 0.25, "influences": NOISE},
    ),
    (
        "grow_path",
        "tropism noise, 100,000 steps, exact noise",
        {
            "mode": "tropism",
            "steps": 100_000,
            "W": 0.25,
            "influences": [{**NOISE[0], "subdivisions": 0}],
        },
    ),
    (
        "grow_path",
        "waypoints, 1,000 turns x 8 fillet steps",
        {
            "mode": "waypoints",
            "step_length": 0.01,
            "waypoints": [
                {"distance": 0.1, "direction": d}
                for d in ([1, 0, 0], [0, 0, 1], [0, 1, 0], [0, 0, 1]) * 250
            ],
        },
    ),
    (
        "build_helix",
        "B-DNA, 10,000 bp, tubes + rungs, one object",
        {"preset": "b_dna", "steps": 10_000},
    ),
    (
        "build_helix",
        "collagen, 10,000 steps, 3 curves",
        {"preset": "collagen", "steps": 10_000, "sweep": False},
    ),
    ("build_shell", "heart, 128 segments x 259 rings", {"segments": 128, "rings_between": 128}),
    (
        "build_vertebral_column",
        "24 bodies, separate objects",
        {"preset": "custom", "count": 24, "angles_deg": 3.0},
    ),
    ("run_preset", "coronary_lad", {"name": "coronary_lad"}),
    ("run_preset", "lumbar_spine", {"name": "lumbar_spine"}),
]


def main() -> None:
    load_tools()
    b = Bridge(
        Settings(
            out_dir=Path(tempfile.mkdtemp()), bridge_host=None, bridge_port=None, bridge_token=None
        )
    )
    b.start()
    try:
        ping = b.call("ping")[0]
        print(
            f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"numpy {np.__version__}, Blender {ping['blender']} (headless bpy)"
        )
        print(f"{'tool':24s} {'case':46s} {'wall s':>8s} {'bridge s':>9s}  result")
        for tool, label, raw in CASES:
            args = TOOLS[tool].args(**raw).model_dump()
            best = None
            for _ in range(3):
                b.call("clear_scene")
                t = time.perf_counter()
                res, _ = b.call(tool, args, timeout=600)
                wall = time.perf_counter() - t
                if best is None or wall < best[0]:
                    best = (wall, res["elapsed_ms"] / 1e3, res)
            wall, inside, res = best
            size = ""
            if res.get("path"):
                size = f"{res['path']['stats']['points']:,} path points"
            objs = res.get("objects") or ([res] if "stats" in res else [])
            if res.get("tube"):
                objs = [res["tube"]]
            verts = sum((o.get("stats") or {}).get("vertices", 0) for o in objs)
            if verts:
                size += f"{', ' if size else ''}{verts:,} vertices"
            print(f"{tool:24s} {label:46s} {wall:8.3f} {inside:9.3f}  {size}")
        b.call("clear_scene")
        b.call(
            "grow_path",
            TOOLS["grow_path"]
            .args(steps=999_999, beta_deg=0.1, step_length=0.001, name="Long")
            .model_dump(),
        )
        t = time.perf_counter()
        _, att = b.call("curve_points", {"name": "Long"})
        print(
            f"{'curve_points':24s} {'read back 1,000,000 points':46s} {time.perf_counter() - t:8.3f}"
        )
        assert att["points"].shape == (1_000_000, 3)
    finally:
        b.stop()


if __name__ == "__main__":
    main()
