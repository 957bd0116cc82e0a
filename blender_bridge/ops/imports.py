"""import_file: a mesh file through Blender's importer, or a skeleton file as a graph object.

Meshes (glb/gltf, obj, stl, ply) go through Blender's own importers (`import_scene.gltf`,
`wm.obj_import`, `wm.stl_import`, `wm.ply_import`; each runs headless, as the tests show) with
their default axes (glTF and OBJ files are Y-up and come in Z-up, STL and PLY as written).
Whatever the file holds becomes ONE mesh object: every imported mesh has its world transform
baked into its vertices, they are joined, and the importer's other objects (empties, cameras,
lights, armatures) are removed, so the object carries one recipe that edit_object can re-run
(a new unit_scale, say).

Skeletons (swc, csv, json; recipes.skeleton_files) become a graph object: a mesh of vertices
(nodes, m) and loose edges, with the point attributes bp_parent (int, -1 for roots) when the
file gives parent links and bp_radius (float, m) when it gives radii, which
sweep_graph(radius_mode="given") sweeps.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import bpy
import numpy as np
from mathutils import Matrix

from recipes.errors import InvalidInput, LimitExceeded
from recipes.files import confined, under
from recipes.graph_readback import PARENT_ATTR, RADIUS_ATTR, graph_report
from recipes.mesh import MeshArrays
from recipes.mesh_files import checked_import, declared_vertices
from recipes.skeleton_files import read_skeleton

from ..contracts.imports import ImportArgs
from ..contracts.scene import listed
from ..dispatch import Request, operation
from ..meshes import create_object, mesh_arrays, set_recipe, write_point_attribute
from ..scene import new_name, object_report


@operation("import_file", mutating=True, args=ImportArgs, replayable=False)
def import_file(req: Request) -> dict[str, Any]:
    """Read a mesh or skeleton file under the output or an import directory into one object."""
    a: ImportArgs = req.params
    stem = Path(a.path.replace("\\", "/")).stem
    name = new_name(a.name, stem.encode("utf-8")[:60].decode("utf-8", "ignore") or "Import")
    if a.skeleton:
        return _skeleton(req, a, name)
    return _mesh(req, a, name)


def _report(a: ImportArgs, path: Path, root: Path, size: int, kind: str) -> dict[str, Any]:
    return {
        "format": a.fmt, "path": under(path, root), "directory": str(root), "bytes": size,
        "unit_scale": a.scale, "kind": kind,
    }  # fmt: skip


# -- skeletons -------------------------------------------------------------------------------


def _skeleton(req: Request, a: ImportArgs, name: str) -> dict[str, Any]:
    suffixes = (Path(a.path).suffix.lower(),)  # the contract checked it against the format
    try:
        path = confined(req.roots, a.path, suffixes, "path")
    except (OSError, RuntimeError) as exc:  # a symlink loop, say
        raise InvalidInput("path", f"cannot be resolved: {exc}") from None
    sk = read_skeleton(path, a.fmt, a.scale, req.vertex_cap, "path")
    root = next(r.resolve() for r in req.roots if r.resolve() in path.parents)
    obj = create_object(name, MeshArrays(vertices=sk.nodes, edges=sk.edges))
    written = []
    if sk.parent is not None:
        write_point_attribute(obj.data, PARENT_ATTR, sk.parent)
        written.append(PARENT_ATTR)
    if sk.radii is not None:
        write_point_attribute(obj.data, RADIUS_ATTR, sk.radii.astype(np.float32))
        written.append(RADIUS_ATTR)
    set_recipe(obj, req.recipe())
    out = object_report(obj)
    rep = _report(a, path, root, path.stat().st_size, "skeleton")
    rep["graph"] = graph_report(mesh_arrays(obj.data), sk.nodes)
    rep["attributes"] = written
    if sk.parent is not None:
        rep["roots"] = int((sk.parent < 0).sum())
    if sk.radii is not None:
        rep["radius_min"], rep["radius_max"] = float(sk.radii.min()), float(sk.radii.max())
    if sk.types is not None:
        kinds, counts = np.unique(sk.types, return_counts=True)
        rep["swc_types"] = {str(k): int(c) for k, c in zip(kinds, counts, strict=True)}
    out["imported"] = rep
    return out


# -- meshes ----------------------------------------------------------------------------------


def _run_importer(fmt: str, path: Path) -> None:
    """Blender's importer for fmt on path, with its defaults (see the module notes)."""
    filepath = str(path)
    if fmt in ("glb", "gltf"):
        bpy.ops.import_scene.gltf(filepath=filepath)
    elif fmt == "obj":
        bpy.ops.wm.obj_import(filepath=filepath)
    elif fmt == "stl":
        bpy.ops.wm.stl_import(filepath=filepath)
    else:
        bpy.ops.wm.ply_import(filepath=filepath)


