"""The wire protocol between the MCP server and a bridge; imported by both, never imports bpy.

A frame on TCP (127.0.0.1 by default):

    magic b"BPR1" | u32 header length | u64 payload length | header JSON (UTF-8) | payload

big-endian. The header is a JSON object; binary attachments (numpy arrays, PNG bytes) are
concatenated in the payload and described in the header's "attachments" list as
{"name", "kind": "array"|"bytes", "dtype", "shape", "offset", "nbytes"}, so large meshes and
images never pass through base64 or shared file paths.

Request header: {"id": int, "op": str, "args": {...}, "attachments": [...]}.
Reply header:   {"id": int, "ok": true, "result": {...}, "attachments": [...]}
             or {"id": int, "ok": false, "error": {"type", "message", "field"}}.

While a request runs, the bridge may send progress frames before its reply:
                {"id": int, "progress": {"done": float, "total": float | null, "message": str}}
(no "ok" key: a reader keeps reading until the frame with "ok"). The client may send
                {"id": int, "op": "cancel"}
on the same connection while its request runs: the bridge stops the operation at its next
check and replies with the error type "cancelled" (the scene is left as it was). A cancel
frame gets no reply of its own, and one for a request already answered is ignored.

The first request on a connection must be {"op": "hello", "args": {"token": ...}}; the
bridge compares the token in constant time and refuses everything before it.
"""

from __future__ import annotations

import json
import socket
import struct
from dataclasses import dataclass, field
from typing import Any

import numpy as np

MAGIC = b"BPR1"
PREFIX = struct.Struct("!4sIQ")
PROTOCOL_VERSION = 1

#: Largest header JSON accepted (1 MiB): arguments are small; arrays go in the payload.
MAX_HEADER_BYTES = 1 << 20
#: Largest payload accepted by default (512 MiB): ~5 million vertices plus faces fit easily.
MAX_PAYLOAD_BYTES = 512 << 20

ALLOWED_DTYPES = {"float32", "float64", "int32", "int64", "uint8", "bool"}


class ProtocolError(Exception):
    """A frame that breaks the protocol: the connection is closed after replying."""


class ConnectionClosed(ProtocolError):
    """The peer closed the connection (cleanly, between frames, or mid-frame)."""


@dataclass
class Frame:
    """A decoded frame: the JSON header plus named attachments (ndarray or bytes)."""

    header: dict[str, Any]
    attachments: dict[str, Any] = field(default_factory=dict)


def encode(
    header: dict[str, Any], attachments: dict[str, Any] | None = None
) -> list[bytes | memoryview]:
    """Frame parts ready for sendall: prefix, header JSON, then each attachment's bytes."""
    header = dict(header)
    parts: list[bytes | memoryview] = []
    descr = []
    offset = 0
    for name, value in (attachments or {}).items():
        if isinstance(value, (bytes, bytearray, memoryview)):
            buf = memoryview(value).cast("B")
            descr.append({"name": name, "kind": "bytes", "offset": offset, "nbytes": buf.nbytes})
        else:
            arr = np.ascontiguousarray(value)
            if arr.dtype.name not in ALLOWED_DTYPES:
                raise ProtocolError(f"attachment {name!r}: dtype {arr.dtype} not allowed")
            # Flat first: memoryview refuses to cast a view with a 0 in its shape, e.g. the
            # (0, 2) edge array of a point cloud (the shape travels in the header).
            buf = memoryview(arr.reshape(-1)).cast("B")
            descr.append(
                {
                    "name": name,
                    "kind": "array",
                    "dtype": arr.dtype.name,
                    "shape": list(arr.shape),
                    "offset": offset,
                    "nbytes": buf.nbytes,
                }
            )
        parts.append(buf)
        offset += buf.nbytes
    header["attachments"] = descr
    head = json.dumps(header, separators=(",", ":"), allow_nan=False).encode("utf-8")
    if len(head) > MAX_HEADER_BYTES:
        raise ProtocolError(f"header of {len(head)} bytes exceeds {MAX_HEADER_BYTES}")
    return [PREFIX.pack(MAGIC, len(head), offset), head, *parts]


def encode_reply(
    header: dict[str, Any], attachments: dict[str, Any] | None = None
) -> list[bytes | memoryview]:
    """Encode a reply; one that cannot be encoded (a dtype the wire refuses, NaN in the JSON)
    becomes an internal-error reply with the same id, so the connection survives."""
    try:
        return encode(header, attachments)
    except (ProtocolError, ValueError, TypeError) as exc:
        return encode(
            error_header(header.get("id"), INTERNAL, f"the reply could not be encoded: {exc}")
        )


def send(
    sock: socket.socket, header: dict[str, Any], attachments: dict[str, Any] | None = None
) -> None:
    """Encode and write one frame (blocking; the socket's timeout applies)."""
    for part in encode(header, attachments):
        sock.sendall(part)


def _recv_exact(sock: socket.socket, n: int, into: bytearray | None = None) -> bytearray:
    buf = into if into is not None else bytearray(n)
    view = memoryview(buf)
    got = 0
    while got < n:
        k = sock.recv_into(view[got:], n - got)
        if k == 0:
            raise ConnectionClosed("peer closed the connection" + (" mid-frame" if got else ""))
        got += k
    return buf


