"""Scene tools: what is there, one object in detail, deleting, clearing."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field

from ..models import ObjectName, ObjectResult, summarize
from .base import Output, ToolEnv, tool

GROUP = "scene"


class NoArgs(BaseModel):
    pass


class SceneObject(BaseModel):
    name: str
    type: str
    has_recipe: bool
    vertices: int | None = None
    faces: int | None = None


class SceneInfo(BaseModel):
    scene: str
    count: int
    objects: list[SceneObject]
    blender: str = Field(description="Blender version of the bridge")
    headless: bool
    bridge_restarts: int = Field(description="times the server had to restart a crashed bridge")
    bridge_pid: int = Field(description="process id of the Blender that serves the bridge")
    code_execution: bool = Field(
        False,
        description="whether execute_blender_code is enabled (BP_ALLOW_CODE=1 or serve "
        "--allow-code; off by default)",
    )


@tool("scene_info", NoArgs, SceneInfo, read_only=True, idempotent=True)
def scene_info(env: ToolEnv, args: NoArgs) -> Output:
    """List every object in the scene with its type and size, plus the bridge's status."""
    ping, _ = env.call("ping")
    res, _ = env.call("scene_info")
    info = SceneInfo(
        scene=res["scene"],
        count=res["count"],
        objects=res["objects"],
        blender=ping["blender"],
        headless=ping["background"],
        bridge_restarts=env.bridge.restarts,
        bridge_pid=ping["pid"],
        code_execution=env.settings.allow_code,
    )
    names = ", ".join(o.name for o in info.objects[:20]) + (" ..." if info.count > 20 else "")
    return Output(info, f"{info.count} object(s) in {info.scene}: {names or 'empty'}")


class ObjectInfoArgs(BaseModel):
    name: ObjectName


class ObjectInfo(ObjectResult):
    recipe: dict[str, Any] | None = Field(
        None, description="the tool call that made it (tool, args, version)"
    )
    location: list[float] | None = None


@tool("object_info", ObjectInfoArgs, ObjectInfo, read_only=True, idempotent=True)
def object_info(env: ToolEnv, args: ObjectInfoArgs) -> Output:
    """One object's mesh statistics, materials and the recorded recipe that generated it."""
    res, _ = env.call("object_info", {"name": args.name})
    info = ObjectInfo.model_validate(res)
    made = f"; made by {info.recipe['tool']}" if info.recipe else ""
    return Output(info, summarize(info) + made)


class DeleteArgs(BaseModel):
    names: list[ObjectName] = Field(
        min_length=1, max_length=10_000, description="Objects to delete; all must exist."
    )


class Deleted(BaseModel):
    deleted: list[str]


@tool("delete_objects", DeleteArgs, Deleted, destructive=True, idempotent=False)
def delete_objects(env: ToolEnv, args: DeleteArgs) -> Output:
    """Delete the named objects (all or nothing: an unknown name deletes none)."""
    res, _ = env.call("delete_objects", {"names": args.names})
    out = Deleted(deleted=res["deleted"])
    return Output(out, f"deleted {len(out.deleted)} object(s): {', '.join(out.deleted)}")


class Cleared(BaseModel):
    deleted: int


@tool("clear_scene", NoArgs, Cleared, destructive=True, idempotent=True)
def clear_scene(env: ToolEnv, args: NoArgs) -> Output:
    """Remove every object (and unused meshes and materials): start from an empty scene."""
    res, _ = env.call("clear_scene")
    return Output(
        Cleared(deleted=res["deleted"]), f"scene cleared ({res['deleted']} object(s) removed)"
    )
