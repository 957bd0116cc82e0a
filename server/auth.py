"""Who may use the HTTP transport: a static bearer token, and tokens from a built-in OAuth server.

Two ways in, checked by one `BearerTokenVerifier` (the SDK's `TokenVerifier`):

- the static bearer token (programmatic clients, Claude Code `--header`), from `BP_HTTP_TOKEN`
  or generated at launch and written to a 0600 file in the output directory; compared in
  constant time and never logged;
- access tokens issued by `OwnerOAuthProvider`, an `OAuthAuthorizationServerProvider` for a
  single owner: the SDK's auth routes (`/authorize`, `/token`, `/register`, `/revoke`, metadata)
  drive it, and a consent page unlocked by the owner's passphrase (server/consent.py) approves
  each authorization. Access tokens are short-lived; refresh tokens rotate on every use.

Every token is stored by its SHA-256 only, so the state file (registered clients and live
grants, 0600, so a restart does not disconnect clients) never holds a usable token.

Registration is open to anyone who can reach the server, so what it may cost is bounded: each
client's metadata is small (`MAX_CLIENT_NAME_CHARS`, `MAX_REDIRECT_URIS`, `MAX_URI_CHARS`,
`MAX_METADATA_BYTES`; the request body itself is capped in server/http.py, which also limits
the rate), at most `MAX_CLIENTS` are kept, nothing of it is logged but a short prefix, and the
state is written by a worker thread, once per burst of changes, never on the event loop that
serves the MCP calls. A write costs what changed, not the whole state: the entries added,
replaced or removed since the last write are appended to a change log beside the snapshot
(one fsynced JSON line each; entries are immutable, so identity tells what changed). The log
is folded into a new snapshot once it outgrows the snapshot or `COMPACT_LINES`, and whenever
an entry is removed (an expired or rotated token: those follow authenticated use, and its
digest then leaves the files at once).

A replayed authorization code, or a refresh token used again after it was rotated, means
someone else holds a copy: the whole grant issued from it is revoked then (RFC 6749 §4.1.2,
RFC 9700 §4.14.2), so the thief's tokens and the legitimate client's die together and the
owner authorizes again.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import logging
import os
import re
import secrets
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

import anyio
import anyio.to_thread
from mcp.server.auth.provider import (
    AccessToken,
    AuthorizationCode,
    AuthorizationParams,
    AuthorizeError,
    RefreshToken,
    RegistrationError,
    TokenError,
    construct_redirect_uri,
)
from mcp.shared.auth import InvalidScopeError, OAuthClientInformationFull, OAuthToken
from pydantic import AnyHttpUrl, ValidationError

from .http_options import ACCESS_TTL, DEFAULT_REDIRECT_HOSTS

log = logging.getLogger(__name__)

TOKEN_ENV = "BP_HTTP_TOKEN"
TOKEN_FILE = "http_token"  # under <out>/auth/
STATE_FILE = "oauth_state.json"  # under <out>/auth/
MIN_TOKEN_CHARS = 32  # a static token from the environment must be at least this long
STATIC_CLIENT_ID = "static-bearer-token"
OWNER = "owner"  # the one resource owner this server knows

REFRESH_TTL = 30 * 86400  # seconds a refresh token lives (each use replaces it)
CODE_TTL = 300  # seconds an authorization code lives (RFC 6749 §4.1.2: short)
CONSENT_TTL = 600  # seconds the owner has to answer a consent page
MAX_CLIENTS = 200  # registrations kept; registration is open to anyone, so it is bounded
MAX_PENDING = 100  # consent pages waiting for an answer
MAX_CLIENT_NAME_CHARS = 200
MAX_REDIRECT_URIS = 8
MAX_URI_CHARS = 2000
MAX_METADATA_BYTES = 8192  # one client's registered metadata, as JSON
LOGGED_NAME_CHARS = 64  # of a client's name in a log line
LOOPBACK_HOSTS = frozenset({"127.0.0.1", "localhost", "::1", "[::1]"})


def token_digest(token: str) -> str:
    """SHA-256 hex of a token: the only form in which tokens are stored or compared."""
    return hashlib.sha256(token.encode("utf-8", "surrogatepass")).hexdigest()


def spent_digest(token: str) -> str:
    """The digest under which a used-up token is remembered (for replay detection): another
    hash than a live token's, so a spent record can never be taken for a live token."""
    return token_digest("spent\0" + token)


