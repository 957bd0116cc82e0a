"""Tropism growth with a noise influence, 100,000 steps: ours vs the catalogue's loop.

The catalogue (Sez. 10) grows one step at a time with mathutils: get_noise_vector (three
mathutils.noise.noise calls at offset positions, normalized), vector_blend_step
(D = normalize((1 - W) L + W G)), and a frame update by L.rotation_difference(D) applied to
the 4x4 matrix (its "look_at(D) . T(d)" with parallel transport). Ours is
recipes.tropism.grow_tropism with a NoiseField influence: same recurrence, the step loop in
pure float arithmetic, frames computed afterwards in one vectorized transport; by default the
noise is read from a lattice of 1/8 of its cell by trilinear interpolation (noise.LatticeNoise),
and timed as well with the exact noise (subdivisions=0).
Also timed: the same recurrence written with numpy calls per step (the obvious port), on
fewer steps and extrapolated linearly.

Run: .venv/bin/python benchmarks/bench_grow_path.py  (needs the bpy wheel for mathutils)
"""

from __future__ import annotations

import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import bpy  # mathutils ships inside the bpy wheel
import mathutils
import mathutils.noise as mnoise
import numpy as np
from mathutils import Matrix, Vector

from recipes import noise, tropism

STEPS = 100_000
STEP = 0.01
W = 0.25  # the catalogue's coronary example: scale 3.0, seed 42, W 0.25
SCALE = 3.0
SEED = 42


def catalogue_loop(steps: int, w: float = W) -> list:
    """As the catalogue writes it: Vector/Matrix per step, mathutils.noise per point."""

    def get_noise_vector(pos, scale=1.0, seed=0):
        p = pos * scale
        vx = mnoise.noise(p + Vector((seed, 0, 0)))
        vy = mnoise.noise(p + Vector((seed + 1, 0, 0)))
        vz = mnoise.noise(p + Vector((seed + 2, 0, 0)))
        return Vector((vx, vy, vz)).normalized()

    m = Matrix.Identity(4)
    out = []
    for _ in range(steps):
        pos = m.translation.copy()
        L = (m @ Vector((0, 0, 1)) - pos).normalized()
        G = get_noise_vector(pos, scale=SCALE, seed=SEED)
        D = ((1 - w) * L + w * G).normalized()
        rot = L.rotation_difference(D).to_matrix() @ m.to_3x3()
        m = rot.to_4x4()
        m.translation = pos + D * STEP
        out.append(m.copy())
    return out


def numpy_per_step(steps: int) -> np.ndarray:
    """The obvious numpy port: one batched-noise call on a single point per step."""
    p = np.zeros(3)
    L = np.array([0.0, 0.0, 1.0])
    out = np.empty((steps, 3))
    for i in range(steps):
        G = noise.noise_vector(p[None, :], SCALE, SEED)[0]
        gn = np.linalg.norm(G)
        G = G / gn if gn > 1e-12 else G  # zero on lattice points, e.g. the start
        D = (1 - W) * L + W * G
        D /= np.linalg.norm(D)
        p = p + STEP * D
        L = D
        out[i] = p
    return out


def ours(steps: int, w: float = W, subdivisions: int = noise.DEFAULT_SUBDIVISIONS):
    """Default NoiseField: the noise sampled on a lattice of 1/8 of its cell, interpolated;
    subdivisions=0: exact Perlin noise at every step (the previous behaviour)."""
    return tropism.grow_tropism(
        (0, 0, 0),
        (0, 0, 1),
        steps,
        STEP,
        w,
        [tropism.NoiseField(SCALE, SEED, subdivisions=subdivisions)],
    )


def best_of(fn, n: int, reps: int = 3, **kw) -> float:
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        fn(n, **kw)
        times.append(time.perf_counter() - t)
    return min(times)


def explore_report() -> None:
    """A walk that keeps entering new lattice cells (W = 0.05: mostly straight), where the
    interpolated field's per-cell set-up is not repaid by later steps in the same cell."""
    w = 0.05
    t_cat = best_of(catalogue_loop, STEPS, w=w)
    f = ours(STEPS, w=w)
    cells = len({tuple(c) for c in np.floor(f.points * SCALE * 8).astype(int).tolist()})
    print(
        f"exploring walk, W {w}: extent {np.ptp(f.points, axis=0).round(1).tolist()} units, "
        f"{cells:,} lattice cells entered ({STEPS / cells:.1f} steps per cell)"
    )
    print(f"  catalogue mathutils loop : {t_cat:8.3f} s")
    for k in (8, 4, 0):
        t = best_of(ours, STEPS, w=w, subdivisions=k)
        label = f"ours, subdivisions {k}" + (" (exact)" if k == 0 else "")
        print(f"  {label:25s}: {t:8.3f} s  ratio catalogue / ours {t_cat / t:5.2f}x")


def main() -> None:
    t_naive_probe = best_of(catalogue_loop, 10_000, 1)
    naive_steps = STEPS if t_naive_probe * STEPS / 10_000 < 120 else 10_000
    t_naive = best_of(catalogue_loop, naive_steps)
    t_naive_100k = t_naive * STEPS / naive_steps
    t_ours = best_of(ours, STEPS)
    t_exact = best_of(ours, STEPS, subdivisions=0)
    np_steps = 5_000
    t_np = best_of(numpy_per_step, np_steps, 1) * STEPS / np_steps
    f = ours(STEPS)
    cells = len({tuple(c) for c in np.floor(f.points * SCALE * 8).astype(int).tolist()})
    ortho = float(np.abs(np.einsum("ij,ij->i", f.tangents, f.normals)).max())
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, numpy {np.__version__}, "
        f"bpy {bpy.app.version_string}, mathutils {mathutils.__name__}"
    )
    print(
        f"steps {STEPS:,}, step {STEP}, W {W}, noise scale {SCALE}, seed {SEED}: "
        f"{cells:,} lattice cells entered ({STEPS / cells:.0f} steps per cell)"
    )
    note = (
        "" if naive_steps == STEPS else f" (measured at {naive_steps:,}, x{STEPS // naive_steps})"
    )
    print(f"catalogue mathutils loop : {t_naive_100k:8.3f} s{note}")
    print(f"numpy call per step      : {t_np:8.3f} s (measured at {np_steps:,}, extrapolated)")
    print(f"ours (grow_tropism)      : {t_ours:8.3f} s  incl. frames; max |T.N| {ortho:.1e}")
    print(f"ours, exact noise        : {t_exact:8.3f} s  (NoiseField subdivisions=0)")
    print(f"ratio catalogue / ours   : {t_naive_100k / t_ours:8.2f}x")
    print(f"ratio catalogue / exact  : {t_naive_100k / t_exact:8.2f}x")
    print(f"ratio numpy-per-step / ours: {t_np / t_ours:6.1f}x")
    explore_report()


if __name__ == "__main__":
    main()
