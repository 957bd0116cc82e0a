"""The core's mesh container: plain arrays in the layout Blender's attribute buffers take.

A polygon mesh is stored as Blender stores it: ``corner_verts`` lists the vertex of every face
corner, face ``i`` owns corners ``face_starts[i] : face_starts[i] + face_sizes[i]``. Optional
``edges`` hold loose edges (graphs, wire meshes); faces' edges are derived, never stored.

Also here, written once for every recipe: :func:`fan_triangles` (polygons to triangles) and
:func:`vec3` (one validated 3-vector argument).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import InvalidInput


@dataclass
class MeshArrays:
    """vertices (n, 3) float32; corner_verts (c,) int32; face_starts (f,) int32;
    face_sizes (f,) int32; edges (e, 2) int32 (loose/wire edges only); material_indices
    (f,) int32 or None (per-face material slot)."""

    vertices: np.ndarray
    corner_verts: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))
    face_starts: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))
    face_sizes: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))
    edges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int32))
    material_indices: np.ndarray | None = None
    face_edges: np.ndarray | None = None
    corner_edges: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.vertices = np.ascontiguousarray(self.vertices, dtype=np.float32).reshape(-1, 3)
        self.corner_verts = np.ascontiguousarray(self.corner_verts, dtype=np.int32).ravel()
        self.face_starts = np.ascontiguousarray(self.face_starts, dtype=np.int32).ravel()
        self.face_sizes = np.ascontiguousarray(self.face_sizes, dtype=np.int32).ravel()
        self.edges = np.ascontiguousarray(self.edges, dtype=np.int32).reshape(-1, 2)
        if self.material_indices is not None:
            self.material_indices = np.ascontiguousarray(self.material_indices, np.int32).ravel()

    @classmethod
    def from_faces(cls, vertices: np.ndarray, faces: np.ndarray, **kw: Any) -> MeshArrays:
        """Mesh from faces of one size: faces (f, k) int, k >= 3 (triangles, quads)."""
        faces = np.asarray(faces, dtype=np.int32)
        f, k = faces.shape
        return cls(
            vertices=vertices,
            corner_verts=faces.ravel(),
            face_starts=np.arange(f, dtype=np.int32) * k,
            face_sizes=np.full(f, k, dtype=np.int32),
            **kw,
        )

    @classmethod
    def concatenate(cls, parts: list[MeshArrays]) -> MeshArrays:
        """One mesh holding every part (indices shifted); parts keep their material indices."""
        if not parts:
            return cls(vertices=np.zeros((0, 3), np.float32))
        v_off = np.cumsum([0] + [len(p.vertices) for p in parts[:-1]])
        c_off = np.cumsum([0] + [len(p.corner_verts) for p in parts[:-1]])
        has_mat = any(p.material_indices is not None for p in parts)
        return cls(
            vertices=np.concatenate([p.vertices for p in parts]),
            corner_verts=np.concatenate([p.corner_verts + o for p, o in zip(parts, v_off)]),
            face_starts=np.concatenate([p.face_starts + o for p, o in zip(parts, c_off)]),
            face_sizes=np.concatenate([p.face_sizes for p in parts]),
            edges=np.concatenate([p.edges + o for p, o in zip(parts, v_off)]),
            material_indices=(
                np.concatenate(
                    [
                        p.material_indices
                        if p.material_indices is not None
                        else np.zeros(len(p.face_sizes), np.int32)
                        for p in parts
                    ]
                )
                if has_mat
                else None
            ),
        )

    @property
    def n_vertices(self) -> int:
        return len(self.vertices)

    @property
    def n_faces(self) -> int:
        return len(self.face_sizes)

    def face_list(self) -> list[list[int]]:
        """Faces as Python lists (for tests and small meshes only, never a hot path)."""
        return [
            self.corner_verts[s : s + k].tolist()
            for s, k in zip(self.face_starts.tolist(), self.face_sizes.tolist())
        ]


def fan_triangles(mesh: MeshArrays) -> tuple[np.ndarray, np.ndarray]:
    """Every polygon as a fan from its first corner (corner 0 to each later edge).

    Returns (triangles (t, 3) int64 vertex indices keeping each face's winding,
    face_of_triangle (t,) int64 index of the source face); a face of k >= 3 corners gives
    k - 2 triangles, one of fewer corners none. Fans are exact for convex faces, which is
    what the recipes build (quads and triangles).
    """
    sizes = mesh.face_sizes.astype(np.int64)
    n_tri = np.maximum(sizes - 2, 0)
    face = np.repeat(np.arange(len(sizes), dtype=np.int64), n_tri)
    # Position of each triangle within its face's fan: 0, 1, ..., size - 3.
    first = np.cumsum(n_tri) - n_tri
    local = np.arange(int(n_tri.sum()), dtype=np.int64) - first[face]
    start = mesh.face_starts.astype(np.int64)[face]
    cv = mesh.corner_verts.astype(np.int64)
    return np.stack([cv[start], cv[start + local + 1], cv[start + local + 2]], axis=1), face


def vec3(value: Any, field: str, *, broadcast: bool = False, nonzero: bool = False) -> np.ndarray:
    """value as a finite float64 (3,) vector (a copy), or InvalidInput naming field.

    Accepts any array-like of 3 numbers (also nested, e.g. [[x, y, z]]). broadcast: a single
    number s means (s, s, s) (radii, sizes). nonzero: refuse a vector shorter than 1e-12
    (directions).
    """
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInput(field, f"must be 3 finite numbers, got {value!r}") from None
    if broadcast and arr.ndim == 0:
        arr = np.full(3, float(arr))
    arr = arr.reshape(-1)
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise InvalidInput(field, f"must be 3 finite numbers, got {arr.tolist()}")
    if nonzero and np.linalg.norm(arr) < 1e-12:
        raise InvalidInput(field, "must be a non-zero vector")
    return arr