def same_resource(a: str | None, b: str) -> bool:
    """Whether two resource URLs name the same resource (case, default port, trailing slash aside)."""
    try:
        return str(AnyHttpUrl(a or "")).removesuffix("/") == str(AnyHttpUrl(b)).removesuffix("/")
    except ValidationError:
        return False


# --- the static bearer token -------------------------------------------------------------


@dataclass(frozen=True)
class StaticToken:
    """The static bearer token; `file` is where a generated one was written (None: from env)."""

    token: str = field(repr=False)
    file: Path | None = None

    def matches(self, candidate: str) -> bool:
        """Constant-time comparison (digests of equal length, whatever the candidate's length)."""
        return hmac.compare_digest(
            hashlib.sha256(candidate.encode("utf-8", "surrogatepass")).digest(),
            hashlib.sha256(self.token.encode("utf-8")).digest(),
        )


def _private_dir(path: Path) -> Path:
    path.mkdir(parents=True, exist_ok=True)
    os.chmod(path, 0o700)
    return path


def _write_private(path: Path, text: str) -> None:
    """Write a file only its owner can read (0600), atomically: no moment with wider permissions."""
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def load_static_token(out_dir: Path, environ: dict[str, str] | None = None) -> StaticToken | str:
    """The static token from `BP_HTTP_TOKEN`, or a fresh one written to `<out>/auth/http_token`.

    Returns an error message instead when the environment's token is too short to be a secret.
    A generated token changes on every launch; set BP_HTTP_TOKEN for one that lasts.
    """
    env = os.environ if environ is None else environ
    given = env.get(TOKEN_ENV)
    if given is not None:
        given = given.strip()
        if len(given) < MIN_TOKEN_CHARS or not given.isprintable() or " " in given:
            return (
                f"{TOKEN_ENV} must be at least {MIN_TOKEN_CHARS} printable characters without "
                "spaces (e.g. `python -c 'import secrets; print(secrets.token_urlsafe(32))'`)"
            )
        return StaticToken(given)
    path = _private_dir(out_dir / "auth") / TOKEN_FILE
    token = secrets.token_urlsafe(32)
    _write_private(path, token + "\n")
    return StaticToken(token, path)


# --- the OAuth authorization server --------------------------------------------------------


SCOPE_TOKEN = re.compile(r"^[\x21\x23-\x5B\x5D-\x7E]{1,64}$")  # RFC 6749 §3.3 scope-token
MAX_SCOPES = 16


class OwnerClient(OAuthClientInformationFull):
    """A registered client whose authorization requests may name any scopes.

    This server has one permission (use the tools), so scopes mean nothing here; but clients
    ask for some anyway: Claude Code registers without `scope` and then requests
    `offline_access` (plus whatever the metadata lists), which the SDK's default check (only
    the scopes given at registration) would refuse with invalid_scope. Any well-formed list is
    granted as asked, and carried on the tokens.
    """

    def validate_scope(self, requested_scope: str | None) -> list[str] | None:
        if requested_scope is None:
            return None
        scopes = requested_scope.split()
        if len(scopes) > MAX_SCOPES or not all(SCOPE_TOKEN.match(s) for s in scopes):
            raise InvalidScopeError(f"scope must be at most {MAX_SCOPES} RFC 6749 scope tokens")
        return scopes


@dataclass(frozen=True)
class Grant:
    """One issued token (stored under its digest), bound to a grant chain and a resource."""

    client_id: str
    scopes: list[str]
    expires_at: float
    resource: str
    grant_id: str  # shared by the access and refresh tokens of one authorization


@dataclass
class PendingConsent:
    """An authorization request waiting for the owner's answer on the consent page."""

    id: str
    client: OAuthClientInformationFull
    params: AuthorizationParams
    expires_at: float
    failures: int = 0  # wrong passphrases typed for this request


