"""Seeded gradient noise evaluated on whole arrays of points (no mathutils).

(Kept whole, ~520 lines: the lattice, the gradients, the cached cells and the curl share one
hash and one cell layout; split, each half would need the other's internals.)

- `perlin3`: Ken Perlin's improved noise (Perlin, "Improving Noise", SIGGRAPH 2002): integer
  lattice, a permutation table hashing each cell corner to one of 12 edge-midpoint gradients
  (16 entries, 4 repeated, as in the reference code), quintic fade 6t^5 - 15t^4 + 10t^3 (C2,
  so the field and its first two derivatives are continuous). Zero at lattice points, values
  in about [-1, 1]. The analytic gradient comes with it (`perlin3_grad`).
- `noise_vector`: a 3-component field. "offset" mode: three independent scalar fields (their
  own permutations, decorrelated), as the catalogue's get_noise_vector (Sez. 10.B:
  server/catalogue/techniques/noise-field.toml) intends with its seed, seed+1, seed+2
  offsets. "curl" mode: the curl of that vector potential (Bridson, Hourihan & Nordenstam,
  "Curl-Noise for Procedural Fluid Flow", SIGGRAPH 2007), divergence-free: paths following it
  swirl without sinks or sources.
- `perlin1`: 1D gradient noise along a parameter (smooth per-step angle variation).

Frequency: points are multiplied by `frequency` before lookup, so the lattice spacing — the
size of one noise feature — is 1 / frequency model units (the catalogue's `scale=3.0`, in
noise-field.toml's parameters, is frequency 3: features about 0.33 units apart). Every
function works on (m, 3) at once: the only Python loop is over the 8 cell corners.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache

import numpy as np

from . import checks
from .errors import InvalidInput

#: Gradient of Perlin's grad(hash, x, y, z) for hash & 15 (his 2002 reference code):
#: u = x if h < 8 else y; v = y if h < 4 else (x if h in (12, 14) else z); signs from bits 0, 1.
_GRAD = np.array(
    [
        [1, 1, 0],
        [-1, 1, 0],
        [1, -1, 0],
        [-1, -1, 0],
        [1, 0, 1],
        [-1, 0, 1],
        [1, 0, -1],
        [-1, 0, -1],
        [0, 1, 1],
        [0, -1, 1],
        [0, 1, -1],
        [0, -1, -1],
        [1, 1, 0],
        [0, -1, 1],
        [-1, 1, 0],
        [0, -1, -1],
    ],
    dtype=np.float64,
)

_GX, _GY, _GZ = (np.ascontiguousarray(_GRAD[:, i]) for i in range(3))


@lru_cache(maxsize=64)
def _permutation(seed: int) -> np.ndarray:
    """Doubled permutation table (512,) int64 for a seed (Perlin's table is one fixed draw)."""
    p = np.random.default_rng(seed).permutation(256).astype(np.intp)
    return np.concatenate([p, p])


def _seed(seed: object, field: str = "seed") -> int:
    return checks.integer(seed, field, 0, 2**63 - 1)


def _prepare(points: object, frequency: float, field: str) -> np.ndarray:
    pts = checks.points(points, field, min_count=0)
    f = checks.number(frequency, "frequency", 0.0, lo_open=True)
    return pts * f


def _perlin_core(p: np.ndarray, perm: np.ndarray, want_grad: bool):
    """Value (m,) and optionally gradient (m, 3) of improved noise at lattice coords p (m, 3).

    Corner hashes share their prefixes (perm[X], perm[perm[X] + Y]: 2 + 4 + 8 gathers, not
    24) and gradients are gathered per component, so a point costs a few dozen array passes.
    """
    cell = np.floor(p)
    f = p - cell  # position inside the cell, [0, 1)
    c = cell.astype(np.intp) & 255
    fx, fy, fz = f[:, 0], f[:, 1], f[:, 2]
    ux, uy, uz = (t * t * t * (t * (t * 6.0 - 15.0) + 10.0) for t in (fx, fy, fz))
    a = (perm[c[:, 0]], perm[c[:, 0] + 1])
    b = [perm[a[i] + c[:, 1] + j] for i in (0, 1) for j in (0, 1)]  # index 2 i + j
    rx = (fx, fx - 1.0)
    ry = (fy, fy - 1.0)
    rz = (fz, fz - 1.0)
    dots = {}
    grads = {}
    for i in (0, 1):
        for j in (0, 1):
            for k in (0, 1):
                h = perm[b[2 * i + j] + c[:, 2] + k] & 15
                gx, gy, gz = _GX[h], _GY[h], _GZ[h]
                dots[i, j, k] = gx * rx[i] + gy * ry[j] + gz * rz[k]
                if want_grad:
                    grads[i, j, k] = (gx, gy, gz)

    def lerp(t: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        return lo + t * (hi - lo)

    # Perlin's nested interpolation: along x, then y, then z.
    x00 = lerp(ux, dots[0, 0, 0], dots[1, 0, 0])
    x10 = lerp(ux, dots[0, 1, 0], dots[1, 1, 0])
    x01 = lerp(ux, dots[0, 0, 1], dots[1, 0, 1])
    x11 = lerp(ux, dots[0, 1, 1], dots[1, 1, 1])
    y0 = lerp(uy, x00, x10)
    y1 = lerp(uy, x01, x11)
    value = lerp(uz, y0, y1)
    if not want_grad:
        return value, None
    # d/dx of the trilinear blend of faded weights: product rule over the weights (dfade)
    # and the dot products (whose x-derivative is the gradient's x component).
    dux, duy, duz = (30.0 * t * t * (t * (t - 2.0) + 1.0) for t in (fx, fy, fz))
    wx = (1.0 - ux, ux)
    wy = (1.0 - uy, uy)
    wz = (1.0 - uz, uz)
    dwx = (-dux, dux)
    dwy = (-duy, duy)
    dwz = (-duz, duz)
    g = np.zeros((len(p), 3))
    for (i, j, k), dot in dots.items():
        gx, gy, gz = grads[i, j, k]
        wyz = wy[j] * wz[k]
        wxz = wx[i] * wz[k]
        wxy = wx[i] * wy[j]
        w = wx[i] * wyz
        g[:, 0] += dwx[i] * wyz * dot + w * gx
        g[:, 1] += dwy[j] * wxz * dot + w * gy
        g[:, 2] += dwz[k] * wxy * dot + w * gz
    return value, g


def perlin3(points: object, frequency: float = 1.0, seed: int = 0) -> np.ndarray:
    """Improved Perlin noise (Perlin 2002) at points (m, 3) -> (m,) float64 in about [-1, 1].

    frequency: lattice cells per model unit, > 0. seed: selects the permutation table.
    Smooth (C2), zero at lattice points (integer multiples of 1 / frequency).
    """
    p = _prepare(points, frequency, "points")
    return _perlin_core(p, _permutation(_seed(seed)), False)[0]


def perlin3_grad(
    points: object, frequency: float = 1.0, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Value (m,) and analytic gradient (m, 3) of `perlin3` with respect to the points.

    The gradient is in world units (d noise / d x, already multiplied by frequency).
    """
    f = checks.number(frequency, "frequency", 0.0, lo_open=True)
    p = _prepare(points, f, "points")
    v, g = _perlin_core(p, _permutation(_seed(seed)), True)
    return v, g * f


@lru_cache(maxsize=64)
def _component_seeds(seed: int) -> tuple[int, int, int]:
    """Three decorrelated seeds from one (numpy's SeedSequence spawning)."""
    children = np.random.SeedSequence(seed).generate_state(3, dtype=np.uint32)
    return int(children[0]), int(children[1]), int(children[2])


def noise_vector(
    points: object, frequency: float = 1.0, seed: int = 0, mode: str = "offset"
) -> np.ndarray:
    """3D noise vector field at points (m, 3) -> (m, 3) float64 (not normalized).

    mode "offset": (n1, n2, n3), three independent Perlin fields; components in about
                   [-1, 1], smooth, uncorrelated with each other.
    mode "curl":   curl of the potential (n1, n2, n3) taken in lattice coordinates (so its
                   size does not grow with frequency; multiply by frequency for the world
                   derivative): divergence-free (Bridson et al. 2007), magnitudes ~0..3.
    frequency: lattice cells per model unit, > 0 (feature size 1 / frequency).
    """
    if mode not in ("offset", "curl"):
        raise InvalidInput("mode", f"must be 'offset' or 'curl', got {mode!r}")
    p = _prepare(points, frequency, "points")
    seeds = _component_seeds(_seed(seed))
    if mode == "offset":
        return np.stack([_perlin_core(p, _permutation(s), False)[0] for s in seeds], axis=1)
    g1, g2, g3 = (_perlin_core(p, _permutation(s), True)[1] for s in seeds)
    return np.stack([g3[:, 1] - g2[:, 2], g1[:, 2] - g3[:, 0], g2[:, 0] - g1[:, 1]], axis=1)


def perlin1(t: object, seed: int = 0) -> np.ndarray:
    """1D gradient noise at parameters t (m,) -> (m,) in about [-1, 1].

    Lattice at the integers, one seeded random slope in [-1, 1] per lattice point, quintic
    fade between them (Perlin 2002 in one dimension); zero at integers. Scaled by 2 so that
    its range matches the 3D noise.
    """
    x = np.asarray(t, dtype=np.float64).ravel()
    if not np.isfinite(x).all():
        raise InvalidInput("t", "must be finite numbers")
    perm = _permutation(_seed(seed))
    slopes = np.random.default_rng(_seed(seed)).uniform(-1.0, 1.0, 256)
    cell = np.floor(x)
    f = x - cell
    i0 = cell.astype(np.int64) & 255
    g0 = slopes[perm[i0]]
    g1 = slopes[perm[(i0 + 1) & 255]]
    fade = f * f * f * (f * (f * 6.0 - 15.0) + 10.0)
    return 2.0 * ((1.0 - fade) * g0 * f + fade * g1 * (f - 1.0))


def point_noise_vector(
    frequency: float = 1.0, seed: int = 0
) -> Callable[[float, float, float], tuple[float, float, float]]:
    """A pure-Python evaluator f(x, y, z) -> (n1, n2, n3) of noise_vector(mode="offset") at one
    point, equal to the batched function to round-off, for loops whose next point depends
    on this one (tropism growth).

    Every gradient of the table has exactly two non-zero entries, each +-1, so a corner's
    dot product g . (f - corner) is the sum of two of the twelve numbers
    +-fx, +-(fx - 1), ... : per lattice cell the two indices of every corner of the three
    components are looked up once and cached (a path crosses a cell in many steps), and a
    call is then ~50 float operations per component with no numpy call overhead.
    """
    freq = checks.number(frequency, "frequency", 0.0, lo_open=True)
    perms = [_permutation(s).tolist() for s in _component_seeds(_seed(seed))]
    # For gradient h: the pair of indices into R (below) that sums to g . (f - corner).
    codes = []
    for g in _GRAD.astype(int).tolist():
        codes.append([(axis, sign) for axis, sign in enumerate(g) if sign != 0])
    cache: dict[tuple[int, int, int], tuple[tuple[int, ...], ...]] = {}
    floor = math.floor

    def cell(ix: int, iy: int, iz: int) -> tuple[tuple[int, ...], ...]:
        out = []
        X, Y, Z = ix & 255, iy & 255, iz & 255
        for P in perms:
            cs: list[int] = []
            for i in (0, 1):
                a = P[X + i]
                for j in (0, 1):
                    b = P[a + Y + j]
                    for k in (0, 1):
                        corner = (i, j, k)
                        for axis, sign in codes[P[b + Z + k] & 15]:
                            # R[2 axis + c] = f_axis - c; R[6 + 2 axis + c] = c - f_axis.
                            cs.append((0 if sign > 0 else 6) + 2 * axis + corner[axis])
            out.append(tuple(cs))
        if len(cache) > 65536:  # bound the memory of a very long walk
            cache.clear()
        return tuple(out)

    def evaluate(x: float, y: float, z: float) -> tuple[float, float, float]:
        x *= freq
        y *= freq
        z *= freq
        ix, iy, iz = floor(x), floor(y), floor(z)
        fx, fy, fz = x - ix, y - iy, z - iz
        key = (ix, iy, iz)
        co = cache.get(key)
        if co is None:
            co = cache[key] = cell(ix, iy, iz)
        u = fx * fx * fx * (fx * (fx * 6.0 - 15.0) + 10.0)
        v = fy * fy * fy * (fy * (fy * 6.0 - 15.0) + 10.0)
        w = fz * fz * fz * (fz * (fz * 6.0 - 15.0) + 10.0)
        R = (fx, fx - 1.0, fy, fy - 1.0, fz, fz - 1.0, -fx, 1.0 - fx, -fy, 1.0 - fy, -fz, 1.0 - fz)
        n = [0.0, 0.0, 0.0]
        for m in range(3):
            a0, b0, a1, b1, a2, b2, a3, b3, a4, b4, a5, b5, a6, b6, a7, b7 = co[m]
            # Corners in x-major order: 000, 001, 010, 011, 100, 101, 110, 111.
            d000 = R[a0] + R[b0]
            d001 = R[a1] + R[b1]
            d010 = R[a2] + R[b2]
            d011 = R[a3] + R[b3]
            d100 = R[a4] + R[b4]
            d101 = R[a5] + R[b5]
            d110 = R[a6] + R[b6]
            d111 = R[a7] + R[b7]
            x00 = d000 + u * (d100 - d000)
            x10 = d010 + u * (d110 - d010)
            x01 = d001 + u * (d101 - d001)
            x11 = d011 + u * (d111 - d011)
            y0 = x00 + v * (x10 - x00)
            y1 = x01 + v * (x11 - x01)
            n[m] = y0 + w * (y1 - y0)
        return n[0], n[1], n[2]

    return evaluate


# --- the same fields sampled on a fine lattice and interpolated (fast sequential walks) -----
#
# A walk whose next point depends on the field at this one (tropism growth) evaluates the
# field at one point per step, which in pure Python is the whole cost (~5 us per exact
# evaluation of three Perlin components). LatticeNoise trades exactness for speed: the field
# is sampled at the nodes of a lattice k times finer than the noise's own (spacing
# h = 1 / (frequency k) model units) and read between nodes by trilinear interpolation:
# 3 x 7 multiply-adds per step from the coefficients of the lattice cell the point is in,
# computed when a walk first enters that cell and cached.
#
# A cell's nodes cost two small matrix products: inside a noise cell the improved-noise value
# is sum_c W_c(f) g_c . (f - c) over its 8 corners c (W_c the products of faded weights), and
# its derivatives are likewise linear in the 24 corner gradient components, so at the fixed
# node offsets f it is a constant (nodes x 24) matrix (derivative matrices for the curl)
# times those 24 hashed numbers, which are looked up once per noise cell. Nodes therefore
# equal the exact field to round-off. (Sampling whole noise cells at once, (k + 1)^3 nodes,
# was measured first: a wandering walk touches only ~8 of a cell's k^3 = 512 lattice cells,
# so it spent most of its time on nodes it never used.)
#
# Interpolation error (per component, |interpolated - exact|): second order in h,
# <= (h^2 / 8) (max |n_xx| + max |n_yy| + max |n_zz|). Measured over 200,000 random points,
# offset mode, components in [-1, 1]: k = 4: max 0.13, rms 0.034; k = 8 (the default):
# max 0.041, rms 0.009; k = 16: max 0.010, rms 0.0023 (tests/core/test_noise.py checks
# k = 8 and the factor ~4 per halving of h). The interpolated field is continuous (C0) with
# derivatives that jump across lattice faces, and in curl mode it is divergence-free only up
# to the same interpolation error.

#: Default lattice nodes per noise cell and axis: spacing 1/8 of the noise cell (1/frequency).
DEFAULT_SUBDIVISIONS = 8
MAX_SUBDIVISIONS = 16  # the per-cell matrices are k^3 x 8 x 24 floats (6 MB at 16)
#: Bound on what one LatticeNoise caches for a long wandering walk: lattice cells (24
#: coefficients each, ~0.9 kB) and noise cells' corner gradients (24 x 3 each).
_MAX_CELLS = 32768

# Corner order used throughout: x-major (i, j, k) = 000, 001, 010, 011, 100, 101, 110, 111.
_CORNERS = np.array([(i, j, k) for i in (0, 1) for j in (0, 1) for k in (0, 1)], np.float64)
#: Trilinear coefficients (c0, cu, cv, cw, cuv, cuw, cvw, cuvw) of a cell from its 8 corner
#: values: f = c0 + cu u + cv v + cw w + cuv u v + cuw u w + cvw v w + cuvw u v w.
_TRILINEAR = np.array(
    [
        [1, 0, 0, 0, 0, 0, 0, 0],
        [-1, 0, 0, 0, 1, 0, 0, 0],
        [-1, 0, 1, 0, 0, 0, 0, 0],
        [-1, 1, 0, 0, 0, 0, 0, 0],
        [1, 0, -1, 0, -1, 0, 1, 0],
        [1, -1, 0, 0, -1, 1, 0, 0],
        [1, -1, -1, 1, 0, 0, 0, 0],
        [-1, 1, 1, -1, 1, -1, -1, 1],
    ],
    dtype=np.float64,
)


@lru_cache(maxsize=16)
def _node_matrices(k: int) -> tuple[np.ndarray, np.ndarray]:
    """(A, D): A (K^3, 24) maps one noise cell's corner gradients (8 corners x 3, corner-major)
    to improved-noise values at the cell's K^3 = (k + 1)^3 lattice nodes (node (a, b, c) at
    row (a K + b) K + c, local coordinates (a, b, c) / k); D (3, K^3, 24) to the derivatives
    along x, y, z in lattice coordinates."""
    t = np.arange(k + 1, dtype=np.float64) / k
    fade = t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
    dfade = 30.0 * t * t * (t * (t - 2.0) + 1.0)
    g = np.stack(np.meshgrid(*(np.arange(k + 1),) * 3, indexing="ij"), -1).reshape(-1, 3)
    f = t[g]  # (K^3, 3) local coordinates
    u, du = fade[g], dfade[g]
    a = np.zeros((len(g), 8, 3))
    d = np.zeros((3, len(g), 8, 3))
    for ci, corner in enumerate(_CORNERS):
        w_ax = np.where(corner > 0, u, 1.0 - u)  # (K^3, 3) per-axis weights
        dw_ax = np.where(corner > 0, du, -du)
        w = w_ax.prod(axis=1)
        rel = f - corner  # (K^3, 3)
        a[:, ci, :] = w[:, None] * rel
        for b in range(3):
            others = np.prod(np.delete(w_ax, b, axis=1), axis=1)
            dw = dw_ax[:, b] * others  # d W_c / d f_b
            d[b, :, ci, :] = dw[:, None] * rel
            d[b, :, ci, b] += w
    n = len(g)
    return a.reshape(n, 24), d.reshape(3, n, 24)


def _cell_rows(k: int) -> np.ndarray:
    """(k^3, 8): node rows of every lattice cell's corners (x-major) within a noise cell;
    cell (a, b, c) at index (a k + b) k + c."""
    K = k + 1
    g = np.stack(np.meshgrid(*(np.arange(k),) * 3, indexing="ij"), -1).reshape(-1, 3)
    first = (g[:, 0] * K + g[:, 1]) * K + g[:, 2]
    offsets = np.array([0, 1, K, K + 1, K * K, K * K + 1, K * K + K, K * K + K + 1])
    return first[:, None] + offsets[None, :]


@lru_cache(maxsize=8)
def _cell_matrices(k: int) -> np.ndarray:
    """(k^3, 8, 24): every lattice cell's trilinear coefficients as a matrix on the noise
    cell's 24 corner-gradient numbers (_TRILINEAR times the cell's 8 node rows)."""
    a, _ = _node_matrices(k)
    return np.einsum("ij,cjk->cik", _TRILINEAR, a[_cell_rows(k)])


@lru_cache(maxsize=8)
def _cell_derivative_matrices(k: int) -> np.ndarray:
    """(3, k^3, 8, 24): the same for the derivatives along x, y, z (curl mode)."""
    _, d = _node_matrices(k)
    rows = _cell_rows(k)
    return np.stack([np.einsum("ij,cjk->cik", _TRILINEAR, d[b][rows]) for b in range(3)])


class LatticeNoise:
    """noise_vector(points, frequency, seed, mode) sampled on a lattice of spacing
    1 / (frequency * subdivisions) and trilinearly interpolated (see the notes above).

    `field(points)` evaluates it on (m, 3) arrays; `point_evaluator()` returns a pure-float
    f(x, y, z) -> (v1, v2, v3) equal to `field` to round-off, for sequential loops (it caches
    the coefficients of every lattice cell it enters; `field` caches nothing).
    subdivisions: nodes per noise cell and axis, 1..16 (8: spacing 1/8 of 1/frequency).
    """

    def __init__(
        self,
        frequency: float = 1.0,
        seed: int = 0,
        mode: str = "offset",
        subdivisions: int = DEFAULT_SUBDIVISIONS,
    ) -> None:
        if mode not in ("offset", "curl"):
            raise InvalidInput("mode", f"must be 'offset' or 'curl', got {mode!r}")
        self.frequency = checks.number(frequency, "frequency", 0.0, lo_open=True)
        self.k = checks.integer(subdivisions, "subdivisions", 1, MAX_SUBDIVISIONS)
        self.mode = mode
        self._perm_arrays = [_permutation(s) for s in _component_seeds(_seed(seed))]
        self.perms = [p.tolist() for p in self._perm_arrays]
        self.scale = self.frequency * self.k  # world -> node coordinates
        self._gradients: dict[tuple[int, int, int], np.ndarray] = {}

    def _corner_gradients(self, X: int, Y: int, Z: int) -> np.ndarray:
        """(24, 3): the 8 corner gradients (corner-major, x y z) of noise cell (X, Y, Z)
        (already masked to 0..255) for each of the three component fields."""
        hashes = []
        for P in self.perms:
            for i in (0, 1):
                a = P[X + i]
                for j in (0, 1):
                    b = P[a + Y + j]
                    for k in (0, 1):
                        hashes.append(P[b + Z + k] & 15)
        return _GRAD[hashes].reshape(3, 24).T

    def _coefficients(self, ix: int, iy: int, iz: int) -> list[float]:
        """The trilinear polynomial of lattice cell (ix, iy, iz) for the three components:
        24 coefficients (c0, cu, cv, cw, cuv, cuw, cvw, cuvw) x 3 of its 8 node values, which
        are rows of the node matrices times the noise cell's corner gradients (hashed once
        per noise cell; the noise repeats every 256 cells)."""
        k = self.k
        tx, ty, tz = ix // k, iy // k, iz // k
        key = (tx & 255, ty & 255, tz & 255)
        g = self._gradients.get(key)
        if g is None:
            if len(self._gradients) >= _MAX_CELLS:
                self._gradients.clear()
            g = self._gradients[key] = self._corner_gradients(*key)
        local = ((ix - tx * k) * k + (iy - ty * k)) * k + (iz - tz * k)
        if self.mode == "offset":
            return (_cell_matrices(k)[local] @ g).T.ravel().tolist()
        # curl of the potential (n1, n2, n3), in lattice coordinates as noise_vector
        dx, dy, dz = _cell_derivative_matrices(k)[:, local] @ g  # (8 coefficients, 3) each
        curl = (dy[:, 2] - dz[:, 1], dz[:, 0] - dx[:, 2], dx[:, 1] - dy[:, 0])
        return np.concatenate(curl).tolist()

    def point_evaluator(self) -> Callable[[float, float, float], tuple[float, float, float]]:
        """A pure-float f(x, y, z) -> (v1, v2, v3) of this field (no numpy call per point)."""
        cells: dict[tuple[float, float, float], list[float]] = {}
        coefficients = self._coefficients
        scale = self.scale

        def evaluate(x: float, y: float, z: float) -> tuple[float, float, float]:
            X, Y, Z = x * scale, y * scale, z * scale
            ix, iy, iz = X // 1.0, Y // 1.0, Z // 1.0  # floor without a function call
            u, v, w = X - ix, Y - iy, Z - iz
            key = (ix, iy, iz)
            c = cells.get(key)
            if c is None:
                if len(cells) >= _MAX_CELLS:
                    cells.clear()
                c = cells[key] = coefficients(int(ix), int(iy), int(iz))
            a0, b0, c0, d0, e0, f0, g0, h0, a1, b1, c1, d1, e1, f1, g1, h1, a2, b2, c2, d2, e2, f2, g2, h2 = c  # fmt: skip
            vw = v * w
            return (
                a0 + u * (b0 + v * e0 + w * (f0 + v * h0)) + v * c0 + w * d0 + vw * g0,
                a1 + u * (b1 + v * e1 + w * (f1 + v * h1)) + v * c1 + w * d1 + vw * g1,
                a2 + u * (b2 + v * e2 + w * (f2 + v * h2)) + v * c2 + w * d2 + vw * g2,
            )

        return evaluate

    def field(self, points: object) -> np.ndarray:
        """The interpolated field at points (m, 3) -> (m, 3) float64, the same arithmetic as the
        point evaluator (they agree to round-off, ~1e-15). Node values come from the exact
        batched noise_vector at the distinct corner nodes (nothing cached: scattered points
        would otherwise fill whole noise cells)."""
        pts = checks.points(points, "points", min_count=0)
        if not len(pts):
            return np.zeros((0, 3))
        q = pts * self.scale
        cell = np.floor(q)
        frac = q - cell
        ic = cell.astype(np.int64)
        corners = (ic[:, None, :] + _CORNERS.astype(np.int64)[None, :, :]).reshape(-1, 3)
        nodes, inv = np.unique(corners, axis=0, return_inverse=True)
        vals = self._node_values(nodes)[inv.ravel()].reshape(len(pts), 8, 3)
        c000, c001, c010, c011, c100, c101, c110, c111 = (vals[:, i] for i in range(8))
        a = c000
        b = c100 - c000
        c = c010 - c000
        d = c001 - c000
        e = c000 - c010 - c100 + c110
        f = c000 - c001 - c100 + c101
        g = c000 - c001 - c010 + c011
        h = c001 + c010 - c000 - c011 + c100 - c101 - c110 + c111
        u, v, w = frac[:, :1], frac[:, 1:2], frac[:, 2:]
        vw = v * w
        return a + u * (b + v * e + w * (f + v * h)) + v * c + w * d + vw * g

    def _node_values(self, nodes: np.ndarray) -> np.ndarray:
        """Exact field (n, 3) at integer node coordinates (n, 3) of this lattice."""
        # Node coordinates divided by k are the noise's lattice coordinates: evaluate there
        # with frequency 1 (the same numbers noise_vector computes from world points).
        p = nodes.astype(np.float64) / self.k
        seeds = self._perm_arrays
        if self.mode == "offset":
            return np.stack([_perlin_core(p, perm, False)[0] for perm in seeds], axis=1)
        g1, g2, g3 = (_perlin_core(p, perm, True)[1] for perm in seeds)
        return np.stack([g3[:, 1] - g2[:, 2], g1[:, 2] - g3[:, 0], g2[:, 0] - g1[:, 1]], axis=1)


def kernel_tables(
    frequency: float, seed: int, mode: str, subdivisions: int
) -> tuple[np.ndarray, np.ndarray | None, float, float]:
    """What the compiled tropism kernel (recipes/native/src/tropism.c) needs to evaluate the
    point field of `point_noise_vector` (offset, subdivisions 0), of noise_vector's curl at
    one point (curl, subdivisions 0) or of `LatticeNoise(...).point_evaluator()`:
    (perms (3, 512) int64 — the three components' doubled permutation tables; the node
    matrices the lattice cells' coefficients come from, `_cell_matrices(k)` (offset) or
    `_cell_derivative_matrices(k)` (curl), C-contiguous float64, None for exact noise;
    frequency; lattice scale frequency * k, as LatticeNoise computes it). The gradient
    table is `_GRAD`."""
    freq = checks.number(frequency, "frequency", 0.0, lo_open=True)
    if mode not in ("offset", "curl"):
        raise InvalidInput("mode", f"must be 'offset' or 'curl', got {mode!r}")
    k = checks.integer(subdivisions, "subdivisions", 0, MAX_SUBDIVISIONS)
    seeds = _component_seeds(_seed(seed))
    perms = np.ascontiguousarray(np.stack([_permutation(s) for s in seeds]), dtype=np.int64)
    if not k:
        return perms, None, freq, freq
    mats = _cell_matrices(k) if mode == "offset" else _cell_derivative_matrices(k)
    return perms, np.ascontiguousarray(mats, dtype=np.float64), freq, freq * k
