"""From a graph to sweepable branches (catalogue Sez. 13: "the graph thinks, kinematics builds").

The technique: server/catalogue/techniques/graph-loft.toml.

A branch is a maximal chain of nodes between junctions / leaves (every interior node has
degree 2): a polyline of node indices with the node radii carried along. Branches are what
the sweep turns into tubes (recipes.sweep.sweep along rotation-minimizing frames), and the
tubes are later joined by a boolean union in Blender.

- ``tree_branches``: from a forest (nodes, parent), each branch oriented root -> leaf; a
  branch that starts at a fork takes its own radius (its second node's) at the fork, so a
  thin child does not start as thick as its parent.
- ``graph_branches``: from any graph (nodes, edges); isolated cycles come back closed.
- ``edge_branches``: every edge its own 2-point branch (the wire-frame look).
- ``smooth_branch`` / ``resample_branch``: Chaikin corner cutting (Chaikin 1974) keeping the
  ends, and arc-length resampling (linear or interpolating cubic spline) at a given spacing,
  so sweeps look round; ends are kept, so branches still meet at their junctions.
- ``sweep_branches``: one tube per branch; ends flagged as meeting other branches are pushed
  ``extend`` x radius further along the branch's own line, into the neighbour, so the union
  is connected.
- ``junction_spheres``: an icosphere of the node's radius at every junction (degree >= 3,
  and forks of a tree): round joints for the union.

Chains are found without a per-node Python loop: degree-2 nodes are grouped into components
(scipy csgraph), and one breadth-first search from a virtual source linked to one end of
every chain orders all chains at once. Per-branch work (smoothing, sweeping) loops over
branches, not points.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.interpolate import make_interp_spline
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components

from . import checks, primitives
from .errors import InvalidInput
from .frames import rotation_minimizing_frames
from .graph import check_edges, dedupe_edges, tree_depths
from .mesh import MeshArrays
from .sweep import sweep

#: Most branches one call sweeps.
MAX_BRANCHES = 200_000


@dataclass
class Branch:
    """One chain. nodes (k,) int64 graph node indices (-1 for points made by resampling);
    points (k, 3) float64; radii (k,) float64 or None; closed: a loop (first point not
    repeated at the end); extend_start / extend_end: that end meets other branches."""

    nodes: np.ndarray
    points: np.ndarray
    radii: np.ndarray | None
    closed: bool = False
    extend_start: bool = False
    extend_end: bool = False

    @property
    def length(self) -> float:
        pts = np.vstack([self.points, self.points[:1]]) if self.closed else self.points
        return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


def _radii(radii: Any, n: int) -> np.ndarray | None:
    return None if radii is None else checks.positive_array(radii, "radii", n)


def _chains(n: int, e: np.ndarray, force_break: np.ndarray) -> tuple[list[np.ndarray], list[bool]]:
    """Maximal chains of an undirected simple graph: (list of node-index arrays, closed flags).

    Break nodes: degree != 2 or force_break. A chain runs break -> degree-2 nodes -> break;
    an edge between two break nodes is a 2-node chain; a component of degree-2 nodes with no
    break node is a closed loop (returned without repeating its first node).
    """
    deg = np.bincount(e.ravel(), minlength=n)
    brk = (deg != 2) | force_break
    a, b = e[:, 0], e[:, 1]
    both_break = brk[a] & brk[b]
    chains: list[np.ndarray] = [row for row in e[both_break]]
    closed: list[bool] = [False] * len(chains)
    inner_e = ~brk[a] & ~brk[b]
    mixed = brk[a] ^ brk[b]
    mid = np.flatnonzero(~brk & (deg > 0))
    if len(mid) == 0:
        return chains, closed
    ea, eb = a[inner_e], b[inner_e]
    g = coo_matrix((np.ones(len(ea)), (ea, eb)), shape=(n, n))
    _, comp = connected_components(g, directed=False)
    # Attachment edges: (component, inner node, break node).
    ma, mb = a[mixed], b[mixed]
    inner = np.where(brk[ma], mb, ma)
    outer = np.where(brk[ma], ma, mb)
    ccomp = comp[inner]
    uc, mid_comp = np.unique(comp[mid], return_inverse=True)
    mid_comp = mid_comp.ravel()
    n_att = np.bincount(np.searchsorted(uc, ccomp), minlength=len(uc))
    # Source of every chain component: the inner end of its first attachment, or (loops)
    # its smallest node, whose first loop edge is cut so the BFS runs one way round.
    src = np.full(len(uc), -1, np.int64)
    att_c = np.searchsorted(uc, ccomp)
    order = np.lexsort((np.arange(len(inner)), att_c))
    first_att = order[np.r_[True, att_c[order][1:] != att_c[order][:-1]]] if len(order) else order
    src[att_c[first_att]] = inner[first_att]
    loop = n_att == 0
    keep_e = np.ones(len(ea), bool)
    if loop.any():
        loop_min = np.full(len(uc), np.iinfo(np.int64).max)
        np.minimum.at(loop_min, mid_comp, mid)
        src[loop] = loop_min[loop]
        is_loop_src = np.zeros(n, bool)
        is_loop_src[src[loop]] = True
        touch = np.flatnonzero(is_loop_src[ea] | is_loop_src[eb])
        node_of = np.where(is_loop_src[ea[touch]], ea[touch], eb[touch])
        # cut one edge per loop source: the first edge that touches it
        o = np.lexsort((touch, node_of))
        firsts = o[np.r_[True, node_of[o][1:] != node_of[o][:-1]]]
        keep_e[touch[firsts]] = False
    va = np.concatenate([ea[keep_e], np.full(len(uc), n)])
    vb = np.concatenate([eb[keep_e], src])
    g2 = coo_matrix((np.ones(len(va)), (va, vb)), shape=(n + 1, n + 1)).tocsr()
    bfs = breadth_first_order(g2, n, directed=False, return_predecessors=False)
    rank = np.full(n + 1, -1, np.int64)
    rank[bfs] = np.arange(len(bfs))
    # Attachments: the one at the source end goes first (key -1), the other last.
    att_is_src = inner == src[att_c]
    o = np.lexsort((~att_is_src, att_c))
    second = np.zeros(len(o), bool)
    second[1:] = att_c[o][1:] == att_c[o][:-1]
    key_att = np.where(second, np.iinfo(np.int64).max, -1)
    comp_all = np.concatenate([mid_comp, att_c[o]])
    key_all = np.concatenate([rank[mid], key_att])
    node_all = np.concatenate([mid, outer[o]])
    srt = np.lexsort((key_all, comp_all))
    split = np.flatnonzero(np.diff(comp_all[srt])) + 1
    for c, part in zip(range(len(uc)), np.split(node_all[srt], split), strict=True):
        chains.append(part)
        closed.append(bool(loop[c]))
    return chains, closed


def graph_branches(nodes: Any, edges: Any, radii: Any = None) -> list[Branch]:
    """Branches of an undirected graph: nodes (n, 3), edges (e, 2) (duplicates merged),
    radii None, scalar or (n,) > 0. Ends at nodes of degree >= 3 are flagged to extend."""
    pts = checks.points(nodes, "nodes", min_count=1)
    n = len(pts)
    e = dedupe_edges(check_edges(edges, n), n)
    r = _radii(radii, n)
    deg = np.bincount(e.ravel(), minlength=n)
    chains, closed = _chains(n, e, np.zeros(n, bool))
    return [
        Branch(
            nodes=c,
            points=pts[c],
            radii=None if r is None else r[c],
            closed=cl,
            extend_start=bool(not cl and deg[c[0]] >= 3),
            extend_end=bool(not cl and deg[c[-1]] >= 3),
        )
        for c, cl in zip(chains, closed, strict=True)
    ]


def tree_branches(nodes: Any, parent: Any, radii: Any = None) -> list[Branch]:
    """Branches of a forest: nodes (n, 3), parent (n,) (-1 roots), radii None/scalar/(n,).

    Each branch runs from a root or a fork toward the leaves; a branch starting at a fork (a
    node with >= 2 children, or any non-root start) is flagged extend_start and takes its
    second node's radius at the fork."""
    pts = checks.points(nodes, "nodes", min_count=1)
    n = len(pts)
    depth = tree_depths(parent, "parent")
    if len(depth) != n:
        raise InvalidInput("parent", f"needs {n} entries (one per node), got {len(depth)}")
    p = np.asarray(parent, dtype=np.int64)
    r = _radii(radii, n)
    child = np.flatnonzero(p >= 0)
    e = np.stack([p[child], child], axis=1)
    chains, _ = _chains(n, e, p < 0)
    kids = np.bincount(p[child], minlength=n)
    out = []
    for c in chains:
        if depth[c[0]] > depth[c[-1]]:
            c = c[::-1]
        rad = None if r is None else r[c].copy()
        fork = bool(p[c[0]] >= 0 or kids[c[0]] >= 2)
        if rad is not None and fork and len(c) > 1:
            rad[0] = rad[1]
        out.append(Branch(nodes=c, points=pts[c], radii=rad, extend_start=bool(fork)))
    return out


