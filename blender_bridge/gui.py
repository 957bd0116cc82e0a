"""The GUI host: the bridge inside the Blender a person is using, driven by one bpy timer.

In the interface every bpy call must happen on the main thread, and `bpy.app.timers` is how
Python gets there. So this host has no threads at all: one timer function (`TimerHost.poll`)
accepts connections on a non-blocking listener, reads whatever bytes have arrived into
per-connection frame buffers, authenticates the first frame with the same token check as the
headless host (`headless.check_hello`), runs each complete request through the shared
dispatch table, and writes replies without blocking. One request runs at a time, in arrival
order; each successful mutating call becomes one undo step named after the tool. While a
request runs, its operation's progress frames are written to its connection, and between the
operation's iterations the connection is read for a cancel frame (`ConnChannel`): there is no
other thread to do it, so a render here is cancelled between views, not inside one (its
per-sample progress still goes out, written from Blender's render threads).

The rest of the module is the interface: add-on preferences (address, port, output folder,
start with Blender), a View3D sidebar panel "Procedural" that starts and stops the bridge and
shows what to give the MCP server (host, port, token, with copy buttons), and
`register(package)` / `unregister()` called by the extension's own `__init__.py`.

Module mode (the bpy wheel) never fires timers (FACTS.md); tests call `poll` themselves.
"""

from __future__ import annotations

import logging
import os
import secrets
import socket
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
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
DEFAULT_PORT = 47615  # fixed by default, so the MCP server's settings stay valid across restarts
TOKEN_FILE = "bridge-token"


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


# ---------------------------------------------------------------------------------------------
# The interface: preferences, operators, sidebar panel.


@dataclass
class _State:
    package: str = ""  # the extension's module name, e.g. bl_ext.user_default.blender_procedural
    host: TimerHost | None = None
    error: str = ""  # why the last start failed, shown in the panel
    token: str = ""  # cached: the panel shows it on every redraw
    classes: list[type] = field(default_factory=list)


_state = _State()


@dataclass(frozen=True)
class _Defaults:
    """What start_bridge uses when the preferences are not registered (tests, scripts)."""

    host: str = DEFAULT_HOST
    port: int = DEFAULT_PORT
    out_dir: str = ""
    max_vertices: int = 5_000_000
    start_with_blender: bool = False


def _prefs() -> Any:
    addon = bpy.context.preferences.addons.get(_state.package) if _state.package else None
    return addon.preferences if addon is not None and addon.preferences else _Defaults()


def config_dir() -> Path:
    """This extension's own writable folder (token, default output); created on demand."""
    try:
        return Path(bpy.utils.extension_path_user(_state.package, create=True))
    except (ValueError, AttributeError):  # not an extension (a script, a test, Blender < 4.2)
        return Path(bpy.utils.user_resource("CONFIG", path="blender_procedural", create=True))


def load_token(renew: bool = False) -> str:
    """The bridge token, kept in a file only this user can read; made on first use."""
    if _state.token and not renew:
        return _state.token
    path = config_dir() / TOKEN_FILE
    if not renew:
        try:
            _state.token = path.read_text(encoding="utf-8").strip()
        except FileNotFoundError:
            _state.token = ""
        if _state.token:
            return _state.token
    token = secrets.token_urlsafe(32)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    os.fchmod(fd, 0o600)  # also when an older file had wider permissions
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(token)
    _state.token = token
    return token


def output_dir() -> Path:
    """Where exports go: the preference, or an `out` folder in the extension's own folder."""
    chosen = _prefs().out_dir
    path = Path(bpy.path.abspath(chosen)) if chosen else config_dir() / "out"
    path.mkdir(parents=True, exist_ok=True)
    return path.resolve()


def start_bridge() -> TimerHost:
    """Start listening with the current preferences (a running bridge is returned as is).

    Raises OSError when the address cannot be bound (port in use); the panel shows it.
    """
    if _state.host is not None and _state.host.running:
        return _state.host
    from recipes import __version__

    prefs = _prefs()
    dispatch.load_operations()
    settings = dispatch.Settings(
        out_dir=output_dir(), max_vertices=int(prefs.max_vertices), version=__version__
    )
    try:
        host = TimerHost(
            load_token(),
            settings,
            prefs.host,
            int(prefs.port),
            after_mutation=push_undo_step,
            on_change=_tag_redraw,
        )
    except OSError as exc:
        _state.error = f"cannot listen on {prefs.host}:{prefs.port}: {exc.strerror or exc}"
        _tag_redraw()
        raise
    host.start()
    _state.host, _state.error = host, ""
    log.info("bridge listening on %s:%d", host.host, host.port)
    _tag_redraw()
    return host


