"""Exact distances between triangle meshes: point-triangle, segment-segment, triangle-triangle,
the clearance between two meshes, and inside tests (winding numbers).

Closest points: C. Ericson, "Real-Time Collision Detection" (2005), 5.1.5 (point-triangle,
Voronoi regions) and 5.1.9 (segment-segment), vectorized in float64. Two triangles that do not
meet are closest between a corner of one and the other triangle or between two edges (the
closest pair lies on the boundary of one of them), so their distance is the least of 6
point-triangle and 9 segment-segment distances; triangles that meet (recipes.intersections,
exact) are at distance 0.

Clearance (:func:`clearance`): U = the least distance between a vertex of A and a vertex of B
is an upper bound of the surfaces' distance D (vertices are surface points). A pair of
triangles at distance d has |c1 - c2| <= r1 + r2 + d (bounding spheres), so every pair at
distance <= U is among the sphere candidates with gap U (recipes.intersections.sphere_pairs),
and D is the least exact distance over them. Reported values are that float64 minimum less a
rounding margin (1e-9 of the coordinates' size), so they are never above the true distance of
the two polyhedra.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .intersections import (
    CHUNK,
    bounding_spheres,
    degenerate,
    sphere_pairs,
    triangles_intersect,
)
from .meshops import winding_numbers as winding_numbers_of_mesh

#: Relative rounding margin subtracted from reported distances (times the coordinates' size).
MARGIN = 1e-9


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", a, b)


def closest_on_triangle(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Closest point on triangle abc to p, row by row (all (k, 3)); Ericson 5.1.5.

    A degenerate triangle gives NaN rows where the interior formula divides by zero (callers
    also take edge-edge distances, which cover it)."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = _dot(ab, ap), _dot(ac, ap)
    bp = p - b
    d3, d4 = _dot(ab, bp), _dot(ac, bp)
    cp = p - c
    d5, d6 = _dot(ab, cp), _dot(ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        out = a + ab * (vb / denom)[:, None] + ac * (vc / denom)[:, None]
        w_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        w_ac = d2 / (d2 - d6)
        v_ab = d1 / (d1 - d3)
    regions = [  # lowest priority first: later rows override
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), b + (c - b) * w_bc[:, None]),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + ac * w_ac[:, None]),
        ((d6 >= 0) & (d5 <= d6), c),
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + ab * v_ab[:, None]),
        ((d3 >= 0) & (d4 <= d3), b),
        ((d1 <= 0) & (d2 <= 0), a),
    ]
    for mask, pt in regions:
        out = np.where(mask[:, None], pt, out)
    return out


def closest_segments(
    p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Closest points (on p1q1, on p2q2) of two segments, row by row (k, 3); Ericson 5.1.9."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
    c, b = _dot(d1, r), _dot(d1, d2)
    tiny = 1e-300
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = a * e - b * b
        s = np.where(denom > 0, np.clip((b * f - c * e) / denom, 0, 1), 0.0)
        t = np.where(e > tiny, (b * s + f) / e, 0.0)
        s_lo = np.where(a > tiny, np.clip(-c / a, 0, 1), 0.0)
        s_hi = np.where(a > tiny, np.clip((b - c) / a, 0, 1), 0.0)
        s = np.where(t < 0, s_lo, np.where(t > 1, s_hi, s))
        t = np.clip(t, 0, 1)
        # a point segment (a ~ 0): s = 0, t from f / e; both points: s = t = 0
        only_b = a <= tiny
        s = np.where(only_b, 0.0, s)
        t = np.where(only_b, np.where(e > tiny, np.clip(f / e, 0, 1), 0.0), t)
        only_a = (e <= tiny) & ~only_b
        t = np.where(only_a, 0.0, t)
        s = np.where(only_a, s_lo, s)
    return p1 + d1 * s[:, None], p2 + d2 * t[:, None]


def triangle_distances(
    ta: np.ndarray, tb: np.ndarray, meet: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distance and closest points (on ta, on tb) of triangle pairs ta[i], tb[i] (k, 3, 3).

    meet: (k,) bool, pairs known to meet (distance 0; the closest point pair is then the
    least of the 15 feature pairs, only a location)."""
    k = len(ta)
    best = np.full(k, np.inf)
    pa = np.zeros((k, 3))
    pb = np.zeros((k, 3))

    def take(x: np.ndarray, y: np.ndarray) -> None:
        d = np.linalg.norm(x - y, axis=1)
        d = np.where(np.isnan(d), np.inf, d)
        better = d < best
        best[better] = d[better]
        pa[better] = x[better]
        pb[better] = y[better]

    for i in range(3):
        take(ta[:, i], closest_on_triangle(ta[:, i], tb[:, 0], tb[:, 1], tb[:, 2]))
        take(closest_on_triangle(tb[:, i], ta[:, 0], ta[:, 1], ta[:, 2]), tb[:, i])
    for i in range(3):
        for j in range(3):
            x, y = closest_segments(ta[:, i], ta[:, (i + 1) % 3], tb[:, j], tb[:, (j + 1) % 3])
            take(x, y)
    if meet is not None:
        best = np.where(meet, 0.0, best)
    return best, pa, pb


