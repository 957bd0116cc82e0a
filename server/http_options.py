"""The command line of `serve --transport http`: its options, their defaults, and which were
given (an error with stdio). Kept apart from server/http.py, which loads the SDK's HTTP
stack: `serve` parses its arguments before it loads anything heavy, so the headless Blender
can start at once, beside the loading of the tools (server/cli.py)."""

from __future__ import annotations

import argparse
import os
from collections.abc import Mapping
from dataclasses import dataclass, field

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
PASSPHRASE_ENV = "BP_OAUTH_PASSPHRASE"
ACCESS_TTL = 3600  # seconds an OAuth access token lives
DEFAULT_REDIRECT_HOSTS = ("claude.ai", "claude.com")  # Claude.ai connectors' callback hosts


@dataclass
class HttpOptions:
    """What `serve --transport http` was asked for (ports in 0..65535, TTL in seconds)."""

    host: str = DEFAULT_HOST
    port: int = DEFAULT_PORT
    allow_remote: bool = False
    issuer_url: str | None = None  # public URL of the authorization server (no path)
    resource_url: str | None = None  # public URL of the MCP endpoint, e.g. https://host/mcp
    oauth: bool = False
    passphrase: str | None = field(default=None, repr=False)
    access_ttl: int = ACCESS_TTL
    redirect_hosts: tuple[str, ...] = DEFAULT_REDIRECT_HOSTS
    allowed_origins: tuple[str, ...] = ()


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The `serve` options that apply to --transport http."""
    g = p.add_argument_group("HTTP transport (--transport http)")
    g.add_argument("--host", help=f"address to listen on (default {DEFAULT_HOST})")
    g.add_argument(
        "--port", type=int, help=f"TCP port (default {DEFAULT_PORT}; 0 picks a free one)"
    )
    g.add_argument(
        "--allow-remote",
        action="store_true",
        help="allow a --host other than loopback (the server becomes reachable from the network)",
    )
    g.add_argument(
        "--oauth",
        action="store_true",
        help="also run the built-in OAuth authorization server (for Claude.ai connectors)",
    )
    g.add_argument(
        "--oauth-passphrase-env",
        metavar="NAME",
        help=f"environment variable holding the consent passphrase (default {PASSPHRASE_ENV}); implies --oauth",
    )
    g.add_argument(
        "--issuer-url", help="public URL of the authorization server, e.g. https://bp.example.com"
    )
    g.add_argument(
        "--resource-url", help="public URL of the MCP endpoint, e.g. https://bp.example.com/mcp"
    )
    g.add_argument(
        "--oauth-redirect-host",
        action="append",
        metavar="HOST",
        help="also accept https redirect URIs on HOST at client registration (repeatable; "
        f"default {', '.join(DEFAULT_REDIRECT_HOSTS)} and loopback)",
    )
    g.add_argument(
        "--allow-origin",
        action="append",
        metavar="ORIGIN",
        help="also accept this browser Origin on /mcp (repeatable)",
    )
    g.add_argument(
        "--oauth-access-ttl",
        type=int,
        metavar="SECONDS",
        help=f"lifetime of OAuth access tokens (default {ACCESS_TTL})",
    )


HTTP_ONLY = (
    "host",
    "port",
    "allow_remote",
    "oauth",
    "oauth_passphrase_env",
    "issuer_url",
    "resource_url",
    "oauth_redirect_host",
    "allow_origin",
    "oauth_access_ttl",
)


def options_from_args(
    args: argparse.Namespace, environ: Mapping[str, str] | None = None
) -> HttpOptions:
    """HttpOptions from parsed `serve` arguments; the passphrase comes from the environment."""
    env = os.environ if environ is None else environ
    oauth = bool(args.oauth or args.oauth_passphrase_env)
    return HttpOptions(
        host=args.host if args.host is not None else DEFAULT_HOST,
        port=args.port if args.port is not None else DEFAULT_PORT,
        allow_remote=args.allow_remote,
        issuer_url=args.issuer_url,
        resource_url=args.resource_url,
        oauth=oauth,
        passphrase=env.get(args.oauth_passphrase_env or PASSPHRASE_ENV) if oauth else None,
        access_ttl=ACCESS_TTL if args.oauth_access_ttl is None else args.oauth_access_ttl,
        redirect_hosts=(*DEFAULT_REDIRECT_HOSTS, *(args.oauth_redirect_host or [])),
        allowed_origins=tuple(args.allow_origin or ()),
    )


def http_only_given(args: argparse.Namespace) -> list[str]:
    """The HTTP-only options set on the command line (an error with --transport stdio)."""
    return [
        "--" + name.replace("_", "-")
        for name in HTTP_ONLY
        if getattr(args, name, None) not in (None, False)
    ]
