"""Exact 2D segment intersection and polyline self-intersection (vectorized).

Orientation predicate: the sign of det[[bx-ax, by-ay], [cx-ax, cy-ay]], evaluated in float64
with Shewchuk's static error bound (ccwerrboundA = (3 + 16 eps) eps, J. R. Shewchuk,
"Adaptive Precision Floating-Point Arithmetic and Fast Robust Geometric Predicates", Discrete
Comput. Geom. 18, 1997): where |det| exceeds the bound the float sign is provably right;
the few uncertain rows (near-collinear triples) are re-evaluated exactly with rational
arithmetic (``fractions.Fraction`` of the float64 inputs, which is exact). The answers are
therefore exact for the given float64 coordinates (float32 input converts exactly).

Segment test: the classic orientation-sign case analysis (Cormen et al., "Introduction to
Algorithms", sec. 33.1): closed segments, touching counts as intersecting.

Candidates for a polyline come from a cKDTree on segment midpoints: two segments that meet
have midpoints within (l1 + l2) / 2 <= the longest segment length, so querying pairs within
that radius (slightly enlarged against rounding) misses none.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from . import checks, native
from .errors import InvalidInput

_EPS = np.finfo(np.float64).eps / 2.0  # 2**-53, Shewchuk's epsilon
_CCW_ERRBOUND_A = (3.0 + 16.0 * _EPS) * _EPS


def orient2d(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Exact sign of the turn a -> b -> c for rows of (m, 2) float arrays.

    Returns (m,) int8: +1 counter-clockwise (c left of a->b), -1 clockwise, 0 collinear.
    """
    a = np.asarray(a, np.float64).reshape(-1, 2)
    b = np.asarray(b, np.float64).reshape(-1, 2)
    c = np.asarray(c, np.float64).reshape(-1, 2)
    detleft = (a[:, 0] - c[:, 0]) * (b[:, 1] - c[:, 1])
    detright = (a[:, 1] - c[:, 1]) * (b[:, 0] - c[:, 0])
    det = detleft - detright
    bound = _CCW_ERRBOUND_A * (np.abs(detleft) + np.abs(detright))
    sign = np.sign(det).astype(np.int8)
    unsure = ~(np.abs(det) > bound)
    for i in np.flatnonzero(unsure):  # rare: near-collinear triples only
        ax, ay = Fraction(a[i, 0]), Fraction(a[i, 1])
        bx, by = Fraction(b[i, 0]), Fraction(b[i, 1])
        cx, cy = Fraction(c[i, 0]), Fraction(c[i, 1])
        d = (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)
        sign[i] = (d > 0) - (d < 0)
    return sign


def _on_box(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """c inside the axis box of a, b (exact comparisons; meaningful when collinear)."""
    return (
        (np.minimum(a[:, 0], b[:, 0]) <= c[:, 0])
        & (c[:, 0] <= np.maximum(a[:, 0], b[:, 0]))
        & (np.minimum(a[:, 1], b[:, 1]) <= c[:, 1])
        & (c[:, 1] <= np.maximum(a[:, 1], b[:, 1]))
    )


def segments_intersect_2d(p0: Any, p1: Any, q0: Any, q1: Any) -> np.ndarray:
    """Whether closed segment p0-p1 meets closed segment q0-q1, row by row (exact).

    All inputs (m, 2) float. Returns (m,) bool; touching (an endpoint on the other segment,
    collinear overlap) counts as intersecting.
    """
    p0, p1, q0, q1 = (np.asarray(x, np.float64).reshape(-1, 2) for x in (p0, p1, q0, q1))
    d1 = orient2d(q0, q1, p0)
    d2 = orient2d(q0, q1, p1)
    d3 = orient2d(p0, p1, q0)
    d4 = orient2d(p0, p1, q1)
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)
    touch = (
        ((d1 == 0) & _on_box(q0, q1, p0))
        | ((d2 == 0) & _on_box(q0, q1, p1))
        | ((d3 == 0) & _on_box(p0, p1, q0))
        | ((d4 == 0) & _on_box(p0, p1, q1))
    )
    return proper | touch