def _mesh(req: Request, a: ImportArgs, name: str) -> dict[str, Any]:
    cap = req.vertex_cap
    try:
        path, root, size = checked_import(req.roots, a.path, a.fmt, "path")
    except (OSError, RuntimeError) as exc:  # a symlink loop, an unreadable header
        raise InvalidInput("path", f"cannot be read: {exc}") from None
    declared = declared_vertices(path, a.fmt)
    if declared is not None and declared > cap:
        raise LimitExceeded("path", f"{path.name!r} declares {declared:,} vertices; the cap "
                            f"is {cap:,}")  # fmt: skip
    before = {o.as_pointer() for o in bpy.data.objects}
    before_coll = {c.as_pointer() for c in bpy.data.collections}
    try:
        _run_importer(a.fmt, path)
    except RuntimeError as exc:  # the importer's own report: a bad or truncated file
        raise InvalidInput("path", f"Blender could not import {path.name!r}: {exc}") from None
    new = [o for o in bpy.data.objects if o.as_pointer() not in before]
    meshes = [o for o in new if o.type == "MESH" and len(o.data.vertices)]
    others = [o for o in new if o not in meshes]
    if not meshes:
        raise InvalidInput("path", f"{path.name!r} holds no mesh with vertices")
    # World transforms first (parents may be among the objects removed below), then baked.
    worlds = [o.matrix_world.copy() for o in meshes]
    scale = Matrix.Scale(a.scale, 4)
    for o, mw in zip(meshes, worlds, strict=True):
        if o.data.users > 1:  # an instanced mesh: each object gets its own copy
            o.data = o.data.copy()
        o.parent = None
        o.data.transform(scale @ mw)
        if mw.determinant() < 0:  # a mirror turns the faces inside out: wind them back
            o.data.flip_normals()
        o.matrix_world = Matrix.Identity(4)
    obj = meshes[0]
    if len(meshes) > 1:
        with bpy.context.temp_override(
            active_object=obj, object=obj, selected_objects=meshes,
            selected_editable_objects=meshes,
        ):  # fmt: skip
            bpy.ops.object.join()
    dropped = [o.name for o in others]
    for o in others:
        data = o.data
        bpy.data.objects.remove(o, do_unlink=True)
        if data is not None and data.users == 0:
            bpy.data.batch_remove([data])
    # The object stays where the importer put it (the active collection), unless that is a
    # collection the importer made (a glTF scene): then it goes to the scene's collection,
    # and the importer's collections, now empty, go.
    scene_coll = bpy.context.scene.collection
    existing = before_coll | {scene_coll.as_pointer()}
    made = [c for c in obj.users_collection if c.as_pointer() not in existing]
    if len(made) == len(obj.users_collection):
        scene_coll.objects.link(obj)
    for coll in made:
        coll.objects.unlink(obj)
    for coll in [c for c in bpy.data.collections if c.as_pointer() not in before_coll]:
        if not coll.all_objects:
            bpy.data.collections.remove(coll)
    if len(obj.data.vertices) > cap:
        raise LimitExceeded("path", f"{path.name!r} holds {len(obj.data.vertices):,} "
                            f"vertices; the cap is {cap:,}")  # fmt: skip
    obj.name = name
    obj.data.name = name
    set_recipe(obj, req.recipe())
    out = object_report(obj)
    rep = _report(a, path, root, size, "mesh")
    rep.update(objects_read=len(new), meshes_joined=len(meshes), dropped=listed(dropped))
    out["imported"] = rep
    return out
