"""Scene operations: status, listing, inspecting, deleting, clearing, reading arrays back."""

from __future__ import annotations

import json
import os
import secrets
from typing import Any

import bpy
import numpy as np

from recipes.files import confined
from recipes.measure import mesh_stats

from ..contracts.scene import (
    MAX_LISTED,
    DeleteArgs,
    NoArgs,
    ObjectInfoArgs,
    SceneInfoArgs,
    listed,
)
from ..dispatch import REGISTRY, Request, operation
from ..meshes import get_recipe, read_mesh
from ..scene import object_named, object_report, objects_named


@operation("ping", args=NoArgs)
def ping(req: Request) -> dict[str, Any]:
    """Liveness and versions."""
    return {
        "pong": True,
        "pid": os.getpid(),
        "blender": bpy.app.version_string,
        "background": bool(bpy.app.background),
        "bridge": req.settings.version,
        "operations": sorted(REGISTRY),
        "max_vertices": req.settings.max_vertices,
        "out_dir": str(req.settings.out_dir),
    }


def _entry(obj: bpy.types.Object) -> dict[str, Any]:
    entry: dict[str, Any] = {
        "name": obj.name,
        "type": obj.type,
        "has_recipe": get_recipe(obj) is not None,
    }
    if obj.type == "MESH":
        entry["vertices"] = len(obj.data.vertices)
        entry["faces"] = len(obj.data.polygons)
    return entry


@operation("scene_info", args=SceneInfoArgs)
def scene_info(req: Request) -> dict[str, Any]:
    """Every object (the first MAX_LISTED; with full_to all of them, written to that JSON
    file under the output directory) with its type, vertex/face counts and whether it has a
    recipe."""
    a: SceneInfoArgs = req.params
    scene = bpy.context.scene
    everything = list(scene.objects)
    out: dict[str, Any] = {
        # The bridge's own status too, so that the tool needs one round trip, not two.
        "blender": bpy.app.version_string,
        "headless": bool(bpy.app.background),
        "bridge_pid": os.getpid(),
        "scene": scene.name,
        "count": len(everything),
        "objects": [_entry(o) for o in everything[:MAX_LISTED]],
        "truncated": len(everything) > MAX_LISTED,
    }
    if a.full_to is not None:
        path = confined([req.settings.out_dir], a.full_to, (".json",), "full_to")
        body = {"scene": scene.name, "count": len(everything)}
        body["objects"] = out["objects"] + [_entry(o) for o in everything[MAX_LISTED:]]
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
        try:
            tmp.write_text(json.dumps(body, separators=(",", ":")), encoding="utf-8")
            os.replace(tmp, path)  # atomic: a reader never sees half a file
        finally:
            tmp.unlink(missing_ok=True)
        out["full_path"] = str(path)
    if a.name is not None:
        out["object"] = object_report(object_named(a.name), with_recipe=True)
    return out


@operation("object_info", args=ObjectInfoArgs)
def object_info(req: Request) -> dict[str, Any]:
    """One object's statistics, materials and recorded recipe (large arrays in it are
    references to files under the output directory, so it stays small)."""
    return object_report(object_named(req.params.name), with_recipe=True)


@operation("delete_objects", mutating=True, args=DeleteArgs)
def delete_objects(req: Request) -> dict[str, Any]:
    """Delete the named objects (all or none: every name is checked first) and their meshes,
    or with all=true every object (clear_scene). Lists the first MAX_LISTED names deleted,
    and their count."""
    if req.params.all:
        names = [o.name for o in bpy.context.scene.objects]
        clear()
        return {"deleted": listed(names), "count": len(names)}
    objs = objects_named(req.params.names)
    names = [o.name for o in objs]
    for obj in objs:
        data = obj.data
        bpy.data.objects.remove(obj, do_unlink=True)
        if data is not None and data.users == 0:
            getattr(bpy.data, _data_collection(data)).remove(data)
    return {"deleted": listed(names), "count": len(names)}


@operation("clear_scene", mutating=True, args=NoArgs)
def clear_scene(req: Request) -> dict[str, Any]:
    """Remove every object and orphaned datablock: an empty scene."""
    return {"deleted": clear()}


def clear() -> int:
    """Remove every object of the scene, then every datablock nothing uses any more (meshes,
    materials, images: works in the GUI as well, where resetting to factory settings would
    also reset the user's interface). Returns the number of objects removed."""
    objs = list(bpy.context.scene.objects)
    bpy.data.batch_remove(objs)
    bpy.data.orphans_purge(do_local_ids=True, do_linked_ids=False, do_recursive=True)
    return len(objs)


@operation("mesh_arrays", args=ObjectInfoArgs)
def mesh_arrays_op(req: Request) -> dict[str, Any]:
    """The object's evaluated world-space mesh as attachments (for checks and export)."""
    obj = object_named(req.params.name)
    arrays = read_mesh(obj)
    req.out_attachments.update(
        vertices=arrays.vertices,
        corner_verts=arrays.corner_verts,
        face_starts=arrays.face_starts,
        face_sizes=arrays.face_sizes,
        edges=arrays.edges,
        material_indices=(
            arrays.material_indices
            if arrays.material_indices is not None
            else np.zeros(0, np.int32)
        ),
    )
    return {"name": obj.name, "stats": mesh_stats(arrays)}


def _data_collection(data: bpy.types.ID) -> str:
    return {
        "MESH": "meshes",
        "CURVE": "curves",
        "CURVES": "hair_curves",
        "POINTCLOUD": "pointclouds",
        "CAMERA": "cameras",
        "LIGHT": "lights",
    }.get(data.id_type, "meshes")


@operation("memory_stats", args=NoArgs)
def memory_stats(req: Request) -> dict[str, Any]:
    """Datablock counts per kind and the process's resident memory in MiB, None where it
    cannot be read (leak checks)."""
    kinds = (
        "objects",
        "meshes",
        "materials",
        "images",
        "node_groups",
        "curves",
        "cameras",
        "lights",
        "worlds",
    )
    counts = {k: len(getattr(bpy.data, k)) for k in kinds}
    rss: float | None = None  # unknown where there is no /proc (Windows, macOS)
    try:
        with open("/proc/self/statm") as f:
            rss = round(int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20, 1)
    except OSError:
        pass
    return {"datablocks": counts, "rss_mb": rss}
