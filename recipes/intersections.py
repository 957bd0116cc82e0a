"""Triangle-mesh intersections: exact orientation, candidate pairs, exact triangle-triangle tests.

orient3d: the sign of det[b-a, c-a, d-a] (positive when d is below the plane a, b, c seen with
a, b, c counter-clockwise), in float64 with Shewchuk's static filter (o3derrboundA =
(7 + 56 eps) eps, J. R. Shewchuk, "Adaptive Precision Floating-Point Arithmetic and Fast
Robust Geometric Predicates", Discrete Comput. Geom. 18, 1997): where |det| exceeds the bound
the float sign is provably right; the uncertain rows are evaluated exactly in integers (each
float64 is m * 2**e; a row's twelve coordinates scaled by one power of two are integers, and
orient3d is homogeneous of degree 3, so the sign is unchanged). Signs are therefore exact.

Triangle-triangle test (closed triangles, touching counts): two triangles meet iff an edge of
one meets the other triangle. (Their intersection is a compact convex set; an extreme point of
it is an endpoint of the line segment A n B (non-coplanar case) or a vertex of the
intersection of two coplanar convex polygons, and either lies on an edge of A or of B.) A
segment pq meets a non-degenerate triangle abc iff p, q are not strictly on one side of its
plane and, when not both on it, the signed volumes [p,q,a,b], [p,q,b,c], [p,q,c,a] are not of
mixed strict sign (the line through p, q crosses the closed triangle); a segment in the plane
is tested in 2D (recipes.intersect, exact) on the coordinate plane where the triangle's
projection has non-zero area (exact too: projection drops a coordinate). Every step uses only
exact signs, so the answer is exact for the float64 coordinates. Degenerate triangles (three
collinear corners, exactly) are not tested: they are counted as zero-area faces instead.

Candidates (:func:`sphere_pairs`): each triangle lies in its bounding sphere (centroid, the
farthest corner's distance, enlarged by 1e-9 relative against rounding), so two triangles
within distance g of each other have |c1 - c2| <= r1 + r2 + g; the pairs are found with one
cKDTree per radius class (radii within a factor of 4), counted first with count_neighbors so
that a request over max_pairs is refused before any pair is allocated.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from .errors import LimitExceeded
from .intersect import orient2d, segments_intersect_2d

_EPS = np.finfo(np.float64).eps / 2.0
_O3D_ERRBOUND_A = (7.0 + 56.0 * _EPS) * _EPS
#: Pairs tested per vectorized chunk (bounds the temporary arrays to ~100 MB).
CHUNK = 200_000


def _exact_orient3d(rows: np.ndarray) -> np.ndarray:
    """Exact signs of orient3d for rows (k, 12) = a, b, c, d coordinates (float64)."""
    mant, expo = np.frexp(rows)
    m = (mant * 2.0**53).astype(np.int64)  # exact: |mant| < 1 has 53 significant bits
    e = expo.astype(np.int64) - 53
    e_row = np.where(m != 0, e, np.iinfo(np.int64).max).min(axis=1, keepdims=True)
    e_row = np.where(e_row == np.iinfo(np.int64).max, 0, e_row)
    shift = np.where(m != 0, e - e_row, 0)
    ints = np.left_shift(m.astype(object), shift.astype(object))
    a, b, c, d = ints[:, 0:3], ints[:, 3:6], ints[:, 6:9], ints[:, 9:12]
    ad, bd, cd = a - d, b - d, c - d
    det = (
        ad[:, 2] * (bd[:, 0] * cd[:, 1] - bd[:, 1] * cd[:, 0])
        + bd[:, 2] * (cd[:, 0] * ad[:, 1] - cd[:, 1] * ad[:, 0])
        + cd[:, 2] * (ad[:, 0] * bd[:, 1] - ad[:, 1] * bd[:, 0])
    )
    return np.array([(x > 0) - (x < 0) for x in det], dtype=np.int8)


def orient3d(a: Any, b: Any, c: Any, d: Any) -> np.ndarray:
    """Exact sign of det[a-d, b-d, c-d] for rows of (k, 3) float arrays: (k,) int8 in -1, 0, 1.

    Zero: the four points are coplanar. The sign is Shewchuk's orient3d (negative of the
    usual right-hand det[b-a, c-a, d-a])."""
    a, b, c, d = (np.asarray(x, np.float64).reshape(-1, 3) for x in (a, b, c, d))
    ad, bd, cd = a - d, b - d, c - d
    bdxcdy, cdxbdy = bd[:, 0] * cd[:, 1], cd[:, 0] * bd[:, 1]
    cdxady, adxcdy = cd[:, 0] * ad[:, 1], ad[:, 0] * cd[:, 1]
    adxbdy, bdxady = ad[:, 0] * bd[:, 1], bd[:, 0] * ad[:, 1]
    det = ad[:, 2] * (bdxcdy - cdxbdy) + bd[:, 2] * (cdxady - adxcdy) + cd[:, 2] * (adxbdy - bdxady)
    permanent = (
        (np.abs(bdxcdy) + np.abs(cdxbdy)) * np.abs(ad[:, 2])
        + (np.abs(cdxady) + np.abs(adxcdy)) * np.abs(bd[:, 2])
        + (np.abs(adxbdy) + np.abs(bdxady)) * np.abs(cd[:, 2])
    )
    sign = np.sign(det).astype(np.int8)
    unsure = ~(np.abs(det) > _O3D_ERRBOUND_A * permanent)
    if unsure.any():
        rows = np.concatenate([a[unsure], b[unsure], c[unsure], d[unsure]], axis=1)
        sign[unsure] = _exact_orient3d(rows)
    return sign


def degenerate(tri: np.ndarray) -> np.ndarray:
    """(m,) bool: the triangle's three corners are exactly collinear (tri (m, 3, 3))."""
    out = np.ones(len(tri), bool)
    for i, j in ((0, 1), (1, 2), (2, 0)):
        p = tri[:, :, [i, j]]
        out &= orient2d(p[:, 0], p[:, 1], p[:, 2]) == 0
    return out


