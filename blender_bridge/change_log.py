"""The journal's change log: every completed change, appended and flushed before its reply.

A full save of the scene costs what the scene weighs (0.37 s for 17.5 MB, seconds for 200
MB), whatever the call changed. So the headless host saves the scene (a checkpoint, one of
journal.py's generations) only now and then, when idle or when the log has grown, and between
checkpoints appends each completed change to this log: the operation and its validated
arguments, as its contract serializes them (arrays in binary, files already read), flushed to
disk (fsync) before the reply is released. Its cost follows the call's arguments, not the
scene: a reply still means "done and durable" (a write-ahead log, as databases keep one).

Restoring opens the newest readable checkpoint and replays the log that follows it: the
operations are deterministic (seeded), so the same calls on the same scene make the same
objects. An operation that reads outside state (a file import, open_scene, execute_code) is
not logged: the host takes a checkpoint after it instead, as before.

Files, beside the generations: `NAME.<token>.log` holds the changes made after the
checkpoint that carries `token` (a scene property set only while it is saved, see journal.py).
When the next checkpoint is written, a "next" record naming its token closes the log, so a
fallback to an older generation replays its log, then the next one, up to the newest change.

Record: b"BPL1" | u64 body length | u32 CRC-32 of the body | body, big-endian; the body is a
protocol frame (blender_bridge/protocol.py) with header {"op", "args"} or {"next": token}. A
record cut short by a crash (or one whose CRC fails) ends the log there: its call had not been
answered, since the answer waits for the flush.
"""

from __future__ import annotations

import logging
import os
import stat
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import protocol
from .journal import fsync_dir

log = logging.getLogger(__name__)

MAGIC = b"BPL1"
RECORD = struct.Struct("!4sQI")
#: A record larger than this is damage, not data (a request is capped far below it).
MAX_RECORD = 1 << 34
NEXT = "next"


def log_path(journal: Path, token: str) -> Path:
    """The change log of the checkpoint `token` of journal NAME.blend: NAME.<token>.log."""
    return journal.with_name(f"{journal.stem}.{token}.log")


def logs(journal: Path) -> list[Path]:
    """Every change log of this journal (any checkpoint's)."""
    return sorted(journal.parent.glob(f"{journal.stem}.*.log"))


def encode(header: dict[str, Any], attachments: dict[str, Any] | None = None) -> bytes:
    """One record: a protocol frame behind the record prefix and its CRC."""
    body = b"".join(bytes(p) for p in protocol.encode(header, attachments))
    return RECORD.pack(MAGIC, len(body), zlib.crc32(body)) + body


def change_record(op: str, args: dict[str, Any], attachments: dict[str, Any]) -> bytes:
    return encode({"op": op, "args": args}, attachments)


def next_record(token: str) -> bytes:
    return encode({NEXT: token})


@dataclass
class Entry:
    """A record read back: a change (op, args, attachments) or the next log's token."""

    op: str | None
    args: dict[str, Any]
    attachments: dict[str, Any]
    next: str | None = None


def read(path: Path) -> Iterator[Entry]:
    """The records of a log, in order, up to the first one that is cut short or damaged."""
    try:
        f = open(path, "rb")  # noqa: SIM115 (closed in the finally below, a generator)
    except FileNotFoundError:
        return
    try:
        while True:
            prefix = f.read(RECORD.size)
            if not prefix:
                return
            if len(prefix) < RECORD.size:
                log.warning("change log %s ends in a cut record prefix: ignored", path)
                return
            magic, size, crc = RECORD.unpack(prefix)
            if magic != MAGIC or size > MAX_RECORD:
                log.warning("change log %s: a damaged record: the log ends there", path)
                return
            body = f.read(size)
            if len(body) < size or zlib.crc32(body) != crc:
                log.warning("change log %s ends in a cut or damaged record: ignored", path)
                return
            frame = protocol.decode_frame(body, max_payload=MAX_RECORD)
            h = frame.header
            if NEXT in h:
                yield Entry(None, {}, {}, next=str(h[NEXT]))
            else:
                yield Entry(str(h.get("op")), dict(h.get("args") or {}), frame.attachments)
    finally:
        f.close()


class ChangeLog:
    """The open log of the current checkpoint: append records, flushed together (one fsync
    per batch of calls, as the host's group commit releases their replies together)."""

    def __init__(self, journal: Path, token: str) -> None:
        self.path = log_path(journal, token)
        self.token = token
        self.bytes = 0
        self.changes = 0
        self.seconds = 0.0  # the logged calls' own time: what a replay would take, about
        self._fd: int | None = None

    def _open(self) -> int:
        if self._fd is None:
            created = not self.path.exists()
            fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW, 0o600)
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                os.close(fd)
                raise OSError(f"{self.path} is not a regular file")
            self._fd = fd
            if created:  # the new name must be durable too, not only the bytes
                fsync_dir(self.path.parent)
        return self._fd

    def _write(self, data: bytes) -> None:
        fd = self._open()
        view = memoryview(data)
        while view:
            n = os.write(fd, view)
            view = view[n:]
        os.fsync(fd)
        self.bytes += len(data)

    def append(self, records: list[bytes], seconds: float = 0.0) -> None:
        """Write change records and flush them to disk; OSError (a full disk) leaves the
        caller to take a checkpoint instead."""
        self._write(b"".join(records))
        self.changes += len(records)
        self.seconds += seconds

    def close(self, next_token: str | None = None) -> None:
        """Close the log; with next_token, first end it with the record naming the next log."""
        if next_token is not None and (self._fd is not None or self.path.exists()):
            self._write(next_record(next_token))
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def record_of(
    op_name: str, params: Any, args: dict[str, Any], attachments: dict[str, Any]
) -> bytes:
    """The log record of a completed call: its validated arguments as its contract serializes
    them for the wire (arrays as attachments, so a file it read travels as the array read),
    or, for an operation without a contract, the request's own arguments and attachments."""
    if params is not None and hasattr(params, "model_dump"):
        out: dict[str, Any] = {}
        dumped = params.model_dump(mode="json", context={"attachments": out})
        return change_record(op_name, dumped, out)
    return change_record(op_name, args, attachments)


@dataclass
class Replay:
    """What replaying a checkpoint's logs did."""

    replayed: int = 0
    logged: int = 0
    error: str | None = None
    tokens: list[str] | None = None  # the logs walked, oldest first


def replay(journal: Path, token: str | None, settings: Any) -> Replay:
    """Run the changes logged after checkpoint `token` (then after the checkpoints the logs
    name), in order, through the operations themselves; stop at the first that fails (the
    scene is then as after the change before it, which the result says)."""
    from . import dispatch

    result = Replay(tokens=[])
    assert result.tokens is not None
    while token is not None and token not in result.tokens:
        result.tokens.append(token)
        path, token = log_path(journal, token), None
        for entry in read(path):
            if entry.next is not None:
                # The checkpoint it names exists when its log does (a log is created only
                # after its checkpoint is in place); otherwise that save failed: read on.
                if log_path(journal, entry.next).exists():
                    token = entry.next
                    break
                continue
            result.logged += 1
            header = {"id": f"replay-{result.logged}", "op": entry.op, "args": entry.args}
            reply, _ = dispatch.handle(header, entry.attachments, settings)
            if not reply.get("ok"):
                err = reply.get("error") or {}
                result.error = f"{entry.op}: {err.get('message', 'failed')}"
                log.error("replaying change %d failed: %s", result.logged, result.error)
                return result
            result.replayed += 1
    return result
