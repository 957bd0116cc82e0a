"""Seeded point clouds: in a box, a ball/ellipsoid, a closed mesh's volume, on a mesh surface.

Every sampler takes ``seed`` (numpy.random.default_rng), so the same call gives the same
points. ``min_spacing`` turns any sampler into Poisson-disk sampling by dart throwing
(Cook 1986; the "blue noise" property of Bridson, "Fast Poisson disk sampling in arbitrary
dimensions", SIGGRAPH sketches 2007, without his background grid): candidates come in
vectorized batches, each kept only if no accepted point and no earlier candidate of its batch
is within min_spacing (cKDTree queries; the accepted set lives in a logarithmic-method
KD index, see graph.GrowingKDTree). Dart throwing saturates near a maximal packing; asking
for more points than fit raises InvalidInput with the number that did fit, and
``count=None`` means "fill until a batch of candidates is under 1 % accepted" (near-maximal;
measured at spacing 0.02 in a unit cube: 67,400 points in ~10 s, where filling on to the
0.1 % rule gives 78,500 in ~53 s, on the 2-core machine under load).

Inside test for a closed mesh: ray parity along one fixed generic direction (the mesh is
rotated so that direction is +Z; a generic direction avoids rays grazing the axis-aligned
edges common in modeled meshes). Triangles are binned on a 2D grid over their projected
bounding boxes, so each point tests only the triangles of its cell: O((P + T) * density),
never all point-triangle pairs.

Surface sampling: polygons fan-triangulated, a triangle drawn with probability proportional
to its area, then a uniform point in it by the square-root map (Osada et al., "Shape
distributions", ACM TOG 21(4), 2002).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from . import checks
from .errors import InvalidInput, LimitExceeded
from .graph import GrowingKDTree
from .mesh import MeshArrays, fan_triangles, vec3
from .sets import unique

#: Most points one call returns.
MAX_POINTS = 2_000_000
#: Most triangles (after fan triangulation) of a mesh to sample.
MAX_TRIANGLES = 5_000_000

Sampler = Callable[[np.random.Generator, int], np.ndarray]


def _count(count: Any, allow_none: bool) -> int | None:
    if count is None:
        if not allow_none:
            raise InvalidInput("count", "is required unless min_spacing is given")
        return None
    return checks.integer(count, "count", 1, MAX_POINTS)


def _spacing(min_spacing: Any) -> float | None:
    if min_spacing is None:
        return None
    return checks.number(min_spacing, "min_spacing", lo=0.0, lo_open=True)


def _draw(
    sampler: Sampler,
    count: int | None,
    spacing: float | None,
    rng: np.random.Generator,
    volume_hint: float | None = None,
) -> np.ndarray:
    """count points from sampler, or a Poisson-disk set when spacing is given."""
    if spacing is None:
        assert count is not None
        return sampler(rng, count)
    if count is None and volume_hint is not None:
        # A loose upper bound on a packing at this spacing (spheres of radius spacing/2).
        bound = volume_hint / (np.pi / 6.0 * spacing**3) * 1.5 + 100
        if bound > 2 * MAX_POINTS:
            raise LimitExceeded(
                "min_spacing",
                f"would fit about {bound / 1.5:,.0f} points, over the cap of "
                f"{MAX_POINTS:,}; raise min_spacing or give count",
            )
    target = MAX_POINTS if count is None else count
    index = GrowingKDTree()
    stale = 0
    while len(index) < target:
        need = target - len(index)
        batch = int(min(max(4096, 2 * need if count is not None else 2 * len(index)), 1_000_000))
        cand = sampler(rng, batch)
        if len(index):
            d, _ = index.nearest(cand, upper=spacing)
            cand = cand[d >= spacing]
        if len(cand) > 1:
            pairs = cKDTree(cand).query_pairs(spacing, output_type="ndarray")
            if len(pairs):
                drop = np.zeros(len(cand), bool)
                drop[pairs.max(axis=1)] = True
                cand = cand[~drop]
        index.add(cand[:need])
        # Saturated: with a count to reach, under 0.1 % of a batch accepted three batches in
        # a row; filling (count None), one batch under 1 % (near-maximal: the few gaps
        # left would cost most of the time).
        stale = stale + 1 if len(cand) < 0.001 * batch else 0
        if stale >= 3 or (count is None and len(cand) < 0.01 * batch):
            break
    pts = index.points
    if count is not None and len(pts) < count:
        raise InvalidInput(
            "count",
            f"only {len(pts):,} points fit at min_spacing {spacing:g} (dart-throwing "
            f"saturation); ask for at most that many or lower min_spacing",
        )
    return pts.copy()


def in_box(
    count: Any = None,
    low: Any = (0.0, 0.0, 0.0),
    high: Any = (1.0, 1.0, 1.0),
    seed: int = 0,
    min_spacing: Any = None,
) -> np.ndarray:
    """Uniform points (count, 3) float64 in the axis-aligned box [low, high] (model units).

    count: 1..2,000,000 (None with min_spacing: as many as fit). min_spacing: Poisson-disk
    minimum distance between points, > 0.
    """
    n = _count(count, min_spacing is not None)
    r = _spacing(min_spacing)
    lo, hi = vec3(low, "low", broadcast=True), vec3(high, "high", broadcast=True)
    if not (hi > lo).all():
        raise InvalidInput("high", "must exceed low on every axis")

    def sampler(rng: np.random.Generator, k: int) -> np.ndarray:
        return lo + rng.random((k, 3)) * (hi - lo)

    return _draw(sampler, n, r, np.random.default_rng(seed), float(np.prod(hi - lo)))


def in_ellipsoid(
    count: Any = None,
    center: Any = (0.0, 0.0, 0.0),
    radii: Any = 1.0,
    seed: int = 0,
    min_spacing: Any = None,
) -> np.ndarray:
    """Uniform points (count, 3) in a ball (radii scalar) or axis-aligned ellipsoid (3 radii).

    A uniform point in the unit ball (Gaussian direction, radius u^(1/3)) mapped by the
    diagonal scaling, which keeps the density uniform. radii > 0 (model units).
    """
    n = _count(count, min_spacing is not None)
    r = _spacing(min_spacing)
    c = vec3(center, "center", broadcast=True)
    ax = vec3(radii, "radii", broadcast=True)
    if not (ax > 0).all():
        raise InvalidInput("radii", "must be > 0")

    def sampler(rng: np.random.Generator, k: int) -> np.ndarray:
        d = rng.standard_normal((k, 3))
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
        return c + d * (rng.random((k, 1)) ** (1.0 / 3.0)) * ax

    return _draw(sampler, n, r, np.random.default_rng(seed), 4.0 / 3.0 * np.pi * float(np.prod(ax)))


def on_sphere(
    count: Any = None,
    center: Any = (0.0, 0.0, 0.0),
    radius: float = 1.0,
    seed: int = 0,
    min_spacing: Any = None,
) -> np.ndarray:
    """Uniform points (count, 3) on a sphere's surface (normalized Gaussian directions)."""
    n = _count(count, min_spacing is not None)
    sp = _spacing(min_spacing)
    c = vec3(center, "center", broadcast=True)
    rad = checks.number(radius, "radius", lo=0.0, lo_open=True)

    def sampler(rng: np.random.Generator, k: int) -> np.ndarray:
        d = rng.standard_normal((k, 3))
        return c + rad * d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)

    area = 4.0 * np.pi * rad**2
    return _draw(sampler, n, sp, np.random.default_rng(seed), area * (sp or 1.0))


