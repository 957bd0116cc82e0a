"""Mesh statistics on shapes whose answers are known."""

from __future__ import annotations

import numpy as np
import pytest

from recipes.measure import mesh_stats
from recipes.mesh import MeshArrays

CUBE_V = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
# Outward-facing quads of the unit cube (vertex index = 4x + 2y + z).
CUBE_F = np.array(
    [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
)


def test_unit_cube() -> None:
    s = mesh_stats(MeshArrays.from_faces(CUBE_V, CUBE_F))
    assert (s["vertices"], s["edges"], s["faces"], s["triangles"]) == (8, 12, 6, 12)
    assert s["area"] == pytest.approx(6.0) and s["volume"] == pytest.approx(1.0)
    assert s["watertight"] and s["is_manifold"] and s["closed_shells"] == 1 and s["parts"] == 1


def test_inverted_cube_has_negative_volume() -> None:
    s = mesh_stats(MeshArrays.from_faces(CUBE_V, CUBE_F[:, ::-1]))
    assert s["volume"] == pytest.approx(-1.0)


def test_open_box_reports_boundary_and_no_volume() -> None:
    s = mesh_stats(MeshArrays.from_faces(CUBE_V, CUBE_F[:5]))
    assert s["boundary_edges"] == 4 and not s["watertight"] and s["volume"] is None


def test_flipped_face_is_inconsistent() -> None:
    f = CUBE_F.copy()
    f[0] = f[0][::-1]
    s = mesh_stats(MeshArrays.from_faces(CUBE_V, f))
    assert s["inconsistent_edges"] == 4 and not s["is_manifold"]


def test_three_faces_on_one_edge_is_non_manifold() -> None:
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], float)
    s = mesh_stats(MeshArrays.from_faces(v, np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])))
    assert s["non_manifold_edges"] == 1


def test_bowtie_vertex_is_non_manifold() -> None:
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], float)
    s = mesh_stats(MeshArrays.from_faces(v, np.array([[0, 1, 2], [0, 3, 4]])))
    assert s["non_manifold_vertices"] == 1 and s["non_manifold_edges"] == 0 and s["parts"] == 1


def test_two_cubes_are_two_closed_shells_and_volumes_add() -> None:
    a = MeshArrays.from_faces(CUBE_V, CUBE_F)
    b = MeshArrays.from_faces(CUBE_V + 5, CUBE_F)
    s = mesh_stats(MeshArrays.concatenate([a, b]))
    assert s["parts"] == 2 and s["closed_shells"] == 2 and s["volume"] == pytest.approx(2.0)


def test_wire_edges_and_loose_vertices() -> None:
    m = MeshArrays(vertices=np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]]), edges=np.array([[0, 1]]))
    s = mesh_stats(m)
    assert s["wire_edges"] == 1 and s["loose_vertices"] == 1 and s["faces"] == 0
    assert not s["watertight"]


def test_degenerate_face_is_counted() -> None:
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], float)
    s = mesh_stats(MeshArrays.from_faces(v, np.array([[0, 1, 2], [0, 1, 3]])))
    assert s["degenerate_faces"] == 1
