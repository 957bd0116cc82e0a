"""execute_blender_code: the escape hatch, registered only when explicitly enabled.

Arbitrary Python in Blender can do anything the user can (read files, open sockets), so the
tool is off by default everywhere — stdio and HTTP alike. It exists only when the server was
started with BP_ALLOW_CODE=1 or `blender-procedural serve --allow-code` (server/app.py skips it
otherwise, so an agent never sees it), and the bridge checks the same flag again. `scene_info`
says whether it is enabled.
"""

from __future__ import annotations

from blender_bridge.contracts.code import CodeResult, ExecuteCodeArgs

from .base import Output, ToolEnv, tool

GROUP = "code"

CODE_TOOL = "execute_blender_code"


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
    snippet gets `bpy`; units are metres. Set `result` to return data (JSON, else its repr;
    at most 8,000 bytes: write bulky data to a file under the output directory); the tail of
    what it prints (6,000 characters) and the first 50 objects it added or removed come back.
    Objects it creates have no recipe (edit_object cannot rebuild them). A snippet that raises
    leaves no new datablocks behind, but changes to existing ones are not undone.
    """
    env.progress(0, 1, "running the snippet in Blender")
    res, _ = env.call("execute_code", args)
    out = CodeResult.model_validate(res)
    env.progress(1, 1, "done")
    parts = [f"ran {len(args.code.splitlines())} line(s)"]
    if out.created:
        more = " ..." if out.created_count > 10 else ""
        parts.append(f"created {out.created_count}: {', '.join(out.created[:10])}{more}")
    if out.removed:
        more = " ..." if out.removed_count > 10 else ""
        parts.append(f"removed {out.removed_count}: {', '.join(out.removed[:10])}{more}")
    if out.result is not None:
        shown = str(out.result)
        parts.append(f"result: {shown[:200]}{' ...' if len(shown) > 200 else ''}")
    if out.stdout:
        parts.append(f"stdout: {len(out.stdout)} character(s)")
    return Output(out, "; ".join(parts))
