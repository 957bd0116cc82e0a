"""What tools/list costs an agent: bytes and estimated tokens (bytes / 4) per tool and in all.

Measured as a client receives it: the listing is fetched through the SDK's in-memory client
and each tool is serialized compactly (JSON without spaces, fields the SDK leaves unset
dropped), as on the wire. No Blender is started: listing needs none.

    .venv/bin/python benchmarks/bench_listing.py [--tools kinematic,graphs] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

import anyio
from mcp import Client

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from server.app import create_server
from server.bridge import Bridge
from server.config import Settings, parse_groups
from server.schema import LISTING_BUDGET, TOOL_BUDGET


def compact(value: Any) -> int:
    return len(json.dumps(value, separators=(",", ":"), ensure_ascii=False).encode("utf-8"))


def listing(groups: list[str] | None = None, allow_code: bool = False) -> list[dict[str, Any]]:
    """Every listed tool as the client receives it (JSON-ready dicts)."""

    async def go() -> list[dict[str, Any]]:
        settings = Settings(out_dir=Path(tempfile.mkdtemp(prefix="bp_listing_")))
        settings.tool_groups = groups
        settings.allow_code = allow_code
        srv = create_server(settings, bridge=Bridge(settings))
        async with Client(srv) as client:
            tools = (await client.list_tools()).tools
        return [t.model_dump(mode="json", by_alias=True, exclude_none=True) for t in tools]

    return anyio.run(go)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--tools", help="tool groups (default: all)")
    p.add_argument("--json", action="store_true", help="one JSON object instead of a table")
    args = p.parse_args()
    tools = listing(parse_groups(args.tools or ""))
    rows = sorted(
        (
            {
                "tool": t["name"],
                "bytes": compact(t),
                "input": compact(t.get("inputSchema", {})),
                "output": compact(t.get("outputSchema", {})),
                "description": len(t.get("description", "").encode("utf-8")),
            }
            for t in tools
        ),
        key=lambda r: -r["bytes"],
    )
    total = compact({"tools": tools})
    if args.json:
        print(json.dumps({"total_bytes": total, "tools": rows}))
        return
    print(f"{'tool':28s} {'bytes':>7s} {'~tokens':>8s} {'input':>7s} {'output':>7s} {'descr':>6s}")
    for r in rows:
        print(
            f"{r['tool']:28s} {r['bytes']:7d} {r['bytes'] // 4:8d} {r['input']:7d} "
            f"{r['output']:7d} {r['description']:6d}"
        )
    print(
        f"{'total (' + str(len(rows)) + ' tools)':28s} {total:7d} {total // 4:8d}   "
        f"budget {LISTING_BUDGET} bytes, {TOOL_BUDGET} per tool"
    )


if __name__ == "__main__":
    main()
