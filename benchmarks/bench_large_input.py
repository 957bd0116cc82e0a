"""Large inputs end to end: what a refused 10^7-point spine costs, and what big spines take.

1. A 10,000,000-point spine sent as one `tools/call` line (~250 MB of JSON) to the real
   `blender-procedural serve` over stdio: seconds from the last byte to the error, and the
   server's peak memory growth (VmHWM). Before issue 11 it was parsed whole: refused after
   68.6 s with 6.57 GB. Now the transport refuses the line unread (BP_MAX_MESSAGE_BYTES).
2. build_vessel over MCP (in-memory client, real headless bridge) with a 40,000-point spine as
   a JSON list (failed before with a false "bridge_crashed") and a 1,000,000-point spine from a
   .npy file (3 M vertices): wall time per call, best of N.

    .venv/bin/python benchmarks/bench_large_input.py [--repeat 2]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # the tests' raw stdio client

from tests.e2e.test_oversized_message import (
    INITIALIZE,
    RawClient,
    proc_status_bytes,
    serve_command,
)
from tests.mcp_helpers import call_tools


def refused_spine(points: int = 10_000_000) -> tuple[float, int, str]:
    """(s from the last byte to the reply, peak RSS growth in bytes, the error message)."""
    out = Path(tempfile.mkdtemp(prefix="bp_big_"))
    env = dict(os.environ, BP_OUT_DIR=str(out))
    proc = subprocess.Popen(serve_command(), stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, env=env)  # fmt: skip
    try:
        c = RawClient(proc)
        c.send(INITIALIZE)
        c.reply(1)
        c.send({"jsonrpc": "2.0", "method": "notifications/initialized"})
        hwm0 = proc_status_bytes(proc.pid, "VmHWM")
        assert proc.stdin is not None
        head = b'{"jsonrpc":"2.0","id":7,"method":"tools/call","params":{"name":"build_vessel",'
        proc.stdin.write(head + b'"arguments":{"spine":[')
        row = b"[0.123456,0.654321,1.000001],"
        block = row * 100_000
        for _ in range(points // 100_000):
            proc.stdin.write(block)
        proc.stdin.write(b"[0,0,0]]}}}\n")
        proc.stdin.flush()
        sent = time.perf_counter()
        at, msg = c.reply(7, timeout=120)
        grew = proc_status_bytes(proc.pid, "VmHWM") - hwm0
        return at - sent, grew, msg.get("error", {}).get("message", json.dumps(msg)[:200])
    finally:
        proc.kill()
        proc.wait()


def builds(repeat: int) -> dict[str, float]:
    from server.bridge import Bridge
    from server.config import Settings

    out = Path(tempfile.mkdtemp(prefix="bp_big_"))
    bridge = Bridge(Settings(out_dir=out))
    t = np.linspace(0, 1, 1_000_000)
    np.save(out / "spine_1m.npy", np.stack([np.cos(8 * t), np.sin(8 * t), 4 * t], axis=1))
    t = np.linspace(0, 1, 40_000)
    spine_40k = np.stack([np.cos(8 * t), np.sin(8 * t), 4 * t], axis=1).tolist()
    cases = {
        "40,000-point spine as JSON, 8 segments": {"spine": spine_40k, "segments": 8},
        "1,000,000-point spine from .npy, 3 segments": {"spine": "spine_1m.npy", "segments": 3},
    }
    best: dict[str, float] = {}
    try:
        call_tools(bridge, [("scene_info", {})])  # start Blender outside the timing
        for label, args in cases.items():
            for _ in range(repeat):
                call_tools(bridge, [("delete_objects", {"all": True})])
                t0 = time.perf_counter()
                (res,) = call_tools(bridge, [("build_vessel", args)])
                dt = time.perf_counter() - t0
                assert not res.is_error, res.content[0].text
                best[label] = min(best.get(label, dt), dt)
    finally:
        bridge.stop()
    return best


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeat", type=int, default=2)
    args = p.parse_args()
    print(f"load average: {os.getloadavg()[0]:.2f}")
    dt, grew, message = refused_spine()
    print(f"10^7-point spine over stdio: refused {dt * 1e3:.1f} ms after the last byte, "
          f"peak RSS +{grew / 2**20:.0f} MiB: {message[:120]}")  # fmt: skip
    for label, s in builds(args.repeat).items():
        print(f"build_vessel over MCP, {label}: {s:.2f} s (best of {args.repeat})")


if __name__ == "__main__":
    sys.exit(main())
