"""edit_object: rebuild an object from its recorded recipe with some arguments changed.

The recorded call (the `bp_recipe` custom property: tool, args, version) is run again with the
new arguments, inside this operation's transaction, and the mesh it builds replaces the old
object's mesh in place: the object keeps its name, transform, parent, collections, modifiers
and material slots; only its mesh data and recipe change. A failure at any step (bad arguments,
a result over the vertex cap, a tool that does not build exactly one mesh object) leaves the
object exactly as it was: the rebuilt datablocks are new, so the transaction's rollback removes
them, and nothing of the old object is touched before the rebuild has succeeded.
"""

from __future__ import annotations

import json
import secrets
from typing import Any

import bpy

from recipes.errors import InvalidInput, LimitExceeded, ToolError

from .. import protocol
from ..contracts.scene import RebuildArgs
from ..dispatch import REGISTRY, Request, operation, prepare
from ..in_place import swap_mesh
from ..meshes import get_recipe, set_recipe
from ..scene import object_named, object_report

#: Operations whose recipe must never be re-run by an edit.
NOT_REBUILDABLE = frozenset({"edit_object", "execute_code"})


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def _changes_field(field: str | None, changed: set[str]) -> str | None:
    """A rebuild's error field, as the caller spelled it: 'radius[0]' -> 'changes.radius[0]'
    when radius was one of the changes."""
    if field is None:
        return None
    root = field.split("[", 1)[0].split(".", 1)[0]
    return f"changes.{field}" if root in changed else field


@operation("edit_object", mutating=True, args=RebuildArgs)
def edit_object(req: Request) -> dict[str, Any]:
    """Re-run the object's recorded tool with new args and swap the new mesh into the object.

    args (RebuildArgs): name (the object), args (the complete new arguments of the recorded
    tool; arrays in them may travel as this request's attachments), changed (the argument
    names the caller changed, for error fields), base_args (the recorded args the caller
    read; the edit is refused if the recipe changed since).
    """
    a: RebuildArgs = req.params
    obj = object_named(a.name)
    if obj.type != "MESH":
        raise ToolError(
            "name",
            f"{obj.name!r} is a {obj.type}; only meshes can be edited",
            protocol.INVALID_INPUT,
        )
    recipe = get_recipe(obj)
    if recipe is None:
        raise ToolError(
            "name",
            f"{obj.name!r} has no recorded recipe (it was not made by a tool), so there is no "
            "call to re-run; build it again with the tool you want",
            protocol.INVALID_INPUT,
        )
    tool = recipe.get("tool")
    op = REGISTRY.get(tool) if isinstance(tool, str) else None
    if not isinstance(tool, str) or op is None or not op.mutating or tool in NOT_REBUILDABLE:
        raise ToolError(
            "name",
            f"{obj.name!r} was made by {tool!r}, which this bridge cannot re-run",
            protocol.INVALID_INPUT,
        )
    if a.base_args is not None and _canonical(a.base_args) != _canonical(recipe.get("args")):
        raise ToolError(
            "name",
            f"the recipe of {obj.name!r} changed while the edit was prepared; read it again",
            protocol.INVALID_INPUT,
        )
    changed = set(a.changed)

    before = object_report(obj)
    old_name = obj.name
    before_objects = {o.as_pointer() for o in bpy.data.objects}
    before_materials = {m.as_pointer() for m in bpy.data.materials}
    sub = Request(
        op=tool, args=a.args, attachments=req.attachments, settings=req.settings,
        channel=req.channel,
    )  # fmt: skip
    # The rebuild must not find the object it replaces: a tool that changes an existing object
    # (rather than building one) then fails with not_found instead of modifying it in place,
    # and a builder whose requested name is this object's gets that name free.
    obj.name = f"bp_edit_{secrets.token_hex(6)}"
    try:
        prepare(sub, op)  # the recorded tool's contract, as for any call of it
        op.func(sub)
        built = [o for o in bpy.data.objects if o.as_pointer() not in before_objects]
        if len(built) != 1 or built[0].type != "MESH":
            raise ToolError(
                "name",
                f"re-running {tool} built {len(built)} object(s); edit_object replaces one "
                "mesh object by one (rebuild multi-object results with their tool)",
                protocol.INVALID_INPUT,
            )
    except Exception as exc:
        # Put the object back as it was now; the transaction's rollback then removes the
        # rest of what the rebuild created (meshes, materials).
        for o in [o for o in bpy.data.objects if o.as_pointer() not in before_objects]:
            bpy.data.objects.remove(o, do_unlink=True)
        obj.name = old_name
        raise _edit_error(exc, tool, changed) from None

    tmp = built[0]
    old_mesh, new_mesh = obj.data, tmp.data
    # The object's materials are the user's: they stay (the tool's own, if it made any, go).
    # Only when the old mesh had none are the rebuilt mesh's materials kept.
    if len(old_mesh.materials):
        new_mesh.materials.clear()
        for mat in old_mesh.materials:
            new_mesh.materials.append(mat)
    swap_mesh(obj, new_mesh)  # the old mesh goes (its name passes on) unless it is shared
    bpy.data.objects.remove(tmp, do_unlink=True)
    # The tool's name for the object was only a request; the object keeps its own.
    obj.name = old_name
    for mat in [m for m in bpy.data.materials if m.as_pointer() not in before_materials]:
        if mat.users == 0:
            bpy.data.materials.remove(mat)
    set_recipe(obj, sub.recipe())
    return {
        "name": obj.name,
        "tool": tool,
        "before": before,
        "after": object_report(obj),
        "recipe": get_recipe(obj),
    }


def _edit_error(exc: Exception, tool: str, changed: set[str]) -> Exception:
    """The rebuild's failure as the caller should read it: fields named as in `changes`."""
    if isinstance(exc, InvalidInput):
        etype = (
            protocol.LIMIT_EXCEEDED if isinstance(exc, LimitExceeded) else protocol.INVALID_INPUT
        )
        return ToolError(
            _changes_field(exc.field, changed),
            f"rebuilding with {tool} failed: {exc.message}",
            etype,
        )
    if isinstance(exc, ToolError):
        message = exc.message
        if exc.etype == protocol.NOT_FOUND:
            message = (
                f"{tool} changes an existing object rather than building one, so edit_object "
                f"cannot re-run it ({message})"
            )
        return ToolError(_changes_field(exc.field, changed), message, exc.etype)
    return exc
