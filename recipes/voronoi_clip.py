"""What a Voronoi diagram is clipped by: a box around the seeds, or a convex polyhedron.

Lengths in the seeds' units (metres in the tools), volumes in their cubes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, HalfspaceIntersection


def clip_box(pts: np.ndarray, clip_min: Any, clip_max: Any) -> tuple[np.ndarray, np.ndarray]:
    """The clip box (low (3,), high (3,)) float64: clip_min / clip_max when given (clip_min
    not None), else the points' (n, 3) bounding box grown by 5 % of its longest side on every
    side (at least 5e-11)."""
    if clip_min is None:
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = 0.05 * max(float((hi - lo).max()), 1e-9)
        return lo - pad, hi + pad
    return np.asarray(clip_min, np.float64), np.asarray(clip_max, np.float64)


def polyhedron_volume(normals: np.ndarray, offsets: np.ndarray, inside: np.ndarray) -> float:
    """Volume of the bounded convex polyhedron {x : normals @ x + offsets <= 0}; normals
    (k, 3), offsets (k,), inside (3,) a point strictly inside it."""
    hs = np.column_stack([normals, offsets])
    return float(ConvexHull(HalfspaceIntersection(hs, inside).intersections).volume)
