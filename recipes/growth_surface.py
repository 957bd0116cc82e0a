"""Differential growth of triangle surfaces: :func:`grow_surface`, its longest-edge splits
and Delaunay flips (model and guarantees: the :mod:`recipes.growth` docstring; the shared
forces and motion rules: :mod:`recipes.growth_forces`).

The split and flip rounds run as compiled kernels where the library is built
(recipes/native/src/growth.c: bp_growth_split_*, bp_growth_flip_*), each the numpy round's
result to the bit, edge table upkeep included; the numpy code is the fallback. Where numpy's
arccos is libm's acos (checked once per process), one call does all of an iteration's rounds
(growth_topology.c: edges keep their slots through the rounds and the sorted table is made
once, so a round costs what it changes), with the same answer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from . import checks, native
from .errors import InvalidInput
from .growth_forces import (
    _MAX_SPLIT_ROUNDS,
    Progress,
    _check,
    _common,
    _direction,
    _edge_norms,
    _f64,
    _grow_rest_edges,
    _i64,
    _kernel,
    _kernel_pairs,
    _limit_short,
    _linked,
    _Noise,
    _params,
    _repulsion_forces,
    _smoothing_forces,
    _spring_forces,
    _step,
    _weights,
)
from .mesh import MeshArrays
from .meshops import check_oriented_manifold, edge_topology, triangle_areas, triangulate
from .sets import unique

_FLIP_ROUNDS = 3


@dataclass
class SurfaceGrowth:
    """A grown surface: mesh (triangles), weights (n,) per vertex (new vertices take the
    mean of the split edge's ends), stats (see :func:`grow_surface`)."""

    mesh: MeshArrays
    weights: np.ndarray
    stats: dict[str, Any]


def _surface_input(mesh_or_vertices: Any, triangles: Any) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(mesh_or_vertices, MeshArrays):
        if triangles is not None:
            raise InvalidInput("triangles", "give either a MeshArrays or vertices + triangles")
        X = mesh_or_vertices.vertices.astype(np.float64)
        F, _ = triangulate(mesh_or_vertices)
        field = "mesh"
    else:
        X = checks.points(mesh_or_vertices, "vertices", min_count=3)
        if triangles is None:
            raise InvalidInput("triangles", "needed with a vertex array")
        F = np.asarray(triangles)
        if F.ndim != 2 or F.shape[1] != 3 or not np.issubdtype(F.dtype, np.integer):
            raise InvalidInput("triangles", f"must be (f, 3) integer indices, got {F.shape}")
        F = F.astype(np.int64)
        field = "triangles"
    check_oriented_manifold(F, len(X), field)
    return X, F


def _update_edges(
    E: np.ndarray,
    FE: np.ndarray,
    F: np.ndarray,
    n: int,
    keep: np.ndarray,
    new_keys: np.ndarray,
    rest: np.ndarray,
    new_rest: np.ndarray,
    changed: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The edge table after a split or flip round, updated instead of rebuilt: what
    meshops.edge_topology(F, n) would return (edges sorted by key min * n + max, face_edges,
    faces_per_edge), and the rest lengths in that order.

    E, FE: the table before (FE may lack rows of faces appended since); keep (e,) bool: the
    edges that stay; new_keys (m,) int64: the added edges' keys over n vertices (distinct,
    none kept), new_rest (m,) their rest lengths; changed: the faces of F whose corners
    changed or were appended (their edges are looked up; every other face's are renumbered).
    Sorted order is the same for any n (hi < n), so kept edges keep their relative order and
    the added ones are merged in by binary search.
    """
    n64 = np.int64(n)
    ki = np.flatnonzero(keep)
    e0, e1 = E[:, 0][ki], E[:, 1][ki]  # 1-D gathers: row gathers of (e, 2) are far slower
    old_keys = e0 * n64 + e1
    o = np.argsort(new_keys, kind="stable")
    added = new_keys[o]
    total = len(old_keys) + len(added)
    at_new = np.searchsorted(old_keys, added) + np.arange(len(added))
    is_new = np.zeros(total, bool)
    is_new[at_new] = True
    at_old = np.flatnonzero(~is_new)
    keys = np.empty(total, np.int64)
    keys[at_new] = added
    keys[at_old] = old_keys
    rest2 = np.empty(total)
    rest2[at_new] = new_rest[o]
    rest2[at_old] = rest[ki]
    remap = np.full(len(E), -1, np.int64)
    remap[ki] = at_old
    FE2 = np.empty((len(F), 3), np.int64)
    FE2[: len(FE)] = remap[FE]
    fc = F[changed]
    a, b = fc, fc[:, [1, 2, 0]]
    FE2[changed] = np.searchsorted(keys, np.minimum(a, b) * n64 + np.maximum(a, b))
    E2 = np.empty((total, 2), np.int64)
    c0, c1 = E2[:, 0], E2[:, 1]
    c0[at_old], c1[at_old] = e0, e1
    c0[at_new], c1[at_new] = added // n64, added % n64
    return E2, FE2, np.bincount(FE2.ravel(), minlength=total), rest2


_NUMPY = object()  # a native round's answer when it cannot run: take the numpy round


def _kernel_takes(X: np.ndarray, extra: list[np.ndarray]) -> bool:
    """Whether the split kernels take these: float64 points (n, 3) and float64 per-vertex
    arrays (n, ...)."""
    if X.dtype != np.float64 or X.shape[1:] != (3,):
        return False
    return all(x.dtype == np.float64 and len(x) == len(X) for x in extra)


def _split_native(
    X: np.ndarray,
    F: np.ndarray,
    E: np.ndarray,
    FE: np.ndarray,
    rest: np.ndarray,
    extra: list[np.ndarray],
    s: float,
    lo: float,
    room: int,
    count: np.ndarray | None,
) -> Any:
    """_split_surface by bp_growth_split_mark / _apply (same answer), or _NUMPY. count: the
    faces per edge (bincount of FE) when the caller has it (saves a recount)."""
    P, I64, F64 = native.P, native.I64, native.F64
    mark = _kernel("bp_growth_split_mark", P, P, I64, P, I64, F64, P, P, P)
    apply = _kernel(
        "bp_growth_split_apply", P, I64, P, I64, P, I64, P, P, P, P, P, I64, I64, P, P, P,
        F64, F64, P, P, P, P, P, P, P, P,
    )  # fmt: skip
    if mark is None or apply is None or not _kernel_takes(X, extra):
        return _NUMPY
    X, F, E, FE, rest = _f64(X), _i64(F), _i64(E), _i64(FE), _f64(rest)
    count = None if count is None else _i64(count)
    extra = [_f64(x) for x in extra]
    n, nf, ne = len(X), len(F), len(E)
    ln = np.empty(ne)
    ok = np.empty(ne, np.uint8)
    idx = np.empty(ne, np.int64)
    k = mark(X.ctypes.data, E.ctypes.data, ne, FE.ctypes.data, nf, float(s), ln.ctypes.data,
             ok.ctypes.data, idx.ctypes.data)  # fmt: skip
    if k < 0 or room <= 0:
        return None
    idx = idx[:k]
    if k > room:
        idx = np.sort(idx[np.argsort(-ln[idx], kind="stable")[:room]])
        ok[:] = 0
        ok[idx] = 1
        k = len(idx)
    X2 = np.empty((n + k, 3))
    extra2 = [np.empty((n + k, *x.shape[1:])) for x in extra]
    src = np.array([x.ctypes.data for x in extra], np.uint64)
    dst = np.array([x.ctypes.data for x in extra2], np.uint64)
    width = np.array([int(np.prod(x.shape[1:])) for x in extra], np.int64)
    F2 = np.empty((nf + 2 * k, 3), np.int64)
    FE2 = np.empty((nf + 2 * k, 3), np.int64)
    E2 = np.empty((ne + 3 * k, 2), np.int64)
    count2 = np.empty(ne + 3 * k, np.int64)
    rest2 = np.empty(ne + 3 * k)
    changed = np.empty(max(4 * k, 1), np.int64)
    res = np.zeros(3, np.int64)
    _check(
        apply(
            X.ctypes.data, n, F.ctypes.data, nf, E.ctypes.data, ne, FE.ctypes.data,
            None if count is None else count.ctypes.data, rest.ctypes.data, ok.ctypes.data,
            idx.ctypes.data, k, len(extra), src.ctypes.data, dst.ctypes.data,
            width.ctypes.data, float(s), float(lo), X2.ctypes.data,
            F2.ctypes.data, E2.ctypes.data, FE2.ctypes.data, count2.ctypes.data,
            rest2.ctypes.data, changed.ctypes.data, res.ctypes.data,
        )
    )  # fmt: skip
    nfs, short, total = (int(v) for v in res)
    return (X2, F2[: nf + nfs], E2[:total], FE2[: nf + nfs], count2[:total], rest2[:total],
            extra2, k, short, changed[: 2 * nfs])  # fmt: skip


#: per process: whether np.arccos gave libm's acos on the check values (None: not checked)
_acos_ok: list[bool] = []


def _topology_ok() -> bool:
    """Once per process: np.arccos against the kernel's acos (libm) on 200,000 cosines
    (uniform, near -1, 0 and 1, the ends and signed zeros), bit for bit. The one-call
    remeshing takes acos for the flip test's arccos, so it runs only where they agree; a
    numpy with its own SIMD arccos keeps the rounds one by one (numpy's arccos between their
    kernels)."""
    if not _acos_ok:
        P, I64 = native.P, native.I64
        fn = _kernel("bp_growth_acos", P, I64, P)
        if fn is None:
            return False
        rng = np.random.default_rng(14)
        tiny = 10.0 ** -rng.uniform(1, 17, 40_000)
        x = np.concatenate([rng.uniform(-1, 1, 100_000), 1 - tiny, tiny - 1, tiny, -tiny,
                            [0.0, -0.0, 1.0, -1.0, 0.5, -0.5]])  # fmt: skip
        got = np.empty_like(x)
        fn(x.ctypes.data, len(x), got.ctypes.data)
        _acos_ok.append(bool(np.array_equal(np.arccos(x).view(np.uint64), got.view(np.uint64))))
    return _acos_ok[0]


def _topology_native(
    X: np.ndarray,
    F: np.ndarray,
    E: np.ndarray,
    FE: np.ndarray,
    rest: np.ndarray,
    extra: list[np.ndarray],
    s: float,
    lo: float,
    max_vertices: int,
) -> Any:
    """One iteration's remeshing (:func:`_flips` of every edge, up to _MAX_SPLIT_ROUNDS rounds
    of :func:`_split_surface`, then :func:`_flips` of the split faces) in one
    bp_growth_topology call, the same answer as those rounds; or _NUMPY (no kernel, acos not
    numpy's arccos here, or a case it declines). Returns (X, F, E, FE, count, rest, extra,
    flips, splits, short splits, whether the vertex cap stopped the splits)."""
    P, I64, F64 = native.P, native.I64, native.F64
    run = native.function("bp_growth_topology", P, P, I64, I64, P, P, P, I64, P, I64, P, P,
                          F64, F64, I64, I64, P, P)  # fmt: skip
    take = _kernel("bp_growth_topology_take", P, P, P, P, P, P, P, P)
    drop = native.function("bp_growth_topology_free", None, P)
    if run is None or take is None or drop is None or not _kernel_takes(X, extra):
        return _NUMPY
    if not _topology_ok():
        return _NUMPY
    X, F, E, FE, rest = _f64(X), _i64(F), _i64(E), _i64(FE), _f64(rest)
    extra = [_f64(x) for x in extra]
    src = np.array([x.ctypes.data for x in extra], np.uint64)
    width = np.array([int(np.prod(x.shape[1:])) for x in extra], np.int64)
    res = np.zeros(7, np.int64)
    status = np.zeros(1, np.int64)
    handle = run(
        X.ctypes.data, len(X), len(extra), src.ctypes.data, width.ctypes.data, F.ctypes.data,
        len(F), E.ctypes.data, len(E), FE.ctypes.data, rest.ctypes.data, float(s), float(lo),
        int(max_vertices), _MAX_SPLIT_ROUNDS, res.ctypes.data, status.ctypes.data,
    )  # fmt: skip
    if not handle:
        if status[0] == -4:  # declined (an edge of three faces): the rounds one by one
            return _NUMPY
        _check(int(status[0]))
        return _NUMPY
    n, nf, ne, flips, splits, short, capped = (int(v) for v in res)
    try:
        X2 = np.empty((n, 3))
        extra2 = [np.empty((n, *x.shape[1:])) for x in extra]
        dst = np.array([x.ctypes.data for x in extra2], np.uint64)
        F2, FE2 = np.empty((nf, 3), np.int64), np.empty((nf, 3), np.int64)
        E2, count2, rest2 = np.empty((ne, 2), np.int64), np.empty(ne, np.int64), np.empty(ne)
    except BaseException:
        drop(handle)
        raise
    _check(take(handle, X2.ctypes.data, dst.ctypes.data, F2.ctypes.data, E2.ctypes.data,
                FE2.ctypes.data, count2.ctypes.data, rest2.ctypes.data))  # fmt: skip
    return X2, F2, E2, FE2, count2, rest2, extra2, flips, splits, short, bool(capped)


def _split_surface(
    X: np.ndarray,
    F: np.ndarray,
    E: np.ndarray,
    FE: np.ndarray,
    rest: np.ndarray,
    extra: list[np.ndarray],
    s: float,
    lo: float,
    room: int,
    count: np.ndarray | None = None,
) -> tuple[Any, ...] | None:
    """One round of independent longest-edge bisections (:mod:`recipes.growth` docstring).

    Returns None when nothing is split, else (X, F, E, FE, faces_per_edge, rest, extra,
    splits, short, changed faces): the new edges' rest lengths are carried by key (unchanged
    edges keep theirs, halves get half, the new median gets its length clipped to
    min_length..s). count (faces per edge), where given, only spares the kernel a recount.
    """
    fast = _split_native(X, F, E, FE, rest, extra, s, lo, room, count)
    if fast is not _NUMPY:
        return fast
    ln = _edge_norms(X, E)
    marked = ln > s
    if not marked.any() or room <= 0:
        return None
    ne = len(E)
    # Only faces with a marked edge matter: elsewhere the longest edge is unmarked, and so
    # are the shorter ones. Each such face's longest edge by (length, edge index).
    fm = np.flatnonzero(marked[FE].any(axis=1))
    fe = FE[fm]
    fl = ln[fe]
    rows = np.arange(len(fm))
    local = np.zeros(len(fm), np.int64)  # (fm,) position of each face's longest edge
    for j in (1, 2):
        cur_l, cur_i = fl[rows, local], fe[rows, local]
        better = (fl[:, j] > cur_l) | ((fl[:, j] == cur_l) & (fe[:, j] > cur_i))
        local[better] = j
    top = fe[rows, local]
    # an edge qualifies if it is marked and the longest edge of every face around it
    not_top = np.ones(fe.shape, bool)
    not_top[rows, local] = False
    ok = marked.copy()
    ok[fe[not_top]] = False
    idx = np.flatnonzero(ok)
    if len(idx) > room:
        idx = np.sort(idx[np.argsort(-ln[idx], kind="stable")[:room]])
        ok = np.zeros(ne, bool)
        ok[idx] = True
    n = len(X)
    new_id = np.full(ne, -1, np.int64)
    new_id[idx] = n + np.arange(len(idx))
    a0, a1 = E[idx, 0], E[idx, 1]
    X = np.concatenate([X, 0.5 * (X[a0] + X[a1])])
    extra = [np.concatenate([x, 0.5 * (x[a0] + x[a1])]) for x in extra]
    sel = np.flatnonzero(ok[top])
    faces = fm[sel]
    k = local[sel]
    r = np.arange(len(faces))
    rot = F[faces][r[:, None], (k[:, None] + np.arange(3)) % 3]  # (a, b, c), split edge a-b
    m = new_id[top[sel]]
    a, b, c = rot[:, 0], rot[:, 1], rot[:, 2]
    F = F.copy()
    F[faces] = np.stack([a, m, c], axis=1)
    changed = np.concatenate([faces, len(F) + np.arange(len(faces))])
    F = np.concatenate([F, np.stack([m, b, c], axis=1)])
    median = np.linalg.norm(X[m] - X[c], axis=1)
    short = int((median < lo).sum())
    # rest lengths of the new edge set, looked up by key (min * n_new + max)
    n2 = np.int64(len(X))
    keep = ~ok
    mid = new_id[idx]
    keys = np.concatenate(
        [
            np.minimum(a0, mid) * n2 + np.maximum(a0, mid),
            np.minimum(a1, mid) * n2 + np.maximum(a1, mid),
            np.minimum(m, c) * n2 + np.maximum(m, c),
        ]
    )
    vals = np.concatenate([rest[idx] / 2, rest[idx] / 2, np.clip(median, lo, s)])
    E2, FE2, count2, rest2 = _update_edges(E, FE, F, len(X), keep, keys, rest, vals, changed)
    return X, F, E2, FE2, count2, rest2, extra, len(idx), short, changed


def _flip_native(
    X: np.ndarray,
    F: np.ndarray,
    E: np.ndarray,
    FE: np.ndarray,
    count: np.ndarray,
    rest: np.ndarray,
    s: float,
    lo: float,
    faces: np.ndarray | None,
    inplace: bool = False,
) -> Any:
    """_flip_surface testing the edges of `faces` (None: all) by bp_growth_flip_test, numpy's
    arccos, bp_growth_flip_apply (same answer), or _NUMPY. inplace: F (int64, contiguous) is
    the caller's to change: the flipped faces are written into it, no copy."""
    P, I64, F64 = native.P, native.I64, native.F64
    test = _kernel("bp_growth_flip_test", P, P, I64, P, P, I64, P, I64, F64, F64, P, P, P, P)
    apply = _kernel(
        "bp_growth_flip_apply", P, I64, P, I64, P, P, I64, P, I64, P, P, P, F64, F64, P, P, P,
        P, P, P,
    )  # fmt: skip
    if test is None or apply is None or X.dtype != np.float64 or X.shape[1:] != (3,):
        return _NUMPY
    if max(len(X), len(F), len(E)) >= 2**31 - 1:  # the kernel keeps indices in 32 bits
        return _NUMPY
    inplace = inplace and F.dtype == np.int64 and F.flags.c_contiguous and F.flags.writeable
    X, F, E, FE, count, rest = _f64(X), _i64(F), _i64(E), _i64(FE), _i64(count), _f64(rest)
    nf, ne = len(F), len(E)
    fc = None if faces is None else _i64(faces)
    cap = ne if fc is None else min(ne, 3 * len(fc))
    rows = np.empty((max(cap, 1), 8), np.int64)
    cos1, cos2, dist = np.empty(max(cap, 1)), np.empty(max(cap, 1)), np.empty(max(cap, 1))
    k = _check(
        test(
            X.ctypes.data, F.ctypes.data, nf, FE.ctypes.data, count.ctypes.data, ne,
            None if fc is None else fc.ctypes.data, 0 if fc is None else len(fc), float(s),
            float(lo), rows.ctypes.data, cos1.ctypes.data, cos2.ctypes.data, dist.ctypes.data,
        )
    )  # fmt: skip
    if k <= 0:
        return None
    # the angles at p and q as _flip_surface's angle() takes them: numpy's arccos of the
    # clipped cosines (contiguous arrays, as there)
    excess = np.arccos(cos1[:k]) + np.arccos(cos2[:k]) - np.pi
    F2 = F if inplace else np.empty_like(F)
    E2 = np.empty_like(E)
    FE2 = np.empty_like(FE)
    count2 = np.empty(ne, np.int64)
    rest2 = np.empty(ne)
    changed = np.empty(2 * k, np.int64)
    flips = _check(
        apply(
            F.ctypes.data, nf, E.ctypes.data, ne, FE.ctypes.data, count.ctypes.data, len(X),
            rest.ctypes.data, k,
            rows.ctypes.data, dist.ctypes.data, excess.ctypes.data, float(s), float(lo),
            F2.ctypes.data, E2.ctypes.data, FE2.ctypes.data, count2.ctypes.data,
            rest2.ctypes.data, changed.ctypes.data,
        )
    )  # fmt: skip
    if flips == 0:
        return None
    return F2, E2, FE2, count2, rest2, flips, changed[: 2 * flips]


