"""The headless host: a socket server whose requests run on the process's main thread.

bpy timers never fire in module mode (docs/facts.md), so this host runs its own loop: socket
threads only read and write frames, and put each request on a queue that the main thread
drains, calling the shared dispatch table. One request runs at a time, in arrival order, so
clients never see each other's half-done work and replies never cross.

While its request runs, a connection's thread forwards the operation's progress frames and
listens for the client's cancel frame (or the connection dropping), which cancels the job:
a queued job is then never started and a running one stops at its next check (channel.py).
"""

from __future__ import annotations

import hmac
import logging
import os
import queue
import select
import socket
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

from . import dispatch, protocol
from .channel import Channel
from .journal_keeper import JournalKeeper

log = logging.getLogger(__name__)

# A new connection has HANDSHAKE_TIMEOUT seconds in all to authenticate (a total deadline,
# not per read: a peer trickling one byte at a time is closed all the same). At most
# MAX_UNAUTHENTICATED connections wait for their hello at once; a new one evicts the oldest, so
# the server's own client, whose hello follows its connect at once, is always admitted.
HANDSHAKE_TIMEOUT = 5.0
MAX_UNAUTHENTICATED = 8
BODY_TIMEOUT = 30.0  # seconds a started frame has to arrive whole
MAX_CONNECTIONS = 32  # authenticated connections
MAX_BATCH = 64  # requests run between two journal saves at most
REAP_POLL = 0.25  # s between looks for handshakes past their deadline
REFUSALS_LOGGED = 5  # wrong hellos logged per REFUSAL_WINDOW; the rest are counted
REFUSAL_WINDOW = 60.0


class LogLimiter:
    """At most `burst` log lines per `window` seconds for one kind of event; the events past
    that are counted and the count is logged with the next line allowed (a peer that sends
    wrong hellos in a loop cannot fill the disk with log lines)."""

    def __init__(self, burst: int = REFUSALS_LOGGED, window: float = REFUSAL_WINDOW) -> None:
        self.burst, self.window = burst, window
        self._lock = threading.Lock()
        self._start = -window
        self._lines = 0
        self._suppressed = 0

    def allow(self) -> tuple[bool, int]:
        """(whether to log this event, how many were suppressed since the last line)."""
        now = time.monotonic()
        with self._lock:
            if now - self._start >= self.window:
                self._start, self._lines = now, 0
            if self._lines >= self.burst:
                self._suppressed += 1
                return False, 0
            self._lines += 1
            suppressed, self._suppressed = self._suppressed, 0
            return True, suppressed


_refusals = LogLimiter()


def check_hello(header: dict[str, Any], token: bytes) -> tuple[bool, dict[str, Any]]:
    """Whether a connection's first frame is a hello with the token, and the reply to send.

    Every host (headless threads, GUI timer) authenticates through this one check: the token
    is compared in constant time, and nothing else runs on a connection before it passes.
    """
    args = header.get("args")
    given = args.get("token") if isinstance(args, dict) else None
    ok = (
        header.get("op") == "hello"
        and isinstance(given, str)
        # surrogatepass: a lone surrogate from JSON is a wrong token, not an exception.
        and hmac.compare_digest(given.encode("utf-8", "surrogatepass"), token)
    )
    if not ok:
        allowed, suppressed = _refusals.allow()
        if allowed:
            log.warning(
                "refused a connection: bad or missing token%s",
                f" ({suppressed} more since the last such line, not logged each)"
                if suppressed
                else "",
            )
        return False, protocol.error_header(
            header.get("id"), protocol.UNAUTHORIZED, "hello with a valid token first", "token"
        )
    return True, {
        "id": header.get("id"),
        "ok": True,
        "result": {"protocol": protocol.PROTOCOL_VERSION},
    }


WAIT_POLL = 0.05  # s between looks at a running job's progress and the client's socket


