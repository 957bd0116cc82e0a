# ruff: noqa: I001  (bmesh must be imported after bpy)
"""Tube of N rings x 32 segments, built several ways in one headless Blender process.

1. naive: the catalogue's code — per-point mathutils parallel transport (quaternion rotation
   method with central-difference tangents) and per-vertex bmesh verts.new / faces.new;
2. ours, numpy: recipes (double-reflection RMF + vectorized sweep), attribute-buffer writing
   (build_vessel builder="numpy");
3. ours, default (build_vessel's default builder): our frames, then Curve to Mesh's layout —
   written by the compiled kernel straight into the mesh (recipes/native), or, with the
   kernels off (BP_NATIVE=0: numpy frames), by our node tree;
4. Geometry Nodes: a poly curve with minimum twist and Curve to Mesh (Blender's C++), evaluated
   and converted to a standalone mesh.
Every variant ends with a standalone mesh object in the scene. Each variant runs `--repeat`
times in a row (its own steady state: what a run leaves freed, the next reuses, which matters
as much as the work here: first-touch page faults are most of the cost of writing a fresh
640k-vertex mesh on this VM), and the variants take turns in `--blocks` such blocks (so load
from other processes falls on all alike); best run of all, with its split by stage for ours
and for GN.

What a run leaves freed depends on the process's history (glibc's adaptive mmap threshold),
and it decides whether a 640k-vertex mesh costs 13 ms or 45 ms to Blender's own Curve to Mesh.
So by default the benchmark runs twice, each time in a fresh process with glibc's allocator
pinned (GLIBC_TUNABLES), the two ends of that range:
- warm: memory is never handed back, so each call reuses what the last one freed (no
  first-touch page faults; what repeated calls in a long session cost);
- cold: every allocation over 128 KiB is fresh from the kernel (a page fault per 4 KiB page
  touched; what a first large call costs).
`--malloc native` runs once, in this process as it is.
Run: .venv/bin/python benchmarks/bench_tube.py
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable

import bpy
import bmesh
import numpy as np
from mathutils import Quaternion, Vector

from blender_bridge.meshes import create_object, mesh_object, tube_mesh
from recipes.frames import rotation_minimizing_frames
from recipes.sections import circle
from recipes.sweep import sweep

SEGMENTS = 32
RADIUS = 0.05


def spine(n: int) -> np.ndarray:
    t = np.linspace(0, 20 * math.pi, n)
    return np.stack([np.cos(t), np.sin(t), 0.05 * t], axis=1)


def naive(pts: np.ndarray) -> bpy.types.Object:
    """The catalogue's parallel_transport + build_vessel, as written there."""
    points = [Vector(p) for p in pts.tolist()]
    n = len(points)
    frames = [None] * n
    t0 = (points[1] - points[0]).normalized()
    up = Vector((0, 0, 1))
    if abs(t0.dot(up)) > 0.99:
        up = Vector((1, 0, 0))
    n0 = t0.cross(up).normalized()
    frames[0] = (t0, n0, t0.cross(n0).normalized())
    for i in range(1, n):
        tp, np_, bp = frames[i - 1]
        tc = (
            (points[i + 1] - points[i - 1]).normalized()
            if i < n - 1
            else (points[i] - points[i - 1]).normalized()
        )
        axis = tp.cross(tc)
        if axis.length > 1e-8:
            axis.normalize()
            q = Quaternion(axis, math.acos(max(-1.0, min(1.0, tp.dot(tc)))))
            nc = q @ np_
            bc = tc.cross(nc).normalized()
            nc = bc.cross(tc).normalized()
        else:
            nc, bc = np_.copy(), bp.copy()
        frames[i] = (tc, nc, bc)
    bm = bmesh.new()
    rings = []
    for pt, (_, nn, bb) in zip(points, frames):
        ring = []
        for j in range(SEGMENTS):
            a = 2 * math.pi * j / SEGMENTS
            ring.append(
                bm.verts.new(pt + nn * (RADIUS * math.cos(a)) + bb * (RADIUS * math.sin(a)))
            )
        rings.append(ring)
    for r0, r1 in itertools.pairwise(rings):
        for j in range(SEGMENTS):
            nj = (j + 1) % SEGMENTS
            bm.faces.new([r0[j], r0[nj], r1[nj], r1[j]])
    me = bpy.data.meshes.new("naive")
    bm.to_mesh(me)
    bm.free()
    obj = bpy.data.objects.new("naive", me)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def ours(pts: np.ndarray) -> bpy.types.Object:
    mesh = sweep(rotation_minimizing_frames(pts), segments=SEGMENTS, radius=RADIUS, caps=False)
    return create_object("ours", mesh)


