"""Voronoi cells with a gap: one closed cell per seed whenever its shrunk cell is not empty.

Independent answers: Monte Carlo membership by brute force over every seed (a point is in the
shrunk cell of seed i when it is inside the clip and at least gap/2 on i's side of the
bisector plane with every other seed), the cells without a gap, and vertex-set distances.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull, cKDTree
from scipy.spatial.distance import cdist

from recipes import scatter
from recipes.measure import mesh_stats
from recipes.voronoi import fibonacci_directions, voronoi_cell_solids

GAP = 0.02


def _ball_seeds() -> tuple[np.ndarray, np.ndarray, float]:
    """The issue's case: 300 seeds in the unit ball (seed 7), two of them 0.0148 m apart;
    the clip sphere is connect_points' default (centroid, 1.05 x the farthest seed)."""
    pts = scatter.in_ellipsoid(300, np.zeros(3), 1.0, 7)
    c = pts.mean(axis=0)
    return pts, c, 1.05 * float(np.linalg.norm(pts - c, axis=1).max())


def _in_shrunk_cell(x: np.ndarray, seeds: np.ndarray, i: int, gap: float) -> np.ndarray:
    """(m,) bool: x (m, 3) at least gap/2 on seed i's side of its bisector with every seed."""
    others = np.delete(seeds, i, axis=0)
    dj = cdist(x, others, "sqeuclidean")
    di = ((x - seeds[i]) ** 2).sum(axis=1)[:, None]
    dist = (dj - di) / (2.0 * np.linalg.norm(others - seeds[i], axis=1))
    return (dist >= gap / 2).all(axis=1)


def _cell_vertices(cells, i: int) -> np.ndarray:
    return cells.vertices[np.unique(cells.triangles[cells.cell == i])]


def _in_clip_sphere(x: np.ndarray, c: np.ndarray, r: float, planes: int = 128) -> np.ndarray:
    d = fibonacci_directions(planes)
    return (x @ d.T - d @ c - r <= 0).all(axis=1)


def test_the_300_seed_ball_gives_300_closed_convex_cells() -> None:
    pts, c, r = _ball_seeds()
    d, _ = cKDTree(pts).query(pts, k=2)
    close = np.flatnonzero(d[:, 1] < GAP)  # seeds nearer a neighbour than the gap
    assert len(close) == 2 and d[close[0], 1] == pytest.approx(0.0148, abs=1e-4)
    cells = voronoi_cell_solids(pts, sphere=(c, r), gap=GAP)
    assert len(cells.dropped) == 0 and set(np.unique(cells.cell)) == set(range(300))
    s = mesh_stats(cells.mesh())
    assert s["boundary_edges"] == 0 and s["non_manifold_edges"] == 0
    assert s["inconsistent_edges"] == 0 and s["closed_shells"] == 300
    vol = cells.volumes(300)
    assert (vol > 0).all()
    for i in range(300):  # convex: the volume of its corners' hull
        assert vol[i] == pytest.approx(ConvexHull(_cell_vertices(cells, i)).volume, rel=1e-9)
    # The close pair's cells (the seeds lie outside them): ~0.0038 m^3 each, checked by
    # Monte Carlo membership in each cell's bounding box.
    rng = np.random.default_rng(0)
    for i in close:
        v = _cell_vertices(cells, i)
        lo, hi = v.min(axis=0), v.max(axis=0)
        x = rng.uniform(lo, hi, (40_000, 3))
        inside = _in_shrunk_cell(x, pts, i, GAP) & _in_clip_sphere(x, c, r)
        frac = inside.mean()
        estimate = frac * np.prod(hi - lo)
        sigma = np.sqrt(frac * (1 - frac) / len(x)) * np.prod(hi - lo)
        assert vol[i] == pytest.approx(estimate, abs=4 * sigma)
        assert vol[i] == pytest.approx(0.0038, rel=0.05)