class JobChannel(Channel):
    """Progress from the main thread (or a render thread) to the connection's thread."""

    def __init__(self) -> None:
        super().__init__()
        self.events: queue.SimpleQueue[dict[str, Any]] = queue.SimpleQueue()

    def send(self, payload: dict[str, Any]) -> None:
        self.events.put(payload)


@dataclass
class Job:
    header: dict[str, Any]
    attachments: dict[str, Any]
    done: threading.Event = field(default_factory=threading.Event)
    reply: tuple[dict[str, Any], dict[str, Any]] | None = None
    channel: JobChannel = field(default_factory=JobChannel)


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
        # Connections still before their hello, with when they were accepted (monotonic s).
        self._unauthenticated: dict[socket.socket, float] = {}
        self._pending_lock = threading.Lock()
        #: The journal (checkpoints and change log), set by the entry point; None: none kept.
        self.keeper: JournalKeeper | None = None
        #: The process that started this bridge (the MCP server), set by the entry point:
        #: once it is gone the bridge stops (None: it serves until asked to stop).
        self.parent_pid: int | None = None
        self._dirty = False

    # -- socket side (threads) -------------------------------------------------------------
    def start(self) -> None:
        threading.Thread(target=self._accept_loop, name="bp-accept", daemon=True).start()
        threading.Thread(target=self._reap_loop, name="bp-reap", daemon=True).start()

    def _accept_loop(self) -> None:
        while not self.stopping.is_set():
            try:
                conn, _ = self.listener.accept()
            except OSError:
                return
            with self._pending_lock:
                if len(self._unauthenticated) >= MAX_UNAUTHENTICATED:
                    oldest = min(self._unauthenticated, key=self._unauthenticated.__getitem__)
                    self._drop_pending(oldest)
                self._unauthenticated[conn] = time.monotonic()
            threading.Thread(target=self._serve, args=(conn,), name="bp-conn", daemon=True).start()

    def _drop_pending(self, conn: socket.socket) -> None:
        """End a connection still before its hello (its thread then sees it closed). Called
        with _pending_lock held, which its own thread takes before closing it."""
        del self._unauthenticated[conn]
        try:
            conn.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass

    def _reap_loop(self) -> None:
        """Close every connection whose handshake passed its total deadline."""
        while not self.stopping.wait(REAP_POLL):
            cutoff = time.monotonic() - HANDSHAKE_TIMEOUT
            with self._pending_lock:
                for conn in [c for c, t in self._unauthenticated.items() if t <= cutoff]:
                    self._drop_pending(conn)

    def _serve(self, conn: socket.socket) -> None:
        authed = False
        try:
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            ok, reply = self._handshake(conn)
            with self._pending_lock:
                if self._unauthenticated.pop(conn, None) is None:
                    return  # evicted or past the deadline meanwhile: already shut down
            if ok and not self._conns.acquire(blocking=False):
                log.warning("refused an authenticated connection: %d open", MAX_CONNECTIONS)
                ok, reply = (
                    False,
                    protocol.error_header(
                        reply.get("id"),
                        protocol.UNAUTHORIZED,
                        f"{MAX_CONNECTIONS} connections open",
                    ),
                )
            authed = ok
            protocol.send(conn, reply)
            if ok:
                conn.settimeout(None)
                pending: deque[protocol.Frame] = deque()  # requests read while one ran
                while not self.stopping.is_set():
                    frame = (
                        pending.popleft()
                        if pending
                        else protocol.recv(conn, body_timeout=BODY_TIMEOUT)
                    )
                    header = frame.header
                    if header.get("op") == "shutdown":
                        protocol.send(
                            conn, {"id": header.get("id"), "ok": True, "result": {"stopping": True}}
                        )
                        self.stopping.set()
                        return
                    if header.get("op") == protocol.CANCEL_OP:
                        continue  # for a request already answered: nothing to stop
                    job = Job(header, frame.attachments)
                    self.jobs.put(job)
                    self._attend(conn, job, pending)
                    assert job.reply is not None
                    for part in protocol.encode_reply(*job.reply):
                        conn.sendall(part)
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
            with self._pending_lock:
                self._unauthenticated.pop(conn, None)
                conn.close()
            if authed:
                self._conns.release()

    def _attend(self, conn: socket.socket, job: Job, pending: deque[protocol.Frame]) -> None:
        """Until the job is done: send its progress frames, and hear a cancel frame.

        Requests the client sends meanwhile (pipelined) wait in pending, answered in order
        after this one. A connection that closes or breaks meanwhile cancels the job (its
        answer has nobody to go to) and raises, ending this connection's thread.
        """
        rid = job.header.get("id")
        try:
            while True:
                finished = job.done.wait(WAIT_POLL)
                while True:
                    try:
                        payload = job.channel.events.get_nowait()
                    except queue.Empty:
                        break
                    protocol.send(conn, {"id": rid, "progress": payload})
                if finished:
                    return
                if select.select([conn], [], [], 0)[0]:
                    frame = protocol.recv(conn, body_timeout=BODY_TIMEOUT)
                    if frame.header.get("op") != protocol.CANCEL_OP:
                        pending.append(frame)
                    elif frame.header.get("id") in (rid, None):
                        job.channel.cancel.cancel("cancelled by the client")
        except BaseException:
            job.channel.cancel.cancel("the client's connection closed")
            raise

    def _handshake(self, conn: socket.socket) -> tuple[bool, dict[str, Any]]:
        """Read the hello: (whether it holds the token, the reply to send). Each read has the
        whole deadline at most; the reaper thread closes the connection once the deadline has
        passed in all."""
        conn.settimeout(HANDSHAKE_TIMEOUT)
        frame = protocol.recv(conn, max_payload=0, body_timeout=HANDSHAKE_TIMEOUT)
        return check_hello(frame.header, self._token)

    # -- main thread -----------------------------------------------------------------------
    def orphaned(self) -> bool:
        """Whether the process that started this bridge has died: the bridge was then handed
        to another parent (POSIX reparents an orphan; on Windows the check never fires). A
        server killed outright (SIGKILL, SIGTERM, out of memory) cannot stop its Blender, which
        would otherwise run on, holding its memory, with nobody to call it."""
        return self.parent_pid is not None and os.getppid() != self.parent_pid

    def _mark_dirty(self, op_name: str) -> None:
        self._dirty = True

    def run(self) -> None:
        """Drain the queue on this (the main) thread until a shutdown request arrives.

        Group commit: the requests already waiting are run as one batch, their changes are
        made durable once (one flush of the change log, or a checkpoint: journal_keeper.py),
        and only then are their replies released, so a reply always means "done and saved"
        while bursts from several clients cost one flush.
        """
        self.start()
        keeper = self.keeper
        try:
            while not self.stopping.is_set():
                try:
                    batch = [self.jobs.get(timeout=0.05)]
                except queue.Empty:
                    if keeper is not None:
                        keeper.idle()
                    if self.orphaned():
                        log.warning(
                            "the process that started this bridge (pid %s) is gone: stopping",
                            self.parent_pid,
                        )
                        self.stopping.set()
                    continue
                while len(batch) < MAX_BATCH:
                    try:
                        batch.append(self.jobs.get_nowait())
                    except queue.Empty:
                        break
                self._dirty = False
                for job in batch:
                    job.reply = dispatch.handle(
                        job.header, job.attachments, self.settings,
                        after_mutation=self._mark_dirty, channel=job.channel,
                        on_change=keeper.note if keeper is not None else None,
                    )  # fmt: skip
                if keeper is not None:
                    if self._dirty:
                        keeper.commit()
                    else:
                        keeper.touch()
                for job in batch:
                    job.done.set()
                if keeper is not None and self._dirty:
                    keeper.after_replies()
        finally:
            if keeper is not None:
                keeper.close()
            self.listener.close()
