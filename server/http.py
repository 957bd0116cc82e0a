"""`blender-procedural serve --transport http`: MCP over streamable HTTP, behind bearer auth.

(Kept whole: URL and host policy and the app assembly are one sequence that decides one
thing, which routes exist under which auth. The command line is server/http_options.py,
auth itself server/auth.py, the consent page server/consent.py, the limits on unknown
callers and the origin policy server/http_limits.py.)

The ASGI app is the SDK's (`MCPServer.streamable_http_app`), served by uvicorn on
127.0.0.1:8765/mcp by default. Every request to /mcp needs `Authorization: Bearer <token>`,
where the token is either the static token (BP_HTTP_TOKEN, or generated into
`<out>/auth/http_token`) or, with `--oauth`, one issued by the built-in authorization server
(server/auth.py) after the owner approved the client on the consent page (server/consent.py).
Without credentials the answer is 401 with `WWW-Authenticate: Bearer ... resource_metadata=`
pointing at the protected resource metadata (RFC 9728) when OAuth is on.

Binding to anything but loopback needs `--allow-remote`. Behind a TLS reverse proxy (what
Claude.ai needs) keep the default bind and pass the public URLs: `--resource-url
https://host/mcp` (and `--issuer-url https://host` when it differs from the resource's origin).
"""

from __future__ import annotations

import argparse
import ipaddress
import logging
import os
import socket
import sys
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast
from urllib.parse import urlparse

from mcp.server.auth.handlers.metadata import MetadataHandler, ProtectedResourceMetadataHandler
from mcp.server.auth.handlers.register import RegistrationHandler
from mcp.server.auth.handlers.revoke import RevocationHandler
from mcp.server.auth.handlers.token import TokenHandler
from mcp.server.auth.middleware.client_auth import ClientAuthenticator
from mcp.server.auth.provider import OAuthAuthorizationServerProvider
from mcp.server.auth.routes import (
    REGISTRATION_PATH,
    REVOCATION_PATH,
    TOKEN_PATH,
    build_metadata,
    build_resource_metadata_url,
    cors_middleware,
    create_auth_routes,
)
from mcp.server.auth.settings import AuthSettings, ClientRegistrationOptions, RevocationOptions
from mcp.server.mcpserver import MCPServer
from mcp.server.transport_security import RequestBodyLimitMiddleware, TransportSecuritySettings
from mcp.shared.auth import ProtectedResourceMetadata
from pydantic import AnyHttpUrl, ValidationError
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import Response
from starlette.routing import Route, request_response
from starlette.types import ASGIApp

from .auth import (
    STATE_FILE,
    TOKEN_ENV,
    BearerTokenVerifier,
    OwnerOAuthProvider,
    StaticToken,
)
from .bridge import Bridge
from .config import Settings
from .consent import UNLOCK_FILE, ConsentPage, FailureLimiter, passphrase_problem
from .http_limits import (
    HEADER_TIMEOUT,
    KEEP_ALIVE_TIMEOUT,
    MAX_FORM_BYTES,
    MAX_REGISTRATION_BYTES,
    REGISTRATION_WINDOW,
    REGISTRATIONS_PER_WINDOW,
    HostOriginGuard,
    RateLimited,
    connection_limits,
    guarded_protocol,
    private_cors,
)
from .http_options import PASSPHRASE_ENV, HttpOptions, options_from_args

if TYPE_CHECKING:
    import uvicorn

log = logging.getLogger(__name__)

DEFAULT_PATH = "/mcp"
WILDCARD_HOSTS = frozenset({"0.0.0.0", "::", ""})
# Origins that browser-based MCP hosts send (Claude Desktop sends Origin: https://claude.ai).
DEFAULT_ORIGINS = ("https://claude.ai", "https://claude.com")
AS_METADATA_PATH = "/.well-known/oauth-authorization-server"
PRM_ROOT_PATH = "/.well-known/oauth-protected-resource"