def stop_bridge() -> None:
    if _state.host is not None:
        _state.host.close()
        _state.host = None
        log.info("bridge stopped")
    _tag_redraw()


def current_host() -> TimerHost | None:
    return _state.host


def mcp_settings() -> str:
    """The environment the MCP server needs to attach to this bridge, one line."""
    host = _state.host
    addr = host.host if host else _prefs().host
    port = host.port if host else _prefs().port
    return f"BP_BRIDGE_HOST={addr} BP_BRIDGE_PORT={port} BP_BRIDGE_TOKEN={load_token()}"


def _tag_redraw() -> None:
    """Redraw the 3D Viewports' sidebars, where the panel lives (state changed in a timer).

    Only the sidebar region: redrawing the whole viewport after every request would cost a
    full scene draw each time.
    """
    wm = bpy.context.window_manager
    if wm is None:
        return
    for window in wm.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                for region in area.regions:
                    if region.type == "UI":
                        region.tag_redraw()


class PROCEDURAL_OT_bridge_start(bpy.types.Operator):
    """Start the MCP bridge: listen for the Blender Procedural MCP server"""

    bl_idname = "procedural.bridge_start"
    bl_label = "Start Bridge"

    def execute(self, context: bpy.types.Context) -> set[str]:
        try:
            host = start_bridge()
        except OSError:
            self.report({"ERROR"}, _state.error)
            return {"CANCELLED"}
        self.report({"INFO"}, f"MCP bridge listening on {host.host}:{host.port}")
        return {"FINISHED"}


class PROCEDURAL_OT_bridge_stop(bpy.types.Operator):
    """Stop the MCP bridge and disconnect its clients"""

    bl_idname = "procedural.bridge_stop"
    bl_label = "Stop Bridge"

    def execute(self, context: bpy.types.Context) -> set[str]:
        stop_bridge()
        return {"FINISHED"}


class PROCEDURAL_OT_copy_token(bpy.types.Operator):
    """Copy the bridge token (BP_BRIDGE_TOKEN for the MCP server) to the clipboard"""

    bl_idname = "procedural.copy_token"
    bl_label = "Copy Token"

    def execute(self, context: bpy.types.Context) -> set[str]:
        context.window_manager.clipboard = load_token()
        self.report({"INFO"}, "bridge token copied")
        return {"FINISHED"}


class PROCEDURAL_OT_copy_settings(bpy.types.Operator):
    """Copy BP_BRIDGE_HOST, BP_BRIDGE_PORT and BP_BRIDGE_TOKEN for the MCP server"""

    bl_idname = "procedural.copy_settings"
    bl_label = "Copy MCP Settings"

    def execute(self, context: bpy.types.Context) -> set[str]:
        context.window_manager.clipboard = mcp_settings()
        self.report({"INFO"}, "MCP server settings copied")
        return {"FINISHED"}


class PROCEDURAL_OT_new_token(bpy.types.Operator):
    """Make a new bridge token; clients using the old one are disconnected"""

    bl_idname = "procedural.new_token"
    bl_label = "New Token"

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        return context.window_manager.invoke_confirm(self, event)

    def execute(self, context: bpy.types.Context) -> set[str]:
        was_running = _state.host is not None
        stop_bridge()
        load_token(renew=True)
        if was_running:
            try:
                start_bridge()
            except OSError:
                self.report({"ERROR"}, _state.error)
                return {"CANCELLED"}
        self.report({"INFO"}, "new bridge token made: give it to the MCP server")
        return {"FINISHED"}


