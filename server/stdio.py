"""MCP over stdio that refuses an oversized message before reading it whole.

The SDK's `mcp.server.stdio.stdio_server` reads each JSON-RPC line whole and then parses it, so
a client (or a runaway agent) that sends a 250 MB line costs the server that line, its decoded
copy and every Python object pydantic builds from it: gigabytes. This transport is a drop-in for
it (same pair of memory streams, `SessionMessage | Exception` to read, `SessionMessage` to write;
same claim of fds 0/1, so stray output from handlers and children misses the wire) that reads
stdin in binary chunks and splits them on b"\\n" itself. A line longer than the limit
(`BP_MAX_MESSAGE_BYTES`, default 64 MiB) stops being buffered as soon as it passes the limit: the
rest of it is counted and dropped up to its newline, so the transport never holds more than the
limit plus one chunk, and the client gets a JSON-RPC error (-32600 Invalid Request) naming the
size and the limit, with the request's id when it can be found near the start of the line. Then
the server reads on. Lines within the limit are parsed exactly as the SDK does.
"""

from __future__ import annotations

import json
import logging
import os
import re
import sys
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass
from typing import BinaryIO

import anyio
import anyio.lowlevel
import mcp_types as types
import pydantic_core
from mcp.server.mcpserver import MCPServer

# Private SDK helpers, used so that this transport claims and restores fds 0/1 exactly as the
# SDK's own stdio_server does and feeds the session the same context-carrying streams.
from mcp.server.stdio import _claim_fd, _open_stdin_diversion, _open_stdout_diversion
from mcp.shared._context_streams import (
    ContextReceiveStream,
    ContextSendStream,
    create_context_streams,
)
from mcp.shared.message import SessionMessage

try:
    import fcntl
except ImportError:  # Windows
    fcntl = None  # type: ignore[assignment]

log = logging.getLogger(__name__)

ENV_VAR = "BP_MAX_MESSAGE_BYTES"
DEFAULT_MAX_MESSAGE_BYTES = 64 * 1024 * 1024
CHUNK_BYTES = 1024 * 1024
"""The most one read takes (one worker-thread hop each); the pipe is widened to match."""
PIPE_BYTES = 1024 * 1024
ID_SCAN_BYTES = 4096
"""How much of an oversized line is kept to look for its request id."""

_ID_RE = re.compile(rb'"id"\s*:\s*(-?\d+|"(?:[^"\\]|\\.)*")')


def widen_pipe(file: BinaryIO, size: int = PIPE_BYTES) -> None:
    """Ask for a pipe buffer of size bytes (Linux F_SETPIPE_SZ, at most
    /proc/sys/fs/pipe-max-size, 1 MiB by default), best effort: a large call then crosses in
    a few reads instead of one per 64 KiB (Linux's default) with a context switch between
    the client and the server at each. Nothing happens where the file is no pipe or the
    system refuses."""
    op = getattr(fcntl, "F_SETPIPE_SZ", None) if fcntl is not None else None
    if op is None:
        return
    try:
        fcntl.fcntl(file.fileno(), op, size)
    except (OSError, ValueError, AttributeError):
        pass


def max_message_bytes_from_env() -> int:
    """The limit from $BP_MAX_MESSAGE_BYTES (bytes, > 0), else the default of 64 MiB."""
    raw = os.environ.get(ENV_VAR, "").strip()
    if not raw:
        return DEFAULT_MAX_MESSAGE_BYTES
    value = int(raw)
    if value <= 0:
        raise ValueError(f"{ENV_VAR} must be a positive number of bytes, got {raw!r}")
    return value


