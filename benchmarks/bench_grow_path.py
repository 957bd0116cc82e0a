"""Tropism growth with a noise influence, 100,000 steps: ours vs the catalogue's loop.

The catalogue (Sez. 10) grows one step at a time with mathutils: get_noise_vector (three
mathutils.noise.noise calls at offset positions, normalized), vector_blend_step
(D = normalize((1 - W) L + W G)), and a frame update by L.rotation_difference(D) applied to
the 4x4 matrix (its "look_at(D) . T(d)" with parallel transport). Ours is
recipes.tropism.grow_tropism with a NoiseField influence: same recurrence, frames computed
afterwards by propagate.transport_frames (compiled in recipes/native/src/transport.c, else
whole-array numpy; both timed alone). Its step loop runs either compiled
(recipes/native/src/tropism.c, when the kernel library is built) or in pure Python floats
(the BP_NATIVE=0 fallback, tropism._grow_loop_python); both are timed here in one process,
whole (grow_tropism, frames included, comparable with the catalogue's loop, which updates
its matrix every step) and the step loop alone, with the default lattice noise
(noise.LatticeNoise, 1/8 of the noise cell) and the exact noise (subdivisions=0).

Two walks: the catalogue's coronary example (W 0.25, settles in a small region), and W 0.05
(mostly straight: it enters a new lattice cell every ~3 steps).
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

from recipes import native, noise, tropism
from recipes.propagate import _transport_frames_numpy, transport_frames

STEPS = 100_000
STEP = 0.01
W = 0.25  # the catalogue's coronary example: scale 3.0, seed 42, W 0.25
SCALE = 3.0
SEED = 42
REPS = 5
FRAME_FIELDS = ("points", "tangents", "normals", "binormals")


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
    """grow_tropism (frames included): the kernel when built, else the Python loop."""
    return tropism.grow_tropism(
        (0, 0, 0),
        (0, 0, 1),
        steps,
        STEP,
        w,
        [tropism.NoiseField(SCALE, SEED, subdivisions=subdivisions)],
    )


def ours_python(steps: int, w: float = W, subdivisions: int = noise.DEFAULT_SUBDIVISIONS):
    """grow_tropism on its BP_NATIVE=0 path (the Python step loop)."""
    old = os.environ.get("BP_NATIVE")
    os.environ["BP_NATIVE"] = "0"
    try:
        return ours(steps, w, subdivisions)
    finally:
        if old is None:
            del os.environ["BP_NATIVE"]
        else:
            os.environ["BP_NATIVE"] = old


def step_loop(steps: int, loop=tropism._grow_loop_native, w: float = W, subdivisions: int = 8):
    """The step loop alone (tropism._grow_loop_python or _grow_loop_native), no frames."""
    infs = [tropism.NoiseField(SCALE, SEED, subdivisions=subdivisions)]
    dirs = np.empty((steps, 3))
    pos = np.zeros((steps + 1, 3))
    done = loop(infs, 0, np.zeros(3), np.array([0.0, 0.0, 1.0]), steps, STEP, w, dirs, pos)
    if done is False:
        raise RuntimeError("the kernel library is not built: python -m recipes.native")
    return dirs, pos


def best_of(fn, n: int, reps: int = REPS, **kw) -> float:
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        fn(n, **kw)
        times.append(time.perf_counter() - t)
    return min(times)


def walk_report(w: float, label: str) -> None:
    """One walk: the catalogue's loop, then ours (Python loop and kernel) per noise field,
    timed round-robin (each round runs every variant once; best of REPS rounds), so that
    all of them see the same load on a shared machine."""
    f = ours(STEPS, w=w)
    cells = len({tuple(c) for c in np.floor(f.points * SCALE * 8).astype(int).tolist()})
    ortho = float(np.abs(np.einsum("ij,ij->i", f.tangents, f.normals)).max())
    print(
        f"\n{label}, W {w}: extent {np.ptp(f.points, axis=0).round(1).tolist()} units, "
        f"{cells:,} lattice cells entered ({STEPS / cells:.1f} steps per cell), "
        f"max |T.N| {ortho:.1e}"
    )
    python, kernel = tropism._grow_loop_python, tropism._grow_loop_native
    variants = [("catalogue mathutils loop", catalogue_loop, {})]
    for k in (noise.DEFAULT_SUBDIVISIONS, 0):
        a = step_loop(STEPS, python, w=w, subdivisions=k)
        b = step_loop(STEPS, kernel, w=w, subdivisions=k)
        same = all(x.tobytes() == y.tobytes() for x, y in zip(a, b, strict=True))
        field = f"k={k}" + (" (exact)" if k == 0 else "")
        print(f"  noise {field}: kernel path bit-identical to the Python loop: {same}")
        variants += [
            (f"{field} grow_tropism, Python loop (BP_NATIVE=0)", ours_python, {"subdivisions": k}),
            (f"{field} grow_tropism, kernel", ours, {"subdivisions": k}),
            (f"{field} step loop alone, Python", step_loop, {"loop": python, "subdivisions": k}),
            (f"{field} step loop alone, kernel", step_loop, {"loop": kernel, "subdivisions": k}),
        ]

    def frames(steps: int, w: float, path=transport_frames) -> None:  # grow_tropism's rest
        path(f.points[: steps + 1], f.tangents[: steps + 1], None)

    fast = transport_frames(f.points, f.tangents, None)
    slow = _transport_frames_numpy(f.points, f.tangents, None)
    same = all(getattr(fast, k).tobytes() == getattr(slow, k).tobytes() for k in FRAME_FIELDS)
    print(f"  frames: kernel bit-identical to the numpy path: {same}")
    variants += [
        ("frames alone, kernel (propagate.transport_frames)", frames, {}),
        ("frames alone, numpy path (BP_NATIVE=0)", frames, {"path": _transport_frames_numpy}),
    ]
    best = [float("inf")] * len(variants)
    for _ in range(REPS):
        for i, (_, fn, kw) in enumerate(variants):
            best[i] = min(best[i], best_of(fn, STEPS, reps=1, w=w, **kw))
    t_cat = best[0]
    for (name, _, _), t in zip(variants, best, strict=True):
        print(f"    {name:52s}: {t * 1e3:8.1f} ms  catalogue / this {t_cat / t:6.2f}x")


def main() -> None:
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, numpy {np.__version__}, "
        f"bpy {bpy.app.version_string}, mathutils {mathutils.__name__}, "
        f"kernel library {'built' if native.lib() is not None else 'ABSENT'}"
    )
    print(f"load average at start: {os.getloadavg()}")
    print(
        f"steps {STEPS:,}, step {STEP}, noise scale {SCALE}, seed {SEED}, best of {REPS} "
        "rounds (ms per 100k steps)"
    )
    walk_report(W, "coronary walk (catalogue example)")
    walk_report(0.05, "exploring walk")
    np_steps = 2_000
    t_np = best_of(numpy_per_step, np_steps, 1) * STEPS / np_steps
    print(f"\nnumpy call per step: {t_np:8.1f} s per 100k (measured at {np_steps:,}, extrapolated)")
    print(f"load average at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
