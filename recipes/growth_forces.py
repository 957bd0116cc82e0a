"""Shared parts of differential growth (:mod:`recipes.growth` docstring: model, guarantees).

What surface and curve growth both use: the limits, parameter checks and defaults, the forces
(springs, repulsion, umbrella smoothing, seeded plane-wave noise) and the motion rules (step
clamp, min-length limiter). Surfaces: :mod:`recipes.growth_surface`; curves:
:mod:`recipes.growth_curve`.

Compiled kernels (recipes/native/src/growth.c) replace the forces, the motion rules and the
repulsion pairs' search where the library is built (and BP_NATIVE is not 0); each mirrors the
numpy function it replaces, operation by operation, so a seeded run is the same to the bit
either way (tests/core/test_native_growth.py). The numpy code below is the fallback.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from . import aside, blas_threads, checks, native
from .errors import InvalidInput
from .sets import unique

MAX_ITERATIONS = 10_000
DEFAULT_MAX_VERTICES = 200_000
_MAX_SPLIT_ROUNDS = 64
_MAX_LIMIT_ROUNDS = 64
_NOISE_WAVES = 12

Progress = Callable[[int, int, int], bool]


class _Noise:
    """Seeded smooth vector field: sum of K random plane waves, ~unit RMS, wavelength scale."""

    def __init__(self, seed: int, scale: float) -> None:
        rng = np.random.default_rng(seed)
        k = rng.normal(size=(_NOISE_WAVES, 3))
        self.k = (k / np.linalg.norm(k, axis=1, keepdims=True)).T * (2.0 * np.pi / scale)
        self.phase = rng.uniform(0.0, 2.0 * np.pi, _NOISE_WAVES)
        self.amp = rng.normal(size=(_NOISE_WAVES, 3)) * np.sqrt(2.0 / _NOISE_WAVES)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        with blas_threads.one_thread():  # no OpenBLAS thread left spinning (its docstring)
            return np.sin(x @ self.k + self.phase) @ self.amp

    def soon(self, x: np.ndarray) -> Callable[[], np.ndarray]:
        """self(x), begun now; the returned call gives it. From _NOISE_ASIDE points on (and
        with a second core) it runs on the worker thread of recipes/aside.py: np.sin (the
        cost: 12 libm sines per point) releases the GIL, as do the pair kernel's walk and
        the forces after it, so the noise takes a core of its own. The same function on the same array: the same
        bits either way. x must not change until the call."""
        return aside.soon(lambda: self(x), aside=len(x) >= _NOISE_ASIDE)


_NOISE_ASIDE = 20_000


def _params(
    *,
    lengths: np.ndarray,
    rest_length: Any,
    split_length: Any,
    min_length: Any,
    repulsion_radius: Any,
    default_radius: float,
    max_step: Any,
) -> tuple[float, float, float, float, float]:
    mean = float(lengths.mean())
    if not mean > 0:
        raise InvalidInput("vertices", "edges have zero length")
    L = mean if rest_length is None else checks.number(rest_length, "rest_length", 0, lo_open=True)
    s = (
        1.5 * L
        if split_length is None
        else checks.number(split_length, "split_length", 0, lo_open=True)
    )
    lo = 0.4 * s if min_length is None else checks.number(min_length, "min_length", 0, lo_open=True)
    if lo > s / 2:
        raise InvalidInput("min_length", f"must be <= split_length / 2 = {s / 2:g}, got {lo:g}")
    if not lo <= L <= s:
        raise InvalidInput(
            "rest_length", f"must be in min_length..split_length = {lo:g}..{s:g}, got {L:g}"
        )
    R = (
        default_radius * s
        if repulsion_radius is None
        else checks.number(repulsion_radius, "repulsion_radius", 0, lo_open=True)
    )
    step = 0.25 * lo if max_step is None else checks.number(max_step, "max_step", 0, lo_open=True)
    return L, s, lo, R, step


def _grow_rest(rest: np.ndarray, g: float, w_edge: np.ndarray, cap: float) -> np.ndarray:
    """Rest lengths after one iteration of growth: rest * (1 + g * w_edge), at most cap."""
    if g == 0:
        return rest
    return np.minimum(rest * (1.0 + g * w_edge), np.maximum(rest, cap))


def _grow_rest_edges(
    rest: np.ndarray, g: float, w: np.ndarray, E: np.ndarray, cap: float
) -> np.ndarray:
    """_grow_rest(rest, g, 0.5 * (w[E[:, 0]] + w[E[:, 1]]), cap)."""
    P, I64, F64 = native.P, native.I64, native.F64
    fn = _kernel("bp_growth_rest", P, P, P, I64, F64, F64, P)
    if fn is None or g == 0:
        return _grow_rest(rest, g, 0.5 * (w[E[:, 0]] + w[E[:, 1]]), cap)
    rc, wc, Ec = _f64(rest), _f64(w), _i64(E)
    out = np.empty(len(rc))
    fn(rc.ctypes.data, wc.ctypes.data, Ec.ctypes.data, len(Ec), float(g), float(cap),
       out.ctypes.data)  # fmt: skip
    return out


def _weights(weights: Any, n: int) -> np.ndarray:
    if weights is None:
        return np.ones(n)
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim == 0:
        w = np.full(n, float(w))
    if w.shape != (n,):
        raise InvalidInput("weights", f"needs {n} values (one per vertex), got {w.size}")
    bad = ~(np.isfinite(w) & (w >= 0) & (w <= 1))
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidInput(f"weights[{i}]", f"must be in 0..1, got {w[i]:g}")
    return w


def _direction(direction: Any) -> np.ndarray | None:
    if direction is None:
        return None
    d = checks.points([direction], "direction")[0]
    ln = np.linalg.norm(d)
    if ln < 1e-12:
        raise InvalidInput("direction", "must be a non-zero vector")
    return d / ln


def _common(
    iterations: Any,
    attraction: Any,
    repulsion: Any,
    noise: Any,
    direction_strength: Any,
    time_step: Any,
    damping: Any,
    rebuild_every: Any,
    max_vertices: Any,
    seed: Any,
    progress: Any,
) -> dict[str, Any]:
    out = {
        "iterations": checks.integer(iterations, "iterations", 0, MAX_ITERATIONS),
        "attraction": checks.number(attraction, "attraction", 0, 10),
        "repulsion": checks.number(repulsion, "repulsion", 0, 10),
        "noise": checks.number(noise, "noise", 0, 10),
        "direction_strength": checks.number(direction_strength, "direction_strength", -10, 10),
        "time_step": checks.number(time_step, "time_step", 0, 1, lo_open=True),
        "damping": checks.number(damping, "damping", 0, 1, hi_open=True),
        "rebuild_every": checks.integer(rebuild_every, "rebuild_every", 1, 100),
        "max_vertices": checks.integer(
            DEFAULT_MAX_VERTICES if max_vertices is None else max_vertices,
            "max_vertices",
            3,
            checks.DEFAULT_MAX_VERTICES,
        ),
        "seed": checks.integer(seed, "seed", 0, 2**63 - 1),
    }
    if progress is not None and not callable(progress):
        raise InvalidInput("progress", "must be callable(iteration, n_iterations, n_vertices)")
    return out


def _f64(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def _i64(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.int64)


def _kernel(name: str, *argtypes: Any) -> Any | None:
    """The growth kernel `name` (returning int64), or None: numpy path."""
    return native.function(name, native.I64, *argtypes)


def _check(status: int) -> int:
    if status == -2:
        raise MemoryError("growth kernel: out of memory")
    return status


# ------------------------------------------------------------- repulsion pairs ----------
#
# The numpy paths take cKDTree(X).query_pairs(r, output_type="ndarray"): its order (the tree
# walk's) is the order the repulsion forces are summed in, so the kernel gives the same pairs
# in the same order: bp_growth_pairs walks scipy's tree as query_pairs does, and
# bp_growth_pairs_built first builds that tree itself (scipy's build with libstdc++'s
# nth_element and partition). Each is checked once per process against scipy on a few point
# sets (the walk: pairs array for array; the build: indices and node buffer) and used only
# where it agrees; a scipy or C++ library that differs keeps scipy's tree or query_pairs.
# From 20,000 points the walk runs on the CPUs' threads (up to 4): node pairs are handed out
# as tasks and their pairs and forces emitted afterwards in the walk's order, so the output
# and every force's sum are the one-thread walk's (bp_growth_walk_config sets the threads).
# Where only the forces are wanted (keep=False: the loop searches again next iteration), the
# pairs are not written out at all.

#: per process: whether the walk / the build agreed with scipy on the check sets (None: not
#: checked yet)
_pairs_ok: bool | None = None
_build_ok: bool | None = None
#: pairs per point of the last search (sizes the next output buffer)
_pairs_per_point = [12.0]

_NODE_FIELDS = [0, 1, 2, 3, 4, 7, 8]  # ckdtreenode's words but the two pointers


def _run_pairs(
    call: Callable[[np.ndarray, int], int], n: int, keep: bool = True
) -> np.ndarray | None:
    """Run a pair kernel into an output buffer sized from the last search, again with room
    when it did not fit; None when the kernel declines. keep False: the caller needs only
    what the walk summed (the repulsion), not the pairs: nothing is written (no buffer of
    ~16 bytes per pair to fault in), and an empty (0, 2) array stands for them."""
    if not keep:
        none = np.empty((0, 2), np.int64)
        return none if _check(call(none, 0)) >= 0 else None
    cap = int(n * _pairs_per_point[0] * 1.25) + 1024
    while True:
        out = np.empty((cap, 2), np.int64)
        got = _check(call(out, cap))
        if got < 0:
            return None
        if got <= cap:
            _pairs_per_point[0] = max(got / max(n, 1), 1.0)
            return out[:got]
        cap = got


def _tree_pairs(
    tree: cKDTree,
    r: float,
    mode: int,
    E: np.ndarray | None,
    rep: tuple[float, float, np.ndarray] | None = None,
    keep: bool = True,
) -> np.ndarray | None:
    """bp_growth_pairs on a built tree: query_pairs(r, output_type="ndarray") as int64, less
    mesh edges (mode 1, E sorted) or curve neighbours (mode 2); None without the kernel.
    rep (R, k, out (n, 3)): also _repulsion_forces(tree.data, pairs, R, k) into out; keep
    False: only that (:func:`_run_pairs`)."""
    P, I64, F64 = native.P, native.I64, native.F64
    fn = _kernel("bp_growth_pairs", P, I64, P, I64, I64, P, P, P, F64, I64, P, I64, P, I64, F64,
                 F64, P)  # fmt: skip
    if fn is None:
        return None
    nodes = np.frombuffer(tree.__getstate__()[0], dtype=np.int64)
    data = _f64(tree.data)
    n, m = data.shape
    if nodes.size % 9 or m > 8:
        return None
    indices, mins, maxes = _i64(tree.indices), _f64(tree.mins), _f64(tree.maxes)
    edges = _i64(E) if E is not None else np.zeros((0, 2), np.int64)
    return _run_pairs(
        lambda out, cap: fn(
            nodes.ctypes.data, nodes.size // 9, data.ctypes.data, n, m, indices.ctypes.data,
            mins.ctypes.data, maxes.ctypes.data, float(r), mode, edges.ctypes.data,
            len(edges), out.ctypes.data, cap, *_rep_args(rep, data),
        ),
        n,
        keep,
    )  # fmt: skip


def _rep_args(rep: tuple[float, float, np.ndarray] | None, data: np.ndarray) -> tuple[Any, ...]:
    if rep is None:
        return 0.0, 0.0, None
    R, k, out = rep
    if out.shape != data.shape or out.dtype != np.float64 or not out.flags.c_contiguous:
        raise ValueError("repulsion output must be a C-contiguous float64 array like X")
    return float(R), float(k), out.ctypes.data


def _built_pairs(
    X: np.ndarray,
    r: float,
    mode: int,
    E: np.ndarray | None,
    rep: tuple[float, float, np.ndarray] | None = None,
    keep: bool = True,
) -> np.ndarray | None:
    """bp_growth_pairs_built: _tree_pairs(cKDTree(X), ...) with the kernel's own tree build;
    None without the kernel or for points it does not take (not (n, 3), not finite)."""
    P, I64, F64 = native.P, native.I64, native.F64
    fn = _kernel("bp_growth_pairs_built", P, I64, I64, F64, I64, P, I64, P, I64, F64, F64, P)
    if fn is None or X.ndim != 2 or X.shape[1] != 3 or len(X) == 0:
        return None
    data = _f64(X)
    edges = _i64(E) if E is not None else np.zeros((0, 2), np.int64)
    return _run_pairs(
        lambda out, cap: fn(
            data.ctypes.data, len(data), 3, float(r), mode, edges.ctypes.data, len(edges),
            out.ctypes.data, cap, *_rep_args(rep, data),
        ),
        len(data),
        keep,
    )  # fmt: skip


def _kdtree_native(X: np.ndarray) -> tuple[np.ndarray, ...] | None:
    """The kernel's tree of X (n, 3): (indices, nodes (k, 9) int64 words, mins, maxes), as
    cKDTree(X) holds them; None without the kernel."""
    P, I64 = native.P, native.I64
    fn = _kernel("bp_growth_kdtree", P, I64, I64, I64, P, P, I64, P, P)
    if fn is None:
        return None
    data = _f64(X)
    n = len(data)
    indices = np.empty(n, np.int64)
    cap = 4 * n // 8 + 64
    nodes = np.zeros((cap, 9), np.int64)
    mins, maxes = np.empty(3), np.empty(3)
    got = _check(fn(data.ctypes.data, n, 3, 16, indices.ctypes.data, nodes.ctypes.data, cap,
                    mins.ctypes.data, maxes.ctypes.data))  # fmt: skip
    if got < 0 or got > cap:
        return None
    return indices, nodes[:got], mins, maxes


def _check_sets() -> list[tuple[np.ndarray, float]]:
    """Point sets the pair kernels are checked on: uniform, clustered, flat, repeated and
    rounded points (ties in the median searches), a small and a larger set."""
    rng = np.random.default_rng(14)
    flat = np.c_[rng.random((1500, 2)), np.zeros(1500)]
    dup = np.repeat(rng.random((300, 3)), 3, axis=0)
    grid = np.round(rng.random((3000, 3)), 2)
    return [(rng.random((2000, 3)), 0.09), (rng.normal(size=(1500, 3)) ** 3, 0.2),
            (flat, 0.05), (dup, 0.15), (grid, 0.05), (rng.random((20, 3)), 0.5),
            (rng.random((20000, 3)), 0.04)]  # fmt: skip


def _pairs_native_ok() -> bool:
    """Once per process: bp_growth_pairs against scipy's query_pairs on the check sets, array
    for array, and bp_growth_kdtree against cKDTree's indices and nodes (_build_ok)."""
    global _pairs_ok, _build_ok
    if native.lib() is None:
        return False
    if _pairs_ok is None:
        hint = _pairs_per_point[0]
        pairs_ok = build_ok = True
        for pts, r in _check_sets():
            tree = cKDTree(pts)
            got = _tree_pairs(tree, r, 0, None)
            want = tree.query_pairs(r, output_type="ndarray").astype(np.int64).reshape(-1, 2)
            pairs_ok = pairs_ok and got is not None and np.array_equal(got, want)
            own = _kdtree_native(pts)
            theirs = np.frombuffer(tree.__getstate__()[0], dtype=np.int64).reshape(-1, 9)
            build_ok = (
                build_ok
                and own is not None
                and np.array_equal(own[0], tree.indices)
                and own[1].shape == theirs.shape
                and np.array_equal(own[1][:, _NODE_FIELDS], theirs[:, _NODE_FIELDS])
                and np.array_equal(own[2], tree.mins)
                and np.array_equal(own[3], tree.maxes)
            )
        _pairs_ok, _build_ok = pairs_ok, pairs_ok and build_ok
        _pairs_per_point[0] = hint
    return _pairs_ok


