# ruff: noqa: I001  (bmesh must be imported after bpy)
"""Tube of N rings x 32 segments, built three ways in one headless Blender process.

1. naive: the catalogue's code — per-point mathutils parallel transport (quaternion rotation
   method with central-difference tangents) and per-vertex bmesh verts.new / faces.new;
2. ours: recipes (double-reflection RMF + vectorized sweep) and attribute-buffer mesh writing;
3. Geometry Nodes: a poly curve with minimum twist and Curve to Mesh (Blender's C++), evaluated
   and converted to a standalone mesh.
Every variant ends with a standalone mesh object in the scene. Best of `--repeat` runs.
Run: .venv/bin/python benchmarks/bench_tube.py
"""

from __future__ import annotations

import argparse
import itertools
import math
import time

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


def ours_gn(pts: np.ndarray) -> bpy.types.Object:
    """Our frames; Blender's C++ lays out topology and vertices from them (build_vessel's default)."""
    f = rotation_minimizing_frames(pts)
    r = np.full(len(pts), RADIUS)
    me = tube_mesh(
        "ours_gn", f.points, f.normals, f.binormals, r, r, circle(SEGMENTS), False, False
    )
    return mesh_object("ours_gn", me)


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


def geometry_nodes(pts: np.ndarray) -> bpy.types.Object:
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
    dg = bpy.context.evaluated_depsgraph_get()
    me = bpy.data.meshes.new_from_object(src.evaluated_get(dg))
    obj = bpy.data.objects.new("gn", me)
    bpy.context.scene.collection.objects.link(obj)
    bpy.data.objects.remove(src)
    bpy.data.curves.remove(cu)
    return obj


def best(fn, pts: np.ndarray, repeat: int) -> tuple[float, int]:
    times = []
    nv = 0
    for _ in range(repeat):
        t0 = time.perf_counter()
        obj = fn(pts)
        times.append(time.perf_counter() - t0)
        nv = len(obj.data.vertices)
        me = obj.data
        bpy.data.objects.remove(obj)
        bpy.data.meshes.remove(me)
    return min(times), nv


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--sizes", type=int, nargs="+", default=[2000, 20000])
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    print(f"Blender {bpy.app.version_string}, numpy {np.__version__}; best of {args.repeat}")
    print(
        "| rings x 32 | vertices | naive (catalogue) | ours: numpy + buffers | ours: frames + GN layout "
        "| GN Curve to Mesh | naive / ours | ours / GN |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for n in args.sizes:
        pts = spine(n)
        tn, nv = best(naive, pts, args.repeat)
        to, nv2 = best(ours, pts, args.repeat)
        tq, nv4 = best(ours_gn, pts, args.repeat)
        tg, nv3 = best(geometry_nodes, pts, args.repeat)
        assert nv == nv2 == nv3 == nv4 == n * SEGMENTS, (nv, nv2, nv3, nv4)
        print(
            f"| {n:,} | {nv:,} | {tn * 1e3:.1f} ms | {to * 1e3:.1f} ms | {tq * 1e3:.1f} ms | "
            f"{tg * 1e3:.1f} ms | {tn / tq:.0f}x | {tq / tg:.2f}x |"
        )


if __name__ == "__main__":
    main()