class PROCEDURAL_PT_bridge(bpy.types.Panel):
    """View3D > Sidebar > Procedural: start/stop the bridge, what to give the MCP server."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Procedural"
    bl_label = "MCP Bridge"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        host = _state.host
        if host is not None and host.running:
            layout.operator(PROCEDURAL_OT_bridge_stop.bl_idname, icon="PAUSE")
            col = layout.column(align=True)
            col.label(text=f"{host.host}:{host.port}", icon="LINKED")
            col.label(text=f"{host.clients} client(s), {host.requests} request(s)")
            if host.last_op:
                col.label(
                    text=f"Last: {host.last_op}", icon="CHECKMARK" if host.last_ok else "ERROR"
                )
        else:
            layout.operator(PROCEDURAL_OT_bridge_start.bl_idname, icon="PLAY")
            prefs = _prefs()
            layout.label(text=f"{prefs.host}:{prefs.port or 'any port'}", icon="UNLINKED")
            if _state.error:
                layout.label(text=_state.error, icon="ERROR")
        box = layout.box()
        box.label(text="For the MCP server:")
        row = box.row(align=True)
        token = load_token()
        row.label(text=f"Token: {token[:6]}…")
        row.operator(PROCEDURAL_OT_copy_token.bl_idname, text="", icon="COPYDOWN")
        row.operator(PROCEDURAL_OT_new_token.bl_idname, text="", icon="FILE_REFRESH")
        box.operator(PROCEDURAL_OT_copy_settings.bl_idname, icon="COPYDOWN")


def _preferences_class(package: str) -> type[bpy.types.AddonPreferences]:
    """Add-on preferences for this extension (bl_idname must be the extension's module)."""

    def draw(self: Any, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "host")
        layout.prop(self, "port")
        layout.prop(self, "out_dir")
        layout.prop(self, "max_vertices")
        layout.prop(self, "start_with_blender")
        layout.label(text="Changes apply the next time the bridge starts.", icon="INFO")

    d = _Defaults()
    return type(
        "PROCEDURAL_AP_preferences",
        (bpy.types.AddonPreferences,),
        {
            "bl_idname": package,
            "draw": draw,
            "__annotations__": {
                "host": bpy.props.StringProperty(
                    name="Address",
                    description="Address to listen on. Keep 127.0.0.1 unless the MCP server "
                    "runs elsewhere: the token is the only protection and nothing is encrypted",
                    default=d.host,
                ),
                "port": bpy.props.IntProperty(
                    name="Port",
                    description="TCP port to listen on (0: any free port, shown in the panel)",
                    default=d.port,
                    min=0,
                    max=65535,
                ),
                "out_dir": bpy.props.StringProperty(
                    name="Output Folder",
                    description="Where exports are written (paths are confined to it). Empty: "
                    "a folder in this extension's user directory. Use the MCP server's "
                    "BP_OUT_DIR to keep them in one place",
                    default=d.out_dir,
                    subtype="DIR_PATH",
                ),
                "max_vertices": bpy.props.IntProperty(
                    name="Vertex Cap",
                    description="Largest mesh one tool call may create",
                    default=d.max_vertices,
                    min=1000,
                ),
                "start_with_blender": bpy.props.BoolProperty(
                    name="Start with Blender",
                    description="Start the bridge when Blender starts (and keep it running "
                    "across opened files)",
                    default=d.start_with_blender,
                ),
            },
        },
    )


def autostart() -> None:
    """Start the bridge if the preference asks for it (a timer: once Blender is ready)."""
    if _prefs().start_with_blender and (_state.host is None or not _state.host.running):
        try:
            start_bridge()
        except OSError as exc:
            log.warning("bridge did not start with Blender: %s", exc)


@bpy.app.handlers.persistent
def _on_load_post(*_args: Any) -> None:
    """After a file is opened: keep a running bridge's timer alive, or start it if asked."""
    host = _state.host
    if host is not None and host.running:
        host.start()  # no-op while the persistent timer is registered
    else:
        autostart()


_CLASSES: tuple[type, ...] = (
    PROCEDURAL_OT_bridge_start,
    PROCEDURAL_OT_bridge_stop,
    PROCEDURAL_OT_copy_token,
    PROCEDURAL_OT_copy_settings,
    PROCEDURAL_OT_new_token,
    PROCEDURAL_PT_bridge,
)


def _autostart_timer() -> None:
    autostart()
    return None  # one shot


def register(package: str) -> None:
    """Register preferences, operators and the panel for the extension called package."""
    _state.package = package
    _state.classes = [_preferences_class(package), *_CLASSES]
    for cls in _state.classes:
        bpy.utils.register_class(cls)
    if _on_load_post not in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.append(_on_load_post)
    # Preferences are readable once register() returns and Blender is up: decide then.
    bpy.app.timers.register(_autostart_timer, first_interval=0.5, persistent=True)


def unregister() -> None:
    """Stop the bridge and remove everything register() added."""
    stop_bridge()
    if bpy.app.timers.is_registered(_autostart_timer):
        bpy.app.timers.unregister(_autostart_timer)
    if _on_load_post in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_on_load_post)
    for cls in reversed(_state.classes):
        bpy.utils.unregister_class(cls)
    _state.classes = []
    _state.package = _state.token = ""
