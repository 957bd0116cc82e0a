"""Scene tools: what is there, one object in detail, deleting, clearing."""

from __future__ import annotations

from blender_bridge.contracts.scene import (
    MAX_LISTED,
    Cleared,
    DeleteArgs,
    Deleted,
    NoArgs,
    ObjectInfo,
    ObjectInfoArgs,
    SceneInfo,
    SceneInfoArgs,
)

from ..models import summarize
from .base import Output, ToolEnv, tool

GROUP = "scene"


@tool("scene_info", SceneInfoArgs, SceneInfo, read_only=True, idempotent=True)
def scene_info(env: ToolEnv, args: SceneInfoArgs) -> Output:
    """The scene's objects (type, size) and the bridge's status.

    The first 100 objects are listed (`truncated` says when there are more; `count` is the
    total); `full_to` writes every object to a JSON file under the output directory.
    """
    ping, _ = env.call("ping")
    res, _ = env.call("scene_info", args)
    info = SceneInfo(
        **res,
        blender=ping["blender"],
        headless=ping["background"],
        bridge_restarts=env.bridge.restarts,
        bridge_pid=ping["pid"],
        code_execution=env.settings.allow_code,
    )
    names = ", ".join(o.name for o in info.objects[:20]) + (" ..." if info.count > 20 else "")
    text = f"{info.count} object(s) in {info.scene}: {names or 'empty'}"
    if info.truncated:
        text += f" (the first {MAX_LISTED} listed"
        text += f"; all in {info.full_path})" if info.full_path else "; full_to writes all)"
    elif info.full_path:
        text += f" (written to {info.full_path})"
    return Output(info, text)


@tool("object_info", ObjectInfoArgs, ObjectInfo, read_only=True, idempotent=True)
def object_info(env: ToolEnv, args: ObjectInfoArgs) -> Output:
    """One object's statistics, materials and recipe (the call that made it).

    The recipe is the tool call that made the object, with its complete validated arguments;
    large arrays in it (a spine of thousands of points) are references to files under the
    output directory ({file, shape, sha256}), so the result stays small.
    """
    res, _ = env.call("object_info", args)
    info = ObjectInfo.model_validate(res)
    made = f"; made by {info.recipe['tool']}" if info.recipe else ""
    return Output(info, summarize(info) + made)


@tool("delete_objects", DeleteArgs, Deleted, destructive=True, idempotent=False)
def delete_objects(env: ToolEnv, args: DeleteArgs) -> Output:
    """Delete objects by name (all or none).

    An unknown name deletes none. The result lists the first 100 names deleted and their count.
    """
    res, _ = env.call("delete_objects", args)
    out = Deleted.model_validate(res)
    names = ", ".join(out.deleted[:20]) + (" ..." if out.count > 20 else "")
    return Output(out, f"deleted {out.count} object(s): {names}")


@tool("clear_scene", NoArgs, Cleared, destructive=True, idempotent=True)
def clear_scene(env: ToolEnv, args: NoArgs) -> Output:
    """Remove every object: an empty scene.

    Meshes, materials and images no object uses any more go too.
    """
    res, _ = env.call("clear_scene")
    return Output(
        Cleared(deleted=res["deleted"]), f"scene cleared ({res['deleted']} object(s) removed)"
    )
