from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull, cKDTree

from recipes.errors import InvalidInput
from recipes.measure import mesh_stats
from recipes.voronoi import cell_volumes, voronoi_cells, voronoi_edges

BOX = ((0.0, 0.0, 0.0), (2.0, 1.0, 1.5))


def _seeds(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.random((n, 3)) * np.array(BOX[1]) * 0.98 + 0.01


def _cells(mesh):
    """Per cell: (vertex array, triangle array local to it)."""
    tris = mesh.corner_verts.reshape(-1, 3)
    out = {}
    for c in np.unique(mesh.material_indices):
        t = tris[mesh.material_indices == c]
        used = np.unique(t)
        remap = np.full(len(mesh.vertices), -1)
        remap[used] = np.arange(len(used))
        out[int(c)] = (mesh.vertices[used].astype(float), remap[t])
    return out


def test_cells_are_closed_convex_and_fill_the_box():
    seeds = _seeds(120)
    mesh = voronoi_cells(seeds, box=BOX)
    s = mesh_stats(mesh)
    # Closed: every edge shared by exactly two faces, consistently oriented, 120 shells.
    assert s["boundary_edges"] == 0 and s["non_manifold_edges"] == 0
    assert s["inconsistent_edges"] == 0 and s["closed_shells"] == 120
    vol = cell_volumes(mesh, 120)
    assert (vol > 0).all()  # outward normals
    assert vol.sum() == pytest.approx(2.0 * 1.0 * 1.5, rel=1e-6)
    for c, (v, t) in _cells(mesh).items():
        # Convex: the cell's volume equals the volume of its corners' convex hull (a
        # non-convex closed surface encloses strictly less), and every corner lies on the
        # inner side of the face planes, up to float32 rounding on short edges.
        assert vol[c] == pytest.approx(ConvexHull(v).volume, rel=1e-6)
        n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        side = np.einsum("fk,fvk->fv", n, v[None, :, :] - v[t[:, 0]][:, None, :])
        assert side.max() < 1e-4


def test_cell_corners_are_nearest_to_their_own_seed():
    seeds = _seeds(60, seed=1)
    mesh = voronoi_cells(seeds, box=BOX)
    v = mesh.vertices.astype(float)
    owner = np.zeros(len(v), int)
    tris = mesh.corner_verts.reshape(-1, 3)
    owner[tris.ravel()] = np.repeat(mesh.material_indices, 3)
    d_own = np.linalg.norm(v - seeds[owner], axis=1)
    d_near, _ = cKDTree(seeds).query(v)
    assert (d_own <= d_near + 1e-5).all()


def test_gap_and_shrink():
    seeds = _seeds(40, seed=2)
    full = cell_volumes(voronoi_cells(seeds, box=BOX), 40)
    shrunk = cell_volumes(voronoi_cells(seeds, box=BOX, shrink=0.2), 40)
    assert np.allclose(shrunk, full * 0.8**3, rtol=1e-5)
    gap = 0.05
    mesh = voronoi_cells(seeds, box=BOX, gap=gap)
    v = mesh.vertices.astype(float)
    tris = mesh.corner_verts.reshape(-1, 3)
    owner = np.zeros(len(v), int)
    owner[tris.ravel()] = np.repeat(mesh.material_indices, 3)
    # Every corner of cell i is at least gap/2 inside each bisector plane with any seed j.
    pi = seeds[owner][:, None, :]
    pj = seeds[None, :, :]
    u = pj - pi
    norm = np.linalg.norm(u, axis=2)
    norm[norm == 0] = np.inf
    signed = np.einsum("vjk,vjk->vj", u, v[:, None, :] - 0.5 * (pi + pj)) / norm
    signed[np.arange(len(v)), owner] = -np.inf
    assert signed.max() <= -gap / 2 + 1e-5
    assert mesh_stats(mesh)["closed_shells"] == len(np.unique(mesh.material_indices))


def test_sphere_clip_contains_the_sphere_and_is_close_to_it():
    rng = np.random.default_rng(3)
    d = rng.normal(size=(80, 3))
    seeds = d / np.linalg.norm(d, axis=1, keepdims=True) * rng.random((80, 1)) ** (1 / 3) * 0.95
    mesh = voronoi_cells(seeds, sphere=((0, 0, 0), 1.0), sphere_planes=256)
    vol = cell_volumes(mesh, 80).sum()
    sphere = 4 / 3 * np.pi
    assert sphere < vol < sphere * 1.02
    assert mesh_stats(mesh)["closed_shells"] == 80


def test_bad_input():
    seeds = _seeds(10)
    with pytest.raises(InvalidInput) as e:
        voronoi_cells(np.vstack([seeds, [[5.0, 0.5, 0.5]]]), box=BOX)
    assert e.value.field == "seeds[10]"
    with pytest.raises(InvalidInput) as e:
        voronoi_cells(np.vstack([seeds, seeds[:1]]), box=BOX)
    assert e.value.field.startswith("seeds[")
    with pytest.raises(InvalidInput) as e:
        voronoi_cells(seeds, box=BOX, shrink=1.0)
    assert e.value.field == "shrink"
    with pytest.raises(InvalidInput) as e:
        voronoi_cells(_seeds(50), max_cells=20)
    assert e.value.field == "seeds"


@pytest.mark.parametrize("dims", [2, 3])
def test_ridge_edges_are_equidistant_from_their_nearest_seeds(dims):
    rng = np.random.default_rng(10 + dims)
    seeds = rng.random((150, dims))
    lo, hi = np.full(dims, 0.2), np.full(dims, 0.8)
    g = voronoi_edges(seeds, bounds=(lo, hi))
    nodes = g.nodes[:, :dims]
    assert (nodes >= lo - 1e-9).all() and (nodes <= hi + 1e-9).all()
    # Any point of a Voronoi edge is equidistant from its `dims` nearest seeds (2 in 2D,
    # 3 in 3D): check the edges' midpoints.
    mid = 0.5 * (nodes[g.edges[:, 0]] + nodes[g.edges[:, 1]])
    d, _ = cKDTree(seeds).query(mid, k=dims)
    assert np.allclose(d[:, 0], d[:, -1], rtol=1e-7, atol=1e-9)
    assert g.n_edges > 100
