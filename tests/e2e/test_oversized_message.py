"""An oversized MCP message on stdio is refused unread: quick error, bounded memory, server lives.

The end-to-end test launches the real `blender-procedural serve` and speaks raw JSON-RPC lines to
it; nothing here calls Blender (initialize and tools/list do not start the bridge).
"""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import anyio
import mcp_types as types
import pytest
from mcp.shared.message import SessionMessage

from server.stdio import (
    DEFAULT_MAX_MESSAGE_BYTES,
    ENV_VAR,
    LineSplitter,
    OversizedLine,
    _parse,
    stdio_server,
    widen_pipe,
)

# ---- the line splitter -----------------------------------------------------------------------


def feed_all(splitter: LineSplitter, chunks: list[bytes]) -> list[Any]:
    out: list[Any] = []
    for c in chunks:
        out += splitter.feed(c)
        assert splitter.buffered <= splitter.limit
    return out + splitter.close()


def test_a_message_split_across_chunks_comes_out_whole() -> None:
    s = LineSplitter(limit=100)
    assert feed_all(s, [b'{"a"', b":", b"1}", b"\n"]) == [b'{"a":1}']


def test_several_messages_in_one_chunk_come_out_in_order() -> None:
    s = LineSplitter(limit=100)
    got = feed_all(s, [b'{"a":1}\n{"b":2}\n{"c"', b":3}\n"])
    assert got == [b'{"a":1}', b'{"b":2}', b'{"c":3}']


def test_an_unterminated_last_line_still_counts_at_end_of_input() -> None:
    s = LineSplitter(limit=100)
    assert s.feed(b'{"a":1}\n{"b"') == [b'{"a":1}']
    assert s.close() == [b'{"b"']
    assert s.close() == []


def test_a_line_of_exactly_the_limit_passes_and_one_more_byte_is_refused() -> None:
    s = LineSplitter(limit=8)
    assert feed_all(s, [b"12345678\n"]) == [b"12345678"]
    (big,) = feed_all(s, [b"1234", b"56789\n"])
    assert isinstance(big, OversizedLine) and big.size == 9


def test_an_oversized_line_is_dropped_and_the_next_good_one_parses() -> None:
    s = LineSplitter(limit=32)
    body = b'{"jsonrpc":"2.0","id":7,"method":"tools/call","params":{"x":"' + b"y" * 500 + b'"}}'
    chunks = [body[i : i + 10] for i in range(0, len(body), 10)]
    got = feed_all(s, [*chunks, b'\n{"ok":1}\n'])
    assert len(got) == 2 and got[1] == b'{"ok":1}'
    assert isinstance(got[0], OversizedLine)
    assert got[0].size == len(body) and got[0].request_id() == 7
    assert len(got[0].head) <= 4096


def test_the_refused_request_id_is_found_or_null() -> None:
    assert OversizedLine(10, b'{"id" : "a\\"b", "method"').request_id() == 'a"b'
    assert OversizedLine(10, b'{"jsonrpc":"2.0","id":-3,').request_id() == -3
    assert OversizedLine(10, b'{"method":"notifications/x","params":').request_id() is None


def test_the_transport_refuses_a_long_line_and_parses_the_rest_as_the_sdk_does() -> None:
    """stdio_server over pipes, limit 64 bytes: a refusal with the id, a parse error, a message."""
    in_r, in_w = os.pipe()
    out_r, out_w = os.pipe()
    stdin, feed = os.fdopen(in_r, "rb"), os.fdopen(in_w, "wb")
    stdout, replies = os.fdopen(out_w, "wb"), os.fdopen(out_r, "rb")
    long = b'{"jsonrpc":"2.0","id":"big","method":"ping","params":{"x":"' + b"x" * 200 + b'"}}\n'
    ping = b'{"jsonrpc":"2.0","id":2,"method":"ping"}\n'
    feed.write(long + b"not json\n" + ping)
    feed.close()

    async def go() -> list[Any]:
        got: list[Any] = []
        async with stdio_server(64, stdin=stdin, stdout=stdout) as (read, write):
            async for item in read:
                got.append(item)
            await write.send(SessionMessage(types.JSONRPCResponse(jsonrpc="2.0", id=2, result={})))
            await write.aclose()
        return got

    got = anyio.run(go)
    stdout.close()
    assert len(got) == 2
    assert isinstance(got[0], Exception)  # what the SDK sends for a line that is not JSON-RPC
    assert isinstance(got[1].message, types.JSONRPCRequest) and got[1].message.id == 2
    lines = [json.loads(x) for x in replies.read().splitlines()]
    assert lines[0]["id"] == "big" and lines[0]["error"]["code"] == -32600
    msg = lines[0]["error"]["message"]
    assert str(len(long) - 1) in msg and "64" in msg and ENV_VAR in msg
    assert lines[1] == {"jsonrpc": "2.0", "id": 2, "result": {}}


