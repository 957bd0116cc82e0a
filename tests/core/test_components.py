"""recipes.components against hand-made meshes whose answers are known: boxes of given size."""

from __future__ import annotations

import numpy as np

from recipes.components import (
    cavity_topology,
    component_volumes,
    drop_slivers,
    face_components,
    keep_faces,
    outer_shell,
    part_volume,
    reversed_faces,
    solid_pieces,
)
from recipes.mesh import MeshArrays

# Outward quads of a box whose vertex i has bits (x, y, z) = (i & 1, i >> 1 & 1, i >> 2 & 1).
BOX_F = np.array(
    [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
)


def box(lo, hi, inward: bool = False) -> MeshArrays:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    V = np.array([[(lo, hi)[i & 1][0], (lo, hi)[i >> 1 & 1][1], (lo, hi)[i >> 2 & 1][2]]
                  for i in range(8)])  # fmt: skip
    F = BOX_F[:, ::-1] if inward else BOX_F
    return MeshArrays.from_faces(V, F)


def test_two_disjoint_boxes_are_two_components_with_their_volumes():
    a = box((0, 0, 0), (1, 2, 3))  # 6 m^3
    b = box((5, 0, 0), (5.5, 0.5, 0.5))  # 0.125 m^3
    m = MeshArrays.concatenate([a, b])
    comp, n = face_components(m)
    assert n == 2
    assert (comp[:6] == comp[0]).all() and (comp[6:] == comp[6]).all() and comp[0] != comp[6]
    vol = component_volumes(m, comp, n)
    assert abs(vol[comp[0]] - 6.0) < 1e-9
    assert abs(vol[comp[6]] - 0.125) < 1e-9
    assert abs(part_volume(m) - 6.125) < 1e-9
    assert solid_pieces(m) == (2, 0)


def test_boxes_sharing_a_vertex_are_one_component():
    a = box((0, 0, 0), (1, 1, 1))
    b = box((1, 1, 1), (2, 2, 2))
    m = MeshArrays.concatenate([a, b])
    # Weld b's corner (1, 1, 1), its vertex 0 (index 8), onto a's vertex 7.
    cv = m.corner_verts.copy()
    cv[cv == 8] = 7
    m.corner_verts = cv
    comp, n = face_components(m)
    assert n == 1 and (comp == 0).all()


def test_an_inward_box_has_negative_volume_and_is_a_void():
    shell = MeshArrays.concatenate([box((0, 0, 0), (4, 4, 4)), box((1, 1, 1), (2, 2, 2), True)])
    comp, n = face_components(shell)
    vol = np.sort(component_volumes(shell, comp, n))
    assert np.allclose(vol, [-1.0, 64.0])
    assert solid_pieces(shell) == (1, 1)
    assert abs(part_volume(shell) - 63.0) < 1e-9


def test_keep_faces_renumbers_vertices_and_keeps_materials():
    m = MeshArrays.concatenate([box((0, 0, 0), (1, 1, 1)), box((3, 0, 0), (4, 1, 1))])
    m.material_indices = np.r_[np.zeros(6), np.ones(6)].astype(np.int32)
    keep = np.zeros(12, bool)
    keep[6:] = True
    out = keep_faces(m, keep)
    assert out.n_vertices == 8 and out.n_faces == 6
    assert out.vertices[:, 0].min() == 3.0
    assert (out.material_indices == 1).all()
    assert keep_faces(m, keep, materials=False).material_indices is None
    assert abs(part_volume(out) - 1.0) < 1e-9


def test_reversed_faces_flips_the_volume():
    b = box((0, 0, 0), (1, 2, 1))
    assert abs(part_volume(reversed_faces(b)) + 2.0) < 1e-9


def test_outer_shell_is_the_largest_and_faces_outward():
    big_inward = box((0, 0, 0), (3, 3, 3), inward=True)
    small = box((10, 0, 0), (11, 1, 1))
    shell = outer_shell(MeshArrays.concatenate([small, big_inward]))
    assert shell is not None and shell.n_vertices == 8 and shell.n_faces == 6
    assert abs(part_volume(shell) - 27.0) < 1e-9
    assert shell.vertices[:, 0].max() == 3.0
    # A flat "surface" (a single quad) encloses nothing.
    flat = MeshArrays.from_faces(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]]),
                                 np.array([[0, 1, 2, 3]]))  # fmt: skip
    assert outer_shell(flat) is None


def test_drop_slivers_removes_only_the_tiny_piece():
    big = box((0, 0, 0), (1, 1, 1))
    sliver = box((2, 0, 0), (2.001, 0.001, 0.001))  # 1e-9 m^3
    out, count = drop_slivers(MeshArrays.concatenate([big, sliver]), 1e-6)
    assert count == 1 and out is not None and out.n_faces == 6
    assert abs(part_volume(out) - 1.0) < 1e-9
    assert drop_slivers(big, 1e-6) == (None, 0)  # nothing tiny
    assert drop_slivers(sliver, 1e-6) == (None, 0)  # everything tiny: kept as it is


def test_cavity_topology_enclosed_opened_and_merged():
    outer = box((0, 0, 0), (4, 4, 4))
    wall = box((1, 1, 1), (2, 2, 2), inward=True)
    m = MeshArrays.concatenate([outer, wall])
    ids = np.r_[np.zeros(6), np.full(6, 1)].astype(np.int32)
    t = cavity_topology(m, ids, 1, True)
    assert t == {"enclosed": True, "opens_outside": False, "merged_with": [], "wall_shells": 1}
    # Cavity 2's faces on the outer surface (it broke through), cavity 1 there too: merged.
    ids2 = np.r_[np.full(3, 2), np.full(3, 1), np.full(6, 1)].astype(np.int32)
    t2 = cavity_topology(m, ids2, 2, True)
    assert t2["opens_outside"] is True and t2["enclosed"] is False
    assert t2["merged_with"] == [1] and t2["wall_shells"] == 1
    assert cavity_topology(m, ids, 1, False)["opens_outside"] is None
    assert cavity_topology(m, ids, 7, True)["wall_shells"] == 0
