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

from . import aside, native
from .mesh import MeshArrays
from .meshops import six_volume_terms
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

#: From this many vertices the kernels' positions and geometry run beside their topology
#: (_native_stats): below it the thread hand-off costs what it saves (capped tubes, medians on
#: this project's 2-core machine: 1,920 vertices 0.23 ms either way; 4,800 vertices 0.45 ms
#: inline, 0.35 ms beside; 64,000 vertices 5.2 ms, 3.0 ms).
_ASIDE = 4_000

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


def _closed_twins(
    a: np.ndarray, b: np.ndarray, nv: int
) -> tuple[np.ndarray, np.ndarray, int] | None:
    """(twin (c,) int64: for every corner's directed edge a -> b, the corner whose edge is
    b -> a; the sorted edge keys (lo << bits) | hi, (c / 2,) int64; bits), when the faces
    are closed and consistently oriented (every undirected edge traversed exactly twice,
    once each way, none from a vertex to itself); else None.

    The fast path of mesh_stats: one sort of the forward half-edges (a < b) and one of the
    backward ones, each key packed with its corner index in the low bits (no argsort: ~5x
    slower than a sort here); the two sorted edge lists are equal and strictly increasing
    exactly when the condition holds."""
    nc = len(a)
    vbits, cbits = max(nv - 1, 1).bit_length(), max(nc - 1, 1).bit_length()
    if nc == 0 or nc % 2 or 2 * vbits + cbits > 62 or bool((a == b).any()):
        return None
    fw = a < b
    cf = np.flatnonzero(fw)
    cb = np.flatnonzero(~fw)
    if len(cf) != len(cb):
        return None
    sf = np.sort((((a[cf] << vbits) | b[cf]) << cbits) | cf)
    sb = np.sort((((b[cb] << vbits) | a[cb]) << cbits) | cb)
    ef, eb = sf >> cbits, sb >> cbits
    if not np.array_equal(ef, eb) or not bool((ef[1:] > ef[:-1]).all()):
        return None
    twin = np.empty(nc, np.int64)
    low = (1 << cbits) - 1
    pf, pb = sf & low, sb & low
    twin[pf] = pb
    twin[pb] = pf
    return twin, ef, vbits


def _bowtie_vertices(cv: np.ndarray, prev: np.ndarray, twin: np.ndarray, deg: np.ndarray) -> int:
    """Vertices of a closed, consistently oriented mesh (twin from _closed_twins; deg (nv,)
    corners at each vertex) whose corners form more than one fan: walk each vertex's corners
    one fan step at a time (corner c -> twin[prev[c]], the next face about the vertex); a
    walk back at its start before it has visited every corner of its vertex found a second
    fan. (The fans are the cycles of that step, as the general path's half-edge groups.)"""
    first = np.empty(len(deg), np.int64)
    first[cv] = np.arange(len(cv))
    vid = np.flatnonzero(deg > 1)
    start = first[vid]
    left = deg[vid] - 1  # fan steps before the walk is due back
    c = start
    bad = 0
    while len(c):
        c = twin[prev[c]]
        back = c == start
        bad += int(np.count_nonzero(back & (left > 0)))
        left -= 1
        go = ~back & (left > 0)
        c, start, left = c[go], start[go], left[go]
    return bad


