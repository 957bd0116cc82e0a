"""The GUI host: the bridge inside the Blender a person is using, driven by one bpy timer.

In the interface every bpy call must happen on the main thread, and `bpy.app.timers` is how
Python gets there. So this host has no threads at all: one timer function (`TimerHost.poll`)
accepts connections on a non-blocking listener, reads whatever bytes have arrived into
per-connection frame buffers (`FrameReader`), authenticates the first frame with the same
token check as the headless host (`headless.check_hello`), runs each complete request through
the shared dispatch table, and writes replies without blocking. One request runs at a time, in
arrival order; each successful mutating call becomes one undo step named after the tool. While
a request runs, its operation's progress frames are written to its connection, and between the
operation's iterations the connection is read for a cancel frame (`ConnChannel`): there is no
other thread to do it, so a render here is cancelled between views, not inside one (its
per-sample progress still goes out, written from Blender's render threads).

The interface that starts and stops this host (preferences, sidebar panel, operators, the
extension's register/unregister) is `blender_bridge.ui`; this module has no interface of its
own, so it can be driven without one.

Module mode (the bpy wheel) never fires timers (docs/facts.md); tests call `poll` themselves.
"""

from __future__ import annotations

import logging
import socket
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import bpy

from . import dispatch, protocol
from .channel import Channel
from .headless import BODY_TIMEOUT, HANDSHAKE_TIMEOUT, MAX_CONNECTIONS, check_hello

log = logging.getLogger(__name__)


IDLE_INTERVAL = 0.05  # s between polls with nothing going on: ~20 Hz costs nothing
BUSY_INTERVAL = 0.0  # s: poll again on the next event-loop pass while bytes are moving
READ_BUDGET = 64 << 20  # bytes read per connection per poll, so a huge upload never freezes the UI
WRITE_TIMEOUT = BODY_TIMEOUT  # s a client may stop reading a reply before it is dropped
# s between panel redraws at most: a redraw per request would cost more than the request
# (measured under software GL: 5 ms per ping without, 270 ms with a redraw after each).
REDRAW_INTERVAL = 1.0

DEFAULT_HOST = "127.0.0.1"


class FrameReader:
    """Reassembles one frame at a time from a non-blocking socket, checking sizes first.

    Same layout and limits as `protocol.recv`: the 16-byte prefix is read and checked (magic,
    header <= protocol.MAX_HEADER_BYTES, payload <= max_payload) before the header and payload
    buffers are allocated; the complete frame is parsed by `protocol.decode`.
    """

    def __init__(self, max_payload: int) -> None:
        self.max_payload = max_payload
        #: time.monotonic() of the current frame's first byte; None between frames.
        self.started: float | None = None
        self._reset()

    def _reset(self) -> None:
        self._stage = 0  # 0: prefix, 1: header, 2: payload
        self._buf = bytearray(protocol.PREFIX.size)
        self._got = 0
        self._head = b""
        self._payload_len = 0
        self.started = None

    def read(self, sock: socket.socket, budget: int = READ_BUDGET) -> protocol.Frame | None:
        """Take what has arrived (at most budget bytes); the frame once complete, else None.

        Raises protocol.ConnectionClosed, protocol.ProtocolError (bad prefix or frame) and
        OSError (connection reset).
        """
        while budget > 0:
            view = memoryview(self._buf)[self._got :]
            try:
                n = sock.recv_into(view, min(len(view), budget))
            except (BlockingIOError, InterruptedError):
                return None
            if n == 0:
                where = " mid-frame" if self.started is not None else ""
                raise protocol.ConnectionClosed("peer closed the connection" + where)
            if self.started is None:
                self.started = time.monotonic()
            self._got += n
            budget -= n
            if self._got == len(self._buf):
                frame = self._advance()
                if frame is not None:
                    return frame
        return None

    def _advance(self) -> protocol.Frame | None:
        """The current buffer is full: move to the next stage, or decode the whole frame."""
        if self._stage == 0:
            head_len, payload_len = protocol.check_prefix(self._buf, self.max_payload)
            self._payload_len = payload_len
            self._stage, self._buf, self._got = 1, bytearray(head_len), 0
            if head_len:
                return None
        if self._stage == 1:
            self._head = bytes(self._buf)
            self._stage, self._buf, self._got = 2, bytearray(self._payload_len), 0
            if self._payload_len:
                return None
        frame = protocol.decode(self._head, self._buf)
        self._reset()
        return frame


