"""Voronoi diagrams (catalogue Sez. 12.3: server/catalogue/techniques/voronoi.toml): cell edges as a graph, and clipped 3D cell solids.

The Voronoi cell of seed p_i is every point nearer p_i than any other seed: the intersection
of the half-spaces bounded by the bisector planes of p_i and its Delaunay neighbours (the dual;
Delaunay 1934, computed with Qhull, Barber et al. 1996).

- ``voronoi_edges``: the finite ridges' edges (scipy.spatial.Voronoi), clipped to a box, as a
  Graph (2D or 3D). Unbounded ridges are left out, so outer cells stay open.
- ``voronoi_cells``: every cell clipped to a box or a sphere as a closed convex solid: for
  each cell, scipy.spatial.HalfspaceIntersection of its bisector half-spaces and the clip
  region's half-spaces (seed as the interior point), then ConvexHull of the corners gives
  outward triangles. A sphere is approximated by the circumscribed polyhedron of
  ``sphere_planes`` tangent planes at Fibonacci-sphere directions (so it contains the
  sphere; its volume exceeds the sphere's by about 3.2 / sphere_planes, measured: +5.1 % at
  64 planes, +2.5 % at 128, +1.2 % at 256, +0.6 % at 512).
  ``gap`` moves each bisector plane gap/2 toward its seed (a uniform gap of width gap between
  neighbours: foam, trabecular bone, scales): the shrunk cell is the intersection of the
  offset half-spaces, exact. Qhull needs a point inside it: the seed, or, where the seed is
  not well inside (a neighbour nearer than about gap, a seed near the clip's surface), the
  Chebyshev centre from a small LP (scipy.optimize.linprog, HiGHS, ~2 ms); the cell is empty
  exactly when the Chebyshev radius is <= 0 (a seed then has no cell: ``dropped``).
  ``shrink`` then scales each cell toward its seed. A Python loop runs over the cells (each a
  small Qhull call, ~0.3 ms); the count is capped.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError, Voronoi, cKDTree

from . import checks
from .delaunay import delaunay_graph_edges
from .errors import InvalidInput, LimitExceeded
from .graph import Graph, dedupe_edges
from .mesh import MeshArrays
from .meshops import signed_volumes
from .sets import unique

#: Most seeds for voronoi_edges (scipy Voronoi memory).
MAX_SEEDS_EDGES = 500_000
#: Most cells voronoi_cells builds (one Qhull call each).
MAX_CELLS = 20_000


def _seeds(value: Any, field: str, dims: tuple[int, ...], cap: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(field, f"must be a list of points ({exc})") from None
    d = arr.shape[1] if arr.ndim == 2 and arr.shape[1] in dims else dims[-1]
    pts = checks.points(arr, field, min_count=1, dims=d)
    if len(pts) > cap:
        raise LimitExceeded(field, f"has {len(pts):,} seeds, at most {cap:,} allowed")
    return pts


def _box(bounds: Any, field: str, dims: int) -> tuple[np.ndarray, np.ndarray]:
    b = np.asarray(bounds, dtype=np.float64)
    if b.shape != (2, dims) or not np.isfinite(b).all():
        raise InvalidInput(field, f"must be ((min x, y{', z' if dims == 3 else ''}), (max ...))")
    if not (b[1] > b[0]).all():
        raise InvalidInput(field, "max must exceed min on every axis")
    return b[0], b[1]


def voronoi_edges(seeds: Any, bounds: Any = None) -> Graph:
    """Edges of the bounded Voronoi ridges of seeds (n, 2) or (n, 3), clipped to a box.

    seeds:  2D or 3D points, distinct, 3 <= n <= 500,000 (n >= 5 in 3D), not degenerate.
    bounds: ((min x, y[, z]), (max x, y[, z])) clip box; default the seeds' bounding box.
            Segments crossing it are cut at its faces (new nodes there).
    Returns Graph(nodes (m, 3) float64 — 2D gets z = 0 —, edges (e, 2) int64, unique).
    """
    pts = _seeds(seeds, "seeds", (2, 3), MAX_SEEDS_EDGES)
    d = pts.shape[1]
    if len(pts) < d + 2:
        raise InvalidInput("seeds", f"needs at least {d + 2} seeds in {d}D, got {len(pts)}")
    lo, hi = (pts.min(axis=0), pts.max(axis=0)) if bounds is None else _box(bounds, "bounds", d)
    try:
        vor = Voronoi(pts)
    except QhullError:
        raise InvalidInput(
            "seeds", f"are degenerate in {d}D (on a line/plane, or repeated)"
        ) from None
    rv = vor.ridge_vertices
    if d == 2:
        seg = np.asarray(rv, dtype=np.int64).reshape(-1, 2)
    else:
        sizes = np.fromiter((len(r) for r in rv), dtype=np.int64, count=len(rv))
        flat = np.fromiter((v for r in rv for v in r), dtype=np.int64, count=int(sizes.sum()))
        starts = np.cumsum(sizes) - sizes
        nxt = np.arange(len(flat)) + 1
        ends = starts + sizes
        ridge_of = np.repeat(np.arange(len(rv)), sizes)
        nxt[nxt == ends[ridge_of]] = starts[ridge_of[nxt == ends[ridge_of]]]
        seg = np.stack([flat, flat[nxt]], axis=1)
    seg = seg[(seg >= 0).all(axis=1)]
    verts = vor.vertices
    seg = dedupe_edges(seg, len(verts))
    a, b = verts[seg[:, 0]], verts[seg[:, 1]]
    t0, t1, ok = _clip_segments(a, b, lo, hi)
    seg, a, b, t0, t1 = seg[ok], a[ok], b[ok], t0[ok], t1[ok]
    cut0, cut1 = t0 > 0.0, t1 < 1.0
    # Unclipped endpoints keep their Voronoi vertex; clipped ones become new nodes.
    new0 = a[cut0] + t0[cut0, None] * (b[cut0] - a[cut0])
    new1 = a[cut1] + t1[cut1, None] * (b[cut1] - a[cut1])
    nv = len(verts)
    e = seg.copy()
    e[cut0, 0] = nv + np.arange(cut0.sum())
    e[cut1, 1] = nv + cut0.sum() + np.arange(cut1.sum())
    nodes = np.concatenate([verts, new0, new1])
    used = unique(e)
    remap = np.full(len(nodes), -1, np.int64)
    remap[used] = np.arange(len(used))
    nodes = nodes[used]
    if d == 2:
        nodes = np.column_stack([nodes, np.zeros(len(nodes))])
    return Graph(nodes=nodes, edges=np.sort(remap[e], axis=1))


def _clip_segments(
    a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Liang-Barsky (1984) clip of segments a->b (m, d) to the box [lo, hi], vectorized.

    Returns (t0, t1, keep): the kept part is a + t (b - a) for t in [t0, t1]."""
    dv = b - a
    t0 = np.zeros(len(a))
    t1 = np.ones(len(a))
    keep = np.ones(len(a), bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for ax in range(a.shape[1]):
            for p, q in ((-dv[:, ax], a[:, ax] - lo[ax]), (dv[:, ax], hi[ax] - a[:, ax])):
                par = p == 0
                keep &= ~(par & (q < 0))
                r = q / p
                enter = (p < 0) & ~par
                leave = (p > 0) & ~par
                t0 = np.where(enter, np.maximum(t0, r), t0)
                t1 = np.where(leave, np.minimum(t1, r), t1)
    keep &= t0 < t1
    return t0, t1, keep


def fibonacci_directions(count: int) -> np.ndarray:
    """count unit vectors (count, 3) spread evenly on the sphere (golden-angle spiral)."""
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = i * np.pi * (3.0 - np.sqrt(5.0))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


@dataclass
class VoronoiCells:
    """Closed convex cells in float64: vertices (m, 3), triangles (t, 3) int64 with outward
    normals, cell (t,) int32 = the seed whose cell each triangle bounds, dropped (k,) int64 =
    the seeds the gap left without a cell (their shrunk cell is empty)."""

    vertices: np.ndarray
    triangles: np.ndarray
    cell: np.ndarray
    dropped: np.ndarray

    def mesh(self) -> MeshArrays:
        """One MeshArrays (float32 vertices), material_indices[f] = the cell's seed."""
        mesh = MeshArrays.from_faces(self.vertices, self.triangles)
        mesh.material_indices = self.cell.astype(np.int32)
        return mesh

    def volumes(self, n_cells: int) -> np.ndarray:
        """Volume (n_cells,) float64 of each seed's cell (0 for a dropped seed), units^3."""
        return signed_volumes(self.vertices, self.triangles, self.cell, n_cells)


def voronoi_cells(
    seeds: Any,
    box: Any = None,
    sphere: Any = None,
    gap: float = 0.0,
    shrink: float = 0.0,
    sphere_planes: int = 128,
    max_cells: int = MAX_CELLS,
) -> MeshArrays:
    """3D Voronoi cells of seeds, clipped to a box or a sphere, as closed convex solids.

    The arguments are voronoi_cell_solids'. Returns one MeshArrays: every cell a closed
    convex triangle mesh with outward normals; material_indices[f] = index of the seed whose
    cell face f bounds.
    """
    return voronoi_cell_solids(seeds, box, sphere, gap, shrink, sphere_planes, max_cells).mesh()


def voronoi_cell_solids(
    seeds: Any,
    box: Any = None,
    sphere: Any = None,
    gap: float = 0.0,
    shrink: float = 0.0,
    sphere_planes: int = 128,
    max_cells: int = MAX_CELLS,
) -> VoronoiCells:
    """3D Voronoi cells of seeds, clipped to a box or a sphere, as closed convex solids.

    seeds:         (n, 3) distinct points strictly inside the clip region, 1 <= n <= max_cells.
    box:           ((min x, y, z), (max x, y, z)); default (when sphere is None too) the
                   seeds' bounding box grown by 5 % of its largest side on every side.
    sphere:        ((cx, cy, cz), radius): clip to the circumscribed polyhedron of
                   sphere_planes (8..2000) tangent planes (see module notes).
    gap:           >= 0, width of the empty gap between neighbouring cells (model units):
                   every bisector plane of a cell moves gap/2 inward (the clip's planes stay).
                   A seed keeps its cell whenever that shrunk cell is not empty (its Chebyshev
                   radius exceeds 1e-9 of the clip's size), even when the seed itself lies
                   outside it (a neighbour nearer than gap); the others are ``dropped``.
    shrink:        in [0, 1): each cell's corners move toward its seed by this fraction
                   (toward the cell's Chebyshev centre when the gap left the seed outside).
    Returns VoronoiCells (float64; ``.mesh()`` is voronoi_cells' MeshArrays).
    """
    cap = checks.integer(max_cells, "max_cells", 1, 200_000)
    pts = _seeds(seeds, "seeds", (3,), cap)
    n = len(pts)
    g = checks.number(gap, "gap", lo=0.0)
    s = checks.number(shrink, "shrink", lo=0.0, hi=1.0, hi_open=True)
    if box is not None and sphere is not None:
        raise InvalidInput("sphere", "give either box or sphere, not both")
    if sphere is not None:
        try:
            centre = np.asarray(sphere[0], dtype=np.float64).reshape(3)
            radius = float(sphere[1])
        except (TypeError, ValueError, IndexError):
            raise InvalidInput("sphere", "must be ((cx, cy, cz), radius)") from None
        if not (np.isfinite(centre).all() and np.isfinite(radius) and radius > 0):
            raise InvalidInput("sphere", "needs a finite centre and a radius > 0")
        k = checks.integer(sphere_planes, "sphere_planes", 8, 2000)
        dirs = fibonacci_directions(k)
        clip = np.column_stack([dirs, -(dirs @ centre) - radius])
        outside = np.linalg.norm(pts - centre, axis=1) >= radius
        field_name = "sphere"
        size = 2.0 * radius
    else:
        if box is None:
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            pad = 0.05 * max(float((hi - lo).max()), 1e-9)
            lo, hi = lo - pad, hi + pad
        else:
            lo, hi = _box(box, "box", 3)
        eye = np.eye(3)
        clip = np.vstack([np.column_stack([-eye, lo]), np.column_stack([eye, -hi])])
        outside = ((pts <= lo) | (pts >= hi)).any(axis=1)
        field_name = "box"
        size = float((hi - lo).max())
    if outside.any():
        i = int(np.argmax(outside))
        raise InvalidInput(f"seeds[{i}]", f"must lie strictly inside the {field_name}")
    d_nn = np.full(n, np.inf)
    if n > 1:
        d_nn, _ = cKDTree(pts).query(pts, k=2)
        d_nn = d_nn[:, 1]
        if (d_nn == 0).any():
            i = int(np.argmax(d_nn == 0))
            raise InvalidInput(f"seeds[{i}]", "repeats another seed; seeds must be distinct")
    # Bisector half-spaces of every Delaunay neighbour pair, both directions, in one pass:
    # for cell i and neighbour j, u = (p_j - p_i)/|p_j - p_i|: u.x - u.(p_i + p_j)/2 + g/2 <= 0
    # (every normal is a unit vector, so a half-space's slack is a distance).
    e = delaunay_graph_edges(pts) if n > 1 else np.zeros((0, 2), np.int64)
    own = np.concatenate([e[:, 0], e[:, 1]])
    other = np.concatenate([e[:, 1], e[:, 0]])
    u = pts[other] - pts[own]
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    mid = 0.5 * (pts[other] + pts[own])
    hs = np.column_stack([u, -np.einsum("ij,ij->i", u, mid) + 0.5 * g])
    order = np.argsort(own, kind="stable")
    hs = hs[order]
    starts = np.searchsorted(own[order], np.arange(n + 1))
    eps = 1e-9 * size
    parts_v: list[np.ndarray] = []
    parts_f: list[np.ndarray] = []
    parts_id: list[int] = []
    dropped: list[int] = []
    offset = 0
    for i in range(n):
        cell_hs = np.vstack([hs[starts[i] : starts[i + 1]], clip])
        inside = _interior_point(cell_hs, pts[i], 0.05 * min(d_nn[i], size), eps)
        if inside is None:
            dropped.append(i)  # the gap leaves this cell empty
            continue
        try:
            corners = HalfspaceIntersection(cell_hs, inside).intersections
            hull = ConvexHull(corners)
        except QhullError:
            dropped.append(i)  # a sliver thinner than Qhull resolves
            continue
        simp = hull.simplices.astype(np.int64)
        a, b, c = corners[simp[:, 0]], corners[simp[:, 1]], corners[simp[:, 2]]
        flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), hull.equations[:, :3]) < 0
        simp[flip] = simp[flip][:, [0, 2, 1]]
        used = unique(simp)
        remap = np.full(len(corners), -1, np.int64)
        remap[used] = np.arange(len(used))
        v = corners[used]
        if s > 0:
            v = inside + (1.0 - s) * (v - inside)
        parts_v.append(v)
        parts_f.append(remap[simp] + offset)
        parts_id.append(i)
        offset += len(v)
    if not parts_v:
        raise InvalidInput("gap", "leaves no cell (gap is wider than the seed spacing)")
    counts = np.array([len(f) for f in parts_f])
    return VoronoiCells(
        vertices=np.concatenate(parts_v),
        triangles=np.concatenate(parts_f),
        cell=np.repeat(np.array(parts_id, np.int32), counts),
        dropped=np.array(dropped, np.int64),
    )