def min_pair_distance(
    tri_a: np.ndarray, tri_b: np.ndarray, i: np.ndarray, j: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray, int]:
    """The least exact distance over pairs (tri_a[i], tri_b[j]), meeting pairs at 0.

    Returns (distance, point on a, point on b, how many pairs meet); inf when no pairs."""
    best, pa, pb, meets = np.inf, np.zeros(3), np.zeros(3), 0
    good_a, good_b = ~degenerate(tri_a), ~degenerate(tri_b)
    for lo in range(0, len(i), CHUNK):
        a, b = tri_a[i[lo : lo + CHUNK]], tri_b[j[lo : lo + CHUNK]]
        test = good_a[i[lo : lo + CHUNK]] & good_b[j[lo : lo + CHUNK]]
        meet = np.zeros(len(a), bool)
        meet[test] = triangles_intersect(a[test], b[test])
        meets += int(meet.sum())
        d, xa, xb = triangle_distances(a, b, meet)
        m = int(np.argmin(d))
        if d[m] < best:
            best, pa, pb = float(d[m]), xa[m], xb[m]
    return best, pa, pb, meets


def winding_numbers(points: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Generalized winding number of each point (p, 3) w.r.t. the triangles (m, 3, 3):
    about +-1 inside a closed surface (sign by orientation), 0 outside
    (meshops.winding_numbers on the triangles' own corners)."""
    tri = np.asarray(tri, np.float64)
    corners = np.arange(3 * len(tri)).reshape(-1, 3)
    return winding_numbers_of_mesh(points, tri.reshape(-1, 3), corners)


def component_seeds(n_vertices: int, tris: np.ndarray, cap: int = 256) -> np.ndarray:
    """One vertex index of each connected piece of the triangles (at most cap pieces)."""
    used = np.unique(tris)
    if not len(used):
        return np.zeros(0, np.int64)
    a = np.concatenate([tris[:, 0], tris[:, 1]])
    b = np.concatenate([tris[:, 1], tris[:, 2]])
    g = coo_matrix((np.ones(len(a)), (a, b)), shape=(n_vertices, n_vertices))
    _, label = connected_components(g, directed=False)
    _, first = np.unique(label[used], return_index=True)
    return used[first][:cap].astype(np.int64)


def clearance(
    va: np.ndarray,
    ta: np.ndarray,
    vb: np.ndarray,
    tb: np.ndarray,
    closed_a: bool = False,
    closed_b: bool = False,
    max_pairs: int = 5_000_000,
) -> dict[str, Any]:
    """The distance between two triangle meshes, or that they overlap (see the module).

    va/vb (n, 3) vertices, ta/tb (m, 3) int triangles. Returns {"distance": the exact least
    distance less the rounding margin (0 when they overlap), "points": [on A, on B],
    "surfaces_meet": a triangle of A meets one of B (exact), "inside": a piece of one lies
    inside the other (closed meshes only: winding number of one vertex per piece; None
    when neither is closed), "overlapping"}."""
    va, vb = np.asarray(va, np.float64), np.asarray(vb, np.float64)
    ta, tb = np.asarray(ta, np.int64).reshape(-1, 3), np.asarray(tb, np.int64).reshape(-1, 3)
    tri_a, tri_b = va[ta], vb[tb]
    used_a, used_b = va[np.unique(ta)], vb[np.unique(tb)]
    upper = float(cKDTree(used_b).query(used_a, k=1)[0].min())
    ca, ra = bounding_spheres(tri_a)
    cb, rb = bounding_spheres(tri_b)
    i, j = sphere_pairs(ca, ra, cb, rb, gap=upper * (1 + 1e-9), max_pairs=max_pairs)
    d, pa, pb, meets = min_pair_distance(tri_a, tri_b, i, j)
    d = min(d, upper)  # never needed when the candidates hold the nearest vertices' triangles
    inside: bool | None = None
    if meets == 0 and (closed_a or closed_b):
        inside = False
        if closed_b:
            seeds = va[component_seeds(len(va), ta)]
            inside |= bool((np.abs(winding_numbers(seeds, tri_b)) > 0.5).any())
        if closed_a:
            seeds = vb[component_seeds(len(vb), tb)]
            inside |= bool((np.abs(winding_numbers(seeds, tri_a)) > 0.5).any())
    scale = float(max(np.abs(va).max(), np.abs(vb).max()))
    overlapping = meets > 0 or bool(inside)
    dist = 0.0 if meets else max(0.0, d - MARGIN * scale)
    return {
        "distance": dist,
        "points": [pa.tolist(), pb.tolist()],
        "surfaces_meet": meets > 0,
        "meeting_pairs": meets,
        "inside": inside,
        "overlapping": overlapping,
        "candidates": len(i),
    }