@dataclass
class _Conn:
    """One client connection and its buffers."""

    sock: socket.socket
    peer: str
    opened: float
    reader: FrameReader
    authed: bool = False
    out: deque[memoryview] = field(default_factory=deque)
    out_since: float | None = None  # when queued output last moved (None: nothing queued)
    closing: bool = False  # close once the queued reply is sent
    pending: deque[protocol.Frame] = field(default_factory=deque)  # read while one ran


class ConnChannel(Channel):
    """A running request's channel in the timer host: writes its progress frames to the
    connection, and reads the connection for its cancel frame (main thread only).

    Progress may also come from Blender's render threads (Cycles samples) while the main
    thread is inside the render and leaves the connection alone; a lock keeps those writers
    apart. Once the operation returns, only the main thread touches the connection again.
    """

    def __init__(self, host: TimerHost, conn: _Conn, request_id: Any) -> None:
        super().__init__()
        self.host, self.conn, self.rid = host, conn, request_id
        self._lock = threading.Lock()

    def send(self, payload: dict[str, Any]) -> None:
        with self._lock:
            self.host._queue(self.conn, {"id": self.rid, "progress": payload}, {})
            try:
                self.host._flush(self.conn)
            except OSError:
                self.cancel.cancel("the client's connection broke")

    def poll(self) -> None:
        conn = self.conn
        while not self.cancel.is_set():
            try:
                frame = conn.reader.read(conn.sock)
            except (protocol.ProtocolError, OSError):
                conn.closing = True  # closed once the reply is queued and sent (or fails)
                self.cancel.cancel("the client's connection closed")
                return
            if frame is None:
                return
            if frame.header.get("op") != protocol.CANCEL_OP:
                conn.pending.append(frame)  # pipelined: answered in order after this one
            elif frame.header.get("id") in (self.rid, None):
                self.cancel.cancel("cancelled by the client")


