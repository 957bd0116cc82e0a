"""Nobody in without the token, no input that breaks the bridge, no secret in logs."""

from __future__ import annotations

import json
import random
import socket
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from blender_bridge import protocol
from server.bridge_client import BridgeClient

pytestmark = pytest.mark.blender


def _send_and_close(port: int, data: bytes) -> None:
    with socket.create_connection(("127.0.0.1", port), timeout=15) as s:
        try:
            s.sendall(data)
            s.shutdown(socket.SHUT_WR)
            s.recv(65536)
        except OSError:
            pass  # the bridge may close first: that is an answer too


def _frame(header: dict, payload: bytes = b"", declared: int | None = None) -> bytes:
    head = json.dumps(header).encode()
    n = len(payload) if declared is None else declared
    return protocol.PREFIX.pack(protocol.MAGIC, len(head), n) + head + payload


def test_fuzzed_frames_never_stop_the_bridge(bridge) -> None:
    """Random bytes, truncated frames, huge lengths, wrong tokens, garbage attachments."""
    port, token = bridge.process.port, bridge.process.token
    rng = random.Random(1234)
    cases = 0
    for _ in range(60):
        _send_and_close(port, rng.randbytes(rng.randint(0, 200)))
        cases += 1
    for _ in range(30):
        good = _frame({"id": 1, "op": "hello", "args": {"token": token}})
        _send_and_close(port, good[: rng.randint(1, len(good) - 1)])  # truncated
        cases += 1
    for declared in (2**31, 2**40, 2**63):
        _send_and_close(port, _frame({"op": "hello"}, declared=declared))
        cases += 1
    for bad in ("", "x" * 43, token[:-1], token + "x", None, 123):
        _send_and_close(port, _frame({"id": 1, "op": "hello", "args": {"token": bad}}))
        cases += 1
    hello = _frame({"id": 1, "op": "hello", "args": {"token": token}})
    garbage = [
        {
            "id": 2,
            "op": "build_vessel",
            "args": {},
            "attachments": [
                {"name": "spine", "dtype": "float64", "shape": [99, 3], "offset": 0, "nbytes": 8}
            ],
        },
        {
            "id": 2,
            "op": "build_vessel",
            "args": {},
            "attachments": [
                {"name": "spine", "dtype": "object", "shape": [1], "offset": 0, "nbytes": 8}
            ],
        },
        {"id": 2, "op": "build_vessel", "args": "not a dict"},
        {"id": 2, "op": None},
        {"id": 2, "op": "no_such_op", "args": {}},
    ]
    for h in garbage:
        _send_and_close(port, hello + _frame(h, b"\x00" * 8))
        cases += 1
    assert cases > 100
    assert BridgeClient("127.0.0.1", port, token).call("ping")[0]["pong"]


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.binary(max_size=300))
def test_decode_of_random_payloads_only_raises_protocol_errors(data: bytes) -> None:
    try:
        protocol.decode(data[:100], bytearray(data[100:]))
    except protocol.ProtocolError:
        pass


def test_valid_header_with_garbage_attachment_is_an_error_value(bridge) -> None:
    port, token = bridge.process.port, bridge.process.token
    with socket.create_connection(("127.0.0.1", port), timeout=15) as s:
        protocol.send(s, {"id": 0, "op": "hello", "args": {"token": token}})
        assert protocol.recv(s).header["ok"]
        # A spine attachment of the wrong shape: refused as an error naming the field.
        import numpy as np

        protocol.send(s, {"id": 5, "op": "build_vessel", "args": {}}, {"spine": np.zeros((4, 2))})
        reply = protocol.recv(s).header
        assert reply["ok"] is False and reply["error"]["field"] == "spine" and reply["id"] == 5


def test_bridge_listens_on_loopback_only(bridge) -> None:
    port = bridge.process.port
    with open("/proc/net/tcp") as f:
        rows = [line.split() for line in f.readlines()[1:]]
    listening = [r[1] for r in rows if r[3] == "0A" and int(r[1].split(":")[1], 16) == port]
    assert listening and all(addr.startswith("0100007F:") for addr in listening)


def test_token_never_appears_in_logs_or_results(bridge, out_dir: Path) -> None:
    token = bridge.process.token
    res, _ = bridge.call("ping")
    assert token not in json.dumps(res)
    BridgeClient("127.0.0.1", bridge.process.port, "wrong").close()
    for log in (out_dir / "logs").glob("*.log"):
        assert token not in log.read_text(errors="replace")
