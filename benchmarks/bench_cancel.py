"""How fast a cancel takes effect, and how often progress arrives, on a real headless bridge.

For each long operation the server-side client starts it, asks to cancel after `after`
seconds, and measures the latency from the moment `cancelled()` first answered True to the
moment the call returned (cancel frame sent, operation stopped at its next check, transaction
rolled back, reply read). For a Cycles render, which Blender cannot stop midway, the latency
includes replacing the headless Blender and restoring the journal; the time until the next
call is answered is measured too. Progress: frames per second while a growth runs.

    .venv/bin/python benchmarks/bench_cancel.py [--repeat 5] [--out benchmarks/results_cancel.md]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from server.bridge import Bridge
from server.bridge_client import BridgeError
from server.config import Settings

CASES: dict[str, tuple[str, dict[str, Any]]] = {
    "differential_growth (disc, 10,000 iterations)": (
        "differential_growth",
        {"preset": "disc", "iterations": 10_000, "max_seconds": 600},
    ),
    "space_colonization (60,000 attractors)": (
        "space_colonization",
        {
            "attractor_count": 60_000,
            "attractor_radii": [1.0, 1.0, 1.0],
            "roots": [[0.0, 0.0, -1.2]],
            "step": 0.004,
            "max_iterations": 20_000,
        },
    ),
    "render_views (Cycles, 4,096 samples, 1024 px)": (
        "render_views",
        {"engine": "cycles", "samples": 4096, "size": 1024},
    ),
}


def cancel_once(bridge: Bridge, op: str, args: dict[str, Any], after: float) -> dict[str, float]:
    t0 = time.monotonic()
    asked: list[float] = []
    frames: list[float] = []

    def cancelled() -> bool:
        if time.monotonic() - t0 > after:
            if not asked:
                asked.append(time.monotonic())
            return True
        return False

    try:
        bridge.call(op, args, on_progress=lambda _: frames.append(time.monotonic()),
                    cancelled=cancelled)  # fmt: skip
        raise RuntimeError(f"{op} finished before the cancel")
    except BridgeError as exc:
        if exc.etype != "cancelled":
            raise
        stopped = exc.stopped
    ended = time.monotonic()
    bridge.call("ping", timeout=120)
    ready = time.monotonic()
    running = [f for f in frames if f < asked[0]]
    span = running[-1] - running[0] if len(running) > 1 else 0.0
    return {
        "latency": ended - asked[0],
        "next_call": ready - asked[0],
        "restarted": 0.0 if stopped else 1.0,
        "frames_per_s": (len(running) - 1) / span if span > 0 else 0.0,
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--after", type=float, default=1.5, help="seconds before the cancel")
    p.add_argument("--out", default="benchmarks/results_cancel.md")
    a = p.parse_args()
    out_dir = Path(tempfile.mkdtemp(prefix="bp_bench_cancel_"))
    bridge = Bridge(Settings(out_dir=out_dir, bridge_host=None, bridge_port=None,
                             bridge_token=None))  # fmt: skip
    bridge.start()
    bridge.call("build_vessel", {"spine": [[0, 0, 0], [0, 0, 1]], "name": "Kept"})
    rows = []
    try:
        for label, (op, args) in CASES.items():
            runs = [cancel_once(bridge, op, args, a.after) for _ in range(a.repeat)]
            lat = [r["latency"] for r in runs]
            nxt = [r["next_call"] for r in runs]
            rates = [r["frames_per_s"] for r in runs if r["frames_per_s"] > 0]
            fps = statistics.median(rates) if rates else None
            rows.append(
                f"| {label} | {statistics.median(lat) * 1e3:.0f} ms | {max(lat) * 1e3:.0f} ms | "
                f"{statistics.median(nxt) * 1e3:.0f} ms | "
                f"{'yes' if any(r['restarted'] for r in runs) else 'no'} | "
                f"{'-' if fps is None else f'{fps:.1f}'} |"
            )
            print(rows[-1], flush=True)
        names = [o["name"] for o in bridge.call("scene_info")[0]["objects"]]
    finally:
        bridge.stop()
    load = os.getloadavg()[0]
    text = "\n".join(
        [
            "# Cancellation latency and progress rate (`bench_cancel.py`)",
            "",
            f"{a.repeat} runs per operation, cancel asked {a.after:g} s after the start; "
            f"load {load:.1f} on {os.cpu_count()} cores. Latency: from the client's cancel to "
            "the call's return; next call: from the cancel to the next ping answered.",
            "",
            "| operation | latency (median) | latency (max) | next call answered (median) "
            "| bridge replaced | progress frames / s |",
            "|---|---|---|---|---|---|",
            *rows,
            "",
            f"Scene after all runs: {names} (only the object built before them).",
            "",
        ]
    )
    Path(a.out).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