def _flip_surface(
    X: np.ndarray,
    F: np.ndarray,
    E: np.ndarray,
    FE: np.ndarray,
    count: np.ndarray,
    rest: np.ndarray,
    s: float,
    lo: float,
    consider: np.ndarray | None = None,
) -> tuple[Any, ...] | None:
    """One round of independent Delaunay edge flips (Botsch & Kobbelt 2004 remeshing).

    Interior edge u-v between triangles (u, v, p) and (v, u, q) becomes p-q when the angles
    at p and q sum to more than pi (the flipped pair is the better-shaped one), the new edge
    does not exist yet, its length is within min_length..s, and neither new triangle turns
    against the old ones (no fold). Flipped edges form an independent set (the worst edge of
    every face around it), so no triangle takes part in two flips. Winding is kept:
    (u, q, p), (q, v, p). consider: indices of the only edges to test (None: all); the
    geometric tests are the cost, and after a round only edges of the faces it changed can
    newly qualify. Returns None when nothing flips, else (F, E, FE, count, rest, flips,
    changed faces).
    """
    ne = len(E)
    interior = count == 2
    if consider is not None:
        only = np.zeros(ne, bool)
        only[consider] = True
        interior &= only
    inner = np.flatnonzero(interior)
    if len(inner) == 0:
        return None
    # the two faces of every interior edge, and the local slot of the edge in each: its
    # first and last corner slot (linear, no sort)
    flat = FE.ravel()
    slots = np.flatnonzero(interior[flat])  # the corner slots of the edges tested
    first = np.full(ne, len(flat), np.int64)
    last = np.full(ne, -1, np.int64)
    np.minimum.at(first, flat[slots], slots)
    np.maximum.at(last, flat[slots], slots)
    f1, f2 = first[inner] // 3, last[inner] // 3
    k1, k2 = first[inner] % 3, last[inner] % 3
    u = F[f1, k1]
    v = F[f1, (k1 + 1) % 3]
    p = F[f1, (k1 + 2) % 3]
    q = F[f2, (k2 + 2) % 3]

    # Geometry on coordinate columns (1-D gathers); every operation is the one np.cross,
    # np.linalg.norm and np.einsum("ij,ij->i") do, in their order (x + z, then y, for the
    # einsum), so each test comes out as it did on the (n, 3) rows.
    cu, cv, cp, cq = ([X[:, k][i] for k in range(3)] for i in (u, v, p, q))

    def sub(x: list[np.ndarray], y: list[np.ndarray]) -> list[np.ndarray]:
        return [x[0] - y[0], x[1] - y[1], x[2] - y[2]]

    def dot(x: list[np.ndarray], y: list[np.ndarray]) -> np.ndarray:
        return (x[0] * y[0] + x[2] * y[2]) + x[1] * y[1]

    def norm(x: list[np.ndarray]) -> np.ndarray:
        return np.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])

    def cross(x: list[np.ndarray], y: list[np.ndarray]) -> list[np.ndarray]:
        return [
            x[1] * y[2] - x[2] * y[1],
            x[2] * y[0] - x[0] * y[2],
            x[0] * y[1] - x[1] * y[0],
        ]

    def angle(at: list[np.ndarray], x: list[np.ndarray], y: list[np.ndarray]) -> np.ndarray:
        a, b = sub(x, at), sub(y, at)
        cosv = dot(a, b) / np.maximum(norm(a) * norm(b), 1e-300)
        return np.arccos(np.clip(cosv, -1.0, 1.0))

    excess = angle(cp, cu, cv) + angle(cq, cu, cv) - np.pi
    new_len = norm(sub(cp, cq))
    n1 = cross(sub(cv, cu), sub(cp, cu))
    n2 = cross(sub(cu, cv), sub(cq, cv))
    m1 = cross(sub(cq, cu), sub(cp, cu))
    m2 = cross(sub(cv, cq), sub(cp, cq))
    ref = [n1[0] + n2[0], n1[1] + n2[1], n1[2] + n2[2]]
    cand = (
        (excess > 1e-6)
        & (p != q)
        & (new_len >= lo)
        & (new_len <= s)
        & (dot(m1, ref) > 0)
        & (dot(m2, ref) > 0)
    )
    n = np.int64(len(X))
    if cand.any():
        # edge keys are sorted (edge_topology): a binary search says whether p-q exists
        ekeys = E[:, 0] * n + E[:, 1]
        pq = np.minimum(p[cand], q[cand]) * n + np.maximum(p[cand], q[cand])
        at = np.minimum(np.searchsorted(ekeys, pq), ne - 1)
        exists = np.zeros(len(cand), bool)
        exists[cand] = ekeys[at] == pq
        cand &= ~exists
    if not cand.any():
        return None
    # rank the candidates by (excess, edge index); every other edge ranks below them (-1)
    c = np.flatnonzero(cand)
    e = inner[c]
    rank = np.full(ne, -1, np.int64)
    rank[e[np.lexsort((e, excess[c]))]] = np.arange(len(c))
    # per face of a candidate: the best rank among its edges
    ok = (rank[e] == rank[FE[f1[c]]].max(axis=1)) & (rank[e] == rank[FE[f2[c]]].max(axis=1))
    c = c[ok]
    if len(c) == 0:
        return None
    # two flips may still create the same new edge p-q: keep the first of each key
    key = np.minimum(p[c], q[c]) * n + np.maximum(p[c], q[c])
    _, first = np.unique(key, return_index=True)
    c = c[np.sort(first)]
    F = F.copy()
    F[f1[c]] = np.stack([u[c], q[c], p[c]], axis=1)
    F[f2[c]] = np.stack([q[c], v[c], p[c]], axis=1)
    gone = np.zeros(ne, bool)
    gone[inner[c]] = True
    faces = np.concatenate([f1[c], f2[c]])
    E2, FE2, count2, rest2 = _update_edges(
        E, FE, F, len(X), ~gone, key[np.sort(first)], rest, np.clip(new_len[c], lo, s), faces
    )
    return F, E2, FE2, count2, rest2, len(c), faces


