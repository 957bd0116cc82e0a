"""Boolean cavity time per solver, modifier_apply vs evaluated-depsgraph bake, in one process.

Case (as docs/facts.md): a UV sphere of 20,480 faces (160 segments x 128 rings, radius 1) minus an
icosphere (Blender subdivisions 3, radius 0.5, centred: an enclosed cavity). For each solver
(EXACT, FLOAT, MANIFOLD) and each way of getting the result:

* modifier_apply: a Boolean modifier on a fresh copy of the sphere, applied by the operator
  (needs an active object: context temp_override);
* bake: the same modifier on a fresh copy, the evaluated mesh baked into a new datablock with
  ``bpy.data.meshes.new_from_object(obj.evaluated_get(depsgraph))`` (what ops/cavity.py does);

best of 3, each checked (the volume dropped by the cutter's volume, 2 closed shells). Also:
MANIFOLD on a non-manifold target (one face deleted) must be caught; our whole add_cavity
operation (statistics before/after, verdict, topology, material check) and build_heart;
and Subdivision Surface with and without the limit surface (the subdivide tool's choice).

Run: .venv/bin/python benchmarks/bench_boolean.py  (prints a Markdown section; append it to
benchmarks/results_surfaces.md)
"""

from __future__ import annotations

import os
import platform
import sys
import time
from pathlib import Path

import bpy
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from blender_bridge.dispatch import Settings, handle, load_operations
from blender_bridge.meshes import mesh_arrays
from recipes.measure import mesh_stats

REPEAT = 3
SOLVERS = ("EXACT", "FLOAT", "MANIFOLD")


def fresh_scene() -> tuple[bpy.types.Object, bpy.types.Object]:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.mesh.primitive_uv_sphere_add(segments=160, ring_count=128, radius=1.0)
    sphere = bpy.context.active_object
    sphere.name = "Sphere"
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=3, radius=0.5)
    cutter = bpy.context.active_object
    cutter.name = "Cutter"
    cutter.hide_set(True)
    return sphere, cutter


def copy_of(obj: bpy.types.Object) -> bpy.types.Object:
    dup = obj.copy()
    dup.data = obj.data.copy()
    bpy.context.scene.collection.objects.link(dup)
    return dup


def add_boolean(obj: bpy.types.Object, cutter: bpy.types.Object, solver: str) -> str:
    mod = obj.modifiers.new("cavity", "BOOLEAN")
    mod.operation = "DIFFERENCE"
    mod.object = cutter
    mod.solver = solver
    return mod.name


def run_apply(sphere, cutter, solver) -> tuple[float, bpy.types.Mesh]:
    obj = copy_of(sphere)
    name = add_boolean(obj, cutter, solver)
    t0 = time.perf_counter()
    with bpy.context.temp_override(object=obj, active_object=obj):
        bpy.ops.object.modifier_apply(modifier=name)
    return time.perf_counter() - t0, obj.data


def run_bake(sphere, cutter, solver) -> tuple[float, bpy.types.Mesh]:
    obj = copy_of(sphere)
    add_boolean(obj, cutter, solver)
    t0 = time.perf_counter()
    dg = bpy.context.evaluated_depsgraph_get()
    me = bpy.data.meshes.new_from_object(obj.evaluated_get(dg))
    return time.perf_counter() - t0, me


def best(fn, *args) -> tuple[float, dict]:
    times, st = [], None
    for _ in range(REPEAT):
        t, me = fn(*args)
        times.append(t)
        st = mesh_stats(mesh_arrays(me))
    return min(times), st