def _native_pairs(X: np.ndarray, r: float, mode: int, E: np.ndarray | None) -> np.ndarray | None:
    """cKDTree(X).query_pairs(r) as the numpy paths filter it (mode 1: not edges of E; mode
    2: not curve neighbours), by the kernel, in query_pairs' order; None: numpy path."""
    if not _pairs_native_ok():
        return None
    if _build_ok:
        got = _built_pairs(X, r, mode, E)
        if got is not None:
            return got
    return _tree_pairs(cKDTree(X), r, mode, E)


def _native_pairs_repulsion(
    X: np.ndarray,
    r: float,
    mode: int,
    E: np.ndarray | None,
    R: float,
    k: float,
    keep: bool = True,
) -> tuple[np.ndarray, np.ndarray] | None:
    """(_native_pairs(X, r, mode, E), _repulsion_forces(X, those pairs, R, k)) in one walk:
    the forces summed as the pairs come out, in their order; None: numpy path. keep False:
    the pairs are not written out (an empty array in their place)."""
    if not _pairs_native_ok() or X.dtype != np.float64 or X.ndim != 2 or X.shape[1] != 3:
        return None
    Xc = _f64(X)
    out = np.empty_like(Xc)
    got = _built_pairs(Xc, r, mode, E, (R, k, out), keep) if _build_ok else None
    if got is None:
        tree = cKDTree(Xc)
        if not np.shares_memory(tree.data, Xc):
            return None
        got = _tree_pairs(tree, r, mode, E, (R, k, out), keep)
    return None if got is None else (got, out)


