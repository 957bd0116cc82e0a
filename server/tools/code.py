"""execute_blender_code: the escape hatch, registered only when explicitly enabled.

Arbitrary Python in Blender can do anything the user can (read files, open sockets), so the
tool is off by default everywhere — stdio and HTTP alike. It exists only when the server was
started with BP_ALLOW_CODE=1 or `blender-procedural serve --allow-code` (server/app.py skips it
otherwise, so an agent never sees it), and the bridge checks the same flag again. `scene_info`
says whether it is enabled.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field

from .base import Output, ToolEnv, tool

GROUP = "code"

CODE_TOOL = "execute_blender_code"


class ExecuteCodeArgs(BaseModel):
    code: str = Field(
        min_length=1,
        max_length=200_000,
        description="Python source run inside Blender with `bpy` imported. Set a variable "
        "`result` to return data (JSON-serializable, else its repr is returned); print() output "
        "is captured. Units are metres. If it raises, every datablock it created is removed.",
        examples=["import bpy\nresult = [o.name for o in bpy.context.scene.objects]"],
    )


class CodeResult(BaseModel):
    stdout: str = Field(description="what the snippet printed (the last 64,000 characters)")
    result: Any = Field(None, description="the snippet's `result` variable")
    result_is_repr: bool = Field(
        False, description="true when `result` was not JSON-serializable and is its repr()"
    )
    created: list[str] = Field(default_factory=list, description="objects the snippet added")
    removed: list[str] = Field(default_factory=list, description="objects the snippet removed")


@tool(
    CODE_TOOL,
    ExecuteCodeArgs,
    CodeResult,
    destructive=True,
    title="Execute Blender Python (escape hatch)",
    timeout=300.0,
)
def execute_blender_code(env: ToolEnv, args: ExecuteCodeArgs) -> Output:
    """Run a Python snippet inside Blender — an escape hatch for what no typed tool does yet.

    Prefer the typed tools: they validate input, record a recipe and report statistics. The
    snippet gets `bpy`; set `result` to return data; printed output is returned. Objects it
    creates have no recipe (edit_object cannot rebuild them). A snippet that raises leaves no
    new datablocks behind, but changes to existing ones are not undone.
    """
    env.progress(0, 1, "running the snippet in Blender")
    res, _ = env.call("execute_code", {"code": args.code})
    out = CodeResult.model_validate(res)
    env.progress(1, 1, "done")
    parts = [f"ran {len(args.code.splitlines())} line(s)"]
    if out.created:
        parts.append(f"created {', '.join(out.created[:10])}")
    if out.removed:
        parts.append(f"removed {', '.join(out.removed[:10])}")
    if out.result is not None:
        shown = str(out.result)
        parts.append(f"result: {shown[:200]}{' ...' if len(shown) > 200 else ''}")
    if out.stdout:
        parts.append(f"stdout: {len(out.stdout)} character(s)")
    return Output(out, "; ".join(parts))