def main() -> None:
    lines = []
    sphere, cutter = fresh_scene()
    v_sphere = mesh_stats(mesh_arrays(sphere.data))["volume"]
    v_cut = mesh_stats(mesh_arrays(cutter.data))["volume"]
    lines.append(
        f"Sphere {len(sphere.data.polygons):,} faces (volume {v_sphere:.6f}), cutter icosphere "
        f"{len(cutter.data.polygons):,} faces (volume {v_cut:.6f}); best of {REPEAT}, one process."
    )
    lines.append("")
    lines.append("| solver | modifier_apply | evaluated-depsgraph bake | result checked |")
    lines.append("|---|---|---|---|")
    for solver in SOLVERS:
        ta, sa = best(run_apply, sphere, cutter, solver)
        tb, sb = best(run_bake, sphere, cutter, solver)
        ok = all(
            s["watertight"]
            and s["closed_shells"] == 2
            and abs(s["volume"] - (v_sphere - v_cut)) < 1e-6 * v_sphere
            for s in (sa, sb)
        )
        lines.append(
            f"| {solver} | {ta:.3f} s | {tb:.3f} s | "
            f"{'volume = sphere - cutter, 2 closed shells' if ok else 'FAILED'} |"
        )

    # MANIFOLD on a non-manifold target: the modifier does nothing (docs/facts.md) ...
    import bmesh  # after bpy (the bpy module provides it)

    open_obj = copy_of(sphere)
    me = open_obj.data

    bm = bmesh.new()
    bm.from_mesh(me)
    bm.faces.ensure_lookup_table()
    bmesh.ops.delete(bm, geom=[bm.faces[0]], context="FACES")
    bm.to_mesh(me)
    bm.free()
    n_open = len(me.polygons)
    _, res = run_bake(open_obj, cutter, "MANIFOLD")
    lines.append("")
    lines.append(
        f"MANIFOLD on the sphere with one face deleted: {n_open:,} faces in, {len(res.polygons):,} "
        f"out ({'unchanged: a silent no-op' if len(res.polygons) == n_open else 'changed'}); "
        "add_cavity detects this (no face carries the new cavity id) and uses EXACT."
    )

    # Our whole operation, and the heart.
    load_operations()
    settings = Settings()
    rows = []
    for solver in SOLVERS:
        times = []
        for _ in range(REPEAT):
            bpy.ops.wm.read_factory_settings(use_empty=True)
            bpy.ops.mesh.primitive_uv_sphere_add(segments=160, ring_count=128, radius=1.0)
            bpy.context.active_object.name = "S"
            t0 = time.perf_counter()
            head, _ = handle(
                {"id": 1, "op": "add_cavity", "args": {"target": "S", "center": [0, 0, 0],
                 "semi_axes": [0.5, 0.5, 0.5], "cutter_subdivisions": 2, "solver": solver,
                 "material": "endocardium"}},
                {},
                settings,
            )  # fmt: skip
            times.append(time.perf_counter() - t0)
            assert head["ok"], head
        cav = head["result"]["cavity"]
        rows.append(
            f"| add_cavity, {solver} | {min(times):.3f} s | verdict {cav['verdict']}, "
            f"carve incl. checks {cav['boolean_ms']:.0f} ms |"
        )
    times = []
    for _ in range(REPEAT):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        t0 = time.perf_counter()
        head, _ = handle({"id": 1, "op": "build_heart", "args": {}}, {}, settings)
        times.append(time.perf_counter() - t0)
        assert head["ok"], head
    h = head["result"]["heart"]
    rows.append(
        f"| build_heart (defaults: 2 levels, {head['result']['stats']['vertices']:,} vertices, "
        f"4 MANIFOLD cavities) | {min(times):.3f} s | {h['closed_shells']} closed shells |"
    )
    lines.append("")
    lines.append("| whole operation (checks included) | time | result |")
    lines.append("|---|---|---|")
    lines.extend(rows)

    # Subdivision Surface with and without the limit surface (heart shell, 2 levels).
    from blender_bridge.meshes import create_object
    from recipes.heart import HEART_SHELL_PROFILE
    from recipes.loft import build_shell

    bpy.ops.wm.read_factory_settings(use_empty=True)
    shell = create_object("Shell", build_shell(HEART_SHELL_PROFILE, 0.13, unit=1.0, segments=64))
    lines.append("")
    lines.append(f"Subdivision Surface, 2 levels, heart shell ({len(shell.data.vertices):,} "
                 "vertices), bake via new_from_object, best of 3:")  # fmt: skip
    lines.append("")
    lines.append("| use_limit_surface | time | vertices |")
    lines.append("|---|---|---|")
    for limit in (True, False):
        ts = []
        for _ in range(REPEAT):
            obj = copy_of(shell)
            mod = obj.modifiers.new("s", "SUBSURF")
            mod.levels = 2
            mod.use_limit_surface = limit
            t0 = time.perf_counter()
            me = bpy.data.meshes.new_from_object(
                obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
            )
            ts.append(time.perf_counter() - t0)
        lines.append(f"| {limit} | {min(ts):.3f} s | {len(me.vertices):,} |")

    head = (
        f"## Boolean cavities and subdivision ({time.strftime('%Y-%m-%d')})\n\n"
        f"Machine: {os.cpu_count()} cores, {platform.machine()}, Python "
        f"{platform.python_version()}, numpy {np.__version__}, bpy {bpy.app.version_string}; "
        f"load average at start {os.getloadavg()[0]:.1f}.\n"
    )
    print(head + "\n" + "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
