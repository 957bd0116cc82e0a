"""Nearest points on a mesh's surface, by Blender's BVH tree (mathutils.bvhtree).

Points and normals are world-space (n, 3) float64, in the mesh's units (metres).
"""

from __future__ import annotations

import numpy as np
from mathutils import Vector
from mathutils.bvhtree import BVHTree

from recipes.errors import ToolError
from recipes.mesh import MeshArrays, fan_triangles

from . import protocol


def surface_tree(mesh: MeshArrays) -> BVHTree:
    """A BVH over a mesh's (fan-triangulated) faces, for nearest-point and ray queries."""
    tris, _ = fan_triangles(mesh)
    return BVHTree.FromPolygons(
        mesh.vertices.astype(np.float64).tolist(), tris.tolist(), all_triangles=True
    )


def nearest_on_surface(tree: BVHTree, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(closest surface point (n, 3), that face's unit normal (n, 3)) for every point."""
    loc = np.empty((len(points), 3))
    nrm = np.empty((len(points), 3))
    for i, p in enumerate(points.tolist()):
        hit = tree.find_nearest(Vector(p))
        if hit[0] is None:
            raise ToolError(None, "nearest-point query found no surface", protocol.INTERNAL)
        loc[i] = hit[0]
        nrm[i] = hit[1]
    return loc, nrm