def plane_frame(points: Any, normal: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """Plane through points (m, 3): (origin (3,), basis (3, 3) rows u, v, n).

    normal None: least-squares plane (SVD of the centred points, n = smallest direction).
    """
    P = checks.points(points, "points", min_count=3)
    origin = P.mean(axis=0)
    if normal is None:
        _, _, vt = np.linalg.svd(P - origin, full_matrices=False)
        n = vt[2]
    else:
        n = checks.points([normal], "normal")[0]
        ln = np.linalg.norm(n)
        if ln < 1e-12:
            raise InvalidInput("normal", "must be a non-zero vector")
        n = n / ln
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = np.cross(n, helper)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    return origin, np.stack([u, v, n])


def project_to_plane(points: Any, normal: Any = None) -> np.ndarray:
    """2D coordinates (m, 2) of points (m, 3) in their plane (see :func:`plane_frame`).

    For a curve that is not planar, crossings of the projection need not be 3D contacts.
    """
    P = checks.points(points, "points", min_count=3)
    origin, basis = plane_frame(P, normal)
    return (P - origin) @ basis[:2].T


def polyline_self_intersections(points: Any, closed: bool = True, normal: Any = None) -> np.ndarray:
    """Pairs of segments of a polyline that intersect (exact), as (k, 2) int64, i < j, in
    lexicographic order.

    points: (m, 2) or (m, 3) (3D points are projected on their plane, or on the plane with the
    given normal). Segment i runs from points[i] to points[i + 1] (and m-1 -> 0 when closed).
    Neighbouring segments share a vertex, which is not counted; they are reported only when
    they fold back over each other (collinear overlap).

    The compiled kernel (recipes/native/src/intersect.c) finds the pairs whose boxes overlap
    and decides those its float filter is sure of; the rest, and every pair where the library
    is not built, are decided here exactly. The answer is the same set either way.
    """
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise InvalidInput("points", f"must be (m, 2) or (m, 3), got shape {arr.shape}")
    P = checks.points(arr, "points", min_count=2, dims=arr.shape[1])
    if P.shape[1] == 3:
        P = project_to_plane(P, normal)
    m = len(P)
    nseg = m if closed else m - 1
    if nseg < 2:
        return np.zeros((0, 2), np.int64)
    a, b = P[:nseg], np.roll(P, -1, axis=0)[:nseg]  # segment s: a[s] -> b[s]
    found = _native_crossings(P, closed)
    if found is not None:
        sure, unsure = found
        if len(unsure):
            sure = np.concatenate([sure, unsure[_pairs_meet(a, b, unsure, closed)]])
        return _lexicographic(sure)
    length = np.linalg.norm(b - a, axis=1)
    r = float(length.max()) * (1.0 + 1e-9) + 1e-300
    pairs = cKDTree((a + b) / 2.0).query_pairs(r, output_type="ndarray").astype(np.int64)
    if len(pairs) == 0:
        return np.zeros((0, 2), np.int64)
    pairs = np.sort(pairs, axis=1)
    return _lexicographic(pairs[_pairs_meet(a, b, pairs, closed)])


def _pairs_meet(a: np.ndarray, b: np.ndarray, pairs: np.ndarray, closed: bool) -> np.ndarray:
    """For segment pairs (k, 2), i < j, of segments a[s] -> b[s]: whether each meets (exact):
    neighbours only when they fold back over each other, others when they touch or cross."""
    nseg = len(a)
    i, j = pairs[:, 0], pairs[:, 1]
    adjacent = (j == i + 1) | (closed & (i == 0) & (j == nseg - 1))
    hit = np.zeros(len(pairs), bool)
    far = ~adjacent
    if far.any():
        hit[far] = segments_intersect_2d(a[i[far]], b[i[far]], a[j[far]], b[j[far]])
    if adjacent.any():
        ii, jj = i[adjacent], j[adjacent]
        wrap = jj == ii + 1
        # order each adjacent pair as (first, second) along the curve: first ends where second starts
        f = np.where(wrap, ii, jj)
        s = np.where(wrap, jj, ii)
        A, B, C = a[f], b[f], b[s]  # B shared
        col = orient2d(A, B, C) == 0
        fold = col & (_on_box(B, A, C) | _on_box(B, C, A)) & ~np.all(C == B, axis=1)
        hit[adjacent] = fold
    return hit


def _lexicographic(pairs: np.ndarray) -> np.ndarray:
    """pairs (k, 2) int64 in lexicographic order."""
    pairs = pairs.reshape(-1, 2).astype(np.int64, copy=False)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def _native_crossings(P: np.ndarray, closed: bool) -> tuple[np.ndarray, np.ndarray] | None:
    """(pairs that certainly meet, pairs left to decide) by bp_polyline_crossings from 2D
    points P (m, 2), or None without the library."""
    I64, ptr = native.I64, native.P
    fn = native.function("bp_polyline_crossings", I64, ptr, I64, I64, ptr, I64, ptr, I64, ptr)
    if fn is None:
        return None
    pts = np.ascontiguousarray(P, dtype=np.float64)
    room = [64, 64]
    while True:
        sure, unsure = np.empty((room[0], 2), np.int64), np.empty((room[1], 2), np.int64)
        counts = np.zeros(2, np.int64)
        status = fn(
            native.ptr(pts, np.float64), len(pts), int(closed), native.ptr(sure, np.int64),
            room[0], native.ptr(unsure, np.int64), room[1], native.ptr(counts, np.int64),
        )  # fmt: skip
        if status < 0:
            return None
        got = [int(counts[0]), int(counts[1])]
        if got[0] <= room[0] and got[1] <= room[1]:
            return sure[: got[0]], unsure[: got[1]]
        room = [max(room[0], got[0]), max(room[1], got[1])]