Split = dict[str, float]


def ours_default(pts: np.ndarray, split: Split) -> bpy.types.Object:
    """build_vessel's default builder: our frames, Blender's Curve to Mesh layout (tube_mesh)."""
    t0 = time.perf_counter()
    f = rotation_minimizing_frames(pts)
    split["frames"] = time.perf_counter() - t0
    r = np.full(len(pts), RADIUS)
    me = tube_mesh(
        "ours_gn", f.points, f.normals, f.binormals, r, r, circle(SEGMENTS), False, False,
        split=split,
    )  # fmt: skip
    t0 = time.perf_counter()
    obj = mesh_object("ours_gn", me)
    split["object + link"] = time.perf_counter() - t0
    return obj


def ours_no_kernels(pts: np.ndarray, split: Split) -> bpy.types.Object:
    """The same builder with the compiled kernels off (BP_NATIVE=0): numpy frames, node tree."""
    os.environ["BP_NATIVE"] = "0"
    try:
        return ours_default(pts, split)
    finally:
        os.environ.pop("BP_NATIVE")


def _gn_tree() -> bpy.types.NodeTree:
    tree = bpy.data.node_groups.get("bench_c2m")
    if tree is not None:
        return tree
    tree = bpy.data.node_groups.new("bench_c2m", "GeometryNodeTree")
    tree.interface.new_socket(name="Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket(name="Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    n_in = tree.nodes.new("NodeGroupInput")
    n_out = tree.nodes.new("NodeGroupOutput")
    c2m = tree.nodes.new("GeometryNodeCurveToMesh")
    circle = tree.nodes.new("GeometryNodeCurvePrimitiveCircle")
    circle.inputs["Resolution"].default_value = SEGMENTS
    circle.inputs["Radius"].default_value = RADIUS
    tree.links.new(n_in.outputs[0], c2m.inputs["Curve"])
    tree.links.new(circle.outputs["Curve"], c2m.inputs["Profile Curve"])
    tree.links.new(c2m.outputs["Mesh"], n_out.inputs[0])
    return tree


def geometry_nodes(pts: np.ndarray, split: Split) -> bpy.types.Object:
    t0 = time.perf_counter()
    cu = bpy.data.curves.new("gn", "CURVE")
    cu.dimensions = "3D"
    cu.twist_mode = "MINIMUM"
    sp = cu.splines.new("POLY")
    sp.points.add(len(pts) - 1)
    co = np.ones((len(pts), 4), np.float32)
    co[:, :3] = pts
    sp.points.foreach_set("co", co.ravel())
    src = bpy.data.objects.new("gn_src", cu)
    bpy.context.scene.collection.objects.link(src)
    mod = src.modifiers.new("c2m", "NODES")
    mod.node_group = _gn_tree()
    t1 = time.perf_counter()
    dg = bpy.context.evaluated_depsgraph_get()
    t2 = time.perf_counter()
    me = bpy.data.meshes.new_from_object(src.evaluated_get(dg))
    t3 = time.perf_counter()
    obj = bpy.data.objects.new("gn", me)
    bpy.context.scene.collection.objects.link(obj)
    bpy.data.objects.remove(src)
    bpy.data.curves.remove(cu)
    t4 = time.perf_counter()
    split.update(
        {"curve write": t1 - t0, "GN eval": t2 - t1, "new_from_object": t3 - t2,
         "object + link, cleanup": t4 - t3}
    )  # fmt: skip
    return obj


def run_once(fn: Callable[..., bpy.types.Object], pts: np.ndarray) -> tuple[float, int, Split]:
    split: Split = {}
    t0 = time.perf_counter()
    obj = fn(pts, split) if fn in (ours_default, ours_no_kernels, geometry_nodes) else fn(pts)
    elapsed = time.perf_counter() - t0
    nv = len(obj.data.vertices)
    me = obj.data
    bpy.data.objects.remove(obj)
    bpy.data.meshes.remove(me)
    return elapsed, nv, split


def best(runs: list[tuple[float, int, Split]]) -> tuple[float, int, Split]:
    return min(runs, key=lambda r: r[0])


def fmt_split(split: Split) -> str:
    return ", ".join(f"{k} {v * 1e3:.2f}" for k, v in split.items())


#: glibc malloc settings per --malloc mode (thresholds in bytes; fixed ones are not adapted)
MALLOC = {
    "warm": "glibc.malloc.mmap_threshold=1073741824:glibc.malloc.trim_threshold=4294967296",
    "cold": "glibc.malloc.mmap_threshold=131072:glibc.malloc.trim_threshold=131072",
}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--sizes", type=int, nargs="+", default=[2000, 20000])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--blocks", type=int, default=2)
    p.add_argument("--no-naive", action="store_true", help="skip the (slow) catalogue variant")
    p.add_argument("--malloc", choices=["both", "warm", "cold", "native"], default="both")
    args = p.parse_args()
    if args.malloc == "both" or (
        args.malloc in MALLOC and os.environ.get("GLIBC_TUNABLES") != MALLOC[args.malloc]
    ):
        rest = ["--sizes", *map(str, args.sizes), "--repeat", str(args.repeat)]
        rest += ["--blocks", str(args.blocks)] + (["--no-naive"] if args.no_naive else [])
        for mode in ("warm", "cold") if args.malloc == "both" else (args.malloc,):
            print(f"\n## malloc: {mode} ({MALLOC[mode]})", flush=True)
            env = {**os.environ, "GLIBC_TUNABLES": MALLOC[mode]}
            cmd = [sys.executable, __file__, *rest, "--malloc", mode]
            subprocess.run(cmd, env=env, check=True)
        return
    bpy.ops.wm.read_factory_settings(use_empty=True)
    load = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    print(
        f"Blender {bpy.app.version_string}, numpy {np.__version__}; best of {args.blocks} "
        f"blocks of {args.repeat}"
    )
    print(f"uptime: {load}")
    variants: list[Callable[..., bpy.types.Object]] = [
        ours,
        ours_default,
        ours_no_kernels,
        geometry_nodes,
    ]
    if not args.no_naive:
        variants.insert(0, naive)
    results = {}
    for n in args.sizes:
        pts = spine(n)
        runs: dict[str, list[tuple[float, int, Split]]] = {v.__name__: [] for v in variants}
        for _ in range(args.blocks):
            for v in variants:
                runs[v.__name__] += [run_once(v, pts) for _ in range(args.repeat)]
        results[n] = {name: best(r) for name, r in runs.items()}
        counts = {name: r[1] for name, r in results[n].items()}
        assert set(counts.values()) == {n * SEGMENTS}, counts
    print(
        "| rings x 32 | vertices | naive (catalogue) | ours: numpy + buffers "
        "| ours: default builder | ours: default, kernels off | GN Curve to Mesh "
        "| naive / ours | ours / GN |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for n, res in results.items():
        t = {name: r[0] * 1e3 for name, r in res.items()}
        tn = t.get("naive", math.nan)
        tq, tg = t["ours_default"], t["geometry_nodes"]
        print(
            f"| {n:,} | {n * SEGMENTS:,} | {tn:.1f} ms | {t['ours']:.1f} ms | {tq:.1f} ms | "
            f"{t['ours_no_kernels']:.1f} ms | {tg:.1f} ms | {tn / tq:.0f}x | {tq / tg:.2f}x |"
        )
    print("\nSplit of the best round (ms):")
    for n, res in results.items():
        for name in ("ours_default", "ours_no_kernels", "geometry_nodes"):
            total, _, split = res[name]
            print(f"- {n:,} x 32, {name} ({total * 1e3:.2f}): {fmt_split(split)}")
    print(f"uptime: {subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()}")


if __name__ == "__main__":
    main()