def _mesh_triangles(mesh: Any, field: str = "mesh") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if not isinstance(mesh, MeshArrays):
        raise InvalidInput(field, "must be a MeshArrays")
    if mesh.n_faces == 0:
        raise InvalidInput(field, "has no faces")
    tris, face = fan_triangles(mesh)
    if len(tris) > MAX_TRIANGLES:
        raise LimitExceeded(field, f"has {len(tris):,} triangles, at most {MAX_TRIANGLES:,}")
    return mesh.vertices.astype(np.float64), tris, face


def on_surface(
    mesh: Any, count: Any = None, seed: int = 0, min_spacing: Any = None, return_faces: bool = False
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Area-weighted uniform points (count, 3) on a mesh's faces (any polygons).

    mesh: MeshArrays with faces. min_spacing: Poisson-disk distance (straight-line, 3D).
    return_faces: also return the face index (count,) int64 of every point (only without
    min_spacing).
    """
    v, tris, face = _mesh_triangles(mesh)
    n = _count(count, min_spacing is not None)
    sp = _spacing(min_spacing)
    a, b, c = v[tris[:, 0]], v[tris[:, 1]], v[tris[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    cum = np.cumsum(area)
    total = float(cum[-1])
    if total <= 0:
        raise InvalidInput("mesh", "has zero surface area")
    picked: list[np.ndarray] = []

    def sampler(rng: np.random.Generator, k: int) -> np.ndarray:
        t = np.minimum(np.searchsorted(cum, rng.random(k) * total, side="right"), len(cum) - 1)
        r1 = np.sqrt(rng.random((k, 1)))
        r2 = rng.random((k, 1))
        picked.append(t)
        return (1 - r1) * a[t] + r1 * (1 - r2) * b[t] + r1 * r2 * c[t]

    pts = _draw(sampler, n, sp, np.random.default_rng(seed), total * (sp or 1.0))
    if return_faces:
        if sp is not None:
            raise InvalidInput("return_faces", "is only available without min_spacing")
        return pts, face[picked[0]]
    return pts


#: A fixed generic rotation (Rodrigues, axis (0.31, 0.57, 0.76) normalized, 0.7 rad): the ray
#: direction of the inside test is this rotation's preimage of +Z.
def _generic_rotation() -> np.ndarray:
    k = np.array([0.31, 0.57, 0.76])
    k /= np.linalg.norm(k)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    ang = 0.7
    return np.eye(3) + np.sin(ang) * kx + (1 - np.cos(ang)) * kx @ kx


def check_closed(tris: np.ndarray, n_verts: int, field: str = "mesh") -> None:
    """Refuse a triangle set with a boundary (an edge not used an even number of times)."""
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    key = np.minimum(e[:, 0], e[:, 1]) * max(n_verts, 1) + np.maximum(e[:, 0], e[:, 1])
    _, counts = np.unique(key, return_counts=True)
    open_edges = int((counts % 2 == 1).sum())
    if open_edges:
        raise InvalidInput(field, f"must be closed to have an inside: {open_edges} open edges")


def inside_mesh(mesh: Any, points: Any, check: bool = True) -> np.ndarray:
    """Whether each point (p, 3) lies inside a closed mesh: (p,) bool, by ray parity.

    mesh: closed MeshArrays (refused when an edge has an odd number of faces, with check).
    Points exactly on the surface may go either way.
    """
    v, tris, _ = _mesh_triangles(mesh)
    if check:
        check_closed(tris, len(v))
    pts = checks.points(points, "points", min_count=1)
    rot = _generic_rotation()
    vr = v @ rot.T
    pr = pts @ rot.T
    a, b, c = vr[tris[:, 0]], vr[tris[:, 1]], vr[tris[:, 2]]
    tmin = np.minimum(np.minimum(a, b), c)[:, :2]
    tmax = np.maximum(np.maximum(a, b), c)[:, :2]
    lo, hi = tmin.min(axis=0), tmax.max(axis=0)
    g = int(np.clip(np.sqrt(len(tris)), 1, 1024))
    cell = (hi - lo) / g
    cell = np.where(cell > 0, cell, 1.0)
    i0 = np.clip(((tmin - lo) / cell).astype(np.int64), 0, g - 1)
    i1 = np.clip(((tmax - lo) / cell).astype(np.int64), 0, g - 1)
    span = i1 - i0 + 1
    per_tri = span[:, 0] * span[:, 1]
    tri_id = np.repeat(np.arange(len(tris)), per_tri)
    local = np.arange(int(per_tri.sum())) - np.repeat(np.cumsum(per_tri) - per_tri, per_tri)
    cx = i0[tri_id, 0] + local % span[tri_id, 0]
    cy = i0[tri_id, 1] + local // span[tri_id, 0]
    cell_id = cx * g + cy
    order = np.argsort(cell_id, kind="stable")
    cell_tris = tri_id[order]
    cell_start = np.searchsorted(cell_id[order], np.arange(g * g + 1))

    inside = np.zeros(len(pts), bool)
    pxy = pr[:, :2]
    in_grid = ((pxy >= lo) & (pxy <= hi)).all(axis=1)
    idx = np.flatnonzero(in_grid)
    pc = np.clip(((pxy[idx] - lo) / cell).astype(np.int64), 0, g - 1)
    pcell = pc[:, 0] * g + pc[:, 1]
    cnt = cell_start[pcell + 1] - cell_start[pcell]
    # Batches of points so that a batch's (point, triangle) pairs stay under ~4M.
    csum = np.cumsum(cnt)
    bounds = np.searchsorted(csum, np.arange(0, int(csum[-1]) if len(csum) else 0, 4_000_000))
    bounds = unique(np.concatenate([[0], bounds, [len(idx)]]))
    for s, e in itertools.pairwise(bounds):
        k = cnt[s:e]
        tot = int(k.sum())
        if tot == 0:
            continue
        pid = np.repeat(np.arange(s, e), k)
        off = np.arange(tot) - np.repeat(np.cumsum(k) - k, k)
        t = cell_tris[cell_start[pcell[pid]] + off]
        q = pr[idx[pid]]
        ta, tb, tc = a[t], b[t], c[t]
        w0 = _orient(tb, tc, q)
        w1 = _orient(tc, ta, q)
        w2 = _orient(ta, tb, q)
        hit = ((w0 > 0) & (w1 > 0) & (w2 > 0)) | ((w0 < 0) & (w1 < 0) & (w2 < 0))
        ws = w0 + w1 + w2
        with np.errstate(divide="ignore", invalid="ignore"):
            z = (w0 * ta[:, 2] + w1 * tb[:, 2] + w2 * tc[:, 2]) / ws
        hit &= z > q[:, 2]
        crossings = np.bincount(pid[hit] - s, minlength=e - s)
        inside[idx[s:e]] = crossings % 2 == 1
    return inside


def _orient(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """2D orientation (m,) of p relative to the directed line a->b (xy of (m, 3) arrays)."""
    return (b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[:, 0] - a[:, 0])


def in_mesh(mesh: Any, count: Any = None, seed: int = 0, min_spacing: Any = None) -> np.ndarray:
    """Uniform points (count, 3) inside a closed mesh's volume, by rejection from its
    bounding box with the ray-parity test (inside_mesh).

    mesh: closed MeshArrays. A mesh filling under 0.1 % of its bounding box is refused.
    """
    v, tris, _ = _mesh_triangles(mesh)
    check_closed(tris, len(v))
    n = _count(count, min_spacing is not None)
    sp = _spacing(min_spacing)
    lo, hi = v.min(axis=0), v.max(axis=0)
    ext = np.where(hi > lo, hi - lo, 1e-9)
    probe = lo + np.random.default_rng(seed ^ 0x5EED).random((4096, 3)) * ext
    fill = float(inside_mesh(mesh, probe, check=False).mean())
    if fill < 1e-3:
        raise InvalidInput("mesh", "encloses (almost) no volume: under 0.1 % of its bounding box")

    def sampler(rng: np.random.Generator, k: int) -> np.ndarray:
        out: list[np.ndarray] = []
        got = 0
        while got < k:
            m = int(min((k - got) / max(fill, 1e-3) * 1.2 + 64, 4_000_000))
            cand = lo + rng.random((m, 3)) * ext
            cand = cand[inside_mesh(mesh, cand, check=False)]
            out.append(cand)
            got += len(cand)
        return np.concatenate(out)[:k]

    return _draw(sampler, n, sp, np.random.default_rng(seed), float(np.prod(ext)) * fill)
