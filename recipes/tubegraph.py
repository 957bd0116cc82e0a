"""A graph with node radii as closed parts: swept tubes along its branches and junction spheres.

The parts are what a thick graph is made of before the bridge joins them by a boolean union
(blender_bridge.booleans.thick_graph): each one closed and outward-wound, in world units
(metres). Branches come from recipes.skeleton (a tree's chains, a graph's chains between forks,
or every edge alone), are smoothed (Chaikin) and swept along rotation-minimizing frames.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import checks, primitives
from .graph import components
from .mesh import MeshArrays
from .skeleton import Branch, graph_branches, smooth_branch, sweep_branches, tree_branches

#: Junction spheres are this much larger than the node radius: a sphere of exactly the tube's
#: radius is tangent to the tube's end ring there, and tangent surfaces leave the boolean
#: slivers (measured: 4 closed pieces of ~1e-10 m^3 next to one fork of a 16-part tree).
JUNCTION_SCALE = 1.03


def edge_pieces(
    nodes: np.ndarray, edges: np.ndarray, radii: np.ndarray, parent: np.ndarray | None
) -> list[Branch]:
    """Every edge its own 2-point branch; in a tree (parent (n,) links, -1 roots) an edge
    takes its child's radius (the segment's Murray radius), in a graph it tapers between its
    nodes' radii. nodes (n, 3), edges (e, 2) int, radii (n,) in metres. An end is flagged
    extend_* where its node joins 2 edges or more."""
    deg = np.bincount(edges.ravel(), minlength=len(nodes))
    out = []
    if parent is not None:
        child = np.flatnonzero(parent >= 0)
        for c in child.tolist():
            p = int(parent[c])
            out.append(
                Branch(
                    nodes=np.array([p, c]),
                    points=nodes[[p, c]],
                    radii=np.array([radii[c], radii[c]]),
                    extend_start=bool(deg[p] >= 2),
                    extend_end=bool(deg[c] >= 2),
                )
            )
        return out
    for i, j in edges.tolist():
        out.append(
            Branch(
                nodes=np.array([i, j]),
                points=nodes[[i, j]],
                radii=radii[[i, j]],
                extend_start=bool(deg[i] >= 2),
                extend_end=bool(deg[j] >= 2),
            )
        )
    return out


def graph_parts(
    nodes: np.ndarray,
    edges: np.ndarray,
    parent: np.ndarray | None,
    radii: np.ndarray,
    *,
    pieces: str = "branch",
    segments: int = 12,
    smooth_iterations: int = 1,
    junctions: bool = True,
    junction_subdivisions: int = 2,
    extend: float = 0.5,
    cap: int | None = None,
) -> tuple[list[MeshArrays], int, dict[str, Any]]:
    """The closed parts of a thick graph, the graph's connected component count, a report.

    nodes (n, 3) m; edges (e, 2) int; parent (n,) links of a tree (-1 roots) or None; radii
    (n,) m. pieces: "branch" (chains, smoothed smooth_iterations times) or "edge" (each edge
    alone). Junction spheres (radius JUNCTION_SCALE x the node's, icospheres of
    junction_subdivisions) sit at forks: nodes of degree >= 2 for edge pieces, of >= 2
    children in a tree, of degree >= 3 in a graph. Tubes have `segments` sides, are capped and
    extended `extend` radii past their ends. cap: vertex cap (LimitExceeded before sweeping).
    The report: pieces, branches, tubes, junction_spheres, components, segments,
    smooth_iterations, extend, joined (False)."""
    n = len(nodes)
    if pieces == "edge":
        branches = edge_pieces(nodes, edges, radii, parent)
    elif parent is not None:
        branches = tree_branches(nodes, parent, radii)
    else:
        branches = graph_branches(nodes, edges, radii)
    if pieces == "branch" and smooth_iterations:
        branches = [smooth_branch(b, smooth_iterations) for b in branches]
    deg = np.bincount(edges.ravel(), minlength=n)
    if pieces == "edge":
        jn = np.flatnonzero(deg >= 2)
    elif parent is not None:
        jn = np.flatnonzero(np.bincount(parent[parent >= 0], minlength=n) >= 2)
    else:
        jn = np.flatnonzero(deg >= 3)
    n_sph = len(jn) if junctions else 0
    sph_verts = 10 * 4**junction_subdivisions + 2
    checks.vertex_cap(sum(len(b.points) for b in branches) * segments + n_sph * sph_verts, cap)
    tubes = sweep_branches(branches, segments=segments, caps=True, extend=extend, max_vertices=cap)
    parts = list(tubes)
    if n_sph:
        # Each junction its own closed part (a batched union takes them one by one).
        parts += [
            primitives.icosphere(JUNCTION_SCALE * float(radii[j]), junction_subdivisions, nodes[j])
            for j in jn
        ]
    n_comp = components(n, edges)[0]
    report: dict[str, Any] = {
        "pieces": pieces,
        "branches": len(branches),
        "tubes": len(tubes),
        "junction_spheres": n_sph,
        "components": n_comp,
        "segments": segments,
        "smooth_iterations": smooth_iterations if pieces == "branch" else 0,
        "extend": extend,
        "joined": False,
    }
    return parts, n_comp, report