def _kernel_pairs(
    X: np.ndarray,
    reach: float,
    mode: int,
    E: np.ndarray | None,
    R: float,
    k: float,
    repulsion: Callable[..., np.ndarray],
    keep: bool = True,
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(pairs, their repulsion) by the pair kernel for a growth loop, or (None, None): numpy
    path. repulsion: the loop's _repulsion_forces; where a test replaced it, the pairs only
    (repulsion None: the loop calls its own). keep False: the loop uses the pairs only
    through this repulsion (it searches again next iteration), so where the kernel sums it
    the pairs are not written out and come back empty."""
    if repulsion is _repulsion_forces:
        found = _native_pairs_repulsion(X, reach, mode, E, R, k, keep)
        if found is not None:
            return found
    return _native_pairs(X, reach, mode, E), None


def _edge_vectors(X: np.ndarray, E: np.ndarray) -> tuple[np.ndarray, ...]:
    """(dx, dy, dz, length) of every edge E (e, 2) from E[:, 0] to E[:, 1], each (e,): 1-D
    gathers of the coordinate columns (several times faster than row gathers of the (n, 3)
    array). The length adds x and z first, then y: np.einsum("ij,ij->i", d, d)'s own order
    on numpy 2, so it is bit for bit the einsum's (tests/core/test_growth_same.py)."""
    a, b = E[:, 0], E[:, 1]
    x, y, z = np.ascontiguousarray(X.T)  # contiguous columns gather ~2x faster than strided
    dx = x[b] - x[a]
    dy = y[b] - y[a]
    dz = z[b] - z[a]
    return dx, dy, dz, np.sqrt((dx * dx + dz * dz) + dy * dy)


def _edge_norms(X: np.ndarray, E: np.ndarray) -> np.ndarray:
    """np.linalg.norm(X[E[:, 1]] - X[E[:, 0]], axis=1), bit for bit (its order: x + y, then
    z), on 1-D gathers of the coordinate columns."""
    x, y, z = np.ascontiguousarray(X.T)
    a, b = E[:, 0], E[:, 1]
    dx, dy, dz = x[b] - x[a], y[b] - y[a], z[b] - z[a]
    return np.sqrt(dx * dx + dy * dy + dz * dz)


def _spring_forces(X: np.ndarray, E: np.ndarray, rest: np.ndarray, k: float) -> np.ndarray:
    """Spring force on every vertex (n, 3): edges E (e, 2) toward their rest lengths (e,)."""
    P, I64, F64 = native.P, native.I64, native.F64
    fn = _kernel("bp_growth_springs", P, I64, P, I64, P, F64, P)
    if fn is not None and X.dtype == np.float64:
        Xc, Ec, rc = _f64(X), _i64(E), _f64(rest)
        out = np.empty_like(Xc)
        _check(fn(Xc.ctypes.data, len(Xc), Ec.ctypes.data, len(Ec), rc.ctypes.data, float(k),
                  out.ctypes.data))  # fmt: skip
        return out
    dx, dy, dz, ln = _edge_vectors(X, E)
    g = k * (ln - rest) / np.maximum(ln, 1e-300)
    n = len(X)
    out = np.empty_like(X)
    for c, d in enumerate((dx, dy, dz)):
        f = d * g
        out[:, c] = np.bincount(E[:, 0], f, n) - np.bincount(E[:, 1], f, n)
    return out


def _smoothing_forces(X: np.ndarray, E: np.ndarray, k: float) -> np.ndarray:
    """Umbrella (Laplacian) force k * (mean of the 1-ring - x): a bending resistance that keeps
    growing surfaces smooth (springs alone do not resist folding)."""
    P, I64, F64 = native.P, native.I64, native.F64
    fn = _kernel("bp_growth_smoothing", P, I64, P, I64, F64, P)
    if fn is not None and X.dtype == np.float64:
        Xc, Ec = _f64(X), _i64(E)
        out = np.empty_like(Xc)
        _check(fn(Xc.ctypes.data, len(Xc), Ec.ctypes.data, len(Ec), float(k), out.ctypes.data))
        return out
    n = len(X)
    deg = np.bincount(E.ravel(), minlength=n).astype(np.float64)
    acc = np.empty_like(X)
    for c in range(3):
        col = X[:, c]
        acc[:, c] = np.bincount(E[:, 0], col[E[:, 1]], n) + np.bincount(E[:, 1], col[E[:, 0]], n)
    return k * (acc / np.maximum(deg, 1)[:, None] - X) * (deg > 0)[:, None]


def _linked(pairs: np.ndarray, edge_keys: np.ndarray, n: int) -> np.ndarray:
    """Which pairs (p, 2), p[:, 0] < p[:, 1], are edges (edge_keys sorted, min * n + max)."""
    keys = pairs[:, 0] * np.int64(n) + pairs[:, 1]
    pos = np.searchsorted(edge_keys, keys)
    pos = np.minimum(pos, len(edge_keys) - 1)
    return edge_keys[pos] == keys


def _repulsion_forces(X: np.ndarray, pairs: np.ndarray, R: float, k: float) -> np.ndarray:
    P, I64, F64 = native.P, native.I64, native.F64
    fn = _kernel("bp_growth_repulsion", P, I64, P, I64, F64, F64, P)
    if fn is not None and X.dtype == np.float64:
        Xc, pc = _f64(X), _i64(pairs).reshape(-1, 2)
        out = np.empty_like(Xc)
        _check(fn(Xc.ctypes.data, len(Xc), pc.ctypes.data, len(pc), float(R), float(k),
                  out.ctypes.data))  # fmt: skip
        return out
    n = len(X)
    out = np.zeros_like(X)
    if len(pairs) == 0 or k == 0:
        return out
    d = [X[:, c][pairs[:, 1]] - X[:, c][pairs[:, 0]] for c in range(3)]
    ln = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])  # np.linalg.norm's order
    near = (ln < R) & (ln > 1e-300)
    if not near.any():
        return out
    p, ln = pairs[near], ln[near]
    g = k * (R - ln) / ln
    for c in range(3):
        f = d[c][near] * g  # pushes 1 away from 0 along d
        out[:, c] = np.bincount(p[:, 1], f, n) - np.bincount(p[:, 0], f, n)
    return out


