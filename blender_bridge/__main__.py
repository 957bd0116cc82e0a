"""Headless bridge: `python -m blender_bridge` with the bpy wheel installed.

The token comes from the BP_TOKEN environment variable (never the command line, where other
local users can read it). With --ready-file, the chosen port is written there as JSON once the
socket listens, so a parent process can start it on port 0 without a race.
"""

from __future__ import annotations

import argparse
import gc
import json
import logging
import os
import secrets
import sys
from pathlib import Path
from typing import Any


def keep_journal(path: Path, restored: Any, settings: Any) -> Any:
    """Replay the change logs after the restored checkpoint, then take the checkpoint this
    session's log follows (of the scene as restored and replayed, or of the empty one)."""
    import bpy

    from . import change_log, journal
    from .journal_keeper import JournalKeeper

    chain: list[str] = []
    if restored.objects >= 0:
        done = change_log.replay(path, restored.token, settings)
        restored.replayed, restored.logged = done.replayed, done.logged
        restored.replay_error = done.error
        restored.objects = len(bpy.context.scene.objects)
        chain = list(reversed(done.tokens or []))
        # Whole when nothing failed and the logs walked end with the newest one written.
        newest = max(change_log.logs(path), key=lambda p: p.stat().st_mtime, default=None)
        last = change_log.log_path(path, chain[0]) if chain else None
        restored.complete = done.error is None and (
            restored.generation == 0 or (newest is not None and newest == last)
        )
        if done.logged:
            logging.info(
                "replayed %d of %d logged change(s) after the checkpoint",
                done.replayed,
                done.logged,
            )
    elif change_log.logs(path):
        # Logs whose checkpoint is gone (every generation damaged): kept aside, not deleted.
        restored.damaged += [str(journal.set_aside_file(p)) for p in change_log.logs(path)]
    keeper = JournalKeeper(path, chain)
    # The restored chain's last log ends with a record naming the new checkpoint only when it
    # was replayed whole (then an older generation still replays through to here).
    keeper.log = (
        change_log.ChangeLog(path, chain[0]) if chain and restored.replay_error is None else None
    )
    keeper.checkpoint(link=keeper.log is not None)
    return keeper


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m blender_bridge", description=__doc__)
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=0)
    p.add_argument("--out-dir", default="out")
    p.add_argument("--ready-file", help="write {host, port, pid} here once listening")
    p.add_argument("--max-vertices", type=int, default=5_000_000)
    p.add_argument(
        "--allow-code", action="store_true", help="enable execute_code (arbitrary Python)"
    )
    p.add_argument("--journal", help="save the scene here after every change (.blend)")
    p.add_argument("--restore", action="store_true", help="reopen the journal at start")
    p.add_argument(
        "--parent-pid", type=int, help="stop once this process (the one starting it) is gone"
    )
    args = p.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO, stream=sys.stderr, format="%(asctime)s bridge %(levelname)s %(message)s"
    )

    import bpy

    from . import dispatch, journal
    from .headless import HeadlessHost

    restored = journal.Restored()
    if args.journal and args.restore:
        # Never fails: damaged generations are moved aside and the next older one is tried.
        restored = journal.restore(Path(args.journal))
    if restored.objects < 0:
        bpy.ops.wm.read_factory_settings(use_empty=True)
    dispatch.load_operations()
    token = os.environ.get("BP_TOKEN") or secrets.token_urlsafe(32)
    out_dir = Path(args.out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    from recipes import __version__

    settings = dispatch.Settings(
        out_dir=out_dir,
        max_vertices=args.max_vertices,
        version=__version__,
        allow_code=args.allow_code,
    )
    host = HeadlessHost(token, settings, args.host, args.port)
    host.parent_pid = args.parent_pid
    if args.journal:
        path = Path(args.journal).resolve()
        host.keeper = keep_journal(path, restored, settings)
    info = {
        "host": host.host,
        "port": host.port,
        "pid": os.getpid(),
        "restored": restored.objects,
        "restore": restored.as_dict(),
    }
    if "BP_TOKEN" not in os.environ:
        # Nobody gave a token: keep the generated one in a file only this user can read.
        secret = out_dir / "bridge-token"
        fd = os.open(secret, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w") as f:
            f.write(token)
        logging.info("no BP_TOKEN given: token written to %s", secret)
    if args.ready_file:
        tmp = Path(args.ready_file + ".tmp")
        tmp.write_text(json.dumps(info))
        os.replace(tmp, args.ready_file)
    logging.info("listening on %s:%d", host.host, host.port)
    # What is alive now (bpy's and our modules, ~120k objects) lives as long as the process:
    # out of the collector's walks, a full collection no longer lands on a call (60-75 ms;
    # docs/facts.md, as in server.app.freeze_startup_objects).
    gc.freeze()
    host.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