@dataclass(frozen=True)
class OversizedLine:
    """A line that was longer than the limit: its length and its first bytes, nothing more."""

    size: int
    """Bytes in the line, its newline not counted."""
    head: bytes
    """Its first ID_SCAN_BYTES bytes, where the request id usually is."""

    def request_id(self) -> types.RequestId | None:
        """The request's id if `"id": <number or string>` is in the head, else None."""
        m = _ID_RE.search(self.head)
        if m is None:
            return None
        try:
            value = json.loads(m.group(1))
        except ValueError:
            return None
        return value if isinstance(value, int | str) else None


Line = bytes | bytearray | OversizedLine


class LineSplitter:
    """Cuts a byte stream into newline-terminated lines, never buffering more than `limit` bytes.

    feed() takes each chunk as read and returns the lines it completed, in order: the bytes of a
    line within the limit (without its newline), or an OversizedLine for one longer than it. Once
    a line passes the limit its buffer is freed and its remaining bytes only counted. close() at
    end of input returns the unterminated last line, if any, as a stream without a final newline
    still ends in one message.
    """

    def __init__(self, limit: int = DEFAULT_MAX_MESSAGE_BYTES) -> None:
        if limit <= 0:
            raise ValueError("limit must be positive")
        self.limit = limit
        self._buf = bytearray()
        self._oversized = False
        self._size = 0  # bytes of the current oversized line seen so far
        self._head = b""

    def feed(self, chunk: bytes) -> list[Line]:
        out: list[Line] = []
        start, n = 0, len(chunk)
        while start < n:
            nl = chunk.find(b"\n", start)
            end = n if nl < 0 else nl
            self._take(chunk, start, end)
            if nl < 0:
                break
            out.append(self._finish())
            start = nl + 1
        return out

    def close(self) -> list[Line]:
        if self._oversized or self._buf:
            return [self._finish()]
        return []

    @property
    def buffered(self) -> int:
        """Bytes held for the current line (at most `limit`)."""
        return len(self._buf)

    def _take(self, chunk: bytes, start: int, end: int) -> None:
        length = end - start
        if self._oversized:
            self._size += length
        elif len(self._buf) + length > self.limit:
            head = bytes(self._buf[:ID_SCAN_BYTES])
            if len(head) < ID_SCAN_BYTES:
                head += chunk[start : min(end, start + ID_SCAN_BYTES - len(head))]
            self._oversized, self._size, self._head = True, len(self._buf) + length, head
            self._buf = bytearray()
        else:
            self._buf += chunk[start:end]

    def _finish(self) -> Line:
        if self._oversized:
            line: Line = OversizedLine(self._size, self._head)
            self._oversized, self._size, self._head = False, 0, b""
            return line
        done, self._buf = self._buf, bytearray()
        return done


def refusal(line: OversizedLine, limit: int) -> types.JSONRPCError:
    """The JSON-RPC error answering an oversized line."""
    return types.JSONRPCError(
        jsonrpc="2.0",
        id=line.request_id(),
        error=types.ErrorData(
            code=types.INVALID_REQUEST,
            message=(
                f"Invalid Request: message of {line.size} bytes exceeds the limit of {limit} "
                f"bytes (set {ENV_VAR} to change it); it was discarded unread"
            ),
        ),
    )


def _parse(raw: bytes | bytearray) -> SessionMessage | Exception:
    """One line within the limit, validated as the SDK's stdio_server does (UTF-8, errors
    replaced), into the same message. The JSON is parsed once (pydantic_core.from_json) and
    the result validated as Python, as the SDK's streamable HTTP transport parses a request
    body: validate_json of the message union takes 3x longer on a
    large call (19 ms against 6.3 ms for a 1.3 MB build_vessel call with 20,000 spine
    points, benchmarks/RESULTS.md). Bytes that do not parse (bad JSON, bad UTF-8) go to
    validate_json on the decoded text, for the SDK's own answer."""
    adapter = types.jsonrpc_message_adapter
    try:
        try:
            data = pydantic_core.from_json(raw)
        except ValueError:
            text = raw.decode("utf-8", errors="replace")
            return SessionMessage(adapter.validate_json(text, by_name=False))
        return SessionMessage(adapter.validate_python(data, by_name=False))
    except Exception as exc:
        return exc