@dataclass(frozen=True)
class Urls:
    """The public URLs, canonical as the SDK renders them (compared as strings by clients)."""

    issuer: str
    resource: str
    mcp_path: str
    resource_metadata: str


@dataclass
class HttpRuntime:
    """What `build_http_app` made: the ASGI app and the parts tests and the CLI look at."""

    app: Starlette
    server: MCPServer
    urls: Urls
    verifier: BearerTokenVerifier
    provider: OwnerOAuthProvider | None
    consent: ConsentPage | None


def is_loopback(host: str) -> bool:
    """Whether binding `host` keeps the server on this machine."""
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def _host_in_url(host: str) -> str:
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


def check_options(o: HttpOptions) -> str | None:
    """The first reason these options cannot be served, or None."""
    if not 0 <= o.port <= 65535:
        return f"--port must be in 0..65535, got {o.port}"
    if not is_loopback(o.host) and not o.allow_remote:
        return (
            f"--host {o.host} is reachable from other machines: pass --allow-remote to mean it "
            "(or keep 127.0.0.1 behind a TLS reverse proxy, see docs/remote.md)"
        )
    if o.host in WILDCARD_HOSTS and not (o.resource_url or o.issuer_url):
        return (
            f"--host {o.host or '(all)'} listens on every interface: pass --resource-url with the "
            "URL clients use (e.g. https://bp.example.com/mcp)"
        )
    if o.oauth and (problem := passphrase_problem(o.passphrase)):
        return (
            f"{problem}: OAuth mode needs one (set {PASSPHRASE_ENV} or --oauth-passphrase-env NAME)"
        )
    if o.access_ttl < 60:
        return f"--oauth-access-ttl must be at least 60 seconds, got {o.access_ttl}"
    return None


def resolve_urls(o: HttpOptions, port: int) -> tuple[Urls, AuthSettings] | str:
    """The public URLs and the SDK's AuthSettings, from the options and the bound port."""
    base = f"http://{_host_in_url(o.host)}:{port}"
    resource = o.resource_url or f"{(o.issuer_url or base).rstrip('/')}{DEFAULT_PATH}"
    r = urlparse(resource)
    if r.scheme not in ("http", "https") or not r.hostname:
        return f"--resource-url must be an http(s) URL, got {resource!r}"
    if r.query or r.fragment or r.path in ("", "/"):
        return (
            f"--resource-url needs a path (the MCP endpoint, e.g. /mcp) and no query: {resource!r}"
        )
    issuer = o.issuer_url or f"{r.scheme}://{r.netloc}"
    i = urlparse(issuer)
    if i.scheme not in ("http", "https") or not i.hostname:
        return f"--issuer-url must be an http(s) URL, got {issuer!r}"
    if i.path not in ("", "/") or i.query or i.fragment:
        # The SDK serves /authorize, /token and the metadata at the root of the app.
        return f"--issuer-url must be an origin without a path (e.g. https://bp.example.com): {issuer!r}"
    if o.oauth:
        for name, u in (("--issuer-url", i), ("--resource-url", r)):
            if u.scheme != "https" and not is_loopback(u.hostname or ""):
                return (
                    f"{name} must be https off this machine (OAuth 2.1 and Claude.ai require TLS): "
                    "run behind a TLS reverse proxy, see docs/remote.md"
                )
    try:
        auth = AuthSettings(
            # Strings, as given: the SDK keeps them unnormalized (AnyHttpUrl would add a "/",
            # and the issuer must match the metadata's byte for byte).
            issuer_url=cast(AnyHttpUrl, issuer.rstrip("/")),
            resource_server_url=cast(AnyHttpUrl, resource) if o.oauth else None,
            # Our tokens are all bound to `resource`: refuse any bound elsewhere.
            validate_token_resource=True if o.oauth else None,
            client_registration_options=ClientRegistrationOptions(enabled=True)
            if o.oauth
            else None,
            revocation_options=RevocationOptions(enabled=True) if o.oauth else None,
        )
    except ValidationError as exc:
        return f"invalid URL: {exc.errors()[0].get('msg')}"
    resource_str = resource if not o.oauth else str(auth.resource_server_url)
    urls = Urls(
        issuer=str(auth.issuer_url),
        resource=resource_str,
        mcp_path=r.path.rstrip("/") or DEFAULT_PATH,
        resource_metadata=str(build_resource_metadata_url(auth.resource_server_url))
        if auth.resource_server_url
        else "",
    )
    return urls, auth


