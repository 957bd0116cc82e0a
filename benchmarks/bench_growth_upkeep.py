"""Differential growth with splitting: the code at baseline.BEFORE_ISSUE_14 (0c6d6ad), the
current numpy path (BP_NATIVE=0: the edge table updated after each split and flip round
instead of rebuilt, only the faces a round can touch examined, forces on coordinate columns)
and the compiled kernels (recipes/native/src/growth.c: the repulsion pairs' tree walk and
build, the forces, the motion rules, the split and flip rounds). Same process, best of N,
results asserted identical (all three).

    .venv/bin/python benchmarks/bench_growth_upkeep.py [--repeat 2] [--iterations 50]

Surface: the jittered 100 x 100 grid of bench_growth.py (10,000 vertices), full growth with
noise 0.1; per-iteration time is total / iterations, the last 10 iterations are timed on
their own from the state after the first ones, and 5 more from the end state (54k vertices).
Curve: 400 iterations from a jittered 120-point circle.

Per iteration at the goal's size: each iteration's own time (from one progress callback to the
next: no setup or final statistics), median within each band of vertex counts, best of the
runs; the kernels as they run (the pair walk on the CPUs' threads, the noise on a worker
thread beside it), then on one core (walk on one thread, noise inline), then the numpy path.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from baseline import BEFORE_ISSUE_14, module_at
from bench_growth import jittered_grid

import recipes.growth_curve as curve_now
import recipes.growth_forces as forces_now
import recipes.growth_surface as surface_now
from recipes import native


def before_modules() -> tuple[ModuleType, ModuleType]:
    forces = module_at(BEFORE_ISSUE_14, "growth_forces")
    shared = {
        k: getattr(forces, k) for k in dir(forces) if k.startswith("_") and k in dir(forces_now)
    }
    shared = {k: v for k, v in shared.items() if callable(v) and not k.startswith("__")}
    surface = module_at(BEFORE_ISSUE_14, "growth_surface", **shared)
    curve = module_at(BEFORE_ISSUE_14, "growth_curve", **shared)
    return surface, curve


def best(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    t_best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        t_best = min(t_best, time.perf_counter() - t0)
    return t_best, out


BANDS = ((40_000, 45_000), (45_000, 50_000), (50_000, 56_000))


def per_iteration(V: np.ndarray, F: np.ndarray, it: int, repeat: int) -> list[float]:
    """Median ms of the iterations that start within each of BANDS, best of `repeat` runs."""
    best_ = [np.inf] * len(BANDS)
    for _ in range(repeat):
        stamps = [(time.perf_counter(), len(V))]

        def progress(i: int, total: int, nv: int, stamps: list = stamps) -> bool:
            stamps.append((time.perf_counter(), nv))
            return True

        surface_now.grow_surface(V, F, iterations=it, noise=0.1, progress=progress)
        t = np.array([a for a, _ in stamps])
        nv = np.array([b for _, b in stamps])
        dt = np.diff(t) * 1e3
        for b, (lo, hi) in enumerate(BANDS):
            sel = (nv[:-1] >= lo) & (nv[:-1] < hi)
            if sel.any():
                best_[b] = min(best_[b], float(np.median(dt[sel])))
    return best_


NOISE_ASIDE = forces_now._NOISE_ASIDE


def one_core(on: bool) -> None:
    """The pair walk on one thread and the noise inline (on), or as they run (off)."""
    config = native.function("bp_growth_walk_config", native.I64, native.I64, native.I64)
    assert config is not None, "build the kernels: python -m recipes.native"
    config(1 if on else -1, -1)
    forces_now._NOISE_ASIDE = 10**12 if on else NOISE_ASIDE


def results(grown: Any) -> dict[str, Any]:
    """A growth's stats without internal keys (the baseline's loop leaked "_flipped")."""
    return {k: v for k, v in grown.stats.items() if not k.startswith("_")}


def kernels(on: bool) -> None:
    """Switch the compiled kernels on or off (recipes.native reads BP_NATIVE on every call)."""
    os.environ["BP_NATIVE"] = "1" if on else "0"
    assert (native.lib() is not None) == on, "build the kernels: python -m recipes.native"


def timed(label: str, fn: Callable[[], Any], repeat: int) -> tuple[str, float, Any]:
    """(label, best time, result) of fn, on the path label names ("kernel" or not)."""
    kernels(label == "kernel")
    t, r = best(fn, repeat)
    kernels(True)
    return label, t, r


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--iterations", type=int, default=50)
    args = ap.parse_args()
    kernels(True)
    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs, best of {args.repeat}")
    old_s, old_c = before_modules()
    V, F = jittered_grid()
    it = args.iterations
    pre = it - 10
    paths = (("baseline", old_s), ("numpy", surface_now), ("kernel", surface_now))
    rows = [timed(label, partial(mod.grow_surface, V, F, iterations=it, noise=0.1), args.repeat)
            for label, mod in paths]  # fmt: skip
    ref = rows[0][2]
    for _, _, r in rows[1:]:
        assert np.array_equal(ref.mesh.vertices, r.mesh.vertices) and results(ref) == results(r)
        assert np.array_equal(ref.mesh.corner_verts, r.mesh.corner_verts)
    nv = ref.stats["vertices"]
    t0, t1, t2 = (t for _, t, _ in rows)
    print(f"surface, {it} iterations, 10,000 -> {nv:,} vertices: baseline {t0:.2f} s "
          f"({t0 / it * 1e3:.0f} ms/it), numpy {t1:.2f} s ({t1 / it * 1e3:.0f} ms/it), "
          f"kernel {t2:.2f} s ({t2 / it * 1e3:.0f} ms/it); kernel {t1 / t2:.2f}x numpy, "
          f"{t0 / t2:.2f}x baseline; identical results")  # fmt: skip
    # The last 10 iterations alone, from the state after `pre` (the largest meshes).
    mid = surface_now.grow_surface(V, F, iterations=pre, noise=0.1)
    X, T = mid.mesh.vertices.astype(np.float64), mid.mesh.corner_verts.reshape(-1, 3)
    kw: dict[str, Any] = {"iterations": 10, "noise": 0.1, "rest_length": mid.stats["rest_length"]}
    rows = [timed(label, partial(mod.grow_surface, X, T, **kw), args.repeat)
            for label, mod in paths]  # fmt: skip
    for _, _, r in rows[1:]:
        assert np.array_equal(rows[0][2].mesh.vertices, r.mesh.vertices)
    ta, tb, tc = (t / 10 * 1e3 for _, t, _ in rows)
    print(f"surface, 10 iterations from {len(X):,} to {rows[0][2].stats['vertices']:,} "
          f"vertices: baseline {ta:.0f} ms/it, numpy {tb:.0f} ms/it, kernel {tc:.0f} ms/it; "
          f"kernel {tb / tc:.2f}x numpy, {ta / tc:.2f}x baseline")  # fmt: skip
    # 5 iterations past the 50-iteration run (the goal's size: 50k vertices and more).
    end = ref
    X, T = end.mesh.vertices.astype(np.float64), end.mesh.corner_verts.reshape(-1, 3)
    kw = {"iterations": 5, "noise": 0.1, "rest_length": end.stats["rest_length"]}
    rows = [timed(label, partial(mod.grow_surface, X, T, **kw), args.repeat)
            for label, mod in paths]  # fmt: skip
    for _, _, r in rows[1:]:
        assert np.array_equal(rows[0][2].mesh.vertices, r.mesh.vertices)
    ta, tb, tc = (t / 5 * 1e3 for _, t, _ in rows)
    print(f"surface, 5 iterations from {len(X):,} to {rows[0][2].stats['vertices']:,} "
          f"vertices: baseline {ta:.0f} ms/it, numpy {tb:.0f} ms/it, kernel {tc:.0f} ms/it; "
          f"kernel {tb / tc:.2f}x numpy, {ta / tc:.2f}x baseline")  # fmt: skip
    rows_it = []
    for label in ("kernels", "one core", "numpy"):
        one_core(label == "one core")  # (the library must be on to set it)
        kernels(label != "numpy")
        rows_it.append(per_iteration(V, F, it, args.repeat))
        kernels(True)
        one_core(False)
    for b, (lo, hi) in enumerate(BANDS):
        k, c, p = (r[b] for r in rows_it)
        print(f"surface, per iteration from {lo:,} to {hi:,} vertices: kernels {k:.0f} ms, "
              f"on one core {c:.0f} ms, numpy {p:.0f} ms; kernels {p / k:.2f}x numpy, "
              f"threads {c / k:.2f}x one core")  # fmt: skip
    theta = np.linspace(0, 2 * np.pi, 120, endpoint=False)
    rng = np.random.default_rng(0)
    P = np.c_[np.cos(theta), np.sin(theta)] * (1 + 0.01 * rng.standard_normal((120, 1)))
    cpaths = (("baseline", old_c), ("numpy", curve_now), ("kernel", curve_now))
    rows = [timed(label, partial(mod.grow_curve, P, iterations=400), args.repeat)
            for label, mod in cpaths]  # fmt: skip
    for _, _, c in rows[1:]:
        assert np.array_equal(rows[0][2].points, c.points) and rows[0][2].stats == c.stats
    tc0, tc1, tc2 = (t for _, t, _ in rows)
    print(f"curve, 400 iterations, 120 -> {rows[0][2].stats['vertices']:,} points: baseline "
          f"{tc0:.2f} s, numpy {tc1:.2f} s, kernel {tc2:.2f} s; kernel {tc1 / tc2:.2f}x numpy, "
          f"{tc0 / tc2:.2f}x baseline; identical results")  # fmt: skip
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
