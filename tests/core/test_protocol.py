"""The wire protocol: round trips, limits checked before allocation, malformed frames refused."""

from __future__ import annotations

import socket
import struct

import numpy as np
import pytest

from blender_bridge import protocol


def roundtrip(header: dict, attachments: dict | None = None) -> protocol.Frame:
    a, b = socket.socketpair()
    with a, b:
        protocol.send(a, header, attachments)
        return protocol.recv(b)


def test_arrays_and_bytes_round_trip_exactly() -> None:
    v = np.random.default_rng(0).random((1000, 3)).astype(np.float32)
    f = np.arange(12, dtype=np.int32)
    frame = roundtrip({"id": 7, "op": "x"}, {"v": v, "f": f, "png": b"\x89PNG..."})
    assert frame.header == {"id": 7, "op": "x"}
    assert np.array_equal(frame.attachments["v"], v) and frame.attachments["v"].dtype == np.float32
    assert np.array_equal(frame.attachments["f"], f)
    assert frame.attachments["png"] == b"\x89PNG..."


def raw(prefix: bytes, rest: bytes = b"", **kw: int) -> protocol.Frame:
    a, b = socket.socketpair()
    with a, b:
        a.sendall(prefix + rest)
        a.shutdown(socket.SHUT_WR)
        return protocol.recv(b, **kw)


def test_huge_declared_payload_is_refused_before_reading() -> None:
    with pytest.raises(protocol.ProtocolError, match="exceeds"):
        raw(protocol.PREFIX.pack(protocol.MAGIC, 2, 1 << 40))


def test_huge_declared_header_is_refused() -> None:
    with pytest.raises(protocol.ProtocolError, match="exceeds"):
        raw(protocol.PREFIX.pack(protocol.MAGIC, 1 << 30, 0))


def test_bad_magic_is_refused() -> None:
    with pytest.raises(protocol.ProtocolError, match="magic"):
        raw(b"HTTP" + b"\x00" * 12)


def test_truncated_frame_is_connection_closed() -> None:
    with pytest.raises(protocol.ConnectionClosed, match="mid-frame"):
        raw(protocol.PREFIX.pack(protocol.MAGIC, 100, 0), b"{")


@pytest.mark.parametrize(
    "descr",
    [
        [
            {
                "name": "a",
                "kind": "array",
                "dtype": "float32",
                "shape": [4],
                "offset": 0,
                "nbytes": 999,
            }
        ],
        [{"name": "a", "kind": "array", "dtype": "object", "shape": [1], "offset": 0, "nbytes": 8}],
        [
            {
                "name": "a",
                "kind": "array",
                "dtype": "float32",
                "shape": [3],
                "offset": 0,
                "nbytes": 8,
            }
        ],
        [{"name": "a"}],
        "nope",
    ],
)
def test_garbage_attachment_descriptions_are_refused(descr: object) -> None:
    import json

    head = json.dumps({"id": 1, "attachments": descr}).encode()
    with pytest.raises(protocol.ProtocolError):
        raw(protocol.PREFIX.pack(protocol.MAGIC, len(head), 8), head + b"\x00" * 8)


def test_non_json_header_is_refused() -> None:
    with pytest.raises(protocol.ProtocolError, match="JSON"):
        raw(protocol.PREFIX.pack(protocol.MAGIC, 3, 0), b"\xff\xfe{")


def test_prefix_layout_is_stable() -> None:
    assert protocol.PREFIX.size == 16
    assert protocol.PREFIX.pack(protocol.MAGIC, 1, 2) == b"BPR1" + struct.pack("!IQ", 1, 2)


def test_a_reply_that_cannot_be_encoded_becomes_an_error_reply() -> None:
    import json

    parts = protocol.encode_reply({"id": 3, "ok": True, "result": {"x": float("nan")}})
    head = json.loads(parts[1])
    assert head["id"] == 3 and head["ok"] is False and head["error"]["type"] == "internal_error"