@asynccontextmanager
async def stdio_server(
    max_message_bytes: int | None = None,
    stdin: BinaryIO | None = None,
    stdout: BinaryIO | None = None,
) -> AsyncIterator[
    tuple[ContextReceiveStream[SessionMessage | Exception], ContextSendStream[SessionMessage]]
]:
    """Serve MCP over the process's stdin/stdout (or the binary files given), refusing big lines.

    Yields (read_stream, write_stream) as `mcp.server.stdio.stdio_server` does. Without explicit
    files, fd 0 points at the null device and fd 1 at stderr while serving, as there.
    """
    limit = max_message_bytes or max_message_bytes_from_env()
    restore_stdin: Callable[[], None] | None = None
    restore_stdout: Callable[[], None] | None = None
    try:
        if stdin is None:
            stdin, restore_stdin = _claim_fd(0, sys.stdin, "rb", _open_stdin_diversion)
        if stdout is None:
            stdout, restore_stdout = _claim_fd(1, sys.stdout, "wb", _open_stdout_diversion)
        in_file, out_file = stdin, stdout
        widen_pipe(in_file)
        read_chunk = getattr(in_file, "read1", in_file.read)

        read_stream_writer, read_stream = create_context_streams[SessionMessage | Exception](0)
        write_stream, write_stream_reader = create_context_streams[SessionMessage](0)
        write_lock = anyio.Lock()

        async def write_message(message: types.JSONRPCMessage) -> None:
            data = message.model_dump_json(by_alias=True, exclude_unset=True) + "\n"

            def put() -> None:
                out_file.write(data.encode("utf-8"))
                out_file.flush()

            async with write_lock:  # the reader writes refusals too: one whole line at a time
                await anyio.to_thread.run_sync(put)

        async def stdin_reader() -> None:
            splitter = LineSplitter(limit)
            try:
                async with read_stream_writer:
                    while True:
                        chunk = await anyio.to_thread.run_sync(
                            read_chunk, CHUNK_BYTES, abandon_on_cancel=True
                        )
                        lines = splitter.feed(chunk) if chunk else splitter.close()
                        for line in lines:
                            if isinstance(line, OversizedLine):
                                log.warning(
                                    "refused a %d-byte message (limit %d, %s)",
                                    line.size,
                                    limit,
                                    ENV_VAR,
                                )
                                await write_message(refusal(line, limit))
                            else:
                                await read_stream_writer.send(_parse(line))
                        if not chunk:
                            break
            except anyio.ClosedResourceError:
                await anyio.lowlevel.checkpoint()

        async def stdout_writer() -> None:
            try:
                async with write_stream_reader:
                    async for session_message in write_stream_reader:
                        await write_message(session_message.message)
            except anyio.ClosedResourceError:
                await anyio.lowlevel.checkpoint()

        async with anyio.create_task_group() as tg:
            tg.start_soon(stdin_reader)
            tg.start_soon(stdout_writer)
            yield read_stream, write_stream
    finally:
        if restore_stdout is not None:
            restore_stdout()
        if restore_stdin is not None:
            restore_stdin()


async def run_stdio_async(server: MCPServer, max_message_bytes: int | None = None) -> None:
    """MCPServer.run_stdio_async over this transport instead of the SDK's."""
    lowlevel = server._lowlevel_server  # what MCPServer.run_stdio_async runs, too
    async with stdio_server(max_message_bytes) as (read_stream, write_stream):
        await lowlevel.run(read_stream, write_stream, lowlevel.create_initialization_options())


def run_stdio(server: MCPServer, max_message_bytes: int | None = None) -> None:
    """Blocking: serve `server` on stdio with the message size limit (MCPServer.run("stdio"))."""
    anyio.run(run_stdio_async, server, max_message_bytes)