def test_shrunk_cells_lie_in_their_cells_with_the_gap_between_neighbours() -> None:
    pts, c, r = _ball_seeds()
    full = voronoi_cell_solids(pts, sphere=(c, r))
    cells = voronoi_cell_solids(pts, sphere=(c, r), gap=GAP)
    for i in range(300):
        v = _cell_vertices(cells, i)
        eq = ConvexHull(_cell_vertices(full, i)).equations
        assert (v @ eq[:, :3].T + eq[:, 3]).max() <= 1e-12  # inside the unshrunk cell
        # Every corner at least gap/2 inside the bisector plane with every other seed.
        assert _in_shrunk_cell(v, pts, i, GAP * (1 - 1e-9)).all()
    # Adjacent cells (sharing a face without the gap): their shrunk cells' corners >= gap apart.
    owner = np.repeat(full.cell, 3)
    corner = full.triangles.ravel()
    key = np.round(full.vertices[corner], 9)
    _, inv = np.unique(key, axis=0, return_inverse=True)
    pairs = set()
    for g in np.unique(inv):
        own = np.unique(owner[inv == g])
        pairs |= {(int(a), int(b)) for a in own for b in own if a < b}
    assert len(pairs) > 1000
    gaps = [cdist(_cell_vertices(cells, a), _cell_vertices(cells, b)).min() for a, b in pairs]
    assert min(gaps) >= GAP - 1e-12


def test_volumes_fill_the_clip_without_gap_and_match_monte_carlo_with_it() -> None:
    rng = np.random.default_rng(4)
    lo, hi = np.zeros(3), np.array([2.0, 1.0, 1.5])
    pts = rng.uniform(lo + 0.01, hi - 0.01, (120, 3))
    cells = voronoi_cell_solids(pts, box=(lo, hi))
    assert cells.volumes(120).sum() == pytest.approx(3.0, rel=1e-9)  # float64 corners
    gap = 0.04
    vol = voronoi_cell_solids(pts, box=(lo, hi), gap=gap).volumes(120)
    x = rng.uniform(lo, hi, (200_000, 3))
    owner = cKDTree(pts).query(x)[1]
    inside = np.zeros(len(x), bool)
    for i in range(120):
        sel = owner == i
        inside[sel] = _in_shrunk_cell(x[sel], pts, i, gap)
    frac = inside.mean()
    sigma = 3.0 * np.sqrt(frac * (1 - frac) / len(x))
    assert vol.sum() == pytest.approx(3.0 * frac, abs=4 * sigma)
    assert vol.sum() < 3.0 * (1 - 0.1)  # the gaps remove a visible share


def boxed_pair() -> np.ndarray:
    """(72, 3) seeds in the unit box: a 4^3 grid, then a pair 0.01 m apart (seeds 64, 65)
    boxed in by six seeds 0.02 m from its midpoint m: with gap 0.03 the pair's cells are
    empty (seed 64's lies above z = m - 0.0125 + 0.015 and below z = m - 0.015)."""
    axis = np.linspace(0.1, 0.9, 4)
    grid = np.stack(np.meshgrid(axis, axis, axis), -1).reshape(-1, 3)
    m = np.full(3, 0.5)
    pair = m + np.array([[0, 0, -0.005], [0, 0, 0.005]])
    ring = m + 0.02 * np.vstack([np.eye(3), -np.eye(3)])
    return np.vstack([grid, pair, ring])


def test_a_seed_pair_whose_shrunk_cells_are_empty_is_dropped() -> None:
    pts = boxed_pair()
    n, m = len(pts), np.full(3, 0.5)
    cells = voronoi_cell_solids(pts, box=((0, 0, 0), (1, 1, 1)), gap=0.03)
    assert cells.dropped.tolist() == [64, 65]
    assert set(np.unique(cells.cell)) == set(range(n)) - {64, 65}
    assert mesh_stats(cells.mesh())["closed_shells"] == n - 2
    # Independent: no point near the pair is in either seed's shrunk cell.
    x = np.random.default_rng(1).uniform(m - 0.03, m + 0.03, (50_000, 3))
    assert not _in_shrunk_cell(x, pts, 64, 0.03).any()
    assert not _in_shrunk_cell(x, pts, 65, 0.03).any()
