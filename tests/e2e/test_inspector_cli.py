"""The MCP Inspector's CLI (the reference client from the MCP project) lists our tools and
calls one with flat arguments, through the real `blender-procedural serve` on stdio.

The Inspector checks structured content against each tool's output schema, error results
included, and sends a list argument whose schema also admits a string (a file name) as JSON
text: both are what this test holds. It needs `npx` (Node) and the npm registry; without
them it is skipped.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(shutil.which("npx") is None, reason="needs npx (Node.js)"),
]
INSPECTOR = "@modelcontextprotocol/inspector@2.12.0"


def run_inspector(out_dir: Path, *args: str) -> subprocess.CompletedProcess[str]:
    serve = Path(sys.executable).parent / "blender-procedural"
    env = dict(os.environ, BP_OUT_DIR=str(out_dir))
    for k in ("BP_BRIDGE_HOST", "BP_BRIDGE_PORT", "BP_BRIDGE_TOKEN"):
        env.pop(k, None)
    proc = subprocess.run(
        ["npx", "-y", INSPECTOR, "--cli", str(serve), "serve", *args],
        capture_output=True, text=True, timeout=400, env=env, check=False,
    )  # fmt: skip
    if proc.returncode != 0 and "npm error" in proc.stderr:
        pytest.skip(f"the Inspector could not be installed: {proc.stderr[-300:]}")
    return proc


def inspector(out_dir: Path, *args: str) -> dict:
    proc = run_inspector(out_dir, *args)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout)


def test_the_inspector_lists_every_tool(tmp_path) -> None:
    tools = inspector(tmp_path, "--method", "tools/list")["tools"]
    names = {t["name"] for t in tools}
    assert {"build_vessel", "grow_path", "connect_points", "scene_info"} <= names


@pytest.mark.blender
def test_the_inspector_calls_a_tool_with_flat_arguments(tmp_path) -> None:
    res = inspector(
        tmp_path, "--method", "tools/call", "--tool-name", "build_vessel",
        "--tool-arg", "spine=[[0,0,0],[0,0.5,0.5],[0,0,1]]", "--tool-arg", "radius=0.05",
        "--tool-arg", "segments=12",
    )  # fmt: skip
    assert not res.get("isError"), res
    stats = res["structuredContent"]["stats"]
    assert stats["vertices"] == 36 and stats["watertight"]
    # A refused call: the Inspector reports the tool's error (it exits non-zero for one), not
    # a result that breaks the output schema.
    bad = run_inspector(
        tmp_path, "--method", "tools/call", "--tool-name", "build_vessel",
        "--tool-arg", "spine=[[0,0,0]]",
    )  # fmt: skip
    said = bad.stdout + bad.stderr
    assert "tool_is_error" in said and "output schema" not in said, said[-2000:]
