"""The headless host: a socket server whose requests run on the process's main thread.

bpy timers never fire in module mode (FACTS.md), so this host runs its own loop: socket
threads only read and write frames, and put each request on a queue that the main thread
drains, calling the shared dispatch table. One request runs at a time, in arrival order, so
clients never see each other's half-done work and replies never cross.
"""

from __future__ import annotations

import hmac
import logging
import queue
import socket
import threading
from dataclasses import dataclass, field
from typing import Any

from . import dispatch, protocol

log = logging.getLogger(__name__)

HANDSHAKE_TIMEOUT = 10.0  # seconds a new connection has to authenticate
BODY_TIMEOUT = 30.0  # seconds a started frame has to arrive whole
MAX_CONNECTIONS = 32


@dataclass
class Job:
    header: dict[str, Any]
    attachments: dict[str, Any]
    done: threading.Event = field(default_factory=threading.Event)
    reply: tuple[dict[str, Any], dict[str, Any]] | None = None


class HeadlessHost:
    """Listen on host:port (0 picks a free port); authenticate with token; serve forever."""

    def __init__(
        self, token: str, settings: dispatch.Settings, host: str = "127.0.0.1", port: int = 0
    ) -> None:
        if not token:
            raise ValueError("a token is required")
        self._token = token.encode("utf-8")
        self.settings = settings
        self.listener = socket.create_server((host, port))
        self.host, self.port = self.listener.getsockname()[:2]
        self.jobs: queue.Queue[Job] = queue.Queue()
        self.stopping = threading.Event()
        self._conns = threading.BoundedSemaphore(MAX_CONNECTIONS)

    # -- socket side (threads) -------------------------------------------------------------
    def start(self) -> None:
        threading.Thread(target=self._accept_loop, name="bp-accept", daemon=True).start()

    def _accept_loop(self) -> None:
        while not self.stopping.is_set():
            try:
                conn, _ = self.listener.accept()
            except OSError:
                return
            if not self._conns.acquire(blocking=False):
                conn.close()
                continue
            threading.Thread(target=self._serve, args=(conn,), name="bp-conn", daemon=True).start()

    def _serve(self, conn: socket.socket) -> None:
        try:
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            if self._handshake(conn):
                conn.settimeout(None)
                while not self.stopping.is_set():
                    frame = protocol.recv(conn, body_timeout=BODY_TIMEOUT)
                    header = frame.header
                    if header.get("op") == "shutdown":
                        protocol.send(
                            conn, {"id": header.get("id"), "ok": True, "result": {"stopping": True}}
                        )
                        self.stopping.set()
                        return
                    job = Job(header, frame.attachments)
                    self.jobs.put(job)
                    job.done.wait()
                    assert job.reply is not None
                    protocol.send(conn, *job.reply)
        except protocol.ConnectionClosed:
            pass
        except protocol.ProtocolError as exc:
            log.info("closing connection after protocol error: %s", exc)
            try:
                protocol.send(conn, protocol.error_header(None, protocol.PROTOCOL, str(exc)))
            except OSError:
                pass
        except (OSError, ValueError) as exc:
            log.info("connection dropped: %s", exc)
        finally:
            conn.close()
            self._conns.release()

    def _handshake(self, conn: socket.socket) -> bool:
        conn.settimeout(HANDSHAKE_TIMEOUT)
        frame = protocol.recv(conn, max_payload=0, body_timeout=HANDSHAKE_TIMEOUT)
        h = frame.header
        token = (h.get("args") or {}).get("token") if isinstance(h.get("args"), dict) else None
        ok = (
            h.get("op") == "hello"
            and isinstance(token, str)
            and hmac.compare_digest(token.encode("utf-8"), self._token)
        )
        if not ok:
            protocol.send(
                conn,
                protocol.error_header(
                    h.get("id"), protocol.UNAUTHORIZED, "hello with a valid token first", "token"
                ),
            )
            log.warning("refused a connection: bad or missing token")
            return False
        protocol.send(
            conn, {"id": h.get("id"), "ok": True, "result": {"protocol": protocol.PROTOCOL_VERSION}}
        )
        return True

    # -- main thread -----------------------------------------------------------------------
    def run(self) -> None:
        """Drain the queue on this (the main) thread until a shutdown request arrives."""
        self.start()
        try:
            while not self.stopping.is_set():
                try:
                    job = self.jobs.get(timeout=0.05)
                except queue.Empty:
                    continue
                job.reply = dispatch.handle(job.header, job.attachments, self.settings)
                job.done.set()
        finally:
            self.listener.close()