def short(text: str | None, limit: int = LOGGED_NAME_CHARS) -> str:
    """A client-supplied string fit for a log line: repr'd (no control characters) and cut."""
    if text is None:
        return "None"
    return repr(text[:limit]) + (f"... ({len(text)} chars)" if len(text) > limit else "")


def metadata_problem(info: OAuthClientInformationFull) -> str | None:
    """Why a registration's metadata is too large to keep, or None."""
    name = info.client_name or ""
    if len(name) > MAX_CLIENT_NAME_CHARS:
        return f"client_name has {len(name)} characters, over the limit of {MAX_CLIENT_NAME_CHARS}"
    uris = [str(u) for u in info.redirect_uris or []]
    if len(uris) > MAX_REDIRECT_URIS:
        return f"redirect_uris has {len(uris)} entries, over the limit of {MAX_REDIRECT_URIS}"
    if any(len(u) > MAX_URI_CHARS for u in uris):
        return f"a redirect URI is longer than {MAX_URI_CHARS} characters"
    size = len(info.model_dump_json(exclude_none=True))
    if size > MAX_METADATA_BYTES:
        return f"the client metadata takes {size} bytes, over the limit of {MAX_METADATA_BYTES}"
    return None


def redirect_allowed(uri: str, hosts: frozenset[str]) -> bool:
    """Loopback http(s) redirects (native clients, RFC 8252), or https to an allowed host."""
    p = urlparse(uri)
    host = (p.hostname or "").lower()
    if p.fragment or not host:
        return False
    if host in LOOPBACK_HOSTS:
        return p.scheme in ("http", "https")
    return p.scheme == "https" and host in hosts


