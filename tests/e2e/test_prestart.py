"""`serve` starts its Blender as soon as it has read its command line, while it loads the SDK
and the tools and the client initializes and lists them, so an agent's first call does not
wait for Blender's start (benchmarks/bench_round_trip.py measures it); BP_PRESTART=0 leaves
the start to the first call. What `serve` needs before that start loads neither the SDK nor
scipy, and the server's tools never load scipy."""

from __future__ import annotations

import os
import subprocess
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
        # one start: serve's own, before the tools load
        assert (out / "logs" / "server.log").read_text().count("bridge started") == 1
        return before


def test_serve_starts_blender_before_the_first_call(tmp_path: Path) -> None:
    require_blender()
    assert anyio.run(_session, tmp_path / "a", "1")  # started, though no call had been made
    assert not anyio.run(_session, tmp_path / "b", "0")  # only the call started it


def _modules_loaded(code: str, tmp_path: Path) -> set[str]:
    """The top-level packages a fresh interpreter has loaded after running code (which may
    print its own words first)."""
    script = code + "\nimport sys\nprint(' '.join(sorted({m.split('.')[0] for m in sys.modules})))"
    env = {k: v for k, v in os.environ.items() if not k.startswith("BP_")}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2])
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True,
        cwd=tmp_path, env=env, timeout=60,
    )  # fmt: skip
    return set(out.stdout.split())


def test_serve_starts_blender_before_it_loads_the_sdk_or_scipy(tmp_path: Path) -> None:
    """`serve` asks for Blender's start right after reading its command line: the SDK and
    its HTTP stack (~1 s to load) and scipy are not loaded yet at that moment. The probe
    stands in for the start and ends the process there."""
    words = _modules_loaded(
        "import sys\nfrom server import bridge, cli\n"
        "def probe(self):\n"
        "    print('AT-START', *sorted({'mcp', 'starlette', 'uvicorn', 'scipy'} & set(sys.modules)))\n"
        "    sys.stdout.flush()\n"
        "    raise SystemExit(0)\n"
        "bridge.Bridge.warm_up = probe\n"
        "cli.main(['serve', '--out-dir', 'out'])",
        tmp_path,
    )
    assert words == {"AT-START"}


def test_the_servers_tools_load_without_scipy(tmp_path: Path) -> None:
    """Every tool's contract loads without scipy (0.25-0.5 s of the server's start): the
    recipes they take constants and checks from import it where they compute."""
    loaded = _modules_loaded(
        "from pathlib import Path\nfrom server.app import create_server\n"
        "from server.config import Settings\ns = Settings()\ns.out_dir = Path('out')\n"
        "s.prestart = False\ncreate_server(s)",
        tmp_path,
    )
    assert "mcp" in loaded and "numpy" in loaded
    assert "scipy" not in loaded