def _general_topology(
    a: np.ndarray, b: np.ndarray, prev: np.ndarray, wkey: np.ndarray, nv: int
) -> tuple[int, int, int, int, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Edge table of any mesh by np.unique (with counts: numpy sorts): (face edges,
    boundary, non-manifold and inconsistent edges, non-manifold vertices, wire edge keys
    lo * nv + hi, component edge endpoints ea, eb, vertices of bad edges)."""
    m = max(nv, 1)
    cv = a
    nc = len(cv)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    ukey, inv, counts = np.unique(lo * m + hi, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    n_face_edges = len(ukey)
    forward = np.bincount(inv, weights=(a < b), minlength=n_face_edges)
    boundary = int((counts == 1).sum())
    non_manifold_e = int((counts > 2).sum())
    inconsistent = int(((counts == 2) & (forward != 1)).sum())
    wire_keys = np.setdiff1d(wkey, ukey, assume_unique=True)

    # Non-manifold vertices: join, at each corner's vertex, the half-edge nodes of the two
    # edges that meet there; a vertex whose nodes fall into several groups has several fans.
    e_out = inv  # edge corner -> next, incident to cv[corner] as its endpoint
    e_in = inv[prev]  # edge prev -> corner
    node_out = e_out * 2 + (cv != lo).astype(np.int64)
    node_in = e_in * 2 + (cv != lo[prev]).astype(np.int64)
    nm_vertices = 0
    if nc:
        _, labels = _components(2 * n_face_edges, node_in, node_out)
        pairs = unique(cv * (2 * n_face_edges) + labels[node_out])
        fans = np.bincount(pairs // (2 * n_face_edges), minlength=nv)
        nm_vertices = int((fans > 1).sum())
    ea = np.concatenate([lo, wire_keys // m])
    eb = np.concatenate([hi, wire_keys % m])
    bad_edge = (counts != 2) | (forward != 1)
    return (
        n_face_edges, boundary, non_manifold_e, inconsistent, nm_vertices, wire_keys,
        ea, eb, lo[bad_edge[inv]],
    )  # fmt: skip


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
    edge has two consistently oriented faces, whatever the positions. Triangles are the
    faces' fans (mesh.fan_triangles), area and volume summed over them.

    Computed by the compiled kernels (recipes/native/src/measure.c, `_native_stats`) where
    the library is built, else by numpy (`_numpy_mesh_stats`); both give the same dict, the
    numbers the one general path gave (tests/core/test_measure_fast.py,
    test_native_measure.py).
    """
    stats = _native_stats(mesh, volume_always)
    if stats is not None:
        return stats
    return _numpy_mesh_stats(mesh, volume_always)


def _numpy_mesh_stats(mesh: MeshArrays, volume_always: bool = False) -> dict[str, Any]:
    """mesh_stats by numpy and scipy. A closed, consistently oriented mesh (the usual
    answer) takes a fast path of two sorts and a walk about each vertex (_closed_twins,
    _bowtie_vertices); any other mesh the general one (edge table by np.unique, fans as
    graph components)."""
    v = mesh.vertices.astype(np.float64)
    nv = len(v)
    sizes = mesh.face_sizes.astype(np.int64)
    nf = len(sizes)
    starts = mesh.face_starts.astype(np.int64)
    cv = mesh.corner_verts.astype(np.int64)
    nc = len(cv)
    m = max(nv, 1)

    # Corners lie face after face; each corner's directed edge runs from its vertex (a) to
    # the next corner's in its face (b); prev is the corner before it in its face.
    face_of_corner = np.repeat(np.arange(nf), sizes)
    full = sizes > 0
    first_c, last_c = starts[full], (starts + sizes - 1)[full]
    b = np.empty(nc, np.int64)
    b[:-1] = cv[1:]
    b[last_c] = cv[first_c]
    prev = np.arange(-1, nc - 1)
    prev[first_c] = last_c
    a = cv
    wire = mesh.edges.astype(np.int64)
    wlo, whi = np.minimum(wire[:, 0], wire[:, 1]), np.maximum(wire[:, 0], wire[:, 1])

    closed = _closed_twins(a, b, nv)
    bad_edge_vertices = np.zeros(0, np.int64)
    if closed is not None:
        twin, ekey, vbits = closed
        n_face_edges = len(ekey)
        boundary = non_manifold_e = inconsistent = 0
        low = (1 << vbits) - 1
        elo, ehi = ekey >> vbits, ekey & low
        wk = unique((wlo << vbits) | whi)  # the listed edges, keyed as ekey
        if len(wk) == n_face_edges and np.array_equal(wk, ekey):
            wk = wk[:0]  # the usual read-back: exactly the faces' edges
        else:
            wk = wk[ekey[np.minimum(np.searchsorted(ekey, wk), n_face_edges - 1)] != wk]
        wire_keys = (wk >> vbits) * m + (wk & low)
        deg = np.bincount(cv, minlength=nv)
        nm_vertices = _bowtie_vertices(cv, prev, twin, deg)
        ea = np.concatenate([elo, wire_keys // m])
        eb = np.concatenate([ehi, wire_keys % m])
    else:
        wkey = unique(wlo * m + whi)
        (
            n_face_edges, boundary, non_manifold_e, inconsistent, nm_vertices, wire_keys,
            ea, eb, bad_edge_vertices,
        ) = _general_topology(a, b, prev, wkey, nv)  # fmt: skip
    n_wire = len(wire_keys)

    # Connected pieces over face edges and wire edges; loose vertices are pieces of their own.
    used = np.zeros(nv, bool)
    used[ea] = True
    used[eb] = True
    loose_vertices = int(nv - used.sum())
    n_parts, part = _components(nv, ea, eb) if nv else (0, np.zeros(0, np.int64))
    n_parts = int(n_parts) - loose_vertices

    # Geometry on coordinate columns per corner: 1-D gathers (several times faster than row
    # gathers of an (n, 3) array); the arithmetic is np.cross / np.linalg.norm's, term by
    # term, so every number is the one they give.
    cols = [np.ascontiguousarray(v[:, k])[cv] for k in range(3)]  # each corner's x, y, z
    # Fan triangles (mesh.fan_triangles' order): (face's first corner, c, c + 1) for every
    # corner c that is neither the first nor the last of its face.
    mid = np.ones(nc, bool)
    mid[first_c] = False
    mid[last_c] = False
    t1 = np.flatnonzero(mid)
    tri_face = face_of_corner[t1]
    t0 = starts[tri_face]
    tri = [(c[t0], c[t1], c[t1 + 1]) for c in cols]  # per coordinate: the three corners'
    (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = tri
    ux, uy, uz = x1 - x0, y1 - y0, z1 - z0
    wx, wy, wz = x2 - x0, y2 - y0, z2 - z0
    cx, cy, cz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    tri_area = 0.5 * np.sqrt(cx * cx + cy * cy + cz * cz)
    face_area = np.bincount(tri_face, weights=tri_area, minlength=nf)
    extent = float(np.ptp(v, axis=0).max()) if nv else 0.0

    # Positions: vertices at one float32 point (what a file reader merges).
    twin_v, coincident = coincident_vertices(v)
    d2 = np.zeros(nc)
    for c in cols:  # each corner's edge a -> b, squared length
        cb = np.empty(nc)
        cb[:-1] = c[1:]
        cb[last_c] = c[first_c]
        cb -= c
        d2 += cb * cb
    perimeter = np.bincount(face_of_corner, weights=np.sqrt(d2), minlength=nf)
    is_degenerate = 2 * face_area <= ZERO_WIDTH * max(extent, 1e-30) * perimeter

    # Closed shells: face-connected pieces whose own edges are all used twice, consistently,
    # with no vertex sharing its position with another and no zero-area face.
    closed_shells = 0
    if nf:
        piece_of_face = part[cv[starts]]
        bad_piece = np.zeros(nv, bool)
        bad_piece[part[bad_edge_vertices]] = True
        if coincident:  # a piece is itself closed unless two of ITS vertices coincide
            own_twin, _ = coincident_vertices(v[twin_v], part[twin_v])
            bad_piece[part[twin_v][own_twin]] = True
        bad_piece[piece_of_face[is_degenerate]] = True
        face_pieces = unique(piece_of_face)
        closed_shells = int((~bad_piece[face_pieces]).sum())

    topo_manifold = nf > 0 and non_manifold_e == 0 and nm_vertices == 0 and inconsistent == 0
    topo_closed = bool(topo_manifold and boundary == 0)
    is_manifold = bool(topo_manifold and coincident == 0)
    degenerate = int(is_degenerate.sum())
    watertight = bool(is_manifold and boundary == 0 and degenerate == 0)
    volume = None
    if topo_closed or (volume_always and nf):
        # meshops.signed_volume's sum: about the centroid (exact for a closed surface) or,
        # for an open one, the origin.
        apex = v.mean(axis=0) if topo_closed else np.zeros(3)
        volume = float(six_volume_terms(tri, apex).sum() / 6.0)
    return {
        "vertices": nv,
        "edges": int(n_face_edges + n_wire),
        "faces": nf,
        "triangles": len(t1),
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


def _native_stats(
    mesh: MeshArrays, volume_always: bool = False, general_only: bool = False
) -> dict[str, Any] | None:
    """mesh_stats by the compiled kernels (recipes/native/src/measure.c), or None where they
    are absent (not built, BP_NATIVE=0) or decline the input (a layout MeshArrays does not
    make: a face of no corner, an index out of range, another dtype): the numpy path then
    answers. The same definitions and the same numbers, float for float: the kernels repeat
    the numpy path's arithmetic in its order (np.sum's pairwise order included).
    general_only: every vertex by the kernel's general case (tests compare it with the
    fast case for closed vertices).

    From _ASIDE vertices on, the positions and the geometry run on the worker thread
    (recipes/aside.py) while the topology runs here: they read only the positions and the
    faces. The geometry cannot wait for the topology's verdict, so it takes the apex a
    closed mesh takes (the vertices' mean); an open mesh asked for its volume
    (volume_always) has its geometry run again about the origin. The closed shells come
    from the topology's last pass, or from bp_mesh_shells once the zero-width faces and the
    coincident vertices are known, where there are any."""
    P, I64, F64 = native.P, native.I64, native.F64
    topology = native.function(
        "bp_mesh_topology", I64, I64, I64, P, P, I64, P, I64, P, I64, P, P, P
    )  # fmt: skip
    geometry = native.function(
        "bp_mesh_geometry", I64, I64, P, I64, P, P, I64, P, P, F64, I64, P, P, P
    )  # fmt: skip
    positions = native.function("bp_vertex_positions", I64, I64, P, P, P)
    shells_of = native.function("bp_mesh_shells", I64, I64, I64, P, P, P, P, P)
    if topology is None or geometry is None or positions is None or shells_of is None:
        return None  # (a library older than bp_mesh_shells has the older geometry kernel)
    vf, cv, starts, sizes = mesh.vertices, mesh.corner_verts, mesh.face_starts, mesh.face_sizes
    wire = mesh.edges
    arrays: list[tuple[np.ndarray, Any, int]] = [
        (vf, np.float32, 2), (cv, np.int32, 1), (starts, np.int32, 1), (sizes, np.int32, 1),
        (wire, np.int32, 2),
    ]  # fmt: skip
    for arr, dtype, ndim in arrays:
        if arr.dtype != dtype or arr.ndim != ndim or not arr.flags.c_contiguous:
            return None
    if vf.shape[1] != 3 or wire.shape[1] != 2 or len(starts) != len(sizes):
        return None
    nv, nf, nc, nw = len(vf), len(sizes), len(cv), len(wire)

    i32, u8, f32, f64 = np.int32, np.uint8, np.float32, np.float64
    ptr = native.ptr
    twin = np.empty(nv, u8)
    box = np.zeros(9)  # min, max and sum of the coordinates
    sums = np.zeros(2)
    counts = np.zeros(2, np.int64)
    zero_width = np.empty(nf, u8)

    def run_geometry(apex: np.ndarray) -> int:
        extent = float((box[3:6] - box[0:3]).max()) if nv else 0.0
        return int(geometry(
            nv, ptr(vf, f32), nf, ptr(starts, i32), ptr(sizes, i32), nc, ptr(cv, i32),
            ptr(apex, f64), ZERO_WIDTH * max(extent, 1e-30), int(nf > 0), ptr(sums, f64),
            ptr(counts, np.int64), ptr(zero_width, u8),
        ))  # fmt: skip

    def positions_and_geometry() -> tuple[int, int]:
        coincident = int(positions(nv, ptr(vf, f32), ptr(twin, u8), ptr(box, f64)))
        if coincident < 0:
            return coincident, 0
        apex = box[6:9] / nv if nv else np.zeros(3)  # v.mean(axis=0)'s division
        return coincident, run_geometry(apex)

    later = aside.soon(positions_and_geometry, aside=nv >= _ASIDE)
    part = np.empty(nv, i32)  # each vertex's piece (its smallest vertex)
    bad = np.empty(nv, u8)  # pieces that are not closed shells
    topo = np.zeros(9, np.int64)
    topo[8] = -1  # (a library that predates the ninth result leaves it: bp_mesh_shells)
    status = topology(
        nv, nf, ptr(starts, i32), ptr(sizes, i32), nc, ptr(cv, i32), nw, ptr(wire, i32),
        int(general_only), ptr(part, i32), ptr(bad, u8), ptr(topo, np.int64),
    )  # fmt: skip
    coincident, geometry_status = later()
    if status < 0 or coincident < 0 or geometry_status < 0:
        return None
    n_face_edges, boundary, non_manifold_e, inconsistent, nm_vertices, n_wire, loose, n_parts = (
        int(x) for x in topo[:8]
    )
    topo_manifold = nf > 0 and non_manifold_e == 0 and nm_vertices == 0 and inconsistent == 0
    topo_closed = bool(topo_manifold and boundary == 0)
    want_volume = topo_closed or (volume_always and nf > 0)
    if want_volume and not topo_closed and run_geometry(np.zeros(3)) < 0:
        return None  # the volume about the origin, as the numpy path takes it when open
    if coincident and nf:  # a piece is itself closed unless two of ITS vertices coincide
        twin_v = twin.view(bool)
        own_twin, _ = coincident_vertices(vf[twin_v], part[twin_v])
        bad[part[twin_v][own_twin]] = 1
    n_tri, degenerate = (int(x) for x in counts)
    closed_shells = int(topo[8])  # right unless a piece has a zero-width face or twins
    if degenerate or (coincident and nf) or closed_shells < 0:
        closed_shells = int(
            shells_of(nv, nf, ptr(starts, i32), ptr(cv, i32), ptr(part, i32),
                      ptr(zero_width, u8), ptr(bad, u8))
        )  # fmt: skip
        if closed_shells < 0:
            return None
    lo, hi = box[0:3], box[3:6]
    dims = hi - lo  # np.ptp's subtraction

    is_manifold = bool(topo_manifold and coincident == 0)
    zeros = [0.0, 0.0, 0.0]
    return {
        "vertices": nv,
        "edges": n_face_edges + n_wire,
        "faces": nf,
        "triangles": n_tri,
        "bbox_min": lo.tolist() if nv else zeros,
        "bbox_max": hi.tolist() if nv else zeros,
        "dimensions": dims.tolist() if nv else zeros,
        "area": float(sums[0]),
        "volume": float(sums[1] / 6.0) if want_volume else None,
        "boundary_edges": boundary,
        "non_manifold_edges": non_manifold_e,
        "non_manifold_vertices": nm_vertices,
        "inconsistent_edges": inconsistent,
        "wire_edges": n_wire,
        "loose_vertices": loose,
        "degenerate_faces": degenerate,
        "coincident_vertices": coincident,
        "parts": n_parts,
        "closed_shells": closed_shells if nf else 0,
        "is_manifold": is_manifold,
        "watertight": bool(is_manifold and boundary == 0 and degenerate == 0),
    }