def transport_security(o: HttpOptions, urls: Urls) -> TransportSecuritySettings:
    """Host/Origin checks on /mcp (DNS rebinding): loopback, the public URLs, Claude's origins."""
    hosts = ["127.0.0.1:*", "localhost:*", "[::1]:*"]
    origins = ["http://127.0.0.1:*", "http://localhost:*", "http://[::1]:*"]
    for url in (urls.issuer, urls.resource):
        p = urlparse(url)
        hosts += [p.netloc, f"{_host_in_url(p.hostname or '')}:*"]
        origins.append(f"{p.scheme}://{p.netloc}")
    if not is_loopback(o.host) and o.host not in WILDCARD_HOSTS:
        hosts += [_host_in_url(o.host), f"{_host_in_url(o.host)}:*"]
    origins += [*DEFAULT_ORIGINS, *o.allowed_origins]
    return TransportSecuritySettings(
        enable_dns_rebinding_protection=True,
        allowed_hosts=list(dict.fromkeys(hosts)),
        allowed_origins=list(dict.fromkeys(origins)),
    )


def _oauth_routes(
    provider: OwnerOAuthProvider,
    auth: AuthSettings,
    urls: Urls,
    security: TransportSecuritySettings,
) -> list[Route]:
    """The SDK's authorization-server routes, with the metadata stating what we also do, and
    the token, registration and revocation endpoints bounded and with CORS for the allowed
    origins only.

    We add to the SDK's RFC 8414 document: public clients ("none" at the token endpoint, which
    the SDK's registration and client authentication accept) and the RFC 9207 `iss` parameter
    that our redirects carry.
    """
    sdk_provider = cast("OAuthAuthorizationServerProvider[Any, Any, Any]", provider)
    registration = auth.client_registration_options or ClientRegistrationOptions()
    routes = create_auth_routes(
        provider=sdk_provider,
        issuer_url=auth.issuer_url,
        client_registration_options=registration,
        revocation_options=auth.revocation_options,
    )
    metadata = build_metadata(
        auth.issuer_url, None, registration, auth.revocation_options or RevocationOptions()
    )
    metadata.token_endpoint_auth_methods_supported = [
        *(metadata.token_endpoint_auth_methods_supported or []),
        "none",
    ]
    metadata.authorization_response_iss_parameter_supported = True
    authenticator = ClientAuthenticator(sdk_provider)

    def bounded(handler: Callable[[Request], Awaitable[Response]], limit: int) -> ASGIApp:
        return private_cors(RequestBodyLimitMiddleware(request_response(handler), limit), security)

    replaced = {
        TOKEN_PATH: bounded(TokenHandler(sdk_provider, authenticator).handle, MAX_FORM_BYTES),
        REGISTRATION_PATH: private_cors(
            RateLimited(
                RequestBodyLimitMiddleware(
                    request_response(RegistrationHandler(sdk_provider, registration).handle),
                    MAX_REGISTRATION_BYTES,
                ),
                REGISTRATIONS_PER_WINDOW,
                REGISTRATION_WINDOW,
            ),
            security,
        ),
        REVOCATION_PATH: bounded(
            RevocationHandler(sdk_provider, authenticator).handle, MAX_FORM_BYTES
        ),
    }
    routes = [r for r in routes if r.path not in (AS_METADATA_PATH, *replaced)]
    routes += [Route(p, endpoint=app, methods=["POST", "OPTIONS"]) for p, app in replaced.items()]
    # The metadata documents are public and read by browser-based clients: CORS "*" there.
    routes.append(
        Route(
            AS_METADATA_PATH,
            endpoint=cors_middleware(MetadataHandler(metadata).handle, ["GET", "OPTIONS"]),
            methods=["GET", "OPTIONS"],
        )
    )
    # RFC 9728 puts the document at the path-inserted URL (the SDK serves that one); some
    # clients (Claude.ai among them) also try the root, so serve the same document there.
    prm = ProtectedResourceMetadata(
        resource=auth.resource_server_url,
        authorization_servers=[auth.issuer_url],
    )
    if urlparse(urls.resource_metadata).path != PRM_ROOT_PATH:
        routes.append(
            Route(
                PRM_ROOT_PATH,
                endpoint=cors_middleware(
                    ProtectedResourceMetadataHandler(prm).handle, ["GET", "OPTIONS"]
                ),
                methods=["GET", "OPTIONS"],
            )
        )
    return routes


