"""Cross-sections for sweeps: closed 2D polygons in the frame's (normal, binormal) plane."""

from __future__ import annotations

import numpy as np

from . import checks
from .errors import InvalidInput

MIN_SEGMENTS = 3
MAX_SEGMENTS = 512


def circle(segments: int, field: str = "segments") -> np.ndarray:
    """Unit circle, (segments, 2) float64, counter-clockwise, first point at angle 0."""
    k = checks.integer(segments, field, MIN_SEGMENTS, MAX_SEGMENTS)
    a = np.arange(k) * (2.0 * np.pi / k)
    return np.stack([np.cos(a), np.sin(a)], axis=1)


def signed_area(poly: np.ndarray) -> float:
    """Shoelace area of a closed 2D polygon (k, 2); > 0 when counter-clockwise."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _segments_cross(p: np.ndarray) -> np.ndarray:
    """(k, k) bool: segment i (p[i] -> p[i+1]) and segment j intersect, adjacent pairs excluded.

    Orientation predicates on every pair (k <= 512, so k^2 is small and fully vectorized);
    touching or collinear overlap counts as an intersection.
    """
    a = p
    b = np.roll(p, -1, axis=0)

    def orient(o: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return (u[..., 0] - o[..., 0]) * (v[..., 1] - o[..., 1]) - (u[..., 1] - o[..., 1]) * (
            v[..., 0] - o[..., 0]
        )

    ai, bi = a[:, None, :], b[:, None, :]
    aj, bj = a[None, :, :], b[None, :, :]
    d1 = orient(ai, bi, aj)
    d2 = orient(ai, bi, bj)
    d3 = orient(aj, bj, ai)
    d4 = orient(aj, bj, bi)
    scale = float(np.abs(p).max()) or 1.0
    eps = 1e-12 * scale * scale
    proper = (d1 * d2 < -eps * eps) & (d3 * d4 < -eps * eps)

    def on_seg(o: np.ndarray, u: np.ndarray, q: np.ndarray, d: np.ndarray) -> np.ndarray:
        lo = np.minimum(o, u) - eps
        hi = np.maximum(o, u) + eps
        inside = ((q >= lo) & (q <= hi)).all(axis=-1)
        return (np.abs(d) <= eps) & inside

    touch = (
        on_seg(ai, bi, aj, d1)
        | on_seg(ai, bi, bj, d2)
        | on_seg(aj, bj, ai, d3)
        | on_seg(aj, bj, bi, d4)
    )
    k = len(p)
    idx = np.arange(k)
    adjacent = (np.abs(idx[:, None] - idx[None, :]) <= 1) | (
        np.abs(idx[:, None] - idx[None, :]) == k - 1
    )
    return (proper | touch) & ~adjacent


def polygon(value: object, field: str = "section") -> np.ndarray:
    """Validate a closed simple polygon and return it counter-clockwise, (k, 2) float64.

    Refuses fewer than 3 or more than 512 points, repeated consecutive points, zero area and
    self-intersections. A clockwise polygon is reversed (orientation is a convention here,
    not a user error).
    """
    poly = checks.points(value, field, min_count=MIN_SEGMENTS, dims=2)
    if len(poly) > MAX_SEGMENTS:
        raise InvalidInput(field, f"has {len(poly)} points, at most {MAX_SEGMENTS} allowed")
    if np.linalg.norm(poly[-1] - poly[0]) == 0.0:
        poly = poly[:-1]  # a polygon given with its first point repeated at the end
        if len(poly) < MIN_SEGMENTS:
            raise InvalidInput(field, "needs at least 3 distinct points")
    seg = np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)
    if (seg == 0.0).any():
        i = int(np.argmax(seg == 0.0))
        raise InvalidInput(f"{field}[{(i + 1) % len(poly)}]", "repeats the previous point")
    extent = float(np.ptp(poly, axis=0).max())
    # Collinear points, told apart from a polygon whose signed area cancels out (a bow tie:
    # its two loops have opposite orientation, so the shoelace sum is zero although neither
    # loop is flat): the second singular value of the centred points is their spread off the
    # best-fitting line.
    spread = np.linalg.svd(poly - poly.mean(axis=0), compute_uv=False)[-1]
    if spread <= 1e-12 * extent * np.sqrt(len(poly)):
        raise InvalidInput(field, "has zero area (all points on a line)")
    cross = _segments_cross(poly)
    if cross.any():
        i, j = np.argwhere(cross)[0]
        k = len(poly)
        raise InvalidInput(
            field,
            f"crosses itself: edge {i}->{(i + 1) % k} crosses edge {j}->{(j + 1) % k}; a "
            "section must be a simple polygon (its points in order around the outline)",
        )
    area = signed_area(poly)
    if abs(area) <= 1e-12 * extent * extent:  # not reached by a simple, non-flat polygon
        raise InvalidInput(field, "has zero area")
    return poly if area > 0 else poly[::-1].copy()