def edge_branches(nodes: Any, edges: Any, radii: Any = None) -> list[Branch]:
    """Every unique edge as its own 2-point branch; ends shared with other edges extend."""
    pts = checks.points(nodes, "nodes", min_count=2)
    n = len(pts)
    e = dedupe_edges(check_edges(edges, n), n)
    r = _radii(radii, n)
    deg = np.bincount(e.ravel(), minlength=n)
    return [
        Branch(
            nodes=row,
            points=pts[row],
            radii=None if r is None else r[row],
            extend_start=bool(deg[row[0]] >= 2),
            extend_end=bool(deg[row[1]] >= 2),
        )
        for row in e
    ]


def smooth_branch(branch: Branch, iterations: int = 2) -> Branch:
    """Chaikin corner cutting, `iterations` (0..6) times; an open branch keeps both ends.

    Each pass replaces segment (P_i, P_i+1) by its 1/4 and 3/4 points (radii alike): the
    limit is the quadratic B-spline of the polyline."""
    k = checks.integer(iterations, "iterations", 0, 6)
    pts = branch.points
    rad = branch.radii
    for _ in range(k):
        if len(pts) < 3 and not branch.closed:
            break
        pts = _chaikin(pts, branch.closed)
        rad = None if rad is None else _chaikin(rad[:, None], branch.closed)[:, 0]
    return Branch(
        nodes=np.full(len(pts), -1, np.int64) if k else branch.nodes,
        points=pts,
        radii=rad,
        closed=branch.closed,
        extend_start=branch.extend_start,
        extend_end=branch.extend_end,
    )