def build_http_app(
    settings: Settings,
    options: HttpOptions,
    static: StaticToken,
    *,
    port: int,
    bridge: Bridge | None = None,
    clock: Callable[[], float] = time.time,
) -> HttpRuntime | str:
    """The ASGI app for `options` on the bound `port`, or why it cannot be built.

    `clock` (epoch seconds) drives token expiry, injectable for tests.
    """
    from .app import create_server

    if problem := check_options(options):
        return problem
    resolved = resolve_urls(options, port)
    if isinstance(resolved, str):
        return resolved
    urls, auth = resolved
    provider: OwnerOAuthProvider | None = None
    consent: ConsentPage | None = None
    if options.oauth:
        provider = OwnerOAuthProvider(
            issuer_url=urls.issuer,
            resource_url=urls.resource,
            state_path=settings.out_dir / "auth" / STATE_FILE,
            redirect_hosts=frozenset(options.redirect_hosts),
            access_ttl=options.access_ttl,
            clock=clock,
        )
        consent = ConsentPage(
            provider,
            options.passphrase or "",
            FailureLimiter(unlock_file=settings.out_dir / "auth" / UNLOCK_FILE),
        )
    verifier = BearerTokenVerifier(static, urls.resource, provider)
    server = create_server(settings, bridge, auth=auth, token_verifier=verifier)
    security = transport_security(options, urls)
    app = server.streamable_http_app(
        streamable_http_path=urls.mcp_path, transport_security=security, host=options.host
    )
    if provider is not None and consent is not None:
        app.router.routes.extend(
            [*_oauth_routes(provider, auth, urls, security), *consent.routes()]
        )
    app.add_middleware(HostOriginGuard, security=security)
    return HttpRuntime(app, server, urls, verifier, provider, consent)


