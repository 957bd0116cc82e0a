"""The box that removes one half of a scene for a cut-away view (metres, world axes)."""

from __future__ import annotations

import numpy as np

from .mesh import MeshArrays

#: The cut plane's normal axis by name.
AXES = {"x": 0, "y": 1, "z": 2}


def half_space_box(
    axis: int, offset: float, sign: float, centre: np.ndarray, size: float
) -> MeshArrays:
    """A closed, outward-wound box (8 vertices, 6 quads) covering the removed half: along
    axis (0, 1, 2) from the plane at offset to offset + size (sign > 0) or offset - size
    (sign < 0), and centre (3,) +/- size across the other two axes."""
    lo = np.array(centre, dtype=np.float64) - size
    hi = np.array(centre, dtype=np.float64) + size
    if sign > 0:
        lo[axis], hi[axis] = offset, offset + size
    else:
        lo[axis], hi[axis] = offset - size, offset
    V = np.array(
        [[x, y, z] for z in (lo[2], hi[2]) for y in (lo[1], hi[1]) for x in (lo[0], hi[0])]
    )
    F = np.array(
        [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    )
    return MeshArrays.from_faces(V, F)
