"""The one place that turns core arrays into Blender meshes, and Blender meshes back into arrays.

Writing goes through attribute buffers with exact dtypes (float32 positions, int32 corner
vertices and loop starts): FACTS.md measured 0.011 s for 64,000 vertices this way against
0.153 s for per-element bmesh and 0.155 s for from_pydata. Reading uses the same buffers.
"""

from __future__ import annotations

import json
from typing import Any

import bpy
import numpy as np

from recipes.mesh import MeshArrays

RECIPE_KEY = "bp_recipe"


def write_mesh(me: bpy.types.Mesh, mesh: MeshArrays) -> None:
    """Fill an empty Blender mesh datablock from MeshArrays."""
    nv, nc, nf = mesh.n_vertices, len(mesh.corner_verts), mesh.n_faces
    me.vertices.add(nv)
    if nv:
        me.attributes["position"].data.foreach_set("vector", mesh.vertices.ravel())
    if mesh.face_edges is not None and mesh.corner_edges is not None and nf:
        # A structured mesh brings its whole edge table: no derivation needed.
        me.edges.add(len(mesh.face_edges))
        me.attributes[".edge_verts"].data.foreach_set("value", mesh.face_edges.ravel())
        me.loops.add(nc)
        me.polygons.add(nf)
        me.attributes[".corner_vert"].data.foreach_set("value", mesh.corner_verts)
        me.attributes[".corner_edge"].data.foreach_set("value", mesh.corner_edges)
        me.polygons.foreach_set("loop_start", mesh.face_starts)
        _write_materials(me, mesh)
        me.update()
        return
    if len(mesh.edges):
        me.edges.add(len(mesh.edges))
        me.edges.foreach_set("vertices", mesh.edges.ravel())
    if nf:
        me.loops.add(nc)
        me.polygons.add(nf)
        me.attributes[".corner_vert"].data.foreach_set("value", mesh.corner_verts)
        me.polygons.foreach_set("loop_start", mesh.face_starts)
        _write_materials(me, mesh)
    # Faces' edges are derived by Blender (calc_edges keeps the loose edges written above).
    me.update(calc_edges=bool(nf))


def _write_materials(me: bpy.types.Mesh, mesh: MeshArrays) -> None:
    if mesh.material_indices is not None:
        attr = me.attributes.get("material_index") or me.attributes.new(
            "material_index", "INT", "FACE"
        )
        attr.data.foreach_set("value", mesh.material_indices)


def create_object(
    name: str,
    mesh: MeshArrays,
    recipe: dict[str, Any] | None = None,
    smooth: bool = False,
    materials: list[bpy.types.Material] | None = None,
    collection: bpy.types.Collection | None = None,
) -> bpy.types.Object:
    """A new mesh object in the scene from MeshArrays, carrying its recipe.

    name is a request: Blender appends .001 etc. when it is taken; the real name is returned
    on the object. recipe (tool, args, version) is stored as JSON on the object so that the
    object can be rebuilt and a saved .blend says how each part was made.
    """
    me = bpy.data.meshes.new(name)
    try:
        write_mesh(me, mesh)
        if smooth and mesh.n_faces:
            me.shade_smooth()
        for mat in materials or []:
            me.materials.append(mat)
        obj = bpy.data.objects.new(name, me)
    except Exception:
        bpy.data.meshes.remove(me)
        raise
    (collection or bpy.context.scene.collection).objects.link(obj)
    if recipe is not None:
        set_recipe(obj, recipe)
    return obj


def set_recipe(obj: bpy.types.Object, recipe: dict[str, Any]) -> None:
    obj[RECIPE_KEY] = json.dumps(recipe, separators=(",", ":"))


def get_recipe(obj: bpy.types.Object) -> dict[str, Any] | None:
    raw = obj.get(RECIPE_KEY)
    if raw is None:
        return None
    try:
        return json.loads(raw)
    except (TypeError, ValueError):
        return None


def read_mesh(obj: bpy.types.Object, world: bool = True, evaluated: bool = True) -> MeshArrays:
    """The object's mesh as arrays (with modifiers applied when evaluated), world space."""
    if evaluated:
        dg = bpy.context.evaluated_depsgraph_get()
        eval_obj = obj.evaluated_get(dg)
        me = eval_obj.to_mesh()
        owner = eval_obj
    else:
        me = obj.data
        owner = None
    try:
        arrays = mesh_arrays(me)
    finally:
        if owner is not None:
            owner.to_mesh_clear()
    if world and len(arrays.vertices):
        m = np.array(obj.matrix_world, dtype=np.float64)
        if not np.allclose(m, np.eye(4)):
            v = arrays.vertices.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
            arrays.vertices = v.astype(np.float32)
    return arrays


def mesh_arrays(me: bpy.types.Mesh) -> MeshArrays:
    """A Blender mesh datablock as MeshArrays (loose edges included in `edges`)."""
    nv, nc, nf, ne = len(me.vertices), len(me.loops), len(me.polygons), len(me.edges)
    verts = np.empty(nv * 3, np.float32)
    if nv:
        me.attributes["position"].data.foreach_get("vector", verts)
    corner = np.empty(nc, np.int32)
    starts = np.empty(nf, np.int32)
    sizes = np.empty(nf, np.int32)
    if nf:
        me.attributes[".corner_vert"].data.foreach_get("value", corner)
        me.polygons.foreach_get("loop_start", starts)
        me.polygons.foreach_get("loop_total", sizes)
    edges = np.empty(ne * 2, np.int32)
    if ne:
        me.edges.foreach_get("vertices", edges)
    mats = None
    attr = me.attributes.get("material_index")
    if attr is not None and nf:
        mats = np.empty(nf, np.int32)
        attr.data.foreach_get("value", mats)
    return MeshArrays(
        vertices=verts.reshape(-1, 3),
        corner_verts=corner,
        face_starts=starts,
        face_sizes=sizes,
        edges=edges.reshape(-1, 2),
        material_indices=mats,
    )
