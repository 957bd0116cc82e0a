"""`blender-procedural batch JOB --out DIR [--workers N] [--ray [ADDRESS]]`."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from recipes.errors import ToolError


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("job", help="the job file (.toml or .json; docs/batch.md)")
    p.add_argument("--out", required=True, help="the batch folder (created; a re-run resumes)")
    p.add_argument("--workers", type=int, help="headless Blenders (default: one per core)")
    p.add_argument(
        "--ray",
        nargs="?",
        const="",
        default=None,
        metavar="ADDRESS",
        help="run on Ray: a cluster's address (auto, ray://HOST:10001) or, alone, a local "
        "instance (needs the ray extra)",
    )


def main(args: argparse.Namespace) -> int:
    """Run the batch; exit code 0 when every variant succeeded, 1 when some failed, 2 for a
    bad job file or a missing Ray, 130 when stopped by Ctrl-C."""
    # Imported here: every `blender-procedural` command line builds this parser, and `serve`
    # must not wait for the job model (0.2 s) before it starts Blender.
    from .job import load_job

    path = Path(args.job)
    try:
        job = load_job(path)
    except ToolError as exc:
        print(f"{path}: {exc.etype}: {exc.message}", file=sys.stderr)
        return 2
    if args.workers is not None and args.workers < 1:
        print("--workers must be at least 1", file=sys.stderr)
        return 2
    out = Path(args.out).resolve()
    (out / "logs").mkdir(parents=True, exist_ok=True)
    logging.basicConfig(
        level=logging.INFO,
        filename=out / "logs" / "batch.log",
        format="%(asctime)s %(name)s %(levelname)s %(message)s",
    )
    from .ray_pool import RayMissing
    from .run import Interrupted, run_batch

    try:
        summary = run_batch(
            job, out, workers=args.workers, ray=args.ray is not None, address=args.ray or None
        )
    except RayMissing as exc:
        print(str(exc), file=sys.stderr)
        return 2
    except Interrupted as stopped:
        print(stopped.summary.line(), file=sys.stderr)
        return 130
    print(summary.line(), file=sys.stderr)
    return 0 if summary.failed == 0 else 1
