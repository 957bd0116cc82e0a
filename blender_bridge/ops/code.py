"""execute_code: the escape hatch — a Python snippet run inside Blender, off unless enabled.

Only a bridge started with --allow-code runs it (the server passes the flag when it was started
with BP_ALLOW_CODE=1 or `serve --allow-code`). The snippet runs in a fresh namespace holding
`bpy`; whatever it prints is captured (sys.stdout is redirected while it runs; Blender's own C
output still goes to the bridge log) and it returns data by setting a variable `result`
(JSON-serializable, else its repr). It is a mutating operation: a snippet that raises has every
datablock it created removed again. Changes it made to existing datablocks cannot be undone that
way — the tool is marked destructive for that reason.
"""

from __future__ import annotations

import contextlib
import io
import json
import traceback
from typing import Any

import bpy

from recipes.errors import ToolError

from .. import protocol
from ..contracts.code import MAX_NAMES, MAX_RESULT_BYTES, MAX_STDOUT, ExecuteCodeArgs
from ..dispatch import Request, operation

FILENAME = "<execute_blender_code>"
CODE_ERROR = "code_error"
DISABLED = "disabled"

HOW_TO_ENABLE = (
    "code execution is disabled: it runs arbitrary Python with your user's rights. Enable it "
    "explicitly with BP_ALLOW_CODE=1 or `blender-procedural serve --allow-code` (a bridge "
    "started by hand: `python -m blender_bridge --allow-code`)"
)


def _tail(text: str, limit: int = MAX_STDOUT) -> str:
    if len(text) <= limit:
        return text
    return f"[... {len(text) - limit} characters cut ...]\n" + text[-limit:]


def _snippet_traceback(exc: BaseException) -> str:
    """The traceback frames inside the snippet only (the bridge's own frames say nothing)."""
    frames = [f for f in traceback.extract_tb(exc.__traceback__) if f.filename == FILENAME]
    lines = [f"  line {f.lineno}, in {f.name}" for f in frames]
    return "\n".join(lines)


def _jsonable(value: Any) -> tuple[Any, bool]:
    """(value, False) when it is strict JSON, else (repr(value), True)."""
    try:
        json.dumps(value, allow_nan=False)
    except (TypeError, ValueError):
        return repr(value)[:MAX_STDOUT], True
    return value, False


@operation("execute_code", mutating=True, args=ExecuteCodeArgs, replayable=False)
def execute_code(req: Request) -> dict[str, Any]:
    """Run the snippet with bpy; return the tail of its stdout, `result`, objects added and
    removed (the first MAX_NAMES of each, and their counts)."""
    if not req.settings.allow_code:
        raise ToolError("code", HOW_TO_ENABLE, DISABLED)
    code = req.params.code
    try:
        compiled = compile(code, FILENAME, "exec")
    except SyntaxError as exc:
        raise ToolError(
            "code", f"syntax error at line {exc.lineno}: {exc.msg}", protocol.INVALID_INPUT
        ) from None

    before = {o.name for o in bpy.context.scene.objects}
    namespace: dict[str, Any] = {"__name__": "__bp_code__", "bpy": bpy, "result": None}
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            exec(compiled, namespace)
    except (Exception, SystemExit) as exc:  # SystemExit too: a snippet must not stop the bridge
        where = _snippet_traceback(exc)
        printed = out.getvalue()
        raise ToolError(
            "code",
            f"{type(exc).__name__}: {exc}"
            + (f"\n{where}" if where else "")
            + (f"\nstdout before the error:\n{_tail(printed, 4000)}" if printed else "")
            + "\nEverything the snippet created was removed.",
            CODE_ERROR,
        ) from None

    result, is_repr = _jsonable(namespace.get("result"))
    size = len(json.dumps(result))
    if size > MAX_RESULT_BYTES:
        raise ToolError(
            "result",
            f"`result` is {size:,} bytes of JSON, over {MAX_RESULT_BYTES:,}: return a summary "
            "(counts, names) and write bulky data to a file under the output directory "
            f"({req.settings.out_dir})",
            protocol.LIMIT_EXCEEDED,
        )
    after = {o.name for o in bpy.context.scene.objects}
    created, removed = sorted(after - before), sorted(before - after)
    return {
        "stdout": _tail(out.getvalue()),
        "result": result,
        "result_is_repr": is_repr,
        "created": created[:MAX_NAMES],
        "removed": removed[:MAX_NAMES],
        "created_count": len(created),
        "removed_count": len(removed),
    }