#: A client's first request, as a raw JSON-RPC client sends it.
INITIALIZE = {
    "jsonrpc": "2.0",
    "id": 1,
    "method": "initialize",
    "params": {
        "protocolVersion": types.LATEST_PROTOCOL_VERSION,
        "capabilities": {},
        "clientInfo": {"name": "oversize-test", "version": "0"},
    },
}

LINES = [
    json.dumps(m).encode()
    for m in [
        INITIALIZE,
        {"jsonrpc": "2.0", "method": "notifications/initialized"},
        {
            "jsonrpc": "2.0",
            "id": "a",
            "method": "tools/call",
            "params": {
                "name": "build_vessel",
                "arguments": {
                    "spine": [
                        [0, 0, 0],
                        [1, 2.5, 1e300],
                        [0.1, -0.0, 5e-324],
                        [0.1 + 0.2, 1.7976931348623157e308, -2.2250738585072014e-308],
                    ],
                    "name": "\u00dcn\u2603",
                    "x": None,
                    "big": 10**30,
                    "t": True,
                },
            },
        },
        {"jsonrpc": "2.0", "id": 3, "result": {"content": []}},
        {"jsonrpc": "2.0", "id": 4, "error": {"code": -32600, "message": "m"}},
        {"jsonrpc": "2.0", "id": 2.0, "method": "ping"},
        {"jsonrpc": "1.0", "id": 2, "method": "ping"},
        {"id": 2, "method": "ping"},
        [1, 2],
    ]
] + [
    b'{"jsonrpc": "2.0", "id": 1, "method": "ping"',
    b"\xff\xfe{}",
    b'{"jsonrpc":"2.0","id":1,"method":"tools/call","params":{"name":"\xff"}}',
    b"",
    b"not json",
    b'{"jsonrpc":"2.0","id":1,"method":"ping"} ',
]


@pytest.mark.parametrize("line", LINES)
def test_a_line_parses_to_what_the_sdks_validate_json_gives(line: bytes) -> None:
    """_parse reads the JSON once and validates it as Python (its docstring says why): the
    same message, or an error where validate_json of the decoded text errs."""
    adapter = types.jsonrpc_message_adapter
    got = _parse(line)
    try:
        want = adapter.validate_json(line.decode("utf-8", errors="replace"), by_name=False)
    except Exception as exc:
        assert isinstance(got, Exception) and type(got) is type(exc)
        return
    assert isinstance(got, SessionMessage)
    assert type(got.message) is type(want)
    assert repr(got.message.model_dump()) == repr(want.model_dump())  # floats to the bit


@pytest.mark.skipif(not hasattr(__import__("fcntl"), "F_GETPIPE_SZ"), reason="Linux pipes")
def test_the_servers_stdin_pipe_is_widened_to_a_mebibyte_where_linux_allows() -> None:
    import fcntl

    if int(Path("/proc/sys/fs/pipe-max-size").read_text()) < 1 << 20:
        pytest.skip("this system caps pipes below 1 MiB")
    r, w = os.pipe()
    with os.fdopen(r, "rb") as reader, os.fdopen(w, "wb"):
        widen_pipe(reader)
        assert fcntl.fcntl(reader.fileno(), fcntl.F_GETPIPE_SZ) == 1 << 20
    with open(os.devnull, "rb") as not_a_pipe:
        widen_pipe(not_a_pipe)  # nothing happens, nothing raised


# ---- the real server -------------------------------------------------------------------------

HUGE_BYTES = 250 * 1000 * 1000
MAX_REFUSAL_S = 5.0  # ~0.1 s measured; generous for a loaded 2-core CI machine
MAX_PEAK_GROWTH_BYTES = 200 * 1024 * 1024


