"""The graph tools over the real bridge: one headless Blender, each call timed end to end.

Every row is a bridge call (what an MCP tool costs, less JSON validation): wall time of the
round trip (best of --repeat), the operation's own elapsed_ms, and what it made, measured by
the bridge (vertices, watertight, closed shells). Sizes span what an agent asks for.

Usage: python benchmarks/bench_graph_tools.py [--quick] [--repeat N]
Prints a Markdown table (copied into benchmarks/results_graph_tools.md).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from server.bridge import Bridge
from server.config import Settings


def cases(quick: bool) -> list[tuple[str, list[tuple[str, dict[str, Any]]], str, dict[str, Any]]]:
    """(label, setup calls, timed op, its args)."""
    k = 10 if quick else 1
    cloud = lambda n, **kw: ("scatter_points", {"count": n, "seed": 1, "name": "C", **kw})  # noqa: E731
    d10 = lambda n: (30 / (4 * 3.14159 * n)) ** (1 / 3)  # noqa: E731  (~10 neighbours)
    tree = [
        ("scatter_points", {"mode": "sphere", "count": 800 // k, "radii": [1, 1, 1.5], "name": "A"}),
        (
            "space_colonization",
            {"attractors_object": "A", "roots": [{"position": [0, 0, -1.6],
             "direction": [0, 0, 1]}], "step": 0.05, "influence_radius": 0.4,
             "kill_distance": 0.1, "name": "T"},
        ),
    ]  # fmt: skip
    return [
        ("scatter box 100k", [], "scatter_points", {"count": 100_000 // k, "name": "P"}),
        (
            "scatter Poisson fill, spacing 0.05, unit cube",
            [],
            "scatter_points",
            {"min_spacing": 0.05 * (2 if quick else 1), "name": "P"},
        ),
        (
            "scatter on_surface 100k + offset",
            [("add_ellipsoid", {"semi_axes": [1, 0.6, 0.4], "subdivisions": 5, "name": "E"})],
            "scatter_points",
            {"mode": "on_surface", "object": "E", "count": 100_000 // k, "offset": 0.01},
        ),
        (
            "plexus 100k (~10 nbrs)",
            [cloud(100_000 // k)],
            "connect_points",
            {"points_object": "C", "mode": "plexus", "d_max": d10(100_000 // k)},
        ),
        ("EMST 20k", [cloud(20_000 // k)], "connect_points", {"points_object": "C", "mode": "mst"}),
        (
            "Delaunay 2D 100k",
            [cloud(100_000 // k, size=[1, 1, 0.1])],
            "connect_points",
            {"points_object": "C", "mode": "delaunay"},
        ),
        (
            "Delaunay 3D edges 20k",
            [cloud(20_000 // k)],
            "connect_points",
            {"points_object": "C", "mode": "delaunay", "delaunay_dim": 3},
        ),
        (
            "convex hull 100k",
            [cloud(100_000 // k, mode="sphere")],
            "connect_points",
            {"points_object": "C", "mode": "delaunay", "delaunay_dim": 3, "hull": True},
        ),
        (
            "Voronoi cells 1,000 (box, gap)",
            [cloud(1000 // k)],
            "connect_points",
            {"points_object": "C", "mode": "voronoi", "gap": 0.005},
        ),
        (
            "Voronoi cells 1,000 (sphere clip)",
            [cloud(1000 // k)],
            "connect_points",
            {"points_object": "C", "mode": "voronoi", "clip": "sphere"},
        ),
        (
            "space colonization, 20k attractors",
            [
                (
                    "scatter_points",
                    {"mode": "sphere", "count": 20_000 // k, "radii": [1, 1, 1.5], "name": "A"},
                )
            ],
            "space_colonization",
            {
                "attractors_object": "A",
                "roots": [[0, 0, -1.6]],
                "step": 0.02,
                "influence_radius": 0.2,
                "kill_distance": 0.04,
            },
        ),
        (
            "sweep_graph tree, join=false",
            tree,
            "sweep_graph",
            {"graph_object": "T", "root_radius": 0.06, "join": False},
        ),
        (
            "sweep_graph tree, join (MANIFOLD)",
            tree,
            "sweep_graph",
            {"graph_object": "T", "root_radius": 0.06},
        ),
        (
            "sweep_graph small tree, join (EXACT)",
            [(*tree[0][:1], {**tree[0][1], "count": 60}), tree[1]],
            "sweep_graph",
            {"graph_object": "T", "root_radius": 0.06, "segments": 8, "solver": "EXACT"},
        ),
        (
            "sweep_graph small tree, join (MANIFOLD)",
            [(*tree[0][:1], {**tree[0][1], "count": 60}), tree[1]],
            "sweep_graph",
            {"graph_object": "T", "root_radius": 0.06, "segments": 8},
        ),
        ("coronary tree, stand-in, 1200 attractors", [], "build_coronary_tree", {}),
        (
            "coronary tree on build_heart, 1200 attractors",
            [("build_heart", {"name": "Heart"})],
            "build_coronary_tree",
            {"heart": "Heart"},
        ),
    ]


def made(res: dict[str, Any]) -> str:
    s = res.get("stats") or {}
    extra = ""
    if "sweep" in res:
        w = res["sweep"]
        extra = f", {w.get('input_parts') or w['tubes'] + w['junction_spheres']} parts" + (
            f", {w['solver_used']}" if w["joined"] else ""
        )
    if "coronary" in res:
        w = res["coronary"]["sweep"]
        extra = f", {w['input_parts']} parts, {w['solver_used']}"
    if "graph" in res:
        extra += f", {res['graph']['edges']:,} edges"
    if "colonization" in res:
        extra += f", {res['colonization']['nodes']:,} nodes"
    wt = "watertight" if s.get("watertight") else "-"
    return f"{s.get('vertices', 0):,} verts, {wt}, {s.get('closed_shells', 0)} shells{extra}"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeat", type=int, default=2)
    opts = ap.parse_args()
    out = Path(tempfile.mkdtemp(prefix="bp_bench_"))
    bridge = Bridge(Settings(out_dir=out, bridge_host=None, bridge_port=None, bridge_token=None))
    bridge.start()
    try:
        ping = bridge.call("ping")[0]
        print(
            f"Blender {ping['blender']}, Python {platform.python_version()}, "
            f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}\n"
        )
        print(f"| job | wall (best of {opts.repeat}) | op elapsed | result |")
        print("|---|---|---|---|")
        for label, setup, op, args in cases(opts.quick):
            if (
                op == "build_coronary_tree"
                and "heart" in args
                and "build_heart" not in ping["operations"]
            ):
                continue
            best, best_res = float("inf"), {}
            for _ in range(opts.repeat):
                bridge.call("clear_scene")
                for s_op, s_args in setup:
                    bridge.call(s_op, s_args)
                t0 = time.perf_counter()
                res, _ = bridge.call(op, args, timeout=600)
                dt = time.perf_counter() - t0
                if dt < best:
                    best, best_res = dt, res
            print(
                f"| {label} | {best:.3f} s | {best_res.get('elapsed_ms', 0) / 1e3:.3f} s "
                f"| {made(best_res)} |",
                flush=True,
            )
    finally:
        bridge.stop()


if __name__ == "__main__":
    main()
