"""What one small tool call costs an agent end to end: `scene_info` over MCP stdio, against the
bridge's own round trip in the same process.

1. baseline: a `Bridge` (server/bridge.py) owning a headless Blender, `call("scene_info")`
   straight over its socket (no MCP, no validation at the edge);
2. over MCP: `python -m server serve` launched as an MCP client launches it, the SDK's stdio
   client calling the `scene_info` tool (JSON-RPC, the contract's validation, the bridge
   call, the result model, the reply).
Both on an empty scene, after warm-up calls; p50 / p90 / best of `--calls` calls, in ms.

And the first call: from launching `serve` to the first answer, with Blender started at once
(the default: while the client initializes and lists the tools) and at the first call
(BP_PRESTART=0), median of `--first` launches.

    .venv/bin/python benchmarks/bench_round_trip.py [--calls 200]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import anyio
from mcp import ClientSession, StdioServerParameters
from mcp.client.stdio import stdio_client

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from server.bridge import Bridge
from server.config import Settings


def summary(times: list[float]) -> dict[str, float]:
    ms = sorted(t * 1e3 for t in times)
    return {
        "p50": statistics.median(ms),
        "p90": ms[int(0.9 * (len(ms) - 1))],
        "best": ms[0],
    }


def in_process(calls: int, out: Path) -> list[float]:
    bridge = Bridge(Settings(out_dir=out, bridge_host=None, bridge_port=None, bridge_token=None))
    bridge.start()
    try:
        for _ in range(10):
            bridge.call("scene_info")
        times = []
        for _ in range(calls):
            t0 = time.perf_counter()
            bridge.call("scene_info")
            times.append(time.perf_counter() - t0)
        return times
    finally:
        bridge.stop()


def over_stdio(calls: int, out: Path) -> list[float]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("BP_")}
    params = StdioServerParameters(
        command=sys.executable, args=["-m", "server", "serve", "--out-dir", str(out)], env=env
    )

    async def go() -> list[float]:
        async with stdio_client(params) as (read, write), ClientSession(read, write) as c:
            await c.initialize()
            for _ in range(10):
                await c.call_tool("scene_info", {})
            times = []
            for _ in range(calls):
                t0 = time.perf_counter()
                r = await c.call_tool("scene_info", {})
                times.append(time.perf_counter() - t0)
                assert not r.is_error, r.content
            return times

    return anyio.run(go)


def first_call(out: Path, prestart: bool, think: float = 0.0) -> tuple[float, float, float]:
    """Seconds from launching `serve` to: initialize answered, tools listed, and the first
    scene_info's own wait (called `think` s after the listing, as a model reads it)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("BP_")}
    env["BP_PRESTART"] = "1" if prestart else "0"
    params = StdioServerParameters(
        command=sys.executable, args=["-m", "server", "serve", "--out-dir", str(out)], env=env
    )

    async def go() -> tuple[float, float, float]:
        t0 = time.perf_counter()
        async with stdio_client(params) as (read, write), ClientSession(read, write) as c:
            await c.initialize()
            t_init = time.perf_counter() - t0
            await c.list_tools()
            t_list = time.perf_counter() - t0
            await anyio.sleep(think)
            t1 = time.perf_counter()
            r = await c.call_tool("scene_info", {})
            assert not r.is_error, r.content
            return t_init, t_list, time.perf_counter() - t1

    return anyio.run(go)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--calls", type=int, default=200)
    p.add_argument("--first", type=int, default=3, help="launches timed for the first call")
    p.add_argument("--think", type=float, nargs="+", default=[0.0, 3.0], help="s before it")
    a = p.parse_args()
    with tempfile.TemporaryDirectory(prefix="bp_rt_") as tmp:
        for think in a.think if a.first > 0 else []:  # --first 0: the round trip alone
            for prestart in (False, True):
                runs = [
                    first_call(Path(tmp) / f"f{think}{prestart}{i}", prestart, think)
                    for i in range(a.first)
                ]
                init, listed, first = (statistics.median(x) for x in zip(*runs))
                print(
                    f"serve launched -> initialize {init:.2f} s, tools listed {listed:.2f} s; "
                    f"the first scene_info, {think:g} s later, waits {first:.2f} s (median of "
                    f"{a.first}; Blender started {'at once' if prestart else 'by the call'})"
                )
    with tempfile.TemporaryDirectory(prefix="bp_rt_") as tmp:
        base = summary(in_process(a.calls, Path(tmp) / "a"))
        mcp = summary(over_stdio(a.calls, Path(tmp) / "b"))
    print(f"load average {os.getloadavg()[0]:.2f}; {a.calls} calls each, ms")
    print(f"{'':28} {'p50':>8} {'p90':>8} {'best':>8}")
    for name, s in (("bridge round trip (baseline)", base), ("scene_info over MCP stdio", mcp)):
        print(f"{name:28} {s['p50']:8.2f} {s['p90']:8.2f} {s['best']:8.2f}")
    print(f"MCP / bridge at p50: {mcp['p50'] / base['p50']:.2f}x")


if __name__ == "__main__":
    main()
