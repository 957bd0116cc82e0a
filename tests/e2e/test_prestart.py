"""`serve` starts its Blender while the client initializes and lists the tools, so an agent's
first call does not wait for Blender's start (benchmarks/bench_round_trip.py measures it);
BP_PRESTART=0 leaves the start to the first call."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import anyio
import pytest
from mcp import ClientSession, StdioServerParameters, stdio_client

from tests.conftest import require_blender

pytestmark = [pytest.mark.blender, pytest.mark.timeout(300)]


def _started(out: Path) -> bool:
    log = out / "logs" / "server.log"
    return log.exists() and "bridge started" in log.read_text()


async def _session(out: Path, prestart: str) -> bool:
    """Whether Blender started before any call (waiting up to 60 s for it where it should);
    then the first call is answered."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("BP_")}
    env["BP_PRESTART"] = prestart
    params = StdioServerParameters(
        command=sys.executable, args=["-m", "server", "serve", "--out-dir", str(out)], env=env
    )
    async with stdio_client(params) as (read, write), ClientSession(read, write) as c:
        await c.initialize()
        await c.list_tools()
        deadline = time.monotonic() + (60 if prestart == "1" else 1.5)
        while not _started(out) and time.monotonic() < deadline:
            await anyio.sleep(0.05)
        before = _started(out)
        r = await c.call_tool("scene_info", {})
        assert not r.is_error, r.content
        assert r.structured_content["bridge_restarts"] == 0  # the same Blender, started once
        return before


def test_serve_starts_blender_before_the_first_call(tmp_path: Path) -> None:
    require_blender()
    assert anyio.run(_session, tmp_path / "a", "1")  # started, though no call had been made
    assert not anyio.run(_session, tmp_path / "b", "0")  # only the call started it
