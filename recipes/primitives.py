"""Closed primitive meshes: icosphere, UV sphere, cylinder; spheres at graph junctions.

All are closed manifolds with outward normals (counter-clockwise seen from outside), built by
whole-array index arithmetic. Junction spheres give round joints where swept branches meet,
for the later boolean union (catalogue Sez. 13: server/catalogue/techniques/graph-loft.toml).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import checks
from .mesh import MeshArrays, vec3

_PHI = (1.0 + 5.0**0.5) / 2.0
#: The icosahedron: 12 vertices (cyclic permutations of (0, +-1, +-phi)), 20 triangles
#: counter-clockwise seen from outside.
_ICO_V = np.array(
    [
        [-1, _PHI, 0], [1, _PHI, 0], [-1, -_PHI, 0], [1, -_PHI, 0],
        [0, -1, _PHI], [0, 1, _PHI], [0, -1, -_PHI], [0, 1, -_PHI],
        [_PHI, 0, -1], [_PHI, 0, 1], [-_PHI, 0, -1], [-_PHI, 0, 1],
    ],
    dtype=np.float64,
)  # fmt: skip
_ICO_F = np.array(
    [
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
        [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
        [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
        [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ],
    dtype=np.int64,
)  # fmt: skip


def unit_icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (10*4^s + 2, 3) float64 on the unit sphere, triangles (20*4^s, 3) int64),
    counter-clockwise seen from outside: the one icosphere builder of the recipes.

    Each level splits every triangle in four at its edge midpoints (pushed to the sphere);
    midpoints are shared through a 1-D edge key (min * n + max, np.unique), so the mesh
    stays closed and no per-face Python loop runs. subdivisions >= 0; callers bound it.
    """
    v = _ICO_V / np.linalg.norm(_ICO_V, axis=1, keepdims=True)
    f = _ICO_F.copy()
    for _ in range(int(subdivisions)):
        nv = len(v)
        e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        key = np.minimum(e[:, 0], e[:, 1]) * nv + np.maximum(e[:, 0], e[:, 1])
        ukey, inv = np.unique(key, return_inverse=True)
        inv = inv.ravel()
        mid = v[ukey // nv] + v[ukey % nv]
        v = np.concatenate([v, mid / np.linalg.norm(mid, axis=1, keepdims=True)])
        m = (inv + nv).reshape(3, -1).T  # midpoints of edges 01, 12, 20 per face
        a, b, c = f[:, 0], f[:, 1], f[:, 2]
        m01, m12, m20 = m[:, 0], m[:, 1], m[:, 2]
        f = np.concatenate(
            [
                np.stack([a, m01, m20], 1),
                np.stack([b, m12, m01], 1),
                np.stack([c, m20, m12], 1),
                np.stack([m01, m12, m20], 1),
            ]
        )
    return v, f


def icosphere(
    radius: float = 1.0, subdivisions: int = 2, center: Any = (0.0, 0.0, 0.0)
) -> MeshArrays:
    """Icosphere: radius > 0 (model units), subdivisions 0..7 (20 * 4^s triangles).

    Returns a closed triangle MeshArrays with outward normals."""
    r = checks.number(radius, "radius", lo=0.0, lo_open=True)
    s = checks.integer(subdivisions, "subdivisions", 0, 7)
    v, f = unit_icosphere(s)
    return MeshArrays.from_faces(v * r + vec3(center, "center"), f)


def uv_sphere(
    radius: float = 1.0, segments: int = 32, rings: int = 16, center: Any = (0.0, 0.0, 0.0)
) -> MeshArrays:
    """UV sphere: `segments` (3..1024) around Z, `rings` (2..1024) from pole to pole.

    Quads between rings, triangle fans at the poles; closed, outward. radius > 0."""
    r = checks.number(radius, "radius", lo=0.0, lo_open=True)
    k = checks.integer(segments, "segments", 3, 1024)
    nr = checks.integer(rings, "rings", 2, 1024)
    theta = np.arange(1, nr) * (np.pi / nr)  # polar angle of the inner rings
    phi = np.arange(k) * (2 * np.pi / k)
    ring = np.stack(
        [
            np.sin(theta)[:, None] * np.cos(phi)[None, :],
            np.sin(theta)[:, None] * np.sin(phi)[None, :],
            np.broadcast_to(np.cos(theta)[:, None], (nr - 1, k)),
        ],
        axis=-1,
    ).reshape(-1, 3)
    verts = np.concatenate([[[0, 0, 1.0]], ring, [[0, 0, -1.0]]])
    top, bottom = 0, len(verts) - 1
    j = np.arange(k)
    j1 = (j + 1) % k
    tri_top = np.stack([np.full(k, top), 1 + j, 1 + j1], 1)
    last = 1 + (nr - 2) * k
    tri_bot = np.stack([np.full(k, bottom), last + j1, last + j], 1)
    i = np.arange(nr - 2)[:, None]
    quads = np.stack(
        [1 + i * k + j, 1 + (i + 1) * k + j, 1 + (i + 1) * k + j1, 1 + i * k + j1], -1
    ).reshape(-1, 4)
    cv = np.concatenate([tri_top.ravel(), quads.ravel(), tri_bot.ravel()])
    sizes = np.concatenate([np.full(k, 3), np.full(len(quads), 4), np.full(k, 3)])
    return MeshArrays(
        vertices=verts * r + vec3(center, "center"),
        corner_verts=cv,
        face_starts=np.cumsum(sizes) - sizes,
        face_sizes=sizes,
    )


def cylinder(
    radius: float = 1.0,
    depth: float = 2.0,
    segments: int = 32,
    center: Any = (0.0, 0.0, 0.0),
    caps: bool = True,
) -> MeshArrays:
    """Cylinder along Z: radius, depth (> 0, model units), segments 3..1024 around.

    Side quads plus one n-gon per end when caps (closed manifold, outward)."""
    r = checks.number(radius, "radius", lo=0.0, lo_open=True)
    h = checks.number(depth, "depth", lo=0.0, lo_open=True)
    k = checks.integer(segments, "segments", 3, 1024)
    a = np.arange(k) * (2 * np.pi / k)
    ring = np.stack([r * np.cos(a), r * np.sin(a), np.zeros(k)], 1)
    half = np.array([0.0, 0.0, h / 2])
    verts = np.concatenate([ring - half, ring + half]) + vec3(center, "center")
    j = np.arange(k)
    j1 = (j + 1) % k
    quads = np.stack([j, j1, k + j1, k + j], 1)
    cv = [quads.ravel()]
    sizes = [np.full(k, 4)]
    if caps:
        cv += [j[::-1], k + j]
        sizes += [np.array([k]), np.array([k])]
    s = np.concatenate(sizes)
    return MeshArrays(
        vertices=verts, corner_verts=np.concatenate(cv), face_starts=np.cumsum(s) - s, face_sizes=s
    )


def spheres_at(
    points: Any, radii: Any, subdivisions: int = 2, max_vertices: int | None = None
) -> MeshArrays:
    """One icosphere per point: points (m, 3), radii scalar or (m,) > 0 (model units).

    Returns one MeshArrays of m closed shells (material_indices = sphere index), built in one
    broadcast (no per-sphere loop)."""
    pts = checks.points(points, "points", min_count=1)
    r = checks.positive_array(radii, "radii", len(pts))
    s = checks.integer(subdivisions, "subdivisions", 0, 5)
    v, f = unit_icosphere(s)
    checks.vertex_cap(len(pts) * len(v), max_vertices, "points")
    verts = pts[:, None, :] + r[:, None, None] * v[None, :, :]
    faces = f[None, :, :] + (np.arange(len(pts)) * len(v))[:, None, None]
    mesh = MeshArrays.from_faces(verts.reshape(-1, 3), faces.reshape(-1, 3))
    mesh.material_indices = np.repeat(np.arange(len(pts), dtype=np.int32), len(f))
    return mesh
