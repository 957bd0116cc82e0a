"""Delaunay triangulations and convex hulls of point clouds (catalogue Sez. 12.2).

The technique: server/catalogue/techniques/delaunay.toml.

Delaunay (1934): no point lies inside the circumscribed circle (2D) / sphere (3D) of any
simplex; among triangulations it maximizes the smallest angle. Computed by Qhull (Barber,
Dobkin & Huhdanpaa, "The Quickhull algorithm for convex hulls", ACM TOMS 22(4), 1996) through
scipy.spatial.Delaunay / ConvexHull, O(n log n) expected.

- ``delaunay_2d``: the terrain / scan case — points projected on a plane (XY by default, or
  the plane normal to a given vector), triangulated there, heights kept; every triangle
  wound counter-clockwise seen from the normal's side, so face normals point "up".
- ``delaunay_3d_edges``: the tetrahedralization's unique edges as a Graph.
- ``convex_hull``: the outer hull as a closed triangle mesh with outward normals.

Coincident points: Qhull keeps only one of a group of (numerically) coincident points in the
triangulation; the others stay as unused vertices (their indices still match the input).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, Delaunay, QhullError, cKDTree

from . import checks
from .errors import InvalidInput, LimitExceeded
from .graph import Graph, dedupe_edges
from .mesh import MeshArrays
from .sets import unique

#: Most points for a 2D triangulation / hull.
MAX_POINTS_2D = 2_000_000
#: Most points for a 3D tetrahedralization (Qhull needs ~2-4 KB per point in 3D).
MAX_POINTS_3D = 1_000_000


def plane_basis(normal: Any = None, field: str = "normal") -> np.ndarray:
    """(3, 3) rows u, v, n: an orthonormal right-handed basis with u x v = n (unit normal).

    normal: (3,) vector, not zero; None means +Z (u = +X, v = +Y).
    """
    if normal is None:
        return np.eye(3)
    n = np.asarray(normal, dtype=np.float64).reshape(-1)
    if n.shape != (3,) or not np.isfinite(n).all() or np.linalg.norm(n) < 1e-12:
        raise InvalidInput(field, "must be a non-zero 3D vector")
    n = n / np.linalg.norm(n)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = helper - np.dot(helper, n) * n
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    return np.stack([u, v, n])


def triangulate_2d(points: Any, normal: Any = None) -> np.ndarray:
    """Delaunay triangles (t, 3) int64 of points (n, 3) projected on the plane normal to
    `normal` (default +Z), each wound counter-clockwise seen from +normal."""
    pts = checks.points(points, "points", min_count=3)
    if len(pts) > MAX_POINTS_2D:
        raise LimitExceeded("points", f"has {len(pts):,} points, at most {MAX_POINTS_2D:,} allowed")
    basis = plane_basis(normal)
    uv = pts @ basis[:2].T
    try:
        tri = Delaunay(uv)
    except QhullError:
        raise InvalidInput(
            "points", "are collinear (or coincident) once projected on the plane: no triangle"
        ) from None
    simp = tri.simplices.astype(np.int64)
    a, b, c = uv[simp[:, 0]], uv[simp[:, 1]], uv[simp[:, 2]]
    area2 = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    flip = area2 < 0
    simp[flip] = simp[flip][:, [0, 2, 1]]
    return simp


def delaunay_2d(points: Any, normal: Any = None) -> MeshArrays:
    """Triangle mesh of a height field / scan: 2D Delaunay in the plane normal to `normal`.

    points: (n, 3) model units, 3 <= n <= 2,000,000, not all collinear in the projection.
    normal: (3,) the "up" direction (default +Z = triangulate on XY, keep Z as height).
    Returns MeshArrays: vertex i = points[i] (float32), triangles facing +normal.
    """
    tris = triangulate_2d(points, normal)
    pts = np.asarray(points, dtype=np.float64)
    return MeshArrays.from_faces(pts, tris)


def _delaunay_nd(pts: np.ndarray, field: str) -> Delaunay:
    try:
        return Delaunay(pts)
    except QhullError:
        raise InvalidInput(
            field,
            f"are degenerate for a {pts.shape[1]}D triangulation (all on a "
            f"{'line' if pts.shape[1] == 2 else 'plane or line'}, or coincident)",
        ) from None


def delaunay_3d_edges(points: Any) -> Graph:
    """Unique edges of the 3D Delaunay tetrahedralization of points (n, 3), 5 <= n <= 1M.

    Refuses coplanar input (InvalidInput on "points"; use delaunay_2d for a flat cloud).
    Returns Graph(nodes = points, edges (e, 2) int64, i < j), deduplicated with a 1-D key.
    """
    pts = checks.points(points, "points", min_count=5)
    if len(pts) > MAX_POINTS_3D:
        raise LimitExceeded("points", f"has {len(pts):,} points, at most {MAX_POINTS_3D:,} allowed")
    tri = _delaunay_nd(pts, "points")
    return Graph(nodes=pts, edges=triangulation_edges(tri))


def triangulation_edges(tri: Delaunay) -> np.ndarray:
    """Unique edges (e, 2) int64 (i < j, sorted) of a scipy Delaunay triangulation: the
    simplices' vertex pairs deduplicated by 1-D key (measured faster than scipy's
    ``vertex_neighbor_vertices`` on a first call: 0.23 s vs 0.45 s for 100k points in 3D)."""
    return simplex_edges(tri.simplices, int(tri.points.shape[0]))


def simplex_edges(simplices: np.ndarray, n_nodes: int) -> np.ndarray:
    """Unique undirected edges (e, 2) of simplices (s, k): all k(k-1)/2 vertex pairs."""
    s = np.asarray(simplices, dtype=np.int64)
    k = s.shape[1]
    ii, jj = np.triu_indices(k, 1)
    e = np.stack([s[:, ii].ravel(), s[:, jj].ravel()], axis=1)
    return dedupe_edges(e, n_nodes)


def convex_hull(points: Any) -> MeshArrays:
    """The convex hull of points (n, 3) as a closed triangle mesh with outward normals.

    points: 4 <= n <= 2,000,000, not all coplanar. Only hull vertices are kept (renumbered in
    increasing input order); coplanar facets come as several triangles.
    Returns MeshArrays (a closed manifold: every edge shared by two triangles).
    """
    pts = checks.points(points, "points", min_count=4)
    if len(pts) > MAX_POINTS_2D:
        raise LimitExceeded("points", f"has {len(pts):,} points, at most {MAX_POINTS_2D:,} allowed")
    try:
        hull = ConvexHull(pts)
    except QhullError:
        raise InvalidInput("points", "are coplanar, collinear or coincident: no 3D hull") from None
    verts, tris = hull_triangles(pts, hull)
    return MeshArrays.from_faces(verts, tris)


def hull_triangles(pts: np.ndarray, hull: ConvexHull) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (h, 3), triangles (t, 3)) of a scipy ConvexHull, outward wound, compacted."""
    simp = hull.simplices.astype(np.int64)
    a, b, c = pts[simp[:, 0]], pts[simp[:, 1]], pts[simp[:, 2]]
    normal = np.cross(b - a, c - a)
    flip = np.einsum("ij,ij->i", normal, hull.equations[:, :3]) < 0
    simp[flip] = simp[flip][:, [0, 2, 1]]
    used = unique(simp)
    remap = np.full(len(pts), -1, np.int64)
    remap[used] = np.arange(len(used))
    return pts[used], remap[simp]


