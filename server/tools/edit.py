"""edit_object: change a few arguments of the call that made an object, and rebuild it in place.

Every object a tool builds records its call (tool + arguments, `object_info` shows it). An edit
merges the changes into those arguments, validates the result with the same argument model the
tool itself uses (so limits and cross-field rules are the tool's), and asks the bridge to rebuild
the object atomically: same name, transform and materials, new mesh, updated recipe; the old and
new statistics come back side by side.
"""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from blender_bridge import protocol
from blender_bridge.contracts.scene import EditObjectArgs, EditResult, ObjectInfoArgs, RebuildArgs

from ..bridge_client import BridgeError
from ..models import ObjectResult
from .base import TOOLS, Output, ToolEnv, describe_validation_error, tool, wire_args

GROUP = "scene"


def _refuse(message: str, field: str | None) -> BridgeError:
    # BridgeError is the error value tools raise; this one never reached the bridge.
    return BridgeError(field, message, protocol.INVALID_INPUT)


def _placeholders(value: Any) -> set[str]:
    """The attachment names a JSON value refers to ({"$attachment": name})."""
    if isinstance(value, dict):
        if len(value) == 1 and "$attachment" in value:
            return {str(value["$attachment"])}
        return set().union(*(_placeholders(v) for v in value.values())) if value else set()
    if isinstance(value, list) and value and isinstance(value[0], (dict, list)):
        return set().union(*(_placeholders(v) for v in value))
    return set()


def _ratio(old: float | None, new: float | None) -> str:
    if old is None or new is None:
        return ""
    return f" (x{new / old:.4g})" if old else ""


@tool(
    "edit_object",
    EditObjectArgs,
    EditResult,
    destructive=True,
    title="Edit object (re-run its recipe with changes)",
)
def edit_object(env: ToolEnv, args: EditObjectArgs) -> Output:
    """Re-run an object's recorded call with some arguments changed.

    `changes` maps argument names to new values (e.g. {"radius": 0.12} to make a vessel 20%
    thicker than 0.1, {"segments": 32}); every other argument keeps its recorded value (see
    object_info), and the merged call is validated by the original tool's own contract.
    Non-destructive editing: "make the vessel 20% thicker" is changes={"radius": 0.12} when it
    was built with radius 0.1; "two more turns" changes the turns (or the spine). The object
    keeps its name, transform and materials; its mesh and recipe are replaced atomically, and
    a bad change leaves it exactly as it was. Returns the before/after statistics.
    """
    steps = 3
    env.progress(0, steps, f"reading the recipe of {args.name}")
    info, _ = env.call("object_info", ObjectInfoArgs(name=args.name))
    recipe = info.get("recipe")
    if not recipe:
        raise _refuse(
            f"{args.name!r} has no recorded recipe (it was not made by a tool), so there is no "
            "call to re-run; build it again with the tool you want",
            "name",
        )
    tool_name = recipe.get("tool")
    spec = TOOLS.get(tool_name)
    if spec is None or spec.name == "edit_object":
        raise _refuse(f"{args.name!r} was made by {tool_name!r}, which has no tool here", "name")
    fields = spec.args.model_fields
    unknown = sorted(set(args.changes) - set(fields))
    if unknown:
        raise _refuse(
            f"{tool_name} has no argument(s) {', '.join(map(repr, unknown))}; its arguments "
            f"are: {', '.join(fields)}",
            "changes",
        )
    if "name" in args.changes:
        raise _refuse("edit_object keeps the object's name; rename is not an edit", "changes.name")

    env.progress(1, steps, f"validating the changes with {tool_name}'s schema")
    recorded: dict[str, Any] = dict(recipe.get("args") or {})
    merged = {k: v for k, v in recorded.items() if k in fields} | args.changes
    try:
        model = spec.args.model_validate(merged)
    except ValidationError as exc:
        raise _refuse(*describe_validation_error(exc, prefix="changes.")) from None
    # Only the changed arguments take their validated values (arrays as attachments of the
    # request, not JSON rows); everything else is sent exactly as recorded (file references
    # included), so the rebuild repeats the original call but for the change.
    attachments: dict[str, Any] = {}
    normalized = wire_args(model, attachments)
    new_args = recorded | {k: normalized[k] for k in args.changes}
    used = _placeholders(new_args)
    attachments = {k: v for k, v in attachments.items() if k in used}

    env.check_cancelled()
    env.progress(2, steps, f"rebuilding {args.name} with {tool_name}")
    rebuild = RebuildArgs(
        name=args.name, args=new_args, changed=sorted(args.changes), base_args=recipe.get("args")
    )
    # Through the same path as every call: the rebuild's progress moves this call's bar from
    # step 2 toward 3, and cancelling the edit stops the rebuild. It may take as long as the
    # original tool may (a growth can run for minutes).
    res, _ = env.call(
        "edit_object", rebuild, attachments, timeout=max(spec.timeout, env.timeout or 0.0)
    )
    env.progress(3, steps, "done")
    # The changed values as the new recipe records them: a large array as its file reference.
    now = (res.get("recipe") or {}).get("args") or {}
    out = EditResult(
        name=res["name"],
        tool=res["tool"],
        changes={k: now.get(k, normalized[k]) for k in args.changes},
        previous={k: recorded.get(k) for k in args.changes},
        before=ObjectResult.model_validate(res["before"]),
        after=ObjectResult.model_validate(res["after"]),
        recipe=res["recipe"],
    )
    return Output(out, _summary(out))


def _summary(out: EditResult) -> str:
    def short(v: Any) -> str:
        s = str(v)
        return s if len(s) <= 40 else s[:37] + "..."

    changed = ", ".join(
        f"{k} {short(out.previous[k])} -> {short(v)}" for k, v in out.changes.items()
    )
    text = f"{out.name} rebuilt by {out.tool} with {changed}"
    b, a = out.before.stats, out.after.stats
    if b is not None and a is not None:
        vol = ""
        if a.volume is not None or b.volume is not None:
            bv = f"{b.volume:.6g}" if b.volume is not None else "open"
            av = f"{a.volume:.6g}" if a.volume is not None else "open"
            vol = f"; volume {bv} -> {av} m^3{_ratio(b.volume, a.volume)}"
        text += (
            f": {b.vertices:,} -> {a.vertices:,} vertices{vol}; area {b.area:.6g} -> "
            f"{a.area:.6g} m^2; {'watertight' if a.watertight else 'NOT watertight'}"
        )
    return text
