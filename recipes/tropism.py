"""Growth by vector blending of a local direction with global influences (catalogue, Sez. 10).

The technique (Sez. 10.A, weights W, influences G): server/catalogue/techniques/tropism.toml;
the noise influence (Sez. 10.B): server/catalogue/techniques/noise-field.toml.

    D(n) = normalize((1 - W) L(n) + W G(P(n))),   P(n+1) = P(n) + d D(n),   L(n+1) = D(n)

L is the direction the tip arrived with (the frame's local Z), G the unit global influence at
the tip, W in [0, 1] (0: straight local growth, 1: follow the field only). Several influences
combine as G = normalize(sum_i w_i g_i(P)):

- gravity (gravitropism): a constant direction, default (0, 0, -1);
- light (phototropism): normalize(light - P);
- attractor (thigmotropism, a vine reaching for a wall point): normalize(point - P);
- repulsion (roots around a stone): normalize(P - centre), at full strength within `radius`
  and fading smoothly to zero over `falloff` beyond it (no falloff: everywhere, as the
  catalogue's obstacle_repulsion);
- noise: the normalized Perlin vector field of noise.py (sinuous coronaries, W 0.2-0.4).

Each step depends on the previous position (G is taken where the tip is), so the recurrence
is one loop over steps; its body is pure float arithmetic (each influence compiled to a small
closure; the noise field read by trilinear interpolation from node values sampled a noise
cell at a time, noise.LatticeNoise, or evaluated exactly from per-cell cached gradients with
subdivisions=0), with no numpy call per step. Where the kernel library is built
(recipes/native) the same loop runs compiled instead, recipes/native/src/tropism.c: the
same float operations in the same order, so the same path bit for bit
(tests/core/test_native_tropism.py), at a fraction of the cost
(benchmarks/results_grow_path.md); the Python loop is the fallback (BP_NATIVE=0, no C
compiler) and the reference. The frames after it (propagate.transport_frames) are compiled
too where the library is built (recipes/native/src/transport.c, bit for bit the numpy
path's); validation is whole-array. A batched relaxation (guess a
window, evaluate the field on all of it, solve the blend recurrence by a prefix scan,
repeat) was tried and measured: in a noise field the walk is chaotic (a 1e-14 change of the
start grows to ~0.1 units over 3,000 steps), the converged front advanced ~2.5 steps per
pass, and it lost to the loop by about 10x (benchmarks/results_grow_path.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import checks, native, noise
from .errors import InvalidInput
from .frames import Frames
from .mesh import vec3
from .propagate import transport_frames

#: Largest number of steps one growth may take.
MAX_STEPS = 1_000_000
#: Largest number of influences combined at once.
MAX_INFLUENCES = 64

_EPS = 1e-12


@dataclass(frozen=True)
class Gravity:
    """Constant direction (gravitropism; (0, 0, 1) for negative gravitropism of shoots)."""

    direction: tuple[float, float, float] = (0.0, 0.0, -1.0)
    weight: float = 1.0


@dataclass(frozen=True)
class Light:
    """Phototropism: toward a light position (model units)."""

    position: tuple[float, float, float]
    weight: float = 1.0


@dataclass(frozen=True)
class Attractor:
    """Thigmotropism / attraction: toward a point (a wall contact, a target)."""

    position: tuple[float, float, float]
    weight: float = 1.0


@dataclass(frozen=True)
class Repulsion:
    """Away from an obstacle centre; a sphere of `radius` at full strength, fading to zero
    over `falloff` (model units) beyond its surface with a smoothstep; falloff None: no fade."""

    center: tuple[float, float, float]
    radius: float = 0.0
    falloff: float | None = None
    weight: float = 1.0


@dataclass(frozen=True)
class NoiseField:
    """The normalized noise vector field (noise.noise_vector): frequency in lattice cells per
    model unit (feature size 1/frequency), mode 'offset' or 'curl'; seed None: the growth's.

    subdivisions k (default 8): the field is the noise sampled on a lattice of spacing
    1 / (frequency k) — 1/8 of the feature size — and trilinearly interpolated
    (noise.LatticeNoise), ~2x cheaper per step than exact noise in the Python loop; it
    differs from the exact field by the interpolation error (offset mode, k = 8: max 0.04,
    rms 0.009 per component of values in [-1, 1]; curl: max 0.22, rms 0.05 of magnitudes
    ~0..3; second order in 1/k). 0: the exact noise (bit-for-bit the earlier behaviour)."""

    frequency: float = 1.0
    seed: int | None = None
    mode: str = "offset"
    weight: float = 1.0
    subdivisions: int = noise.DEFAULT_SUBDIVISIONS


Influence = Gravity | Light | Attractor | Repulsion | NoiseField

_KINDS = {
    "gravity": Gravity,
    "light": Light,
    "attractor": Attractor,
    "repulsion": Repulsion,
    "noise": NoiseField,
}


def parse_influence(value: Any, field: str = "influences[0]") -> Influence:
    """An influence from a dataclass instance or a dict {"type": "gravity", ...} (the
    dataclass fields as keys), validated; raises InvalidInput naming the field."""
    if isinstance(value, (Gravity, Light, Attractor, Repulsion, NoiseField)):
        inf = value
    elif isinstance(value, dict):
        kind = value.get("type")
        if kind not in _KINDS:
            raise InvalidInput(f"{field}.type", f"must be one of {sorted(_KINDS)}, got {kind!r}")
        args = {k: v for k, v in value.items() if k != "type"}
        try:
            inf = _KINDS[kind](**args)
        except TypeError as exc:
            raise InvalidInput(field, f"bad fields for {kind!r}: {exc}") from None
    else:
        raise InvalidInput(field, f"must be an influence or a dict, got {type(value).__name__}")
    checks.number(inf.weight, f"{field}.weight", 0.0)
    if isinstance(inf, Gravity):
        vec3(inf.direction, f"{field}.direction", nonzero=True)
    elif isinstance(inf, (Light, Attractor)):
        vec3(inf.position, f"{field}.position")
    elif isinstance(inf, Repulsion):
        vec3(inf.center, f"{field}.center")
        checks.number(inf.radius, f"{field}.radius", 0.0)
        if inf.falloff is not None:
            checks.number(inf.falloff, f"{field}.falloff", 0.0, lo_open=True)
    else:
        checks.number(inf.frequency, f"{field}.frequency", 0.0, lo_open=True)
        if inf.mode not in ("offset", "curl"):
            raise InvalidInput(f"{field}.mode", f"must be 'offset' or 'curl', got {inf.mode!r}")
        if inf.seed is not None:
            checks.integer(inf.seed, f"{field}.seed", 0, 2**63 - 1)
        checks.integer(inf.subdivisions, f"{field}.subdivisions", 0, noise.MAX_SUBDIVISIONS)
    return inf


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > _EPS, v / np.maximum(n, _EPS), 0.0)


def _one(inf: Influence, p: np.ndarray, seed: int) -> np.ndarray:
    """g_i at points p (m, 3): unit vectors, or shorter where a repulsion fades; zero where
    undefined (at the light point itself)."""
    if isinstance(inf, Gravity):
        return np.broadcast_to(_unit(np.asarray(inf.direction, float)), p.shape)
    if isinstance(inf, (Light, Attractor)):
        return _unit(np.asarray(inf.position, float) - p)
    if isinstance(inf, Repulsion):
        away = p - np.asarray(inf.center, float)
        g = _unit(away)
        if inf.falloff is None:
            return g
        x = np.clip((np.linalg.norm(away, axis=1) - inf.radius) / inf.falloff, 0.0, 1.0)
        return g * (1.0 - x * x * (3.0 - 2.0 * x))[:, None]
    s = seed if inf.seed is None else inf.seed
    if inf.subdivisions:
        return _unit(noise.LatticeNoise(inf.frequency, s, inf.mode, inf.subdivisions).field(p))
    return _unit(noise.noise_vector(p, inf.frequency, s, inf.mode))


def influence_field(influences: list[Any], points: np.ndarray, seed: int = 0) -> np.ndarray:
    """G = normalize(sum_i w_i g_i(P)) at points (m, 3) -> (m, 3) unit (zero where the
    influences cancel). influences: as for grow_tropism."""
    infs = [parse_influence(v, f"influences[{i}]") for i, v in enumerate(influences)]
    pts = checks.points(points, "points", 0)
    return _field(infs, pts, seed)


def _field(infs: list[Influence], p: np.ndarray, seed: int) -> np.ndarray:
    total = np.zeros_like(p)
    for inf in infs:  # a handful of influences, each evaluated on all points at once
        if inf.weight > 0:
            total = total + inf.weight * _one(inf, p, seed)
    return _unit(total)


def blend_direction(local: np.ndarray, G: np.ndarray, W: float) -> np.ndarray:
    """D = normalize((1 - W) L + W G), (m, 3) each; where that sum vanishes (G opposite L at
    W = 0.5, or W = 1 with G = 0) the local direction is kept."""
    w = checks.number(W, "W", 0.0, 1.0)
    s = (1.0 - w) * local + w * G
    n = np.linalg.norm(s, axis=-1, keepdims=True)
    return np.where(n > _EPS, s / np.maximum(n, _EPS), local)


def grow_tropism(
    start: Any,
    direction: Any,
    steps: int,
    step_length: float,
    W: float,
    influences: list[Any],
    seed: int = 0,
    initial_normal: Any = None,
) -> Frames:
    """Grow a path by vector blending (Sez. 10) and return its frames.

    start:        (3,) start position, model units.
    direction:    (3,) initial direction (normalized here), non-zero.
    steps:        number of steps n, 1..1,000,000.
    step_length:  d > 0, model units per step.
    W:            weight of the global influence, 0..1.
    influences:   list of Gravity / Light / Attractor / Repulsion / NoiseField (or dicts with
                  "type"); combined as normalize(sum w_i g_i). Empty: straight growth.
    seed:         noise seed for NoiseField influences that do not set their own.
    initial_normal: (3,) the first frame's normal (projected off direction).
    Returns Frames of n + 1 points: points[k] the tip after k steps; tangents[k] the direction
    it arrived with (tangents[0] = direction), as the catalogue's look_at(D) . T(d) frame;
    normals carried by the minimal rotation between consecutive directions (no twist).
    """
    p0 = vec3(start, "start")
    l0 = vec3(direction, "direction", nonzero=True)
    l0 = l0 / np.linalg.norm(l0)
    n = checks.integer(steps, "steps", 1, MAX_STEPS)
    d = checks.number(step_length, "step_length", 0.0, lo_open=True)
    w = checks.number(W, "W", 0.0, 1.0)
    if not isinstance(influences, (list, tuple)):
        raise InvalidInput("influences", "must be a list of influences")
    if len(influences) > MAX_INFLUENCES:
        raise InvalidInput("influences", f"at most {MAX_INFLUENCES}, got {len(influences)}")
    infs = [parse_influence(v, f"influences[{i}]") for i, v in enumerate(influences)]
    seed = checks.integer(seed, "seed", 0, 2**63 - 1)

    dirs = np.empty((n, 3))
    pos = np.empty((n + 1, 3))
    pos[0] = p0
    if w == 0.0 or not any(inf.weight > 0 for inf in infs):
        # Pure local growth: a straight line, in closed form.
        dirs[:] = l0
        pos[1:] = p0 + d * np.arange(1, n + 1)[:, None] * l0
    else:
        _grow_loop(infs, seed, p0, l0, n, d, w, dirs, pos)
    tangents = np.vstack([l0[None, :], dirs])
    return transport_frames(pos, tangents, initial_normal)


def _point_influence(
    inf: Influence, seed: int, raw: bool = False
) -> Callable[[float, float, float], tuple]:
    """g_i at one point as a pure-float function (x, y, z) -> (gx, gy, gz): the step loop's
    body stays a few dozen float operations, with no numpy call per step. raw: a noise
    field's vector is returned unnormalized and unweighted (for a lone influence, whose
    direction is all the blend uses)."""
    sqrt = math.sqrt
    w = float(inf.weight)
    if isinstance(inf, Gravity):
        gx, gy, gz = (float(c) for c in inf.direction)
        s = w / sqrt(gx * gx + gy * gy + gz * gz)
        const = (gx * s, gy * s, gz * s)
        return lambda x, y, z: const
    if isinstance(inf, (Light, Attractor)):
        px, py, pz = (float(c) for c in inf.position)

        def toward(x: float, y: float, z: float) -> tuple:
            dx, dy, dz = px - x, py - y, pz - z
            n = sqrt(dx * dx + dy * dy + dz * dz)
            if n <= _EPS:
                return (0.0, 0.0, 0.0)
            s = w / n
            return (dx * s, dy * s, dz * s)

        return toward
    if isinstance(inf, Repulsion):
        cx, cy, cz = (float(c) for c in inf.center)
        radius = float(inf.radius)
        fall = None if inf.falloff is None else float(inf.falloff)

        def away(x: float, y: float, z: float) -> tuple:
            dx, dy, dz = x - cx, y - cy, z - cz
            n = sqrt(dx * dx + dy * dy + dz * dz)
            if n <= _EPS:
                return (0.0, 0.0, 0.0)
            s = w / n
            if fall is not None:
                t = min(max((n - radius) / fall, 0.0), 1.0)
                s *= 1.0 - t * t * (3.0 - 2.0 * t)
            return (dx * s, dy * s, dz * s)

        return away
    s_ = seed if inf.seed is None else inf.seed
    if inf.subdivisions:
        vec = noise.LatticeNoise(inf.frequency, s_, inf.mode, inf.subdivisions).point_evaluator()
    elif inf.mode == "offset":
        vec = noise.point_noise_vector(inf.frequency, s_)
    else:
        freq, mode = inf.frequency, inf.mode

        def vec(x: float, y: float, z: float) -> tuple:  # curl: a numpy call per step
            return tuple(noise.noise_vector(np.array([[x, y, z]]), freq, s_, mode)[0])

    if raw:
        return vec

    def unit_noise(x: float, y: float, z: float) -> tuple:
        a, b, c = vec(x, y, z)
        n = sqrt(a * a + b * b + c * c)
        if n <= _EPS:
            return (0.0, 0.0, 0.0)
        s = w / n
        return (a * s, b * s, c * s)

    return unit_noise


def _grow_loop(
    infs: list[Influence],
    seed: int,
    p0: np.ndarray,
    l0: np.ndarray,
    n: int,
    d: float,
    w: float,
    dirs: np.ndarray,
    pos: np.ndarray,
) -> None:
    """Fill dirs (n, 3) and pos (n + 1, 3): the compiled kernel where the library has it
    (recipes/native/src/tropism.c, the same arithmetic as the Python loop), else the
    Python loop."""
    if not _grow_loop_native(infs, seed, p0, l0, n, d, w, dirs, pos):
        _grow_loop_python(infs, seed, p0, l0, n, d, w, dirs, pos)


#: Influence kinds as the kernel numbers them (tropism.c's KIND_*, MODE_*).
_KIND_CONST, _KIND_TOWARD, _KIND_AWAY, _KIND_NOISE = 0, 1, 2, 3
_MODES = {"offset": 0, "curl": 1}


def _grow_loop_native(
    infs: list[Influence],
    seed: int,
    p0: np.ndarray,
    l0: np.ndarray,
    n: int,
    d: float,
    w: float,
    dirs: np.ndarray,
    pos: np.ndarray,
) -> bool:
    """_grow_loop_python's loop in C (bp_tropism_grow): the influences become parameter rows
    (the numbers _point_influence's closures hold), the noise fields their tables
    (noise.kernel_tables). False, having written nothing, without the library (or
    BP_NATIVE=0), when the walk could leave the range where the lattice cell indices are
    exact (2^52 cells: Python's ints have no such limit) or when the kernel could not
    allocate its caches."""
    P, I64, F64 = native.P, native.I64, native.F64
    fn = native.function("bp_tropism_grow", I64, I64, P, P, P, P, P, I64, P, P, I64, F64, F64, P, P)
    if fn is None:
        return False
    active = [inf for inf in infs if inf.weight > 0]
    m = len(active)
    ipar = np.zeros((m, 4), np.int64)  # kind, has_falloff, mode, subdivisions
    dpar = np.zeros((m, 8))  # weight, vector, radius, falloff, frequency, lattice scale
    perms = np.zeros((m, 3, 512), np.int64)
    keep = []  # the node matrices, alive for the call
    mats = np.zeros(m, np.int64)
    for q, inf in enumerate(active):
        dpar[q, 0] = float(inf.weight)
        if isinstance(inf, Gravity):
            ipar[q, 0] = _KIND_CONST
            dpar[q, 1:4] = _point_influence(inf, seed)(0.0, 0.0, 0.0)
        elif isinstance(inf, (Light, Attractor)):
            ipar[q, 0] = _KIND_TOWARD
            dpar[q, 1:4] = [float(c) for c in inf.position]
        elif isinstance(inf, Repulsion):
            ipar[q, 0] = _KIND_AWAY
            dpar[q, 1:4] = [float(c) for c in inf.center]
            dpar[q, 4] = float(inf.radius)
            if inf.falloff is not None:
                ipar[q, 1] = 1
                dpar[q, 5] = float(inf.falloff)
        else:
            s_ = seed if inf.seed is None else inf.seed
            table, mat, freq, scale = noise.kernel_tables(
                inf.frequency, s_, inf.mode, inf.subdivisions
            )
            ipar[q] = (_KIND_NOISE, 0, _MODES[inf.mode], inf.subdivisions)
            dpar[q, 6:8] = (freq, scale)
            perms[q] = table
            if mat is not None:
                keep.append(mat)
                mats[q] = native.ptr(mat, np.float64)
    reach = float(np.abs(p0).max()) + n * d  # no tip gets farther from the origin
    if reach * float(dpar[:, 7].max(initial=0.0)) >= 2.0**52:
        return False
    start = np.array([float(c) for c in p0])
    direction = np.array([float(c) for c in l0])
    grad = np.ascontiguousarray(noise._GRAD)
    tips = pos[1:]
    status = fn(
        m,
        native.ptr(ipar, np.int64),
        native.ptr(dpar, np.float64),
        native.ptr(perms, np.int64),
        native.ptr(mats, np.int64),
        native.ptr(grad, np.float64),
        int(m == 1),
        native.ptr(start, np.float64),
        native.ptr(direction, np.float64),
        n,
        float(d),
        float(w),
        native.ptr(dirs, np.float64),
        native.ptr(tips, np.float64),
    )
    return bool(status == 0)


def _grow_loop_python(
    infs: list[Influence],
    seed: int,
    p0: np.ndarray,
    l0: np.ndarray,
    n: int,
    d: float,
    w: float,
    dirs: np.ndarray,
    pos: np.ndarray,
) -> None:
    """Fill dirs (n, 3) and pos (n + 1, 3): the sequential blend, one step per iteration.

    The body is pure float arithmetic: see the module docstring for why not batched. The
    fallback where the compiled kernel is absent, and the reference it is tested against.
    """
    active = [inf for inf in infs if inf.weight > 0]
    if len(active) == 1:
        # One influence: G = normalize(w g) is g's direction, so its raw vector will do.
        field = _point_influence(active[0], seed, raw=True)
    else:
        fns = [_point_influence(inf, seed) for inf in active]

        def field(x: float, y: float, z: float) -> tuple:
            gx = gy = gz = 0.0
            for fn in fns:
                a, b, c = fn(x, y, z)
                gx += a
                gy += b
                gz += c
            return gx, gy, gz

    sqrt = math.sqrt
    lw = 1.0 - w
    x, y, z = (float(c) for c in p0)
    lx, ly, lz = (float(c) for c in l0)
    out = [0.0] * (6 * n)
    for i in range(n):
        gx, gy, gz = field(x, y, z)
        gn = sqrt(gx * gx + gy * gy + gz * gz)
        if gn > _EPS:
            s = w / gn
            bx, by, bz = lw * lx + gx * s, lw * ly + gy * s, lw * lz + gz * s
        else:
            bx, by, bz = lw * lx, lw * ly, lw * lz
        bn = sqrt(bx * bx + by * by + bz * bz)
        if bn > _EPS:  # else the blend vanished: keep the local direction
            lx, ly, lz = bx / bn, by / bn, bz / bn
        x += d * lx
        y += d * ly
        z += d * lz
        j = 6 * i
        out[j : j + 6] = (lx, ly, lz, x, y, z)
    arr = np.array(out).reshape(n, 6)
    dirs[:] = arr[:, :3]
    pos[1:] = arr[:, 3:]


def angle_to(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (m,) radians between direction arrays a and b (m, 3) (for reports and tests)."""
    c = np.einsum("ij,ij->i", _unit(a), _unit(b))
    s = np.linalg.norm(np.cross(_unit(a), _unit(b)), axis=1)
    return np.arctan2(s, c)


__all__ = [
    "Attractor",
    "Gravity",
    "Influence",
    "Light",
    "NoiseField",
    "Repulsion",
    "angle_to",
    "blend_direction",
    "grow_tropism",
    "influence_field",
    "parse_influence",
]