def _lengths(X: np.ndarray, E: np.ndarray) -> np.ndarray:
    return _edge_vectors(X, E)[3]


_lengths_columns = _lengths  # the kernel mirrors this one (a test may patch _lengths)


def _limit_short(X: np.ndarray, V: np.ndarray, E: np.ndarray, lo: float) -> tuple[np.ndarray, int]:
    """Zero the step of both ends of every edge the step would make < lo and shorter."""
    P, I64, F64 = native.P, native.I64, native.F64
    fn = _kernel("bp_growth_limit", P, P, I64, P, I64, F64, I64)
    if (
        fn is not None
        and X.dtype == V.dtype == np.float64
        and V.flags.c_contiguous
        and _lengths is _lengths_columns
    ):
        Xc, Ec = _f64(X), _i64(E)
        frozen = _check(fn(Xc.ctypes.data, V.ctypes.data, len(V), Ec.ctypes.data, len(Ec),
                           float(lo), _MAX_LIMIT_ROUNDS))  # fmt: skip
        return V, frozen
    old = _lengths(X, E)
    frozen = 0
    for _ in range(_MAX_LIMIT_ROUNDS):
        new = _lengths(X + V, E)
        bad = (new < lo) & (new < old)
        if not bad.any():
            return V, frozen
        ends = unique(E[bad].ravel())
        moving = np.any(V[ends] != 0, axis=1)
        frozen += int(moving.sum())
        V[ends] = 0.0
    V[:] = 0.0  # pragma: no cover - only if the rounds run out
    return V, frozen