def _plane_axes(tri: np.ndarray) -> np.ndarray:
    """(k, 2) coordinate indices of a plane on which each (non-degenerate) triangle's
    projection has non-zero area."""
    axes = np.array([[0, 1], [1, 2], [2, 0]])
    choice = np.full(len(tri), -1)
    for k, (i, j) in enumerate(axes):
        todo = choice < 0
        if not todo.any():
            break
        p = tri[todo][:, :, [i, j]]
        ok = orient2d(p[:, 0], p[:, 1], p[:, 2]) != 0
        idx = np.flatnonzero(todo)[ok]
        choice[idx] = k
    return axes[np.maximum(choice, 0)]


def _coplanar_seg_tri(p: np.ndarray, q: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Segment pq in the plane of the non-degenerate triangle tri: do they meet (exact)."""
    ax = _plane_axes(tri)
    rows = np.arange(len(p))[:, None]
    p2, q2 = p[rows, ax], q[rows, ax]
    t2 = [tri[:, k][rows, ax] for k in range(3)]
    hit = np.zeros(len(p), bool)
    for k in range(3):
        hit |= segments_intersect_2d(p2, q2, t2[k], t2[(k + 1) % 3])
    for pt in (p2, q2):
        s = [orient2d(t2[k], t2[(k + 1) % 3], pt) for k in range(3)]
        pos = (s[0] > 0) | (s[1] > 0) | (s[2] > 0)
        neg = (s[0] < 0) | (s[1] < 0) | (s[2] < 0)
        hit |= ~(pos & neg)
    return hit


def _edges_meet(tri_e: np.ndarray, tri: np.ndarray, s: list[np.ndarray]) -> np.ndarray:
    """Whether an edge of tri_e (k, 3, 3) meets the triangle tri (k, 3, 3); s[k]: the exact
    side of tri_e's corner k against tri's plane."""
    hit = np.zeros(len(tri), bool)
    for k in range(3):
        sp, sq = s[k], s[(k + 1) % 3]
        live = ~hit & ~((sp == sq) & (sp != 0))
        cop = live & (sp == 0) & (sq == 0)
        cross = live & ~cop
        if cross.any():
            p, q = tri_e[cross, k], tri_e[cross, (k + 1) % 3]
            a, b, c = tri[cross, 0], tri[cross, 1], tri[cross, 2]
            s1, s2, s3 = orient3d(p, q, a, b), orient3d(p, q, b, c), orient3d(p, q, c, a)
            pos = (s1 > 0) | (s2 > 0) | (s3 > 0)
            neg = (s1 < 0) | (s2 < 0) | (s3 < 0)
            hit[np.flatnonzero(cross)[~(pos & neg)]] = True
        if cop.any():
            idx = np.flatnonzero(cop)
            hit[idx] |= _coplanar_seg_tri(tri_e[idx, k], tri_e[idx, (k + 1) % 3], tri[idx])
    return hit


def triangles_intersect(ta: np.ndarray, tb: np.ndarray) -> np.ndarray:
    """Row by row: do the closed, non-degenerate triangles ta[i], tb[i] (k, 3, 3) meet (exact).

    Touching (a shared point, a corner on the other triangle) counts as meeting."""
    ta = np.asarray(ta, np.float64)
    tb = np.asarray(tb, np.float64)
    out = np.zeros(len(ta), bool)
    for lo in range(0, len(ta), CHUNK):
        a, b = ta[lo : lo + CHUNK], tb[lo : lo + CHUNK]
        sb = [orient3d(a[:, 0], a[:, 1], a[:, 2], b[:, k]) for k in range(3)]
        sa = [orient3d(b[:, 0], b[:, 1], b[:, 2], a[:, k]) for k in range(3)]
        apart = np.zeros(len(a), bool)
        for s in (sa, sb):
            apart |= ((s[0] > 0) & (s[1] > 0) & (s[2] > 0)) | ((s[0] < 0) & (s[1] < 0) & (s[2] < 0))
        idx = np.flatnonzero(~apart)
        if not len(idx):
            continue
        a, b = a[idx], b[idx]
        sa = [x[idx] for x in sa]
        sb = [x[idx] for x in sb]
        hit = _edges_meet(b, a, sb)
        rest = ~hit
        if rest.any():
            hit[rest] = _edges_meet(a[rest], b[rest], [x[rest] for x in sa])
        out[lo + idx] = hit
    return out


def bounding_spheres(tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centroids (m, 3) and radii (m,) of spheres holding each triangle (m, 3, 3), enlarged
    against rounding (1e-9 relative to the radius and to the coordinates' size)."""
    c = tri.mean(axis=1)
    r = np.linalg.norm(tri - c[:, None, :], axis=2).max(axis=1)
    scale = float(np.abs(tri).max()) if tri.size else 0.0
    return c, r * (1.0 + 1e-9) + 1e-12 * scale


def _classes(r: np.ndarray, max_classes: int = 12) -> list[np.ndarray]:
    """Index groups whose radii lie within a factor of 4 (the smallest group takes the rest)."""
    if not len(r):
        return []
    top = float(r.max())
    if top <= 0:
        return [np.arange(len(r))]
    k = np.floor(np.log(np.maximum(r, top * 1e-30) / top) / np.log(4.0)).astype(np.int64)
    k = np.clip(-k, 0, max_classes - 1)
    return [np.flatnonzero(k == i) for i in range(max_classes) if (k == i).any()]


def sphere_pairs(
    ca: np.ndarray,
    ra: np.ndarray,
    cb: np.ndarray | None = None,
    rb: np.ndarray | None = None,
    gap: float = 0.0,
    max_pairs: int = 5_000_000,
    field: str = "max_pairs",
) -> tuple[np.ndarray, np.ndarray]:
    """Every pair (i, j) with |ca[i] - cb[j]| <= ra[i] + rb[j] + gap (int64 arrays).

    Without cb: pairs within one set, i < j. Refused (LimitExceeded naming field) when the
    KD-tree count of candidates passes max_pairs, before they are allocated."""
    same = cb is None
    cb_ = ca if cb is None else cb
    rb_ = ra if rb is None else rb
    ga, gb = _classes(ra), (_classes(ra) if same else _classes(rb_))
    trees_a = [cKDTree(ca[g]) for g in ga]
    trees_b = trees_a if same else [cKDTree(cb_[g]) for g in gb]
    jobs = []
    total = 0
    for i, g1 in enumerate(ga):
        for j, g2 in enumerate(gb):
            if same and j < i:
                continue
            reach = (float(ra[g1].max()) + float(rb_[g2].max()) + gap) * (1 + 1e-12)
            n = int(trees_a[i].count_neighbors(trees_b[j], reach))
            if same and i == j:
                n = (n - len(g1)) // 2
            total += n
            if total > max_pairs:
                raise LimitExceeded(
                    field,
                    f"over {max_pairs:,} candidate triangle pairs; raise max_pairs (costs time) "
                    "or leave this check out",
                )
            if n:
                jobs.append((i, j, reach))
    pi, pj = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
    for i, j, reach in jobs:
        g1, g2 = ga[i], gb[j]
        if same and i == j:
            pr = trees_a[i].query_pairs(reach, output_type="ndarray")
            a, b = g1[pr[:, 0]], g1[pr[:, 1]]
        else:
            m = trees_a[i].sparse_distance_matrix(trees_b[j], reach, output_type="ndarray")
            a, b = g1[m["i"]], g2[m["j"]]
        d = np.linalg.norm(ca[a] - cb_[b], axis=1)
        keep = d <= (ra[a] + rb_[b] + gap) * (1 + 1e-12)
        a, b = a[keep], b[keep]
        if same:
            a, b = np.minimum(a, b), np.maximum(a, b)
        pi.append(a.astype(np.int64))
        pj.append(b.astype(np.int64))
    return np.concatenate(pi), np.concatenate(pj)


def weld_ids(vertices: np.ndarray) -> np.ndarray:
    """(n,) id per vertex, equal for vertices at exactly the same position."""
    if not len(vertices):
        return np.zeros(0, np.int64)
    _, inv = np.unique(np.asarray(vertices), axis=0, return_inverse=True)
    return inv.ravel().astype(np.int64)


def share_vertex(tris: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """(k,) bool: triangles i and j (rows of tris (m, 3) vertex ids) share a vertex id."""
    a, b = tris[i], tris[j]
    return (a[:, :, None] == b[:, None, :]).any(axis=(1, 2))


def self_intersections(
    vertices: np.ndarray, tris: np.ndarray, max_pairs: int = 5_000_000, max_points: int = 5
) -> dict[str, Any]:
    """Intersecting pairs of non-adjacent triangles of one mesh (exact; see the module).

    vertices (n, 3), tris (m, 3) int. Adjacent: sharing a vertex, where vertices at exactly
    the same position count as one (an unwelded seam is reported as coincident vertices, not
    as intersections). Degenerate triangles are skipped. Returns {"count": pairs that meet,
    "candidates": pairs tested, "points": up to max_points locations [x, y, z] (a point where
    an edge of one triangle crosses the other's plane, or, coplanar, the midpoint of the two
    centroids), "pairs": (count, 2) triangle indices}."""
    v = np.asarray(vertices, np.float64)
    t = np.asarray(tris, np.int64).reshape(-1, 3)
    ids = weld_ids(v)[t] if len(t) else t
    tri = v[t]
    good = np.flatnonzero(~degenerate(tri)) if len(t) else np.zeros(0, np.int64)
    c, r = bounding_spheres(tri[good])
    i, j = sphere_pairs(c, r, max_pairs=max_pairs)
    i, j = good[i], good[j]
    keep = ~share_vertex(ids, i, j)
    i, j = i[keep], j[keep]
    hit = triangles_intersect(tri[i], tri[j])
    pairs = np.stack([i[hit], j[hit]], axis=1)
    points = [meeting_point(tri[a], tri[b]) for a, b in pairs[:max_points]]
    return {"count": len(pairs), "candidates": len(i), "points": points, "pairs": pairs}


def meeting_point(ta: np.ndarray, tb: np.ndarray) -> list[float]:
    """A point near where triangles ta, tb (3, 3) meet (float: a location to look at)."""
    for e, t in ((ta, tb), (tb, ta)):
        n = np.cross(t[1] - t[0], t[2] - t[0])
        h = (e - t[0]) @ n
        for k in range(3):
            hp, hq = h[k], h[(k + 1) % 3]
            if hp == hq:
                continue
            if (hp <= 0 <= hq) or (hq <= 0 <= hp):
                x = e[k] + hp / (hp - hq) * (e[(k + 1) % 3] - e[k])
                if _in_triangle(x, t, n):
                    return [float(x[0]), float(x[1]), float(x[2])]
    m = (ta.mean(axis=0) + tb.mean(axis=0)) / 2.0
    return [float(m[0]), float(m[1]), float(m[2])]


def _in_triangle(x: np.ndarray, t: np.ndarray, n: np.ndarray) -> bool:
    tol = 1e-9 * float(n @ n)
    return all(float(np.cross(t[(k + 1) % 3] - t[k], x - t[k]) @ n) >= -tol for k in range(3))