def serve_command() -> list[str]:
    exe = Path(sys.executable).parent / "blender-procedural"
    return [str(exe), "serve"] if exe.exists() else [sys.executable, "-m", "server", "serve"]


def proc_status_bytes(pid: int, field: str) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) * 1024
    raise AssertionError(f"{field} not in /proc/{pid}/status")


class RawClient:
    """JSON-RPC lines to a server's stdin; its stdout read by a thread into a queue."""

    def __init__(self, proc: subprocess.Popen[bytes]) -> None:
        self.proc = proc
        self.replies: queue.Queue[tuple[float, dict]] = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.replies.put((time.perf_counter(), json.loads(line)))

    def send(self, message: dict) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(json.dumps(message).encode() + b"\n")
        self.proc.stdin.flush()

    def reply(self, request_id: Any, timeout: float = 30) -> tuple[float, dict]:
        deadline = time.monotonic() + timeout
        while True:
            at, msg = self.replies.get(timeout=max(0.01, deadline - time.monotonic()))
            if msg.get("id") == request_id and ("result" in msg or "error" in msg):
                return at, msg


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc for peak RSS")
def test_a_250_mb_message_is_refused_fast_in_bounded_memory_and_the_server_goes_on(
    tmp_path: Path,
) -> None:
    env = dict(os.environ, BP_OUT_DIR=str(tmp_path))
    for k in ("BP_BRIDGE_HOST", "BP_BRIDGE_PORT", "BP_BRIDGE_TOKEN", ENV_VAR):
        env.pop(k, None)
    with (tmp_path / "stderr.txt").open("wb") as err:
        proc = subprocess.Popen(
            serve_command(), stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=err, env=env
        )
    try:
        c = RawClient(proc)
        c.send(INITIALIZE)
        assert "result" in c.reply(1)[1]
        c.send({"jsonrpc": "2.0", "method": "notifications/initialized"})
        c.send({"jsonrpc": "2.0", "id": 2, "method": "tools/list"})
        assert c.reply(2)[1]["result"]["tools"]

        # Reset the peak to the current RSS where the kernel lets us (so startup's peak cannot
        # hide growth), then measure from there.
        try:
            Path(f"/proc/{proc.pid}/clear_refs").write_text("5")
        except OSError:
            pass
        rss_before = proc_status_bytes(proc.pid, "VmRSS")
        hwm_before = proc_status_bytes(proc.pid, "VmHWM")

        head = b'{"jsonrpc":"2.0","id":3,"method":"tools/call","params":{"name":"scene_info",'
        head += b'"arguments":{"pad":"'
        tail = b'"}}}\n'
        block = b"x" * (1 << 20)
        left = HUGE_BYTES - len(head) - len(tail)
        assert proc.stdin is not None
        proc.stdin.write(head)
        while left > 0:
            proc.stdin.write(block[: min(left, len(block))])
            left -= len(block)
        proc.stdin.write(tail)
        proc.stdin.flush()
        sent_at = time.perf_counter()
        at, msg = c.reply(3)
        elapsed = at - sent_at
        hwm_after = proc_status_bytes(proc.pid, "VmHWM")
        growth = hwm_after - max(rss_before, 0)
        print(
            f"\n250 MB message refused {elapsed * 1000:.0f} ms after its last byte; server peak RSS "
            f"{hwm_before / 2**20:.0f} -> {hwm_after / 2**20:.0f} MiB "
            f"(+{growth / 2**20:.0f} MiB over RSS {rss_before / 2**20:.0f} MiB)"
        )
        assert msg["error"]["code"] == -32600
        assert str(HUGE_BYTES - 1) in msg["error"]["message"]
        assert str(DEFAULT_MAX_MESSAGE_BYTES) in msg["error"]["message"]
        assert elapsed < MAX_REFUSAL_S
        assert growth < MAX_PEAK_GROWTH_BYTES

        c.send({"jsonrpc": "2.0", "id": 4, "method": "tools/list"})
        assert c.reply(4)[1]["result"]["tools"]
        assert proc.poll() is None
    finally:
        if proc.stdin:
            proc.stdin.close()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
