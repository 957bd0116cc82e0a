"""np.unique's hash path against sort + neighbour compare (recipes.sets.unique), and what it
means for mesh statistics of a 640k-vertex tube. Same process, best of N.

    .venv/bin/python benchmarks/bench_unique.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np

from recipes import measure, sets
from recipes.frames import rotation_minimizing_frames
from recipes.sections import circle
from recipes.sweep import sweep


def best(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    print(f"numpy {np.__version__}, load average {os.getloadavg()[0]:.2f}")
    keys = np.random.default_rng(0).integers(0, 10**12, 2_560_000)
    keys = np.concatenate([keys, keys])  # every edge key twice, as a closed mesh has them
    a = best(lambda: np.unique(keys), args.repeat)
    b = best(lambda: sets.unique(keys), args.repeat)
    assert np.array_equal(np.unique(keys), sets.unique(keys))
    print(f"unique of 5.12 M int64 keys: np.unique {a * 1e3:.0f} ms, sort + compare "
          f"{b * 1e3:.0f} ms ({a / b:.0f}x)")  # fmt: skip
    t = np.linspace(0, 1, 20_000)
    pts = np.stack([np.cos(40 * t), np.sin(40 * t), 4 * t], axis=1)
    mesh = sweep(rotation_minimizing_frames(pts), section=circle(32), radius=0.05, caps=True)
    fast = best(lambda: measure.mesh_stats(mesh), args.repeat)
    original = sets.unique
    sets.unique = np.unique  # the same statistics through numpy's own unique
    try:
        measure.unique = np.unique
        slow = best(lambda: measure.mesh_stats(mesh), args.repeat)
    finally:
        sets.unique = original
        measure.unique = original
    print(f"mesh_stats of a {len(mesh.vertices):,}-vertex tube: with np.unique {slow * 1e3:.0f} "
          f"ms, with sets.unique {fast * 1e3:.0f} ms ({slow / fast:.1f}x)")  # fmt: skip


if __name__ == "__main__":
    main()