def _chaikin(p: np.ndarray, closed: bool) -> np.ndarray:
    q = np.roll(p, -1, axis=0) if closed else p[1:]
    a = p if closed else p[:-1]
    cut = np.stack([0.75 * a + 0.25 * q, 0.25 * a + 0.75 * q], axis=1).reshape(-1, p.shape[1])
    return cut if closed else np.vstack([p[:1], cut, p[-1:]])


def resample_branch(branch: Branch, spacing: float, method: str = "spline") -> Branch:
    """Points every ~spacing (model units, > 0) along the branch, ends kept.

    method "spline": interpolating cubic spline in chord-length parameter (periodic for a
    loop); "linear": along the polyline. Radii are interpolated linearly in arc length."""
    h = checks.number(spacing, "spacing", lo=0.0, lo_open=True)
    if method not in ("spline", "linear"):
        raise InvalidInput("method", f"must be 'spline' or 'linear', got {method!r}")
    pts = np.vstack([branch.points, branch.points[:1]]) if branch.closed else branch.points
    rad = branch.radii
    if rad is not None and branch.closed:
        rad = np.concatenate([rad, rad[:1]])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    keep = np.r_[True, seg > 1e-12]
    pts = pts[keep]
    rad = None if rad is None else rad[keep]
    s = np.concatenate([[0.0], np.cumsum(seg[seg > 1e-12])])
    total = s[-1]
    if len(pts) < 2 or total <= 0:
        return branch
    count = max(2, int(np.ceil(total / h)) + 1)
    t = np.linspace(0.0, total, count)
    if method == "spline" and len(pts) >= 3:
        if branch.closed:
            spl = make_interp_spline(s, pts, k=3, bc_type="periodic") if len(pts) >= 4 else None
        else:
            spl = make_interp_spline(s, pts, k=min(3, len(pts) - 1))
        if spl is None:
            new = np.stack([np.interp(t, s, pts[:, c]) for c in range(3)], 1)
        else:
            # Uniform in the spline's own arc length (it is longer than the chords): a dense
            # evaluation gives arc length as a function of the parameter, inverted by interp.
            dense_t = np.linspace(0.0, total, 8 * count)
            dense = spl(dense_t)
            arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
            count = max(2, int(np.ceil(arc[-1] / h)) + 1)
            t = np.interp(np.linspace(0.0, arc[-1], count), arc, dense_t)
            new = spl(t)
    else:
        new = np.stack([np.interp(t, s, pts[:, c]) for c in range(3)], 1)
    new_r = None if rad is None else np.interp(t, s, rad)
    if branch.closed:
        new = new[:-1]
        new_r = None if new_r is None else new_r[:-1]
    return Branch(
        nodes=np.full(len(new), -1, np.int64),
        points=new,
        radii=new_r,
        closed=branch.closed,
        extend_start=branch.extend_start,
        extend_end=branch.extend_end,
    )


