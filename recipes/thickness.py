"""Minimum wall thickness of a closed triangle mesh: a figure never above the true minimum.

What is measured. For a point p on face a (outward normal n_a, by the mesh's orientation;
reversed when its signed volume is negative), the wall thickness t(p) is the distance from p
along -n_a to the first point h of a face b that shares no vertex with a (vertices at the same
position count as shared). The mesh's thickness is T = inf over all surface points of t(p).

Why the result is a lower bound of T. The hit h lies (1) in the closed half-space behind a's
plane and (2) in a's prism (h projects into a along n_a). So (a, b) passes the filter below,
and t(p) = |p - h| >= dist(a, b): T is at least the least distance of the passing pairs that
hold a hit (the search below bounds which), and that is returned, less a rounding margin. Filter, conservative (it keeps a pair unless it
is sure): b is kept unless all its corners lie in front of a's plane, or the projections of a
and b onto a's plane are apart along one of the six 2D axes n_a x (edge of a or b) (the
separating-axis test of two triangles in a plane) — every separation is decided with a
tolerance of 1e-9 of the mesh's size in the keeping direction. The nearby faces of a convex
surface never pass (they project beside a), so the figure is the distance across the wall,
not to a neighbour.

Search: the inward prism of a, to depth R, lies in the balls centred at c_a - k h n_a
(k = 0..ceil(R / h), c_a the centroid, in a's plane) of radius sqrt(r_a^2 + h^2 / 4) (r_a: the
farthest corner from c_a): a point x - s n_a (x in a) is within h / 2 of one centre along n_a
and within r_a across. So every face met by a's prism within depth R has its bounding sphere
touching one of those balls (recipes.intersections.sphere_pairs finds them all); of the pairs
that pass the filter, m = the least exact distance. Every ray hit within depth R is at least m
away (its pair is among them) and every other is further than R, so T >= min(m, R): when
m <= R, m is returned. Otherwise R grows 4x, up to the mesh's diagonal (no passing pair:
None). Pairs that meet count 0. h = max(2 r_a, R / 64): at most 65 balls per face.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .distance import MARGIN, min_pair_distance
from .errors import LimitExceeded
from .intersections import bounding_spheres, share_vertex, sphere_pairs, weld_ids
from .meshops import signed_volume


def _kept(ta: np.ndarray, tb: np.ndarray, tol: float) -> np.ndarray:
    """(k,) bool: b might be hit by an inward ray from a (conservative; see the module)."""
    a0 = ta[:, 0]
    n = np.cross(ta[:, 1] - a0, ta[:, 2] - a0)
    ln = np.linalg.norm(n, axis=1)
    inward = -n / np.where(ln > 0, ln, 1.0)[:, None]
    h = np.einsum("kij,kj->ki", tb - a0[:, None], inward)
    keep = (h.max(axis=1) >= -tol) | (ln == 0)
    edges = [ta[:, (i + 1) % 3] - ta[:, i] for i in range(3)]
    edges += [tb[:, (i + 1) % 3] - tb[:, i] for i in range(3)]
    for e in edges:
        axis = np.cross(inward, e)
        la = np.linalg.norm(axis, axis=1)
        pa = np.einsum("kij,kj->ki", ta, axis)
        pb = np.einsum("kij,kj->ki", tb, axis)
        gap = np.maximum(pb.min(axis=1) - pa.max(axis=1), pa.min(axis=1) - pb.max(axis=1))
        keep &= ~((la > 0) & (gap > tol * la))
    return keep


def _prism_pairs(
    tri: np.ndarray, c: np.ndarray, r: np.ndarray, depth: float, max_pairs: int
) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (a, b): b's bounding sphere touches the balls covering a's inward prism to depth
    (see the module); a != b, unique."""
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    ln = np.linalg.norm(n, axis=1)
    inward = -n / np.where(ln > 0, ln, 1.0)[:, None]
    h = np.maximum(2.0 * r, depth / 64.0)
    steps = np.ceil(depth / np.where(h > 0, h, 1.0)).astype(np.int64) + 1
    found_i, found_j = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
    total = 0
    chunk = max(1, 2_000_000 // int(steps.max()))
    for lo in range(0, len(tri), chunk):
        idx = np.arange(lo, min(lo + chunk, len(tri)))
        face = np.repeat(idx, steps[idx])
        k = np.arange(len(face)) - np.repeat(np.cumsum(steps[idx]) - steps[idx], steps[idx])
        centre = c[face] + inward[face] * (k * h[face])[:, None]
        rho = np.sqrt(r[face] ** 2 + (h[face] / 2.0) ** 2) * (1 + 1e-9)
        try:
            qi, qj = sphere_pairs(centre, rho, c, r, max_pairs=max_pairs - total)
        except LimitExceeded:
            raise LimitExceeded(
                "max_pairs",
                f"thickness needs over {max_pairs:,} candidate triangle pairs; "
                "raise max_pairs (costs time) or leave this check out",
            ) from None
        a, b = face[qi], qj
        keep = a != b
        key = np.unique(a[keep] * len(tri) + b[keep])
        total += len(key)
        found_i.append(key // len(tri))
        found_j.append(key % len(tri))
    return np.concatenate(found_i), np.concatenate(found_j)


def min_thickness(
    vertices: np.ndarray, tris: np.ndarray, max_pairs: int = 5_000_000
) -> dict[str, Any] | None:
    """The lower bound of the wall thickness (see the module) of a closed mesh.

    vertices (n, 3), tris (m, 3) int, consistently oriented. Returns {"thickness": the bound
    less the rounding margin (m), "points": [on a, on b], "candidates": pairs measured,
    "depth": the last search depth}, or None when no face has another across it."""
    v = np.asarray(vertices, np.float64)
    t = np.asarray(tris, np.int64).reshape(-1, 3)
    if len(t) < 2:
        return None
    tri = v[t]
    if signed_volume(v, t) < 0:
        tri = tri[:, ::-1]
    ids = weld_ids(v)[t]
    c, r = bounding_spheres(tri)
    used = v[np.unique(t)]
    diag = float(np.linalg.norm(used.max(axis=0) - used.min(axis=0)))
    scale = float(np.abs(v).max())
    tol = 1e-9 * max(diag, scale)
    edge = np.linalg.norm(tri[:, 1] - tri[:, 0], axis=1)
    depth = max(float(np.median(edge)), diag / 64.0)
    while True:
        i, j = _prism_pairs(tri, c, r, depth, max_pairs)
        keep = ~share_vertex(ids, i, j)
        i, j = i[keep], j[keep]
        keep = _kept(tri[i], tri[j], tol)
        i, j = i[keep], j[keep]
        d, pa, pb, _ = min_pair_distance(tri, tri, i, j)
        if d <= depth:
            return {
                "thickness": max(0.0, d - MARGIN * scale),
                "points": [pa.tolist(), pb.tolist()],
                "candidates": len(i),
                "depth": depth,
            }
        if depth >= diag:
            return None
        depth = min(depth * 4.0, diag)
