"""How far apart the points of a cloud are: nearest-neighbour distances (the cloud's units)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def nn_distances(pts: np.ndarray) -> np.ndarray:
    """Distance (n,) float64 from each point of pts (n, 3) to its nearest other point (empty
    for fewer than 2 points)."""
    if len(pts) < 2:
        return np.zeros(0)
    d, _ = cKDTree(pts).query(pts, k=2)
    return d[:, 1]