def recv(
    sock: socket.socket, max_payload: int = MAX_PAYLOAD_BYTES, body_timeout: float | None = None
) -> Frame:
    """Read one frame. Sizes are checked against the limits before anything is allocated.

    body_timeout: once a frame has started, the rest must arrive within this many seconds
    (a half-written frame from a stalled peer raises socket.timeout instead of hanging);
    the socket's own timeout applies while waiting for a frame to start.
    """
    prefix = _recv_exact(sock, PREFIX.size)
    previous = sock.gettimeout()
    if body_timeout is not None:
        sock.settimeout(body_timeout)
    try:
        return _recv_rest(sock, bytes(prefix), max_payload)
    finally:
        if body_timeout is not None:
            sock.settimeout(previous)


def check_prefix(
    prefix: bytes | bytearray, max_payload: int = MAX_PAYLOAD_BYTES
) -> tuple[int, int]:
    """(header length, payload length) of a frame prefix, checked against the limits before
    anything is allocated; ProtocolError otherwise. Shared by every reader (blocking and
    non-blocking hosts)."""
    magic, head_len, payload_len = PREFIX.unpack(bytes(prefix))
    if magic != MAGIC:
        raise ProtocolError("bad magic: not a Blender Procedural frame")
    if head_len > MAX_HEADER_BYTES:
        raise ProtocolError(f"declared header of {head_len} bytes exceeds {MAX_HEADER_BYTES}")
    if payload_len > max_payload:
        raise ProtocolError(f"declared payload of {payload_len} bytes exceeds {max_payload}")
    return head_len, payload_len


def decode_frame(buf: bytes, max_payload: int = MAX_PAYLOAD_BYTES) -> Frame:
    """One whole frame held in memory (prefix, header, payload), checked as recv checks it."""
    head_len, payload_len = check_prefix(buf[: PREFIX.size], max_payload)
    start = PREFIX.size
    if len(buf) < start + head_len + payload_len:
        raise ProtocolError("the frame is shorter than its prefix says")
    return decode(
        buf[start : start + head_len], buf[start + head_len : start + head_len + payload_len]
    )


def _recv_rest(sock: socket.socket, prefix: bytes, max_payload: int) -> Frame:
    head_len, payload_len = check_prefix(prefix, max_payload)
    head = bytes(_recv_exact(sock, head_len))
    payload = _recv_exact(sock, payload_len) if payload_len else bytearray()
    return decode(head, payload)


def decode(head: bytes, payload: bytearray | bytes) -> Frame:
    """Parse a header and slice its attachments out of the payload, validating each entry."""
    try:
        header = json.loads(head.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ProtocolError(f"header is not valid JSON: {exc}") from None
    if not isinstance(header, dict):
        raise ProtocolError("header must be a JSON object")
    descr = header.pop("attachments", []) or []
    if not isinstance(descr, list):
        raise ProtocolError("attachments must be a list")
    out: dict[str, Any] = {}
    total = len(payload)
    view = memoryview(payload)
    for d in descr:
        try:
            name = str(d["name"])
            off = int(d["offset"])
            nbytes = int(d["nbytes"])
            kind = d.get("kind", "array")
        except (KeyError, TypeError, ValueError):
            raise ProtocolError("attachment entries need name, offset and nbytes") from None
        if off < 0 or nbytes < 0 or off + nbytes > total:
            raise ProtocolError(f"attachment {name!r} lies outside the payload")
        chunk = view[off : off + nbytes]
        if kind == "bytes":
            out[name] = bytes(chunk)
            continue
        dtype = d.get("dtype")
        if dtype not in ALLOWED_DTYPES:
            raise ProtocolError(f"attachment {name!r}: dtype {dtype!r} not allowed")
        try:
            shape = tuple(int(s) for s in d.get("shape", []))
        except (TypeError, ValueError):
            raise ProtocolError(f"attachment {name!r}: bad shape") from None
        if any(s < 0 for s in shape):
            raise ProtocolError(f"attachment {name!r}: bad shape {shape}")
        itemsize = np.dtype(dtype).itemsize
        if int(np.prod(shape, dtype=np.int64)) * itemsize != nbytes:
            raise ProtocolError(f"attachment {name!r}: shape {shape} does not match {nbytes} bytes")
        out[name] = np.frombuffer(chunk, dtype=dtype).reshape(shape).copy()
    return Frame(header=header, attachments=out)


def progress_header(
    request_id: Any, done: float, total: float | None = None, message: str | None = None
) -> dict[str, Any]:
    """An intermediate frame of a running request: done of total steps, and what it is doing."""
    return {"id": request_id, "progress": {"done": done, "total": total, "message": message}}


#: The op of a cancel frame (handled by the hosts, never dispatched).
CANCEL_OP = "cancel"


def error_header(
    request_id: Any, etype: str, message: str, field_name: str | None = None
) -> dict[str, Any]:
    """A reply header carrying an error value the agent can act on."""
    return {
        "id": request_id,
        "ok": False,
        "error": {"type": etype, "message": message, "field": field_name},
    }


# Error types shared by server and bridge (the "type" of an error value).
INVALID_INPUT = "invalid_input"  # a field is wrong: see "field"
LIMIT_EXCEEDED = "limit_exceeded"  # a size cap would be passed
NOT_FOUND = "not_found"  # an object name that is not in the scene
UNAUTHORIZED = "unauthorized"  # no or wrong token
PROTOCOL = "protocol_error"  # malformed frame
UNKNOWN_OP = "unknown_operation"
BLENDER_ERROR = "blender_error"  # Blender refused or failed; scene rolled back
INTERNAL = "internal_error"  # a bug: scene rolled back, bridge still up
TIMEOUT = "timeout"
CANCELLED = "cancelled"  # the client cancelled the request; scene rolled back
UNSUPPORTED = "unsupported"  # the operation needs another host (e.g. the GUI)
BRIDGE_CRASHED = "bridge_crashed"