def _interior_point(hs: np.ndarray, seed: np.ndarray, margin: float, eps: float) -> Any:
    """A point well inside {x : hs[:, :3] @ x + hs[:, 3] <= 0} (unit normals), or None when
    that polyhedron is empty (Chebyshev radius <= eps): the seed when it lies at least
    `margin` inside every plane, else the Chebyshev centre (the centre of the largest inscribed
    ball: max r s.t. a_k.x + r <= -b_k, one small LP, HiGHS)."""
    slack = -(hs[:, :3] @ seed + hs[:, 3])
    if slack.min() >= margin:
        return seed
    lp = linprog(
        np.array([0.0, 0.0, 0.0, -1.0]),
        A_ub=np.column_stack([hs[:, :3], np.ones(len(hs))]),
        b_ub=-hs[:, 3],
        bounds=[(None, None)] * 4,
        method="highs",
    )
    if lp.status != 0 or lp.x[3] <= eps:
        return None
    return np.asarray(lp.x[:3], np.float64)


def cell_volumes(mesh: MeshArrays, n_cells: int | None = None) -> np.ndarray:
    """Volume (units^3) of each cell of a voronoi_cells mesh, by material index: the signed
    tetrahedra of each triangle (divergence theorem) about its cell's centroid, summed per
    cell (:func:`recipes.meshops.signed_volumes`)."""
    mat = mesh.material_indices
    if mat is None:
        raise ValueError("cell_volumes needs a voronoi_cells mesh (material index per cell)")
    size = int(mat.max()) + 1 if n_cells is None else n_cells
    tri = mesh.corner_verts.reshape(-1, 3)
    return signed_volumes(mesh.vertices, tri, mat, size)
