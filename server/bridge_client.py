"""A client connection to a bridge: authenticated, with timeouts on every socket step."""

from __future__ import annotations

import itertools
import socket
import threading
from typing import Any

from blender_bridge import protocol

CONNECT_TIMEOUT = 10.0


class BridgeError(Exception):
    """An error value from the bridge (or about reaching it): type, message, field."""

    def __init__(self, etype: str, message: str, field: str | None = None) -> None:
        super().__init__(f"{etype}: {message}" + (f" (field: {field})" if field else ""))
        self.etype = etype
        self.message = message
        self.field = field


class BridgeConnectionError(BridgeError):
    """The connection failed or broke: the bridge may have died."""


class BridgeClient:
    """One connection; `call` is thread-safe (calls are serialized on the connection)."""

    def __init__(self, host: str, port: int, token: str, timeout: float = 300.0) -> None:
        self.host, self.port, self._token = host, port, token
        self.timeout = timeout
        self._sock: socket.socket | None = None
        self._lock = threading.Lock()
        self._ids = itertools.count(1)

    def _connect(self) -> socket.socket:
        try:
            sock = socket.create_connection((self.host, self.port), timeout=CONNECT_TIMEOUT)
        except OSError as exc:
            raise BridgeConnectionError(
                protocol.BRIDGE_CRASHED,
                f"cannot reach the bridge at {self.host}:{self.port}: {exc}",
            ) from None
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        try:
            protocol.send(sock, {"id": 0, "op": "hello", "args": {"token": self._token}})
            frame = protocol.recv(sock)
        except (OSError, protocol.ProtocolError) as exc:
            sock.close()
            raise BridgeConnectionError(
                protocol.BRIDGE_CRASHED, f"handshake failed: {exc}"
            ) from None
        if not frame.header.get("ok"):
            sock.close()
            err = frame.header.get("error") or {}
            raise BridgeError(
                err.get("type", protocol.UNAUTHORIZED),
                err.get("message", "refused"),
                err.get("field"),
            )
        return sock

    def close(self) -> None:
        with self._lock:
            if self._sock is not None:
                self._sock.close()
                self._sock = None

    def call(
        self,
        op: str,
        args: dict[str, Any] | None = None,
        attachments: dict[str, Any] | None = None,
        timeout: float | None = None,
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Run op on the bridge; return (result, attachments) or raise BridgeError."""
        with self._lock:
            if self._sock is None:
                self._sock = self._connect()
            sock = self._sock
            rid = next(self._ids)
            sock.settimeout(timeout or self.timeout)
            try:
                protocol.send(sock, {"id": rid, "op": op, "args": args or {}}, attachments)
                frame = protocol.recv(sock)
            except TimeoutError:
                # The reply may still come later and would then answer the wrong call: drop
                # the connection so the next call starts clean.
                self._drop()
                raise BridgeError(
                    protocol.TIMEOUT, f"{op} took longer than {timeout or self.timeout:g} s"
                ) from None
            except (OSError, protocol.ProtocolError) as exc:
                self._drop()
                raise BridgeConnectionError(
                    protocol.BRIDGE_CRASHED, f"connection to the bridge lost during {op}: {exc}"
                ) from None
        h = frame.header
        if h.get("id") != rid:
            self.close()
            raise BridgeConnectionError(
                protocol.PROTOCOL, f"reply id {h.get('id')} does not match request {rid}"
            )
        if not h.get("ok"):
            err = h.get("error") or {}
            raise BridgeError(
                err.get("type", protocol.INTERNAL),
                err.get("message", "unknown error"),
                err.get("field"),
            )
        return h.get("result") or {}, frame.attachments

    def _drop(self) -> None:
        if self._sock is not None:
            try:
                self._sock.close()
            finally:
                self._sock = None