def sweep_branches(
    branches: list[Branch],
    segments: int = 16,
    caps: bool = True,
    extend: float = 0.5,
    max_vertices: int | None = None,
) -> list[MeshArrays]:
    """One tube per branch (recipes.sweep.sweep along rotation-minimizing frames).

    branches: with radii (model units). segments: 3..512 around. caps: close open tubes
    (closed manifolds). extend: ends flagged extend_start / extend_end move outward along
    the branch's end segment by extend x the radius there (0..4), into the neighbouring
    tubes, so a union of the tubes is connected. Loops sweep closed (no caps needed).
    max_vertices: cap on the total vertex count (checked before any tube is built).
    Returns a list of MeshArrays, one per branch with at least 2 distinct points.
    """
    if len(branches) > MAX_BRANCHES:
        raise InvalidInput("branches", f"has {len(branches):,} branches, at most {MAX_BRANCHES:,}")
    k = checks.integer(segments, "segments", 3, 512)
    ext = checks.number(extend, "extend", lo=0.0, hi=4.0)
    checks.vertex_cap(sum(len(b.points) for b in branches) * k, max_vertices, "branches")
    out = []
    for i, b in enumerate(branches):
        if b.radii is None:
            raise InvalidInput(f"branches[{i}].radii", "are needed to sweep (give radii)")
        pts = b.points.astype(np.float64).copy()
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        keep = np.r_[True, seg > 1e-9 * max(float(seg.max()) if len(seg) else 0.0, 1e-30)]
        pts, rad = pts[keep], b.radii[keep]
        if len(pts) < 2 or (b.closed and len(pts) < 3):
            continue
        if not b.closed and ext > 0:
            if b.extend_start:
                t0 = pts[0] - pts[1]
                pts[0] = pts[0] + ext * rad[0] * t0 / np.linalg.norm(t0)
            if b.extend_end:
                t1 = pts[-1] - pts[-2]
                pts[-1] = pts[-1] + ext * rad[-1] * t1 / np.linalg.norm(t1)
        frames = rotation_minimizing_frames(
            pts, closed=b.closed, tangent_mode="chord" if len(pts) < 4 else "spline"
        )
        out.append(sweep(frames, segments=k, radius=rad, closed=b.closed, caps=caps))
    return out


def junctions(parent_or_edges: Any, n_nodes: int, tree: bool) -> np.ndarray:
    """Indices of junction nodes: tree -> nodes with >= 2 children; graph -> degree >= 3."""
    if tree:
        p = np.asarray(parent_or_edges, dtype=np.int64)
        return np.flatnonzero(np.bincount(p[p >= 0], minlength=n_nodes) >= 2)
    e = dedupe_edges(check_edges(parent_or_edges, n_nodes), n_nodes)
    return np.flatnonzero(np.bincount(e.ravel(), minlength=n_nodes) >= 3)


def junction_spheres(
    nodes: Any,
    radii: Any,
    parent: Any = None,
    edges: Any = None,
    subdivisions: int = 2,
    scale: float = 1.0,
) -> MeshArrays:
    """Icospheres of radius scale x radii[j] at every junction j (give parent or edges).

    nodes (n, 3), radii (n,) or scalar > 0, subdivisions 0..5, scale in (0, 4]. Returns one
    MeshArrays (closed shells; material_indices = junction order), empty if no junction."""
    pts = checks.points(nodes, "nodes", min_count=1)
    n = len(pts)
    r = checks.positive_array(radii, "radii", n)
    sc = checks.number(scale, "scale", lo=0.0, hi=4.0, lo_open=True)
    if (parent is None) == (edges is None):
        raise InvalidInput("parent", "give exactly one of parent (a tree) or edges (a graph)")
    j = junctions(parent if parent is not None else edges, n, tree=parent is not None)
    if len(j) == 0:
        return MeshArrays(vertices=np.zeros((0, 3), np.float32))
    return primitives.spheres_at(pts[j], r[j] * sc, subdivisions)
