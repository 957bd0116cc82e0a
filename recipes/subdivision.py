"""Catmull-Clark subdivision counted before it is run: exact element counts, and the cap.

Blender's Subdivision Surface (Catmull-Clark) splits every n-gon into n quads at the first
level and every quad into 4 after that, so the counts follow from the mesh's vertex, edge,
face and corner counts alone; the bridge refuses a subdivision over the vertex cap before
anything is computed.
"""

from __future__ import annotations

from .errors import LimitExceeded
from .measure import mesh_stats
from .mesh import MeshArrays


def predict_subdivision(mesh: MeshArrays, levels: int) -> dict[str, int]:
    """Exact element counts {vertices, edges, faces} after `levels` Catmull-Clark steps.

    Level 1: V + E + F vertices, every n-gon becomes n quads (F1 = corners), E1 = 2E + corners;
    then quads only: V' = V + E + F, E' = 2E + 4F, F' = 4F. Loose edges are split too.
    """
    st = mesh_stats(mesh)
    v, e, f, c = st["vertices"], st["edges"], mesh.n_faces, len(mesh.corner_verts)
    for k in range(levels):
        if k == 0:
            v, e, f = v + e + f, 2 * e + c, c
        else:
            v, e, f = v + e + f, 2 * e + 4 * f, 4 * f
    return {"vertices": v, "edges": e, "faces": f}


def subdivision_cap(
    mesh: MeshArrays, levels: int, cap: int, field: str = "levels"
) -> dict[str, int]:
    """The predicted counts (:func:`predict_subdivision`); LimitExceeded naming field when
    the vertices would pass cap."""
    pred = predict_subdivision(mesh, levels)
    if pred["vertices"] > cap:
        raise LimitExceeded(
            field,
            f"{levels} level(s) would make {pred['vertices']:,} vertices, over the cap of "
            f"{cap:,} (lower levels or raise max_vertices)",
        )
    return pred
