"""Whether a boolean result is the union of closed parts: the checks, on measured numbers.

A union of closed, outward-wound parts must itself be a closed manifold of positive volume,
no larger than the parts' sum (overlaps only remove volume) and no smaller than the largest
part (every part lies inside the union), in no more solid pieces than the parts' connection
graph has components. docs/facts.md: Blender's MANIFOLD boolean can return "watertight" output in
which overlapping shells were never merged, so the piece count is what proves the union.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def union_problems(st: dict[str, Any], part_volumes: np.ndarray, expected: int) -> list[str]:
    """Why a boolean result is not the union of closed parts (empty: it is).

    st: recipes.measure.mesh_stats of the result (watertight, volume in m^3, boundary /
    non-manifold / inconsistent edge counts, parts), optionally with solid_pieces (components
    of positive volume; enclosed voids, of negative volume, are allowed) which else defaults
    to parts. part_volumes (k,) float: each part's enclosed volume (m^3). expected: the most
    solid pieces allowed (the input graph's connected components)."""
    problems = []
    vol = st["volume"]
    if not st["watertight"]:
        problems.append(
            f"not closed ({st['boundary_edges']} boundary, {st['non_manifold_edges']} "
            f"non-manifold, {st['inconsistent_edges']} inconsistent edges)"
        )
    elif vol is None or vol <= 0:
        problems.append(f"volume {vol} is not positive")
    else:
        if vol > part_volumes.sum() * (1 + 1e-6) + 1e-15:
            problems.append(f"volume {vol:.6g} exceeds the parts' sum {part_volumes.sum():.6g}")
        if vol < part_volumes.max() * 0.99:
            problems.append(f"volume {vol:.6g} is below the largest part's")
    solid = st.get("solid_pieces", st["parts"])
    if solid > expected:
        problems.append(
            f"{solid} pieces where the graph has {expected} connected component(s): the "
            "parts were not merged"
        )
    return problems
