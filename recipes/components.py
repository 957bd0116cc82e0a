"""Face components of a polygon mesh: which faces hang together, what each one encloses.

A *component* is a maximal set of faces joined through shared vertices. On a closed mesh each
component is a closed shell, and its signed volume (divergence theorem over fan triangles,
cubic length units, i.e. m^3 for a mesh in metres) says how it is wound: positive for an
outward-facing shell (an outer surface), negative for an inward-facing one (the wall of an
enclosed cavity). The bridge uses these to read a boolean's result: which shells the faces
of a cavity lie on (:func:`cavity_topology`), which closed pieces are slivers
(:func:`drop_slivers`), which shell is a heart's outer surface (:func:`outer_shell`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .mesh import MeshArrays, fan_triangles
from .meshops import signed_volume, signed_volumes, triangulate


def face_components(mesh: MeshArrays) -> tuple[np.ndarray, int]:
    """(component label (f,) int64 of every face, numbered 0..n-1, and n): faces sharing a
    vertex are in the same component."""
    nv = mesh.n_vertices
    cv = mesh.corner_verts.astype(np.int64)
    face = np.repeat(np.arange(mesh.n_faces), mesh.face_sizes)
    first = cv[mesh.face_starts.astype(np.int64)]
    # Join each corner's vertex to its face's first vertex: faces sharing a vertex are joined.
    g = coo_matrix((np.ones(len(cv), np.int8), (cv, first[face])), shape=(nv, nv))
    _, labels = connected_components(g, directed=False)
    comp = labels[first]
    uniq, comp = np.unique(comp, return_inverse=True)
    return comp.ravel(), len(uniq)


def component_volumes(mesh: MeshArrays, comp: np.ndarray, n: int) -> np.ndarray:
    """Signed enclosed volume (n,) float64 of each face component (comp, n: from
    :func:`face_components`), cubic length units: > 0 outward-wound, < 0 inward-wound."""
    F, face_of = triangulate(mesh)
    return signed_volumes(mesh.vertices, F, comp[face_of], n)


def part_volume(mesh: MeshArrays) -> float:
    """Signed enclosed volume of a whole closed mesh (cubic length units; > 0 when
    outward-wound; meshops.signed_volume)."""
    tris, _ = fan_triangles(mesh)
    return signed_volume(mesh.vertices, tris)


def solid_pieces(mesh: MeshArrays) -> tuple[int, int]:
    """(components of positive volume: solid pieces, components of negative volume: enclosed
    voids) of a closed mesh with faces."""
    comp, n = face_components(mesh)
    vol = component_volumes(mesh, comp, n)
    return int((vol > 0).sum()), int((vol < 0).sum())


def keep_faces(mesh: MeshArrays, keep: np.ndarray, materials: bool = True) -> MeshArrays:
    """The faces where keep (f,) bool is True, as a new mesh holding only the vertices they
    use (renumbered in their old order); face order, winding and, when materials, the
    material indices are kept. At least one face must be kept."""
    sizes = mesh.face_sizes[keep]
    corners = np.concatenate(
        [
            mesh.corner_verts[s : s + k]
            for s, k in zip(mesh.face_starts[keep].tolist(), sizes.tolist())
        ]
    )
    used, cv = np.unique(corners, return_inverse=True)
    mats = mesh.material_indices
    return MeshArrays(
        vertices=mesh.vertices[used],
        corner_verts=cv.ravel(),
        face_starts=np.cumsum(sizes) - sizes,
        face_sizes=sizes,
        material_indices=None if mats is None or not materials else mats[keep],
    )


def reversed_faces(mesh: MeshArrays) -> MeshArrays:
    """The same faces with every face's winding reversed (normals flipped), their corners
    stored in face order."""
    sizes = mesh.face_sizes
    parts = [
        mesh.corner_verts[s : s + k][::-1]
        for s, k in zip(mesh.face_starts.tolist(), sizes.tolist())
    ]
    return MeshArrays(
        vertices=mesh.vertices,
        corner_verts=np.concatenate(parts) if parts else mesh.corner_verts,
        face_starts=np.cumsum(sizes) - sizes,
        face_sizes=sizes,
        material_indices=mesh.material_indices,
    )


def outer_shell(mesh: MeshArrays) -> MeshArrays | None:
    """The component of largest enclosed |volume| (e.g. a heart's outer surface, not its
    cavity walls), oriented outward (an inward-wound one is reversed), without material
    indices; None when no component encloses any volume."""
    comp, n = face_components(mesh)
    vol = component_volumes(mesh, comp, n)
    best = int(np.argmax(np.abs(vol)))
    if abs(vol[best]) <= 0:
        return None
    shell = keep_faces(mesh, comp == best, materials=False)
    return reversed_faces(shell) if vol[best] < 0 else shell


def drop_slivers(mesh: MeshArrays, limit: float) -> tuple[MeshArrays | None, int]:
    """Components of |volume| under limit (cubic length units: a boolean's slivers where two
    surfaces graze) removed: (the mesh without them, or None when there is none to remove or
    every component is one, and how many were removed)."""
    comp, n = face_components(mesh)
    vol = component_volumes(mesh, comp, n)
    tiny = np.abs(vol) < limit
    if not tiny.any() or tiny.all():
        return None, 0
    return keep_faces(mesh, ~tiny[comp]), int(tiny.sum())


def cavity_topology(
    mesh: MeshArrays, ids: np.ndarray, cid: int, watertight: bool
) -> dict[str, Any]:
    """Where the faces of cavity cid ended up, from ids (f,) int, each face's cavity id (0:
    none): enclosed (its faces lie on inner shells only, of negative volume), opens_outside
    (one of them lies on a component of positive volume: the outer surface), merged_with (the
    other cavity ids on those shells, sorted) and wall_shells (how many shells). A mesh that
    is not watertight, or has no face of cid, gives enclosed False and opens_outside None."""
    mine = ids == cid
    if not watertight or not mine.any():
        return {"enclosed": False, "opens_outside": None, "merged_with": [], "wall_shells": 0}
    comp, n = face_components(mesh)
    vol = component_volumes(mesh, comp, n)
    hit = np.unique(comp[mine])
    opens = bool((vol[hit] > 0).any())
    others = np.isin(comp, hit) & (ids != cid) & (ids > 0)
    return {
        "enclosed": not opens,
        "opens_outside": opens,
        "merged_with": sorted(int(i) for i in np.unique(ids[others])),
        "wall_shells": len(hit),
    }
