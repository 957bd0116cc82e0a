"""Changing a mesh object in place, atomically, and recording the change.

The new geometry is computed into a *new* mesh datablock (a temporary object sharing the
target's mesh gets the modifier, the evaluated result is baked with
``bpy.data.meshes.new_from_object``: no operator, no active object needed, docs/facts.md), it is
measured and checked, and only then swapped into the target (:func:`swap_mesh`). A failure at
any step leaves the target's mesh untouched, and the transaction's rollback removes the new
datablocks.

An object changed in place records the change: ``bp_recipe`` becomes the latest call (so
edit_object refuses to re-run a builder and silently drop the change) and ``bp_history``
keeps every call, the original builder's first (:func:`record_change`).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import bpy

from recipes.errors import ToolError

from . import protocol
from .dispatch import Request
from .meshes import get_recipe, set_recipe
from .scene import object_named

HISTORY_KEY = "bp_history"


def mesh_target(name: Any, field: str = "target", need_faces: bool = True) -> bpy.types.Object:
    """The named mesh object, without modifiers (their result would sit on top of an in-place
    change: apply or remove them first), with faces unless need_faces is False."""
    obj = object_named(name, field)
    if obj.type != "MESH":
        raise ToolError(field, f"{obj.name!r} is a {obj.type}, not a mesh", protocol.INVALID_INPUT)
    if len(obj.modifiers):
        mods = ", ".join(m.name for m in obj.modifiers)
        raise ToolError(
            field,
            f"{obj.name!r} has modifiers ({mods}); apply or remove them first (this tool changes "
            "the mesh itself; use subdivide instead of a Subdivision modifier)",
            protocol.INVALID_INPUT,
        )
    if need_faces and not len(obj.data.polygons):
        raise ToolError(field, f"{obj.name!r} has no faces", protocol.INVALID_INPUT)
    return obj


def evaluated_copy(
    me: bpy.types.Mesh, matrix: Any, setup: Callable[[bpy.types.Object], None]
) -> bpy.types.Mesh:
    """A new mesh: me evaluated with the modifiers setup() adds to a temporary object that
    shares me (with the given world matrix). me itself is not changed."""
    tmp = bpy.data.objects.new("_bp_eval", me)
    try:
        tmp.matrix_world = matrix
        bpy.context.scene.collection.objects.link(tmp)
        setup(tmp)
        dg = bpy.context.evaluated_depsgraph_get()
        dg.update()
        return bpy.data.meshes.new_from_object(tmp.evaluated_get(dg))
    finally:
        bpy.data.objects.remove(tmp, do_unlink=True)


def swap_mesh(obj: bpy.types.Object, new_me: bpy.types.Mesh) -> None:
    """Put new_me into obj; the old mesh goes when nothing else uses it (its name passes on)."""
    old = obj.data
    obj.data = new_me
    if old.users == 0:
        name = old.name
        bpy.data.meshes.remove(old)
        new_me.name = name


def record_change(obj: bpy.types.Object, req: Request) -> None:
    """bp_recipe := this call; bp_history := every call that made and changed the object."""
    raw = obj.get(HISTORY_KEY)
    try:
        history = json.loads(raw) if raw else []
    except (TypeError, ValueError):
        history = []
    if not history:
        first = get_recipe(obj)
        if first is not None:
            history.append(first)
    history.append(req.recipe())
    obj[HISTORY_KEY] = json.dumps(history, separators=(",", ":"))
    set_recipe(obj, req.recipe())


def subdivided_mesh(me: bpy.types.Mesh, matrix: Any, levels: int) -> bpy.types.Mesh:
    """A new mesh: me after `levels` Catmull-Clark steps (counts: recipes.subdivision).

    The vertices are the Catmull-Clark points of that level (use_limit_surface off), not
    pushed on to the limit surface: the textbook scheme, and measured (bpy 5.2.3, a 1,100-vertex
    shell to 18,000 vertices) 0.06 s against 2.0 s with the limit surface, whose evaluator
    setup costs ~2 s whatever the level. Same counts and topology either way.
    """

    def setup(tmp: bpy.types.Object) -> None:
        mod = tmp.modifiers.new("bp_subsurf", "SUBSURF")
        mod.subdivision_type = "CATMULL_CLARK"
        mod.levels = levels
        mod.render_levels = levels
        mod.use_limit_surface = False

    return evaluated_copy(me, matrix, setup)
