"""Mesh statistics that prove what a tool made: counts, extent, area, volume, manifoldness.

One function, used for every mesh the product reports on: the bridge reads a Blender mesh
into MeshArrays (after booleans and modifiers) and calls `mesh_stats`; core tests call it on
recipe output directly. Every claim ("watertight") is computed here from the topology.

Definitions (as in Blender's "Select Non-Manifold" and the MANIFOLD boolean's requirements):
- boundary edge: used by exactly one face; non-manifold edge: used by three or more faces;
- consistently oriented: every edge used by two faces is traversed once in each direction;
- non-manifold vertex: its faces form more than one fan (a "bowtie");
- manifold: no non-manifold edge or vertex, consistently oriented (boundaries allowed);
- watertight: manifold with no boundary edge (a closed surface), so its volume is defined,
  AND so on positions too: no two distinct vertices at the same position and no zero-area
  face. A file reader sees only positions (an STL has no vertex indices: every reader,
  trimesh included, merges vertices by position), so a topologically closed mesh with two
  vertices at one point is, read back, a non-manifold one, and a zero-area face has no normal.

"Same position" is exact equality of the float32 coordinates: the precision Blender stores
vertices in and STL, PLY and glTF write them in, so two vertices are coincident exactly when
every such file holds them as one point. (A relative tolerance such as 1e-12 of the bounding
box is below float32's resolution, ~6e-8 relative, so for Blender's meshes it would be the same
test; exact equality needs no tolerance to defend.) Found without numpy's hash path: a 64-bit
key of the three float32 bit patterns is sorted (recipes.sets' reason), and only vertices whose
keys repeat are compared row by row (lexsort), so a false key match is never counted.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .mesh import MeshArrays, fan_triangles
from .meshops import signed_volume
from .sets import unique


def _components(n_nodes: int, a: np.ndarray, b: np.ndarray) -> tuple[int, np.ndarray]:
    """Connected components of an undirected graph given by edge endpoint arrays."""
    g = coo_matrix((np.ones(len(a), np.int8), (a, b)), shape=(n_nodes, n_nodes))
    return connected_components(g, directed=False)


#: A face is of zero area when its width, 2 area / perimeter (half a needle's height), is at
#: most this share of the bounding box's largest side: float32's resolution (2^-23 ~ 1.2e-7
#: relative), below which the coordinates every file holds cannot tell it from a line. A small
#: but well-shaped face is not degenerate, whatever its area.
ZERO_WIDTH = 1e-7

#: Odd 64-bit multiplier (the golden ratio's) that mixes z into the (x, y) key.
_MIX = np.uint64(0x9E3779B97F4A7C15)
_MIX2 = np.uint64(0xC2B2AE3D27D4EB4F)  # and the group (another odd constant)


def _repeated_rows(cols: list[np.ndarray]) -> tuple[np.ndarray, int]:
    """Mask (n,) of the rows of the columns cols (each (n,)) equal to another row, and how
    many rows repeat an earlier one (n minus the distinct rows): lexsort, neighbours."""
    n = len(cols[0])
    order = np.lexsort(cols[::-1])
    same = np.ones(max(n - 1, 0), bool)
    for c in cols:
        sc = c[order]
        same &= sc[1:] == sc[:-1]
    mask = np.zeros(n, bool)
    mask[order[1:][same]] = True
    mask[order[:-1][same]] = True
    return mask, int(same.sum())


def coincident_vertices(
    vertices: np.ndarray, group: np.ndarray | None = None
) -> tuple[np.ndarray, int]:
    """Mask (n,) bool of the vertices whose float32 position (x, y, z) equals another
    vertex's (-0.0 counts as 0.0; NaN equals nothing), and how many vertices a merge by
    position removes (n minus the distinct positions). vertices (n, 3), any float dtype;
    group (n,) int: when given, only vertices of the same group are compared."""
    n = len(vertices)
    mask = np.zeros(n, bool)
    if n < 2:
        return mask, 0
    p = np.ascontiguousarray(vertices, dtype=np.float32) + np.float32(0.0)  # -0.0 -> +0.0
    u = p.view(np.uint32).astype(np.uint64)
    key = ((u[:, 0] << np.uint64(32)) | u[:, 1]) ^ (u[:, 2] * _MIX)
    if group is not None:
        key ^= np.asarray(group).astype(np.uint64) * _MIX2
    s = np.sort(key)
    repeated = s[1:][s[1:] == s[:-1]]
    if not len(repeated):
        return mask, 0  # equal rows have equal keys: none coincide
    repeated = unique(repeated)
    at = np.minimum(np.searchsorted(repeated, key), len(repeated) - 1)
    cand = np.flatnonzero(repeated[at] == key)  # a superset: equal keys, maybe unequal rows
    cols = [p[cand, 0], p[cand, 1], p[cand, 2]]
    if group is not None:
        cols.append(np.asarray(group)[cand])
    found, count = _repeated_rows(cols)
    mask[cand[found]] = True
    return mask, count


def mesh_stats(mesh: MeshArrays, volume_always: bool = False) -> dict[str, Any]:
    """Statistics of a polygon (and/or wire) mesh.

    Returns a JSON-ready dict: vertices, edges, faces, triangles, bbox_min, bbox_max,
    dimensions (model units), area (units^2), volume (units^3, signed by orientation; None
    unless watertight, or always when volume_always: then, for an open mesh, the signed
    tetrahedra about the origin), boundary_edges, non_manifold_edges,
    non_manifold_vertices, wire_edges, loose_vertices, degenerate_faces (of zero width:
    ZERO_WIDTH), coincident_vertices (vertices a merge by
    position removes: the count minus the distinct float32 positions), inconsistent_edges,
    parts (connected pieces, by the vertex indices), closed_shells (pieces that are
    themselves watertight, positions included), is_manifold (topology, and no coincident
    vertices), watertight (module notes). volume is that of the topology: defined once every
    edge has two consistently oriented faces, whatever the positions.
    """
    v = mesh.vertices.astype(np.float64)
    nv = len(v)
    sizes = mesh.face_sizes.astype(np.int64)
    nf = len(sizes)
    starts = mesh.face_starts.astype(np.int64)
    cv = mesh.corner_verts.astype(np.int64)
    nc = len(cv)

    # Directed edge of every corner: this corner's vertex to the next corner's in its face.
    face_of_corner = np.repeat(np.arange(nf), sizes)
    corner = np.arange(nc)
    nxt = corner + 1
    wrap = nxt == (starts + sizes)[face_of_corner]
    nxt[wrap] = starts[face_of_corner[wrap]]
    a, b = cv, cv[nxt]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key = lo * max(nv, 1) + hi
    ukey, inv, counts = np.unique(key, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    n_face_edges = len(ukey)
    forward = np.bincount(inv, weights=(a < b), minlength=n_face_edges)
    boundary = int((counts == 1).sum())
    non_manifold_e = int((counts > 2).sum())
    inconsistent = int(((counts == 2) & (forward != 1)).sum())

    # Wire edges: given edges that no face uses.
    wire = mesh.edges.astype(np.int64)
    if len(wire):
        wkey = unique(
            np.minimum(wire[:, 0], wire[:, 1]) * max(nv, 1) + np.maximum(wire[:, 0], wire[:, 1])
        )
        wire_keys = np.setdiff1d(wkey, ukey, assume_unique=True)
    else:
        wire_keys = np.zeros(0, np.int64)
    n_wire = len(wire_keys)

    # Non-manifold vertices: join, at each corner's vertex, the half-edge nodes of the two
    # edges that meet there; a vertex whose nodes fall into several groups has several fans.
    prev = corner - 1
    first = prev < starts[face_of_corner]
    prev[first] = (starts + sizes - 1)[face_of_corner[first]]
    e_out = inv  # edge corner -> next, incident to cv[corner] as its endpoint
    e_in = inv[prev]  # edge prev -> corner
    node_out = e_out * 2 + (cv != lo[corner]).astype(np.int64)
    lo_in = lo[prev]
    node_in = e_in * 2 + (cv != lo_in).astype(np.int64)
    nm_vertices = 0
    if nc:
        _, labels = _components(2 * n_face_edges, node_in, node_out)
        pairs = unique(cv * (2 * n_face_edges) + labels[node_out])
        fans = np.bincount(pairs // (2 * n_face_edges), minlength=nv)
        nm_vertices = int((fans > 1).sum())

    # Connected pieces over face edges and wire edges; loose vertices are pieces of their own.
    ea = np.concatenate([lo if nc else np.zeros(0, np.int64), wire_keys // max(nv, 1)])
    eb = np.concatenate([hi if nc else np.zeros(0, np.int64), wire_keys % max(nv, 1)])
    used = np.zeros(nv, bool)
    used[ea] = True
    used[eb] = True
    loose_vertices = int(nv - used.sum())
    n_parts, part = _components(nv, ea, eb) if nv else (0, np.zeros(0, np.int64))
    n_parts = int(n_parts) - loose_vertices

    tris, tri_face = fan_triangles(mesh)
    p0, p1, p2 = v[tris[:, 0]], v[tris[:, 1]], v[tris[:, 2]]
    cross = np.cross(p1 - p0, p2 - p0)
    tri_area = 0.5 * np.linalg.norm(cross, axis=1)
    face_area = np.bincount(tri_face, weights=tri_area, minlength=nf)
    extent = float(np.ptp(v, axis=0).max()) if nv else 0.0

    # Positions: vertices at one float32 point (what a file reader merges).
    twin, coincident = coincident_vertices(v)
    edge_len = np.linalg.norm(v[b] - v[a], axis=1)  # each corner's edge (a, b as above)
    perimeter = np.bincount(face_of_corner, weights=edge_len, minlength=nf)
    is_degenerate = 2 * face_area <= ZERO_WIDTH * max(extent, 1e-30) * perimeter

    # Closed shells: face-connected pieces whose own edges are all used twice, consistently,
    # with no vertex sharing its position with another and no zero-area face.
    closed_shells = 0
    if nf:
        piece_of_face = part[cv[starts]]
        bad_edge = (counts != 2) | (forward != 1)
        bad_piece = np.zeros(nv, bool)
        bad_piece[part[lo[bad_edge[inv]]]] = True
        if coincident:  # a piece is itself closed unless two of ITS vertices coincide
            own_twin, _ = coincident_vertices(v[twin], part[twin])
            bad_piece[part[twin][own_twin]] = True
        bad_piece[piece_of_face[is_degenerate]] = True
        face_pieces = unique(piece_of_face)
        closed_shells = int((~bad_piece[face_pieces]).sum())

    topo_manifold = nf > 0 and non_manifold_e == 0 and nm_vertices == 0 and inconsistent == 0
    topo_closed = bool(topo_manifold and boundary == 0)
    is_manifold = bool(topo_manifold and coincident == 0)
    degenerate = int(is_degenerate.sum())
    watertight = bool(is_manifold and boundary == 0 and degenerate == 0)
    volume = None
    if topo_closed:
        volume = signed_volume(v, tris)  # about the centroid: exact for a closed surface
    elif volume_always and nf:
        volume = signed_volume(v, tris, about=(0.0, 0.0, 0.0))  # an open one: origin-bound
    return {
        "vertices": nv,
        "edges": int(n_face_edges + n_wire),
        "faces": nf,
        "triangles": len(tris),
        "bbox_min": v.min(axis=0).tolist() if nv else [0.0, 0.0, 0.0],
        "bbox_max": v.max(axis=0).tolist() if nv else [0.0, 0.0, 0.0],
        "dimensions": np.ptp(v, axis=0).tolist() if nv else [0.0, 0.0, 0.0],
        "area": float(tri_area.sum()),
        "volume": volume,
        "boundary_edges": boundary,
        "non_manifold_edges": non_manifold_e,
        "non_manifold_vertices": nm_vertices,
        "inconsistent_edges": inconsistent,
        "wire_edges": int(n_wire),
        "loose_vertices": loose_vertices,
        "degenerate_faces": degenerate,
        "coincident_vertices": coincident,
        "parts": n_parts,
        "closed_shells": closed_shells,
        "is_manifold": is_manifold,
        "watertight": watertight,
    }
