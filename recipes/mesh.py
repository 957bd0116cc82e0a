"""The core's mesh container: plain arrays in the layout Blender's attribute buffers take.

A polygon mesh is stored as Blender stores it: ``corner_verts`` lists the vertex of every face
corner, face ``i`` owns corners ``face_starts[i] : face_starts[i] + face_sizes[i]``. Optional
``edges`` hold loose edges (graphs, wire meshes); faces' edges are derived, never stored.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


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