class OwnerOAuthProvider:
    """The SDK's OAuthAuthorizationServerProvider for one owner, approving by passphrase.

    `authorize` parks the request and sends the browser to the consent page; the page calls
    `approve` / `deny`, which answer with the client's redirect (code or error, state, iss).
    Registered clients and live tokens (as digests) are saved to `state_path` after each change.
    `clock` (seconds, epoch) is injectable so tests can expire tokens without sleeping.
    """

    def __init__(
        self,
        *,
        issuer_url: str,
        resource_url: str,
        state_path: Path | None,
        redirect_hosts: frozenset[str] = frozenset(DEFAULT_REDIRECT_HOSTS),
        access_ttl: int = ACCESS_TTL,
        refresh_ttl: int = REFRESH_TTL,
        clock: Callable[[], float] = time.time,
    ) -> None:
        self.issuer_url = issuer_url
        self.resource_url = resource_url
        self.state_path = state_path
        self.redirect_hosts = frozenset(h.lower() for h in redirect_hosts)
        self.access_ttl = access_ttl
        self.refresh_ttl = refresh_ttl
        self.clock = clock
        self.clients: dict[str, OwnerClient] = {}
        self.access: dict[str, Grant] = {}  # digest -> grant
        self.refresh: dict[str, Grant] = {}  # digest -> grant
        self.codes: dict[str, AuthorizationCode] = {}  # digest -> code (memory only)
        self.pending: dict[str, PendingConsent] = {}  # memory only
        # Used once already, kept until they would have expired, to recognize a replay:
        # codes (digest -> (grant id, expiry), memory only, as codes are) and rotated refresh
        # tokens (digest -> the grant they belonged to; saved, so a restart still knows them).
        self.spent_codes: dict[str, tuple[str, float]] = {}
        self.spent_refresh: dict[str, Grant] = {}
        self._changes = 0  # state changes made (each asks for a save)
        self._saved = 0  # changes the file on disk holds
        self._save_lock = anyio.Lock()
        self._written: dict[str, dict[str, Any]] = {}  # the stores as the files hold them
        self._log_lines = 0  # lines in the change log
        self._torn = False  # the log ends in a torn line (a crash mid-append)
        self._load()

    # persistence ---------------------------------------------------------------------

    #: The stores saved, by their name in the state file.
    STORES = ("clients", "access", "refresh", "spent_refresh")
    #: The change log is folded into a new snapshot once it holds this many lines, or more
    #: bytes than the snapshot itself.
    COMPACT_LINES = 1000

    @property
    def log_path(self) -> Path | None:
        """The change log beside the snapshot: one JSON line per changed entry."""
        return None if self.state_path is None else self.state_path.with_suffix(".log")

    def _entry(self, store: str, value: Any) -> Any:
        return OwnerClient.model_validate(value) if store == "clients" else Grant(**value)

    def _dump(self, store: str, value: Any) -> Any:
        return value.model_dump(mode="json") if store == "clients" else asdict(value)

    def _load(self) -> None:
        """The snapshot, then every complete line of the change log replayed over it (a torn
        last line, from a crash mid-append, is skipped)."""
        if self.state_path is None or not self.state_path.exists():
            return
        try:
            data = json.loads(self.state_path.read_text(encoding="utf-8"))
            stores: dict[str, dict[str, Any]] = {
                name: {k: self._entry(name, v) for k, v in data.get(name, {}).items()}
                for name in self.STORES
            }
        except (OSError, ValueError, TypeError, ValidationError) as exc:
            # A damaged file costs the clients one re-authorization, never the server's start.
            log.warning("ignoring unreadable OAuth state %s: %s", self.state_path, exc)
            return
        replayed = 0
        assert self.log_path is not None
        if self.log_path.exists():
            for line in self.log_path.read_text(encoding="utf-8").splitlines():
                try:
                    rec = json.loads(line)
                    store = stores[rec["s"]]
                    if rec.get("v") is None:
                        store.pop(rec["k"], None)
                    else:
                        store[rec["k"]] = self._entry(rec["s"], rec["v"])
                    replayed += 1
                except (ValueError, KeyError, TypeError, ValidationError):
                    log.warning("skipping a torn or unreadable OAuth change-log line")
                    self._torn = True  # the next write folds the log: no append after it
        self.clients, self.access = stores["clients"], stores["access"]
        self.refresh, self.spent_refresh = stores["refresh"], stores["spent_refresh"]
        self._written = {name: dict(stores[name]) for name in self.STORES}
        self._log_lines = replayed
        self._prune()
        log.info(
            "OAuth state loaded: %d clients, %d refresh tokens (%d logged changes)",
            len(self.clients), len(self.refresh), replayed,
        )  # fmt: skip

    async def _save(self) -> None:
        """Write the changes in a worker thread, off the event loop. Changes made while a
        write runs are covered by the next one: a burst of changes costs one or two writes,
        never one each on the loop; each write costs what changed (module notes)."""
        if self.state_path is None:
            return
        self._changes += 1
        wanted = self._changes
        async with self._save_lock:
            if self._saved >= wanted:
                return  # a write that started after this change already holds it
            self._prune()
            version = self._changes
            # Shallow copies taken on the loop: the entries themselves are never mutated
            # (a change replaces an entry), so identity tells what changed.
            snapshot: dict[str, dict[str, Any]] = {
                "clients": dict(self.clients),
                "access": dict(self.access),
                "refresh": dict(self.refresh),
                "spent_refresh": dict(self.spent_refresh),
            }
            await anyio.to_thread.run_sync(self._write, snapshot)
            self._saved = version

    def _write(self, snapshot: dict[str, dict[str, Any]]) -> None:
        """Append one line per entry added, replaced or removed since the last write (the
        change log, fsynced); fold everything into a new snapshot when the log grows past
        COMPACT_LINES lines or the snapshot's size."""
        assert self.state_path is not None and self.log_path is not None
        lines = []
        for name in self.STORES:
            old, new = self._written.get(name, {}), snapshot[name]
            for k, v in new.items():
                if old.get(k) is not v:
                    lines.append({"s": name, "k": k, "v": self._dump(name, v)})
            lines.extend({"s": name, "k": k, "v": None} for k in old.keys() - new.keys())
        if not lines:
            return
        try:
            _private_dir(self.state_path.parent)
            text = "".join(json.dumps(r, separators=(",", ":")) + "\n" for r in lines)
            snap_size = self.state_path.stat().st_size if self.state_path.exists() else 0
            log_size = self.log_path.stat().st_size if self.log_path.exists() else 0
            removed = any(r["v"] is None for r in lines)
            if (
                not self.state_path.exists()
                # A removal rewrites the snapshot, so a dead token's digest never lingers in
                # the files (removals follow authenticated token use, not open registration).
                or removed
                or self._torn
                or self._log_lines + len(lines) > self.COMPACT_LINES
                or log_size + len(text) > max(snap_size, 64 * 1024)
            ):
                self._compact(snapshot)
            else:
                fd = os.open(self.log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o600)
                try:
                    os.write(fd, text.encode("utf-8"))
                    os.fsync(fd)
                finally:
                    os.close(fd)
                self._log_lines += len(lines)
            self._written = snapshot
        except OSError as exc:
            log.error("could not save OAuth state to %s: %s", self.state_path, exc)

    def _compact(self, snapshot: dict[str, dict[str, Any]]) -> None:
        """Everything as a new snapshot (written atomically), then the change log emptied."""
        assert self.state_path is not None and self.log_path is not None
        data: dict[str, Any] = {"version": 1}
        for name in self.STORES:
            data[name] = {k: self._dump(name, v) for k, v in snapshot[name].items()}
        _write_private(self.state_path, json.dumps(data, separators=(",", ":")))
        # A crash between the two leaves log lines the snapshot already holds: replaying
        # them again gives the same state.
        self.log_path.unlink(missing_ok=True)
        self._log_lines = 0
        self._torn = False

    def _prune(self) -> None:
        now = self.clock()
        for store in (self.access, self.refresh, self.spent_refresh):
            for k in [k for k, g in store.items() if g.expires_at <= now]:
                del store[k]
        for k in [k for k, (_, exp) in self.spent_codes.items() if exp <= now]:
            del self.spent_codes[k]
        for k in [k for k, c in self.codes.items() if c.expires_at <= now]:
            del self.codes[k]
        for k in [k for k, p in self.pending.items() if p.expires_at <= now]:
            del self.pending[k]

    # clients -------------------------------------------------------------------------

    async def get_client(self, client_id: str) -> OAuthClientInformationFull | None:
        return self.clients.get(client_id)

    async def register_client(self, client_info: OAuthClientInformationFull) -> None:
        """Dynamic client registration (RFC 7591), limited to allowed redirect URIs."""
        uris = [str(u) for u in client_info.redirect_uris or []]
        bad = [u for u in uris if not redirect_allowed(u, self.redirect_hosts)]
        if not uris or bad:
            raise RegistrationError(
                "invalid_redirect_uri",
                f"redirect URI(s) {bad or uris} not allowed: use http://127.0.0.1/localhost "
                f"(any port) or https on one of {sorted(self.redirect_hosts)} "
                "(the server's --oauth-redirect-host adds hosts)",
            )
        if problem := metadata_problem(client_info):
            raise RegistrationError("invalid_client_metadata", problem)
        if len(self.clients) >= MAX_CLIENTS:
            self._evict_client()
        self.clients[client_info.client_id] = OwnerClient.model_validate(client_info.model_dump())
        log.info(
            "OAuth client registered: %s (%s) redirect %s",
            client_info.client_id,
            short(client_info.client_name),
            short(uris[0], 200) + (f" and {len(uris) - 1} more" if len(uris) > 1 else ""),
        )
        await self._save()

    def _evict_client(self) -> None:
        """Drop the oldest registration holding no live token (abandoned or half-done flows)."""
        self._prune()
        live = {g.client_id for g in (*self.access.values(), *self.refresh.values())}
        idle = [c for c in self.clients.values() if c.client_id not in live]
        if not idle:
            raise RegistrationError(
                "invalid_client_metadata", f"too many registered clients ({MAX_CLIENTS})"
            )
        oldest = min(idle, key=lambda c: c.client_id_issued_at or 0)
        del self.clients[oldest.client_id]

    # authorization ---------------------------------------------------------------------

    async def authorize(
        self, client: OAuthClientInformationFull, params: AuthorizationParams
    ) -> str:
        """Park the request and send the browser to the consent page."""
        if params.resource is not None and not same_resource(params.resource, self.resource_url):
            # RFC 8707: tokens here are only ever for this one MCP server.
            raise AuthorizeError(
                "invalid_target", f"this server only issues tokens for {self.resource_url}"
            )
        self._prune()
        if len(self.pending) >= MAX_PENDING:
            oldest = min(self.pending.values(), key=lambda p: p.expires_at)
            del self.pending[oldest.id]
        pid = secrets.token_urlsafe(32)
        self.pending[pid] = PendingConsent(pid, client, params, self.clock() + CONSENT_TTL)
        return f"{self.issuer_url.rstrip('/')}/consent?request={pid}"

    def get_pending(self, pid: str) -> PendingConsent | None:
        """The live consent request with this id, or None (unknown or expired)."""
        self._prune()
        return self.pending.get(pid)

    def approve(self, pid: str) -> str | None:
        """Issue an authorization code for a pending request: the client's redirect URL."""
        p = self.pending.pop(pid, None)
        if p is None or p.expires_at <= self.clock():
            return None
        code = secrets.token_urlsafe(32)  # 256 bits (RFC 6749 §10.10 asks for >= 128)
        self.codes[token_digest(code)] = AuthorizationCode(
            code=code,
            scopes=p.params.scopes or [],
            expires_at=self.clock() + CODE_TTL,
            client_id=p.client.client_id,
            code_challenge=p.params.code_challenge,
            redirect_uri=p.params.redirect_uri,
            redirect_uri_provided_explicitly=p.params.redirect_uri_provided_explicitly,
            resource=self.resource_url,
            subject=OWNER,
        )
        log.info("OAuth authorization approved for client %s", p.client.client_id)
        return construct_redirect_uri(
            str(p.params.redirect_uri), code=code, state=p.params.state, iss=self.issuer_url
        )

    def deny(self, pid: str) -> str | None:
        """Refuse a pending request: the client's redirect URL carrying access_denied."""
        p = self.pending.pop(pid, None)
        if p is None:
            return None
        log.info("OAuth authorization denied for client %s", p.client.client_id)
        return construct_redirect_uri(
            str(p.params.redirect_uri),
            error="access_denied",
            error_description="the owner declined",
            state=p.params.state,
            iss=self.issuer_url,
        )

    async def load_authorization_code(
        self, client: OAuthClientInformationFull, authorization_code: str
    ) -> AuthorizationCode | None:
        spent = self.spent_codes.get(spent_digest(authorization_code))
        if spent is not None:
            # RFC 6749 §4.1.2: a code used twice revokes the tokens issued from it.
            await self._revoke_replayed(spent[0], "authorization code", client.client_id)
            return None
        code = self.codes.get(token_digest(authorization_code))
        if code is None or code.client_id != client.client_id or code.expires_at <= self.clock():
            return None
        return code

    async def exchange_authorization_code(
        self, client: OAuthClientInformationFull, authorization_code: AuthorizationCode
    ) -> OAuthToken:
        # Single use: remove before issuing, so a replayed code finds nothing but its record.
        digest = token_digest(authorization_code.code)
        if self.codes.pop(digest, None) is None:
            raise TokenError("invalid_grant", "authorization code already used")
        grant_id = secrets.token_hex(16)
        self.spent_codes[spent_digest(authorization_code.code)] = (
            grant_id,
            authorization_code.expires_at,
        )
        token = self._issue(client.client_id, authorization_code.scopes, grant_id)
        await self._save()
        return token

    async def _revoke_replayed(self, grant_id: str, what: str, client_id: str) -> None:
        live = sum(g.grant_id == grant_id for g in (*self.access.values(), *self.refresh.values()))
        self._drop_grant(grant_id)
        for k in [k for k, g in self.spent_refresh.items() if g.grant_id == grant_id]:
            del self.spent_refresh[k]
        log.warning(
            "OAuth %s replayed for client %s: its grant is revoked (%d live token(s))",
            what,
            client_id,
            live,
        )
        await self._save()

    # tokens ----------------------------------------------------------------------------

    def _issue(self, client_id: str, scopes: list[str], grant_id: str) -> OAuthToken:
        now = self.clock()
        access, refresh = secrets.token_urlsafe(32), secrets.token_urlsafe(32)
        self.access[token_digest(access)] = Grant(
            client_id, scopes, now + self.access_ttl, self.resource_url, grant_id
        )
        self.refresh[token_digest(refresh)] = Grant(
            client_id, scopes, now + self.refresh_ttl, self.resource_url, grant_id
        )
        return OAuthToken(
            access_token=access,
            expires_in=self.access_ttl,
            scope=" ".join(scopes) or None,
            refresh_token=refresh,
        )

    async def load_refresh_token(
        self, client: OAuthClientInformationFull, refresh_token: str
    ) -> RefreshToken | None:
        spent = self.spent_refresh.get(spent_digest(refresh_token))
        if spent is not None and spent.expires_at > self.clock():
            # RFC 9700 §4.14.2: a rotated refresh token used again revokes the grant.
            await self._revoke_replayed(spent.grant_id, "refresh token", client.client_id)
            return None
        g = self.refresh.get(token_digest(refresh_token))
        if g is None or g.client_id != client.client_id or g.expires_at <= self.clock():
            return None
        return RefreshToken(
            token=refresh_token,
            client_id=g.client_id,
            scopes=g.scopes,
            expires_at=int(g.expires_at),
            resource=g.resource,
            subject=OWNER,
        )

    async def exchange_refresh_token(
        self, client: OAuthClientInformationFull, refresh_token: RefreshToken, scopes: list[str]
    ) -> OAuthToken:
        """Rotate: the old refresh token and the grant's access tokens stop working now."""
        g = self.refresh.pop(token_digest(refresh_token.token), None)
        if g is None:
            raise TokenError("invalid_grant", "refresh token already used")
        self._drop_grant(g.grant_id)
        self.spent_refresh[spent_digest(refresh_token.token)] = g
        token = self._issue(client.client_id, scopes, g.grant_id)
        await self._save()
        return token

    async def load_access_token(self, token: str) -> AccessToken | None:
        g = self.access.get(token_digest(token))
        if g is None:
            return None
        if g.expires_at <= self.clock():
            del self.access[token_digest(token)]
            return None
        return AccessToken(
            token=token,
            client_id=g.client_id,
            scopes=g.scopes,
            expires_at=int(g.expires_at),
            resource=g.resource,
            subject=OWNER,
        )

    def _drop_grant(self, grant_id: str) -> None:
        for store in (self.access, self.refresh):
            for k in [k for k, g in store.items() if g.grant_id == grant_id]:
                del store[k]

    async def revoke_token(self, token: AccessToken | RefreshToken) -> None:
        """RFC 7009: revoking either token of a grant revokes both."""
        d = token_digest(token.token)
        g = self.access.get(d) or self.refresh.get(d)
        if g is not None:
            self._drop_grant(g.grant_id)
            await self._save()
            log.info("OAuth grant revoked for client %s", g.client_id)


# --- the one verifier for both ------------------------------------------------------------


class BearerTokenVerifier:
    """The SDK `TokenVerifier` for this server: the static token, then OAuth-issued tokens.

    Both come back as `AccessToken`s bound to `resource_url`, so the SDK's resource check
    (`validate_token_resource`) accepts them here and nowhere else.
    """

    def __init__(
        self,
        static: StaticToken,
        resource_url: str,
        provider: OwnerOAuthProvider | None = None,
    ) -> None:
        self.static = static
        self.resource_url = resource_url
        self.provider = provider

    async def verify_token(self, token: str) -> AccessToken | None:
        if self.static.matches(token):
            return AccessToken(
                token=token,
                client_id=STATIC_CLIENT_ID,
                scopes=[],
                expires_at=None,
                resource=self.resource_url,
                subject=OWNER,
            )
        if self.provider is not None:
            return await self.provider.load_access_token(token)
        return None
