"""Build the MCP bundle for Claude Desktop: `.venv/bin/python scripts/build_bundle.py --out dist/`.

Writes dist/blender-procedural-<version>.mcpb (a zip with manifest.json and the sources; see
server/bundle.py). Double-click it, or drag it onto Claude Desktop's Extensions settings, to
install. The bundle launches `<executable> serve`; the default executable is this
environment's blender-procedural launcher, so build it with the venv that `make setup` made.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

# Run as a plain script from a checkout: the repository root holds the packages.
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from server import bundle


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="dist", help="output directory (default dist/)")
    p.add_argument(
        "--executable",
        help="the blender-procedural launcher the bundle runs (default: this environment's, "
        f"{bundle.default_executable()}); 'blender-procedural' looks it up on PATH",
    )
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    path = bundle.build(Path(args.out), args.executable)
    logging.info("install: open %s with Claude Desktop (Settings > Extensions)", path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