def _clamp(V: np.ndarray, step: float) -> np.ndarray:
    fn = _kernel("bp_growth_clamp", native.P, native.I64, native.F64)
    if fn is not None and V.dtype == np.float64 and V.flags.c_contiguous and V.ndim == 2:
        fn(V.ctypes.data, len(V), float(step))
        return V
    ln = np.linalg.norm(V, axis=1)
    over = ln > step
    if over.any():
        V[over] *= (step / ln[over])[:, None]
    return V


def _step(
    vel: np.ndarray,
    force: np.ndarray,
    factor: np.ndarray,
    damping: float,
    time_step: float,
    step: float,
) -> np.ndarray:
    """_clamp(damping * vel + time_step * factor[:, None] * force, step): the damped
    velocity update, clamped."""
    P, I64, F64 = native.P, native.I64, native.F64
    fn = _kernel("bp_growth_step", P, P, P, I64, F64, F64, F64, P)
    if fn is None or not (vel.dtype == force.dtype == factor.dtype == np.float64):
        return _clamp(damping * vel + time_step * factor[:, None] * force, step)
    v, f, w = _f64(vel), _f64(force), _f64(factor)
    out = np.empty_like(v)
    fn(v.ctypes.data, f.ctypes.data, w.ctypes.data, len(v), float(damping), float(time_step),
       float(step), out.ctypes.data)  # fmt: skip
    return out


def _edge_stats(X: np.ndarray, E: np.ndarray) -> tuple[float, float]:
    ln = np.linalg.norm(X[E[:, 1]] - X[E[:, 0]], axis=1)
    return float(ln.min()), float(ln.max())