def bind(host: str, port: int) -> socket.socket | str:
    """A listening TCP socket on host:port (port 0: any free one), or why not."""
    try:
        infos = socket.getaddrinfo(
            host or None, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
        )
        family, _, _, _, addr = infos[0]
        sock = socket.socket(family, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(addr)
        sock.listen(128)
    except OSError as exc:
        return f"cannot listen on {host}:{port}: {exc.strerror or exc}"
    sock.set_inheritable(True)
    return sock


class _StderrFilter(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        return record.levelno >= logging.WARNING or record.name == __name__


def log_to_stderr() -> None:
    """In HTTP mode, show this module's notices and every warning on stderr too."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setLevel(logging.INFO)
    handler.addFilter(_StderrFilter())
    handler.setFormatter(logging.Formatter("blender-procedural: %(message)s"))
    logging.getLogger().addHandler(handler)


def uvicorn_server(
    app: Starlette,
    *,
    max_connections: int | None = None,
    header_timeout: float = HEADER_TIMEOUT,
) -> uvicorn.Server:
    """The uvicorn server for `app` (run it with `.run(sockets=[...])` on a bound socket),
    with the connection cap (default: `connection_limits()`), the header timeout and the
    keep-alive timeout."""
    import uvicorn  # only HTTP mode needs it

    cap, backlog = connection_limits()
    config = uvicorn.Config(
        app,
        http=guarded_protocol(max_connections or cap, header_timeout),
        backlog=backlog,
        log_config=None,  # uvicorn's records go to our handlers (server.log, stderr warnings)
        access_log=True,
        lifespan="on",
        proxy_headers=True,
        forwarded_allow_ips="127.0.0.1",  # trust X-Forwarded-* only from a local proxy
        timeout_keep_alive=KEEP_ALIVE_TIMEOUT,
        timeout_graceful_shutdown=5,
    )
    return uvicorn.Server(config)


def serve(settings: Settings, options: HttpOptions, static: StaticToken) -> int:
    """Serve until interrupted; the exit status (2 when the options cannot be served)."""
    if problem := check_options(options):
        log.error("%s", problem)
        return 2
    sock = bind(options.host, options.port)
    if isinstance(sock, str):
        log.error("%s", sock)
        return 2
    port = sock.getsockname()[1]
    rt = build_http_app(settings, options, static, port=port)
    if isinstance(rt, str):
        sock.close()
        log.error("%s", rt)
        return 2
    if not is_loopback(options.host):
        log.warning(
            "listening on %s:%d, reachable from other machines (--allow-remote)", options.host, port
        )
        if urlparse(rt.urls.resource).scheme != "https":
            log.warning("plain HTTP off this machine: bearer tokens travel unencrypted")
    log.info("MCP endpoint %s (listening on %s:%d)", rt.urls.resource, options.host, port)
    if static.file is not None:
        log.info(
            "static bearer token written to %s (new each launch; set BP_HTTP_TOKEN to fix it)",
            static.file,
        )
    else:
        log.info("static bearer token from BP_HTTP_TOKEN")
    if rt.provider is not None:
        log.info(
            "OAuth on: issuer %s, resource metadata %s, consent by passphrase",
            rt.urls.issuer,
            rt.urls.resource_metadata,
        )
    from .app import freeze_startup_objects

    freeze_startup_objects()
    uvicorn_server(rt.app).run(sockets=[sock])
    return 0


def apply_code_policy(settings: Settings, args: argparse.Namespace) -> None:
    """execute_blender_code over HTTP only by an explicit `--allow-code` on this command line.

    BP_ALLOW_CODE=1 is meant for stdio launches (a desktop client's config); an environment
    left over in a shell must not open arbitrary Python to network clients, so HTTP ignores it.
    """
    explicit = bool(getattr(args, "allow_code", False))
    if settings.allow_code and not explicit:
        log.warning("BP_ALLOW_CODE is ignored over HTTP: pass --allow-code to mean it")
    settings.allow_code = explicit
    if explicit:
        log.warning(
            "execute_blender_code is ENABLED over HTTP: every token holder can run arbitrary "
            "Python on this machine"
        )


def main(settings: Settings, args: argparse.Namespace) -> int:
    """`serve --transport http`: check, make the static token, serve."""
    from .auth import load_static_token

    log_to_stderr()
    apply_code_policy(settings, args)
    options = options_from_args(args)
    if problem := check_options(options):
        log.error("%s", problem)
        return 2
    static = load_static_token(settings.out_dir)
    if isinstance(static, str):
        log.error("%s", static)
        return 2
    # Read once, now held in memory: gone from the environment, so no child (the headless
    # Blender, a render helper) inherits the front door's secrets.
    for name in {TOKEN_ENV, PASSPHRASE_ENV, args.oauth_passphrase_env or PASSPHRASE_ENV}:
        os.environ.pop(name, None)
    return serve(settings, options, static)
