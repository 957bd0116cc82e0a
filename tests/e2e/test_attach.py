"""Attach mode: the server drives a bridge it did not start (host, port, token from env)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import anyio
import pytest
from mcp import Client

from tests.conftest import require_blender

pytestmark = pytest.mark.blender
ROOT = Path(__file__).resolve().parents[2]


def test_server_attaches_to_a_running_bridge_and_never_stops_it(
    tmp_path: Path, monkeypatch
) -> None:
    require_blender()
    ready = tmp_path / "ready.json"
    env = dict(os.environ, BP_TOKEN="attach-test-token-0123456789", PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "blender_bridge",
            "--ready-file",
            str(ready),
            "--out-dir",
            str(tmp_path),
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 120
        while not ready.exists():
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        port = json.loads(ready.read_text())["port"]
        monkeypatch.setenv("BP_BRIDGE_HOST", "127.0.0.1")
        monkeypatch.setenv("BP_BRIDGE_PORT", str(port))
        monkeypatch.setenv("BP_BRIDGE_TOKEN", "attach-test-token-0123456789")
        monkeypatch.setenv("BP_OUT_DIR", str(tmp_path))
        from server.app import create_server
        from server.config import Settings

        async def flow() -> None:
            server = create_server(Settings())
            assert server.bridge.process is None  # attached: nothing of ours to start
            async with Client(server) as c:
                r = await c.call_tool("build_vessel", {"spine": [[0, 0, 0], [0, 0, 1], [0, 1, 2]]})
                assert not r.is_error, r.content
                info = await c.call_tool("scene_info", {})
                assert info.structured_content["bridge_pid"] == proc.pid

        anyio.run(flow)
        assert proc.poll() is None  # the server left the bridge it did not start running
    finally:
        proc.terminate()
        proc.wait(timeout=20)