def delaunay_graph_edges(pts: np.ndarray) -> np.ndarray:
    """Delaunay edges (e, 2) int64 of distinct points (u, d), in their own affine dimension.

    Full rank: the d-dimensional Delaunay. Points on a line: the chain of them sorted along
    it; on a plane in 3D: the 2D Delaunay in that plane (principal axes by SVD); fewer points
    than a simplex: all pairs. Points Qhull merges as numerically coincident are joined to
    their nearest point. The result contains every Euclidean MST (and, for the full-rank or
    planar case, every Voronoi neighbour pair) of the points.
    """
    u = len(pts)
    if u == 1:
        return np.zeros((0, 2), np.int64)
    if u == 2:
        return np.array([[0, 1]], np.int64)
    centred = pts - pts.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred, full_matrices=False)
    scale = max(float(sv[0]), 1e-300)
    rank = int((sv > 1e-10 * scale).sum())
    if rank <= 1:
        # On a line: the EMST is the chain of the points sorted along it.
        order = np.argsort(centred @ vt[0], kind="stable")
        return np.stack([order[:-1], order[1:]], axis=1)
    proj = centred @ vt[:rank].T
    if rank + 1 > u:  # fewer points than a simplex needs (e.g. 3 points in 3D): all pairs
        ii, jj = np.triu_indices(u, 1)
        return np.stack([ii, jj], axis=1)
    try:
        tri = Delaunay(proj)
    except QhullError:
        tri = Delaunay(proj, qhull_options="QJ")  # joggled: still a superset in practice
    edges = triangulation_edges(tri)
    # Points Qhull merged as coincident: hang each on its nearest other point.
    in_tri = np.zeros(u, bool)
    in_tri[tri.simplices.ravel()] = True
    lost = np.flatnonzero(~in_tri)
    if len(lost):
        kd = cKDTree(proj)
        _, nb = kd.query(proj[lost], k=2)
        other = np.where(nb[:, 0] == lost, nb[:, 1], nb[:, 0])
        edges = np.concatenate([edges, np.stack([lost, other], axis=1)])
    return edges
