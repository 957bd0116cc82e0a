"""Scene look-ups and reports shared by operations: objects by name, what an object is, and
removing an object with its mesh."""

from __future__ import annotations

from typing import Any

import bpy

from recipes.errors import ToolError
from recipes.measure import mesh_stats

from . import protocol
from .dispatch import not_found
from .meshes import get_recipe, mesh_view

MAX_NAME = 63  # Blender's ID name limit (bytes)


def object_named(name: Any, field: str = "name") -> bpy.types.Object:
    """The scene object called name, or a not_found error naming the field."""
    if not isinstance(name, str) or not name:
        raise ToolError(field, "must be a non-empty object name", protocol.INVALID_INPUT)
    obj = bpy.context.scene.objects.get(name)
    if obj is None:
        raise not_found(name, field)
    return obj


def mesh_of(name: Any, field: str, need_faces: bool = False) -> bpy.types.Object:
    """The named scene object, which must be a mesh (with faces where asked)."""
    obj = object_named(name, field)
    if obj.type != "MESH":
        raise ToolError(field, f"{obj.name!r} is a {obj.type}, not a mesh", protocol.INVALID_INPUT)
    if need_faces and not len(obj.data.polygons):
        raise ToolError(field, f"{obj.name!r} has no faces", protocol.INVALID_INPUT)
    return obj


def remove_object_and_mesh(obj: bpy.types.Object | None) -> None:
    """Remove an object, and its data when nothing else uses it; None, or an object already
    gone, is nothing to do."""
    if obj is None:
        return
    try:
        data = obj.data
        bpy.data.objects.remove(obj, do_unlink=True)
        if data is not None and data.users == 0:
            bpy.data.meshes.remove(data)
    except ReferenceError:
        pass


def objects_named(names: Any, field: str = "names") -> list[bpy.types.Object]:
    """Every named object (all must exist; nothing is done when one is missing)."""
    if not isinstance(names, list):
        raise ToolError(field, "must be a list of object names", protocol.INVALID_INPUT)
    return [object_named(n, f"{field}[{i}]") for i, n in enumerate(names)]


def new_name(value: Any, default: str, field: str = "name") -> str:
    """A requested object name, checked (Blender may still add .001 when it is taken)."""
    name = default if value in (None, "") else value
    if not isinstance(name, str) or len(name.encode("utf-8")) > MAX_NAME:
        raise ToolError(
            field, f"must be a string of at most {MAX_NAME} bytes", protocol.INVALID_INPUT
        )
    return name


def object_report(obj: bpy.types.Object, with_recipe: bool = False) -> dict[str, Any]:
    """Name, type and, for meshes, the statistics of the evaluated mesh in world space."""
    out: dict[str, Any] = {"name": obj.name, "type": obj.type}
    if obj.type == "MESH":
        with mesh_view(obj) as arrays:  # measured in place: no copy of the mesh
            out["stats"] = mesh_stats(arrays)
        out["materials"] = [m.name if m else None for m in obj.data.materials]
    elif obj.type in {"CURVE", "CURVES", "POINTCLOUD"}:
        out["stats"] = None
    if with_recipe:
        out["recipe"] = get_recipe(obj)
        out["location"] = list(obj.location)
    return out