def _flips(X, F, E, FE, count, rest, s, lo, stats, faces=None):
    """Up to _FLIP_ROUNDS rounds of :func:`_flip_surface`; counts flips in stats.

    faces: the only faces whose edges the first round tests (None: every edge; after the
    vertices moved, any edge may qualify). Each later round tests only the edges of the faces
    the round before changed. F is grow_surface's own (a copy of the input): the kernel
    rounds flip its faces in place.
    """
    for _ in range(_FLIP_ROUNDS):
        if faces is not None and len(faces) == 0:
            break
        fl = _flip_native(X, F, E, FE, count, rest, s, lo, faces, inplace=True)
        if fl is _NUMPY:
            consider = None if faces is None else unique(FE[faces].ravel())
            fl = _flip_surface(X, F, E, FE, count, rest, s, lo, consider)
        if fl is None:
            break
        F, E, FE, count, rest, k, faces = fl
        stats["flips"] += k
        stats["_flipped"] = True
    return F, E, FE, count, rest


def grow_surface(
    mesh_or_vertices: Any,
    triangles: Any = None,
    *,
    iterations: int = 50,
    growth_rate: float = 0.02,
    rest_length: float | None = None,
    split_length: float | None = None,
    min_length: float | None = None,
    repulsion_radius: float | None = None,
    attraction: float = 0.5,
    repulsion: float = 0.5,
    smoothing: float = 0.1,
    noise: float = 0.0,
    noise_scale: float | None = None,
    direction: Any = None,
    direction_strength: float = 0.0,
    boundary_stiffness: float = 0.0,
    weights: Any = None,
    time_step: float = 0.5,
    damping: float = 0.2,
    max_step: float | None = None,
    split: bool = True,
    rebuild_every: int = 1,
    max_vertices: int | None = None,
    seed: int = 0,
    progress: Progress | None = None,
) -> SurfaceGrowth:
    """Differential growth of a triangle surface (model, guarantees: :mod:`recipes.growth`).

    mesh_or_vertices: a MeshArrays (polygons are fan-triangulated) or vertices (n, 3) with
    triangles (f, 3) int; must be an oriented manifold (boundary allowed). Lengths are in the
    mesh's units: rest_length L (every edge's initial rest length; default: mean input edge
    length, as the catalogue's target_edge_len: rest_length in
    server/catalogue/techniques/differential-growth.toml), split_length (default 1.5 L; the
    upper bound), min_length (default 0.4 * split_length, at most split_length / 2),
    repulsion_radius (default split_length), max_step per iteration (default min_length / 4).
    growth_rate g >= 0: every edge's rest length grows by the factor 1 + g * (mean weight of
    its ends) per iteration, capped at 1.25 * split_length (0: relaxation + repulsion only).
    attraction, repulsion, noise (x L), direction_strength (x L): force gains; smoothing in
    [0, 1]: umbrella-operator bending resistance (0 = none; without it noise crumples);
    noise_scale: the noise wavelength (default 8 L); direction (3,): constant growth bias.
    boundary_stiffness in [0, 1]: 0 boundary moves freely, 1 boundary pinned (the catalogue
    multiplies boundary motion by its "stiffness", differential-growth.toml's
    boundary_stiffness; here stiffness is resistance, motion is
    scaled by 1 - stiffness). weights (n,) in [0, 1] scale each vertex's motion (0 freezes it).
    time_step, damping: the integrator (damping in [0, 1), 0 = no momentum).
    split False: relaxation only (no growth). rebuild_every: repulsion pairs are re-found
    every k iterations (and after every split), searched with R + 2 k max_step so no pair
    within R is missed in between. max_vertices: growth stops, reason "max_vertices", when the
    next split would pass it (default 200,000). seed fixes the noise. progress(iteration,
    iterations, n_vertices) after each iteration; returning False stops ("cancelled").

    Returns SurfaceGrowth: mesh (float32 vertices, triangles; the first n input vertices keep
    their indices), weights, stats {iterations, stop_reason, vertices_initial, vertices,
    faces, splits, short_splits, over_split, min_edge, max_edge, area_initial, area,
    area_growth, limiter_freezes, rest_length, split_length, min_length, repulsion_radius,
    max_step}.
    """
    X, F = _surface_input(mesh_or_vertices, triangles)
    n0 = len(X)
    opts = _common(iterations, attraction, repulsion, noise, direction_strength, time_step,
                   damping, rebuild_every, max_vertices, seed, progress)  # fmt: skip
    checks.vertex_cap(n0, opts["max_vertices"], "mesh_or_vertices")
    E, FE, count = edge_topology(F, n0)
    L, s, lo, R, step = _params(
        lengths=np.linalg.norm(X[E[:, 1]] - X[E[:, 0]], axis=1),
        rest_length=rest_length, split_length=split_length, min_length=min_length,
        repulsion_radius=repulsion_radius, default_radius=1.0, max_step=max_step,
    )  # fmt: skip
    stiff = checks.number(boundary_stiffness, "boundary_stiffness", 0, 1)
    smooth = checks.number(smoothing, "smoothing", 0, 1)
    g = checks.number(growth_rate, "growth_rate", 0, 1)
    w = _weights(weights, n0)
    rest = np.full(len(E), L)
    dvec = _direction(direction)
    scale = (
        8.0 * L
        if noise_scale is None
        else checks.number(noise_scale, "noise_scale", 0, lo_open=True)
    )
    field = _Noise(opts["seed"], scale) if opts["noise"] > 0 else None
    vel = np.zeros_like(X)
    area0 = float(triangle_areas(X, F).sum())
    stats: dict[str, Any] = {"splits": 0, "short_splits": 0, "flips": 0, "limiter_freezes": 0}
    n_it = opts["iterations"]
    reason = "completed"
    done = 0
    pairs = np.zeros((0, 2), np.int64)
    repel = None  # the repulsion, when the pair kernel summed it with the pairs
    since = opts["rebuild_every"]
    topo_changed = True
    # the pairs are kept only where a later iteration uses them (else only their repulsion)
    keep = opts["rebuild_every"] > 1
    for it in range(1, n_it + 1):
        n = len(X)
        noise_at = None if field is None else field.soon(X)  # beside the pair search
        if topo_changed:
            boundary = np.zeros(n, bool)
            boundary[E[count == 1].ravel()] = True
            factor = w * np.where(boundary, 1.0 - stiff, 1.0)
        if opts["repulsion"] > 0 and (topo_changed or since >= opts["rebuild_every"]):
            reach = R + 2.0 * step * opts["rebuild_every"]
            fast, repel = _kernel_pairs(
                X, reach, 1, E, R, opts["repulsion"], _repulsion_forces, keep
            )
            pairs = (
                fast
                if fast is not None
                else cKDTree(X).query_pairs(reach, output_type="ndarray").astype(np.int64)
            )
            if fast is None and len(pairs):
                edge_keys = E[:, 0] * np.int64(n) + E[:, 1]  # sorted by construction
                if bool((pairs[:, 0] > pairs[:, 1]).any()):  # scipy gives i < j already
                    pairs = np.sort(pairs, axis=1)
                free = ~_linked(pairs, edge_keys, n)  # 1-D gathers: row gathers are slow
                pairs = np.stack([pairs[:, 0][free], pairs[:, 1][free]], axis=1)
            since = 0
        since += 1
        rest = _grow_rest_edges(rest, g, w, E, 1.25 * s)
        force = _spring_forces(X, E, rest, opts["attraction"])
        force += repel if repel is not None else _repulsion_forces(X, pairs, R, opts["repulsion"])
        repel = None
        if smooth > 0:
            force += _smoothing_forces(X, E, smooth)
        if noise_at is not None:
            force += (opts["noise"] * L) * noise_at()
        if dvec is not None and opts["direction_strength"] != 0:
            force += (opts["direction_strength"] * L) * dvec
        vel = _step(vel, force, factor, opts["damping"], opts["time_step"], step)
        vel, frozen = _limit_short(X, vel, E, lo)
        stats["limiter_freezes"] += frozen
        X = X + vel
        phase: Any = _NUMPY
        if split:
            phase = _topology_native(
                X, F, E, FE, rest, [vel, w, factor], s, lo, opts["max_vertices"]
            )
        if phase is not _NUMPY:
            X, F, E, FE, count, rest, (vel, w, factor), nflip, nsplit, nshort = phase[:10]
            stats["flips"] += nflip
            stats["splits"] += nsplit
            stats["short_splits"] += nshort
            topo_changed = nflip > 0 or nsplit > 0
            if phase[10]:
                reason = "max_vertices"
        elif split:
            F, E, FE, count, rest = _flips(X, F, E, FE, count, rest, s, lo, stats)
            topo_changed = stats.pop("_flipped", False)
            split_faces = []  # face indices stay valid: splits rewrite in place and append
            for _ in range(_MAX_SPLIT_ROUNDS):
                room = opts["max_vertices"] - len(X)
                res = _split_surface(X, F, E, FE, rest, [vel, w, factor], s, lo, room, count)
                if res is None:
                    break
                X, F, E, FE, count, rest, (vel, w, factor), k, short, changed = res
                split_faces.append(changed)
                stats["splits"] += k
                stats["short_splits"] += short
                topo_changed = True
                if len(X) >= opts["max_vertices"]:
                    reason = "max_vertices"
                    break
            if split_faces:
                # Nothing moved since the flips above: only the split faces' edges can qualify.
                F, E, FE, count, rest = _flips(
                    X,
                    F,
                    E,
                    FE,
                    count,
                    rest,
                    s,
                    lo,
                    stats,
                    faces=unique(np.concatenate(split_faces)),
                )
                flipped = stats.pop("_flipped", False)  # (popped either way: not a result)
                topo_changed = topo_changed or flipped
        done = it
        if reason == "max_vertices":
            break
        if progress is not None and progress(it, n_it, len(X)) is False:
            reason = "cancelled"
            break
    ln = _edge_norms(X, E)
    area = float(triangle_areas(X, F).sum())
    stats.update(
        iterations=done,
        stop_reason=reason,
        vertices_initial=n0,
        vertices=len(X),
        faces=len(F),
        over_split=int((ln > s).sum()),
        min_edge=float(ln.min()),
        max_edge=float(ln.max()),
        area_initial=area0,
        area=area,
        area_growth=area / area0 if area0 > 0 else float("nan"),
        rest_length=L,
        split_length=s,
        min_length=lo,
        repulsion_radius=R,
        max_step=step,
    )
    return SurfaceGrowth(MeshArrays.from_faces(X, F), w, stats)