class TimerHost:
    """Serve the dispatch table on host:port from the main thread, one `poll` at a time.

    `poll` is the bpy.app.timers function: it returns the seconds until it wants to run again,
    or None once the host is closed (which unregisters the timer). Nothing here blocks, and no
    bpy call happens outside `poll`.

    after_mutation: called with the operation's name after each successful mutating call
    (the GUI passes `push_undo_step`). on_change: called when clients or counters have
    changed, at most every REDRAW_INTERVAL seconds (the GUI redraws its panel).
    """

    def __init__(
        self,
        token: str,
        settings: dispatch.Settings,
        host: str = DEFAULT_HOST,
        port: int = 0,
        after_mutation: Callable[[str], None] | None = None,
        on_change: Callable[[], None] | None = None,
    ) -> None:
        if not token:
            raise ValueError("a token is required")
        self._token = token.encode("utf-8")
        self.settings = settings
        self.after_mutation = after_mutation
        self.on_change = on_change
        self.listener: socket.socket | None = socket.create_server((host, port))
        self.listener.setblocking(False)
        self.host, self.port = self.listener.getsockname()[:2]
        self._conns: list[_Conn] = []
        self.requests = 0  # requests answered since start
        self.last_op: str | None = None
        self.last_ok = True
        self._redraw_due = False
        self._last_redraw = 0.0
        # bpy.app.timers identifies a function by the object itself: keep one bound method.
        self._timer: Callable[[], float | None] = self.poll

    # -- lifecycle -------------------------------------------------------------------------
    @property
    def running(self) -> bool:
        return self.listener is not None

    @property
    def clients(self) -> int:
        """Authenticated connections."""
        return sum(1 for c in self._conns if c.authed)

    def start(self) -> None:
        """Register the poll timer (persistent: it survives opening another .blend file)."""
        if not bpy.app.timers.is_registered(self._timer):
            bpy.app.timers.register(self._timer, first_interval=0.0, persistent=True)

    def timer_registered(self) -> bool:
        return bpy.app.timers.is_registered(self._timer)

    def close(self) -> None:
        """Stop listening, drop every connection and unregister the timer."""
        if bpy.app.timers.is_registered(self._timer):
            bpy.app.timers.unregister(self._timer)
        for conn in list(self._conns):
            self._close(conn)
        if self.listener is not None:
            self.listener.close()
            self.listener = None
        self._changed()
        self._notify(time.monotonic(), force=True)

    # -- the timer -------------------------------------------------------------------------
    def poll(self) -> float | None:
        """One pass over the listener and every connection; seconds until the next pass."""
        if self.listener is None:
            return None
        try:
            return self._poll()
        except Exception:  # Blender unregisters a timer that raises: log and keep serving
            log.exception("bridge poll failed")
            return IDLE_INTERVAL

    def _poll(self) -> float:
        busy = self._accept()
        now = time.monotonic()
        for conn in list(self._conns):
            try:
                busy |= self._service(conn, now)
            except protocol.ConnectionClosed:
                self._close(conn)
            except protocol.ProtocolError as exc:
                log.info("closing connection from %s after protocol error: %s", conn.peer, exc)
                self._fail(conn, exc)
                busy = True
            except (OSError, ValueError) as exc:
                log.info("connection from %s dropped: %s", conn.peer, exc)
                self._close(conn)
        self._notify(now)
        return BUSY_INTERVAL if busy else IDLE_INTERVAL

    def _accept(self) -> bool:
        assert self.listener is not None
        accepted = False
        while True:
            try:
                sock, addr = self.listener.accept()
            except (BlockingIOError, InterruptedError):
                return accepted
            except OSError as exc:
                log.warning("accept failed: %s", exc)
                return accepted
            if len(self._conns) >= MAX_CONNECTIONS:
                log.warning("refused a connection: %d already open", MAX_CONNECTIONS)
                sock.close()
                continue
            sock.setblocking(False)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            # Nothing but a hello, with no payload, before the token is checked.
            self._conns.append(
                _Conn(sock, f"{addr[0]}:{addr[1]}", time.monotonic(), FrameReader(max_payload=0))
            )
            accepted = True

    def _service(self, conn: _Conn, now: float) -> bool:
        """Move one connection forward; True when it did or awaits work (poll again soon)."""
        if self._flush(conn):
            if conn.out_since is not None and now - conn.out_since > WRITE_TIMEOUT:
                log.info("dropping %s: reply unread for %g s", conn.peer, WRITE_TIMEOUT)
                self._close(conn)
            return True
        if conn.closing:
            self._close(conn)
            return True
        if not conn.authed and now - conn.opened > HANDSHAKE_TIMEOUT:
            log.info("dropping %s: no hello within %g s", conn.peer, HANDSHAKE_TIMEOUT)
            self._close(conn)
            return True
        if conn.reader.started is not None and now - conn.reader.started > BODY_TIMEOUT:
            log.info("dropping %s: frame incomplete after %g s", conn.peer, BODY_TIMEOUT)
            self._close(conn)
            return True
        frame = conn.pending.popleft() if conn.pending else conn.reader.read(conn.sock)
        if frame is None:
            return conn.reader.started is not None
        if not conn.authed:
            ok, reply = check_hello(frame.header, self._token)
            self._queue(conn, reply, {})
            if ok:
                conn.authed = True
                conn.reader.max_payload = protocol.MAX_PAYLOAD_BYTES
                self._changed()
            else:
                conn.closing = True
        elif frame.header.get("op") == protocol.CANCEL_OP:
            return True  # for a request already answered: nothing to stop, no reply
        else:
            self._queue(conn, *self._run(conn, frame))
        self._flush(conn)
        return True

    def _refusal(self, header: dict[str, Any]) -> dict[str, Any] | None:
        """An error reply for what this host does not run, or None."""
        name = header.get("op")
        if name == "shutdown":
            # The headless bridge is the server's child and may be told to exit; this one
            # belongs to the person at the keyboard.
            return protocol.error_header(
                header.get("id"),
                protocol.UNSUPPORTED,
                "this bridge runs inside an interactive Blender; stop it from the "
                "Procedural panel in the 3D Viewport's sidebar",
            )
        op = dispatch.REGISTRY.get(name) if isinstance(name, str) else None
        mode = bpy.context.mode
        if op is not None and op.mutating and mode != "OBJECT":
            # Edit and paint modes hold their own copy of the mesh, and their undo steps do
            # not cover objects added or removed behind them: change the scene in Object Mode.
            return protocol.error_header(
                header.get("id"),
                protocol.UNSUPPORTED,
                f"Blender is in {mode} mode; switch to Object Mode (Tab) in the 3D "
                f"Viewport, then retry {name}",
            )
        return None

    def _run(self, conn: _Conn, frame: protocol.Frame) -> tuple[dict[str, Any], dict[str, Any]]:
        header = frame.header
        name = header.get("op")
        refusal = self._refusal(header)
        reply: tuple[dict[str, Any], dict[str, Any]]
        if refusal is not None:
            reply = refusal, {}
        else:
            t0 = time.perf_counter()
            reply = dispatch.handle(
                header, frame.attachments, self.settings, after_mutation=self.after_mutation,
                channel=ConnChannel(self, conn, header.get("id")),
            )  # fmt: skip
            log.info(
                "%s: %s in %.1f ms", name, reply[0].get("ok"), (time.perf_counter() - t0) * 1e3
            )
        self.requests += 1
        self.last_op = name if isinstance(name, str) else None
        self.last_ok = bool(reply[0].get("ok"))
        self._changed()
        return reply

    # -- buffered writes -------------------------------------------------------------------
    def _queue(self, conn: _Conn, header: dict[str, Any], attachments: dict[str, Any]) -> None:
        parts = protocol.encode_reply(header, attachments)
        conn.out.extend(memoryview(p).cast("B") for p in parts)
        if conn.out_since is None:
            conn.out_since = time.monotonic()

    def _flush(self, conn: _Conn) -> bool:
        """Send what the socket takes now; True while some reply is still unsent."""
        while conn.out:
            view = conn.out[0]
            try:
                n = conn.sock.send(view)
            except (BlockingIOError, InterruptedError):
                return True
            if n:
                conn.out_since = time.monotonic()  # WRITE_TIMEOUT counts from the last progress
            if n < len(view):
                conn.out[0] = view[n:]
            else:
                conn.out.popleft()
        conn.out_since = None
        return False

    def _fail(self, conn: _Conn, exc: Exception) -> None:
        """Answer a broken frame with an error value, then close (as the headless host does)."""
        conn.out.clear()
        self._queue(conn, protocol.error_header(None, protocol.PROTOCOL, str(exc)), {})
        conn.closing = True
        try:
            self._flush(conn)
        except OSError:
            self._close(conn)

    def _close(self, conn: _Conn) -> None:
        if conn in self._conns:
            self._conns.remove(conn)
            was_authed = conn.authed
            conn.sock.close()
            if was_authed:
                self._changed()

    def _changed(self) -> None:
        self._redraw_due = True

    def _notify(self, now: float, force: bool = False) -> None:
        """Call on_change for changes since the last call, at most every REDRAW_INTERVAL s."""
        if not self._redraw_due or self.on_change is None:
            return
        if not force and now - self._last_redraw < REDRAW_INTERVAL:
            return
        self._redraw_due, self._last_redraw = False, now
        try:
            self.on_change()
        except Exception:  # a redraw problem must never stop the bridge
            log.exception("on_change failed")


def push_undo_step(op_name: str) -> None:
    """One undo step per successful mutating tool call, named after the tool (Ctrl+Z undoes it)."""
    bpy.ops.ed.undo_push(message=op_name)
