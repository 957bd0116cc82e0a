"""Tropism growth with a noise influence, 100,000 steps: ours vs the catalogue's loop.

The catalogue (Sez. 10) grows one step at a time with mathutils: get_noise_vector (three
mathutils.noise.noise calls at offset positions, normalized), vector_blend_step
(D = normalize((1 - W) L + W G)), and a frame update by L.rotation_difference(D) applied to
the 4x4 matrix (its "look_at(D) . T(d)" with parallel transport). Ours is
recipes.tropism.grow_tropism with a NoiseField influence: same recurrence, the step loop in
pure float arithmetic, frames computed afterwards in one vectorized transport.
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


def catalogue_loop(steps: int) -> list:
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
        D = ((1 - W) * L + W * G).normalized()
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


def ours(steps: int):
    return tropism.grow_tropism(
        (0, 0, 0), (0, 0, 1), steps, STEP, W, [tropism.NoiseField(SCALE, SEED)]
    )


def best_of(fn, n: int, reps: int = 3) -> float:
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        fn(n)
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    t_naive_probe = best_of(catalogue_loop, 10_000, 1)
    naive_steps = STEPS if t_naive_probe * STEPS / 10_000 < 120 else 10_000
    t_naive = best_of(catalogue_loop, naive_steps)
    t_naive_100k = t_naive * STEPS / naive_steps
    t_ours = best_of(ours, STEPS)
    np_steps = 5_000
    t_np = best_of(numpy_per_step, np_steps, 1) * STEPS / np_steps
    f = ours(STEPS)
    ortho = float(np.abs(np.einsum("ij,ij->i", f.tangents, f.normals)).max())
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, numpy {np.__version__}, "
        f"bpy {bpy.app.version_string}, mathutils {mathutils.__name__}"
    )
    print(f"steps {STEPS:,}, step {STEP}, W {W}, noise scale {SCALE}, seed {SEED}")
    note = (
        "" if naive_steps == STEPS else f" (measured at {naive_steps:,}, x{STEPS // naive_steps})"
    )
    print(f"catalogue mathutils loop : {t_naive_100k:8.3f} s{note}")
    print(f"numpy call per step      : {t_np:8.3f} s (measured at {np_steps:,}, extrapolated)")
    print(f"ours (grow_tropism)      : {t_ours:8.3f} s  incl. frames; max |T.N| {ortho:.1e}")
    print(f"ratio catalogue / ours   : {t_naive_100k / t_ours:8.2f}x")
    print(f"ratio numpy-per-step / ours: {t_np / t_ours:6.1f}x")


if __name__ == "__main__":
    main()
