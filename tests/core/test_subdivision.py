"""recipes.subdivision against the counts of a Catmull-Clark cube (known, and Euler's V-E+F)."""

from __future__ import annotations

import numpy as np
import pytest

from recipes.errors import LimitExceeded
from recipes.mesh import MeshArrays
from recipes.subdivision import predict_subdivision, subdivision_cap

CUBE = MeshArrays.from_faces(
    np.array([[i & 1, i >> 1 & 1, i >> 2 & 1] for i in range(8)], float),
    np.array([[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]),
)


def test_cube_counts_by_level():
    assert predict_subdivision(CUBE, 0) == {"vertices": 8, "edges": 12, "faces": 6}
    assert predict_subdivision(CUBE, 1) == {"vertices": 26, "edges": 48, "faces": 24}
    # Blender's default cube at level 2 has 98 vertices.
    assert predict_subdivision(CUBE, 2) == {"vertices": 98, "edges": 192, "faces": 96}
    for k in range(5):
        p = predict_subdivision(CUBE, k)
        assert p["vertices"] - p["edges"] + p["faces"] == 2  # a closed genus-0 surface
        assert p["faces"] == 6 * 4**k


def test_an_ngon_becomes_one_quad_per_corner():
    hexagon = MeshArrays.from_faces(
        np.c_[np.cos(np.arange(6)), np.sin(np.arange(6)), np.zeros(6)], np.arange(6)[None]
    )
    # 6 + 6 edge points + 1 face point; 6 quads; 12 boundary halves + 6 spokes.
    assert predict_subdivision(hexagon, 1) == {"vertices": 13, "edges": 18, "faces": 6}


def test_cap_refuses_before_anything_runs():
    assert subdivision_cap(CUBE, 2, 98)["vertices"] == 98
    with pytest.raises(LimitExceeded) as exc:
        subdivision_cap(CUBE, 2, 97, "subdivide_first")
    assert exc.value.field == "subdivide_first" and "98 vertices" in exc.value.message
