"""The pure stages of build_coronary_tree: trunk paths on a surface, attractors, twig pruning.

Lengths are metres, points (n, 3) float64. The surface itself (nearest points, rays) is the
bridge's (a BVH over the heart's mesh); here it is a function ``project(points (n, 3)) ->
points (n, 3)`` that moves points onto the surface (offset outward as the caller wants).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.interpolate import make_interp_spline

from . import scatter
from .errors import InvalidInput
from .mesh import MeshArrays, fan_triangles
from .skeleton import tree_branches


def trunk_path(
    project: Callable[[np.ndarray], np.ndarray],
    waypoints: list[np.ndarray],
    step: float,
    start: np.ndarray | None = None,
) -> np.ndarray:
    """A smooth surface path (m, 3) from start (if given) through waypoints (each (3,)): a
    chord-length spline (cubic where there are 4 points or more) sampled densely, projected,
    then twice resampled every `step` (m) of arc length and projected again. Repeated points
    (closer than 1e-9 m) are dropped first."""
    pts = np.array(([start] if start is not None else []) + waypoints)
    keep = np.r_[True, np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9]
    pts = pts[keep]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    spl = make_interp_spline(s, pts, k=min(3, len(pts) - 1))
    dense = project(spl(np.linspace(0.0, s[-1], max(8, int(4 * s[-1] / step)))))
    for _ in range(2):
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
        count = max(2, round(arc[-1] / step) + 1)
        t = np.linspace(0.0, arc[-1], count)
        dense = project(np.stack([np.interp(t, arc, dense[:, c]) for c in range(3)], 1))
    return dense


def attractors_on(
    mesh: MeshArrays, count: int, seed: int, z_max: float, offset: float
) -> np.ndarray:
    """Up to count area-uniform points (k, 3) of the mesh's surface below height z_max (m),
    each pushed `offset` (m) outward along its face's normal (the face's first fan
    triangle's: exact for planar faces). Draws in rounds of max(64, 2 count) points (seeds
    seed, seed + 1, ..., at most 8 rounds); InvalidInput (attractor_max_height) when fewer
    than 10 points lie below z_max."""
    tris, face = fan_triangles(mesh)
    v = mesh.vertices.astype(np.float64)
    a, b, c = v[tris[:, 0]], v[tris[:, 1]], v[tris[:, 2]]
    cross = np.cross(b - a, c - a)
    normal = cross / np.maximum(np.linalg.norm(cross, axis=1, keepdims=True), 1e-300)
    out: list[np.ndarray] = []
    got, k, tries = 0, max(64, 2 * count), 0
    while got < count and tries < 8:
        pts, fidx = scatter.on_surface(mesh, k, seed + tries, return_faces=True)
        first = np.searchsorted(face, fidx)
        below = pts[:, 2] < z_max
        out.append(pts[below] + offset * normal[first[below]])
        got += int(below.sum())
        tries += 1
    pts = np.concatenate(out)[:count]
    if len(pts) < 10:
        raise InvalidInput(
            "attractor_max_height", f"leaves {len(pts)} attractors on the surface; raise it"
        )
    return pts


def prune_twigs(nodes: np.ndarray, parent: np.ndarray, n_fixed: int, min_len: float) -> np.ndarray:
    """Mask (n,) bool of the nodes kept when every terminal branch (a chain from a fork or a
    fixed node to a leaf) shorter than min_len (m) is cut off. nodes (n, 3); parent (n,) int
    links (-1 for roots); the first n_fixed nodes (the trunks) always stay, and a branch that
    runs through one of them is never cut."""
    keep = np.ones(len(nodes), bool)
    if min_len <= 0 or len(nodes) == n_fixed:
        return keep
    kids = np.bincount(parent[parent >= 0], minlength=len(nodes))
    for br in tree_branches(nodes, parent):
        c = br.nodes
        if len(c) < 2 or kids[c[-1]] != 0 or (c[1:] < n_fixed).any():
            continue
        if br.length < min_len:
            keep[c[1:]] = False
    return keep


def compact(
    nodes: np.ndarray, parent: np.ndarray, keep: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The kept nodes (k, 3) and their parent links (k,) renumbered; keep (n,) bool must keep
    every kept node's parent."""
    new = np.cumsum(keep) - 1
    p = parent[keep]
    return nodes[keep], np.where(p >= 0, new[np.maximum(p, 0)], -1)
