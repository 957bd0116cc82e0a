"""mesh_stats on positions: what a file reader sees (vertices merged by position).

A mesh whose topology is closed but which holds two distinct vertices at one point, or a
zero-area face, is not watertight: an STL reader merges the two and finds a non-manifold
point. Each case is built by hand with a known answer.
"""

from __future__ import annotations

import numpy as np

from recipes.measure import coincident_vertices, mesh_stats
from recipes.mesh import MeshArrays

CUBE_V = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
CUBE_F = np.array(
    [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
)


def cube(offset: float = 0.0) -> MeshArrays:
    return MeshArrays.from_faces(CUBE_V + offset, CUBE_F)


def test_two_cubes_touching_at_a_corner_are_not_watertight() -> None:
    # Each cube is closed on its own (by index); together, corner (1,1,1) of one is corner
    # (1,1,1) of the other: merged by position, a bowtie vertex.
    s = mesh_stats(MeshArrays.concatenate([cube(0.0), cube(1.0)]))
    assert s["coincident_vertices"] == 1
    assert s["boundary_edges"] == 0 and s["non_manifold_edges"] == 0  # the topology is closed
    assert not s["watertight"] and not s["is_manifold"]
    assert s["parts"] == 2 and s["closed_shells"] == 2  # each piece is itself closed
    assert s["volume"] == 2.0  # the topology's volume is still defined


def test_a_duplicated_vertex_inside_one_shell_is_counted_and_not_watertight() -> None:
    # The +x face uses a twin of vertex 7 (index 8, the same position): by index the cube is
    # open along the twin's two edges; by position it is closed: either way, not watertight.
    v = np.vstack([CUBE_V, CUBE_V[7]])
    f = CUBE_F.copy()
    f[1] = [4, 6, 8, 5]
    s = mesh_stats(MeshArrays.from_faces(v, f))
    assert s["coincident_vertices"] == 1 and not s["watertight"] and s["closed_shells"] == 0


def test_a_cube_with_no_twins_stays_watertight_and_counts_zero() -> None:
    s = mesh_stats(cube())
    assert s["coincident_vertices"] == 0 and s["degenerate_faces"] == 0 and s["watertight"]


def test_a_zero_area_face_makes_a_closed_topology_not_watertight() -> None:
    # Edge 0-4 of the cube split at its midpoint 8: the bottom face becomes the pentagon
    # (0, 2, 6, 4, 8) (planar, positive area) and the front face the triangle (0, 8, 1) and
    # the quad (8, 4, 5, 1): closed, every face of positive area, watertight.
    v = np.vstack([CUBE_V, [[0.5, 0.0, 0.0]]])
    split = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 8, 1], [8, 4, 5, 1], [2, 3, 7, 6],
             [0, 2, 6, 4, 8], [1, 5, 7, 3]]  # fmt: skip
    s0 = mesh_stats(_polys(v, split))
    assert s0["watertight"] and s0["degenerate_faces"] == 0 and s0["boundary_edges"] == 0
    # The front face kept whole and the sliver triangle (0, 8, 4), of zero area, closing the
    # pentagon's split edge: the topology is closed, but one face has no area (no normal).
    sliver = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4, 8],
              [1, 5, 7, 3], [0, 8, 4]]  # fmt: skip
    s = mesh_stats(_polys(v, sliver))
    assert s["boundary_edges"] == 0 and s["non_manifold_edges"] == 0
    assert s["inconsistent_edges"] == 0 and s["degenerate_faces"] == 1
    assert not s["watertight"] and s["closed_shells"] == 0


def _polys(v: np.ndarray, faces: list[list[int]]) -> MeshArrays:
    sizes = np.array([len(f) for f in faces])
    return MeshArrays(
        vertices=v,
        corner_verts=np.concatenate([np.array(f) for f in faces]),
        face_starts=np.concatenate([[0], np.cumsum(sizes)[:-1]]),
        face_sizes=sizes,
    )


def test_coincidence_is_float32_equality_and_ignores_the_sign_of_zero() -> None:
    v = np.array([[0.0, 0.0, 0.0], [-0.0, 0.0, -0.0], [0.1, 0.2, 0.3], [0.1, 0.2, 0.3 + 1e-12]])
    mask, count = coincident_vertices(v)
    # 0 and -0 are one point; 0.3 and 0.3 + 1e-12 are one float32 (what Blender and STL hold).
    assert mask.tolist() == [True, True, True, True] and count == 2
    far = np.array([[0.1, 0.2, 0.3], [0.1, 0.2, np.nextafter(np.float32(0.3), np.float32(1))]])
    assert coincident_vertices(far)[1] == 0  # one float32 step apart: two points
    nan = np.array([[np.nan, 0, 0], [np.nan, 0, 0]])
    assert coincident_vertices(nan)[1] == 0


def test_coincidence_matches_a_brute_force_scan_and_groups_restrict_it() -> None:
    rng = np.random.default_rng(5)
    v = rng.integers(0, 4, size=(400, 3)).astype(float)  # many repeats on a small grid
    mask, count = coincident_vertices(v)
    rows, counts = np.unique(v, axis=0, return_counts=True)
    assert count == len(v) - len(rows)
    inv = np.unique(v, axis=0, return_inverse=True)[1].ravel()
    assert (mask == (counts[inv] > 1)).all()
    group = rng.integers(0, 3, size=len(v))
    gmask, gcount = coincident_vertices(v, group)
    keyed = np.c_[v, group]
    grows, ginv, gcounts = np.unique(keyed, axis=0, return_inverse=True, return_counts=True)
    assert gcount == len(v) - len(grows) and (gmask == (gcounts[ginv.ravel()] > 1)).all()
