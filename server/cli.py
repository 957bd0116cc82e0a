"""`blender-procedural serve` (what MCP clients launch) and `blender-procedural demo`."""

from __future__ import annotations

import argparse
import logging
import os
import sys

from .config import Settings, parse_groups


def _log_to_file(settings: Settings) -> None:
    # stdout belongs to MCP: log to a file (and warnings to stderr). The folder and the file
    # are private (0700/0600): logs name the user's objects and files.
    settings.log_dir.mkdir(parents=True, exist_ok=True)
    os.chmod(settings.log_dir, 0o700)
    os.close(os.open(settings.log_dir / "server.log", os.O_WRONLY | os.O_CREAT, 0o600))
    os.chmod(settings.log_dir / "server.log", 0o600)
    logging.basicConfig(
        level=logging.INFO,
        filename=settings.log_dir / "server.log",
        format="%(asctime)s %(name)s %(levelname)s %(message)s",
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="blender-procedural", description="Procedural modeling MCP server for Blender"
    )
    sub = p.add_subparsers(dest="command", required=True)
    serve = sub.add_parser("serve", help="run the MCP server on stdio (what MCP clients launch)")
    serve.add_argument("--out-dir", help="output directory (default $BP_OUT_DIR or ./out)")
    serve.add_argument(
        "--allow-code",
        action="store_true",
        help="enable execute_blender_code: arbitrary Python in Blender (off by default; "
        "same as BP_ALLOW_CODE=1)",
    )
    serve.add_argument(
        "--tools",
        help="comma-separated tool groups to list (kinematic, surfaces, graphs, compose, scene, "
        "render, batch, guidance, code; default all; same as BP_TOOLS)",
    )
    serve.add_argument(
        "--restore",
        action="store_true",
        help="reopen the scene of the previous session (the newest readable journal in "
        "<out>/journal); without it a new session starts with an empty scene",
    )
    serve.add_argument(
        "--transport",
        choices=("stdio", "http"),
        default="stdio",
        help="stdio (default) or streamable HTTP with bearer/OAuth auth (see docs/remote.md)",
    )
    from . import http_options

    http_options.add_arguments(serve)
    unlock = sub.add_parser(
        "unlock-consent",
        help="lift the OAuth consent page's lockout after too many wrong passphrases "
        "(docs/remote.md)",
    )
    unlock.add_argument(
        "--out-dir", help="the server's output directory (default $BP_OUT_DIR or ./out)"
    )
    demo = sub.add_parser("demo", help="build, measure, render and export a showcase scene")
    demo.add_argument("--out-dir", help="output directory (default ./out)")
    demo.add_argument(
        "--scene",
        action="append",
        choices=["vessels", "kinematic", "heart", "coronary", "composed", "lsystem"],
        help="only these scenes (repeatable; default: all)",
    )
    from .batch import cli as batch_cli

    batch_cli.add_arguments(
        sub.add_parser("batch", help="a job file's variants on headless Blenders (docs/batch.md)")
    )
    args = p.parse_args(argv)
    if args.command == "batch":
        return batch_cli.main(args)
    if args.command == "serve" and args.transport == "stdio" and http_options.http_only_given(args):
        serve.error(f"{', '.join(http_options.http_only_given(args))} need --transport http")

    settings = Settings()
    if args.out_dir:
        from pathlib import Path

        settings.out_dir = Path(args.out_dir).resolve()
    if getattr(args, "allow_code", False):
        settings.allow_code = True
    if getattr(args, "tools", None):
        settings.tool_groups = parse_groups(args.tools)
    if getattr(args, "restore", False):
        settings.restore_previous = True
    if args.command == "serve":
        settings.prestart = os.environ.get("BP_PRESTART", "1").strip() != "0"
    if args.command == "unlock-consent":
        from .consent import request_unlock

        path = request_unlock(settings.out_dir)
        print(f"consent unlock requested ({path}); the next attempt on the page is let through")
        return 0
    settings.out_dir.mkdir(parents=True, exist_ok=True)
    _log_to_file(settings)
    if args.command == "serve" and args.transport == "http":
        from . import http

        return http.main(settings, args)
    if args.command == "serve":
        from .bridge import Bridge

        # Blender starts now, beside the loading of the SDK and the tools (~1.4 s), not after;
        # the bridge is this function's, so it stops here whatever happens after.
        bridge = Bridge(settings)
        if settings.prestart and not settings.attach:
            bridge.warm_up()
        try:
            from .app import create_server, freeze_startup_objects
            from .stdio import run_stdio

            server = create_server(settings, bridge)
            freeze_startup_objects()
            # Not MCPServer.run("stdio"): our transport refuses oversized messages before
            # parsing them.
            run_stdio(server, settings.max_message_bytes)
        finally:
            bridge.stop()
        return 0
    from .demo import run_demo

    return run_demo(settings, args.scene)


if __name__ == "__main__":
    sys.exit(main())
