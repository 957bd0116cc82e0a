"""mesh_stats of a 640k-vertex tube (20,000 rings x 32, caps; issue 14's goal: <= 100 ms)
three ways in one process: as it was before issue 14 (recipes/measure.py and meshops.py at
baseline.BEFORE_ISSUE_14, loaded beside the current modules), the numpy path
(`measure._numpy_mesh_stats`) and the compiled kernels (`measure._native_stats`,
recipes/native/src/measure.c: what `mesh_stats` runs where the library is built). Two forms
of the mesh: the recipe's (no edges listed) and as the bridge reads it back (every edge
listed, shuffled: no order to rely on). Best of N each, the dicts asserted equal to each
other and to tests/core/test_measure_fast.py's reference.

--blender also times the bridge's read-back of the same mesh from Blender (bpy in this
interpreter: blender_bridge.meshes.read_mesh, evaluated and not) and mesh_stats on what it
read (Blender's own edge order), to see which part of a tool call's statistics is the
read and which the counting.

    .venv/bin/python -m recipes.native   # build the kernels first
    .venv/bin/python benchmarks/bench_mesh_stats.py [--repeat 3] [--blender]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from baseline import BEFORE_ISSUE_14, module_at

from recipes import measure, native
from recipes.frames import rotation_minimizing_frames
from recipes.mesh import MeshArrays
from recipes.mesh_quality import face_edges
from recipes.sections import circle
from recipes.sweep import sweep
from tests.core.test_measure_fast import reference_mesh_stats


def best(fn: Callable[[], object], repeat: int) -> float:
    return best_wall_cpu(fn, repeat)[0]


def best_wall_cpu(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    """The best wall time of repeat calls and their best CPU time, this process's (every
    thread: the kernels' work on the worker thread beside the topology counts too): on a
    machine shared with other work the CPU time shows the call's own work (the wall time
    also the time other processes had the cores). CPU above wall: work ran side by side."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return min(wall), min(cpu)


def tube(rings: int = 20_000, sides: int = 32) -> MeshArrays:
    t = np.linspace(0, 1, rings)
    pts = np.stack([np.cos(40 * t), np.sin(40 * t), 4 * t], axis=1)
    return sweep(rotation_minimizing_frames(pts), section=circle(sides), radius=0.05, caps=True)


def load() -> str:
    return "/".join(f"{x:.2f}" for x in os.getloadavg())


def blender_read_back(mesh: MeshArrays, repeat: int) -> None:
    import bpy

    from blender_bridge.meshes import create_object, read_mesh

    obj = create_object("bench_tube", mesh)
    bpy.context.view_layer.update()
    for evaluated in (False, True):
        got = read_mesh(obj, evaluated=evaluated)
        t_read = best(lambda e=evaluated: read_mesh(obj, evaluated=e), repeat)  # type: ignore[misc]
        t_stats = best(lambda g=got: measure.mesh_stats(g), repeat)  # type: ignore[misc]
        t_numpy = best(lambda g=got: measure._numpy_mesh_stats(g), repeat)  # type: ignore[misc]
        assert measure.mesh_stats(got) == measure._numpy_mesh_stats(got)
        print(f"  Blender read_mesh(evaluated={evaluated}): {t_read * 1e3:.1f} ms "
              f"({len(got.vertices):,} vertices, {len(got.edges):,} edges listed); "
              f"mesh_stats on it: kernels {t_stats * 1e3:.1f} ms, numpy {t_numpy * 1e3:.1f} ms")  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--blender", action="store_true", help="also time the bridge's read-back")
    args = p.parse_args()
    if native.function("bp_mesh_topology", native.I64) is None:
        sys.exit("the kernels are not built: .venv/bin/python -m recipes.native")
    print(f"numpy {np.__version__}, load average {load()}")
    mesh = tube()
    old_ops = module_at(BEFORE_ISSUE_14, "meshops")
    before = module_at(BEFORE_ISSUE_14, "measure", signed_volume=old_ops.signed_volume)
    as_read = replace(mesh, edges=np.random.default_rng(1).permutation(face_edges(mesh)))
    ways = (
        ("before", before.mesh_stats),
        ("numpy", measure._numpy_mesh_stats),
        ("kernels", measure._native_stats),
    )
    for label, m in (("recipe mesh", mesh), ("as read back, all edges listed", as_read)):
        want = reference_mesh_stats(m)
        assert all(fn(m) == want for _, fn in ways), "the ways disagree"
        t = {name: best_wall_cpu(lambda f=fn, m=m: f(m), args.repeat) for name, fn in ways}  # type: ignore[misc]
        ms = {k: v[0] * 1e3 for k, v in t.items()}
        print(f"mesh_stats, {len(m.vertices):,}-vertex tube, {label}: "
              + ", ".join(f"{k} {v[0] * 1e3:.1f} ms (CPU {v[1] * 1e3:.1f})" for k, v in t.items())
              + f"; kernels {ms['before'] / ms['kernels']:.0f}x before, "
              f"{ms['numpy'] / ms['kernels']:.1f}x numpy; load {load()}")  # fmt: skip
    if args.blender:
        blender_read_back(mesh, args.repeat)
    print(f"load average after: {load()}")


if __name__ == "__main__":
    main()
