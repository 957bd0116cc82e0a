"""When the headless host logs a change and when it saves the whole scene (a checkpoint).

journal.py keeps the saved generations, change_log.py the log of changes after the newest
one. This keeper decides, for the host's main thread:

- after a batch of calls that changed the scene: append their records to the log with one
  flush, before their replies go out; a call that is not replayable (or a log that cannot be
  written, e.g. a full disk) takes a checkpoint instead, as every call did before;
- a checkpoint once the host has been idle CHECKPOINT_IDLE_S with changes logged (a user's
  or an agent's pause: the save costs nobody a wait), or at once after a batch when the log
  holds more than LOG_MAX_BYTES, LOG_MAX_CHANGES or LOG_MAX_SECONDS of calls (what a replay
  after a crash would cost is kept bounded);
- at start: a checkpoint of the scene it starts with (restored and replayed, or empty), so
  the log always follows a saved file.

Old logs go with the generations they follow: a log is kept while its checkpoint is one of
the kept generations (journal.GENERATIONS).
"""

from __future__ import annotations

import logging
import os
import secrets
import time
from pathlib import Path
from typing import Any

from . import change_log, journal

log = logging.getLogger(__name__)


def _env_float(name: str, default: float) -> float:
    try:
        return float(os.environ.get(name, default))
    except ValueError:
        return default


#: Seconds without a request, with changes logged, before a checkpoint is taken.
CHECKPOINT_IDLE_S = _env_float("BP_JOURNAL_IDLE_S", 2.0)
LOG_MAX_BYTES = 256 << 20
LOG_MAX_CHANGES = 1000
#: Seconds of logged calls (their own run time): about what replaying them would take.
LOG_MAX_SECONDS = 10.0


class JournalKeeper:
    """The journal of one headless host: the open change log and the checkpoint policy."""

    def __init__(self, path: Path, chain: list[str] | None = None) -> None:
        self.path = path
        self.log: change_log.ChangeLog | None = None
        self.chain: list[str] = list(chain or [])  # checkpoint tokens, newest first
        self.pending: list[bytes] = []
        self.pending_seconds = 0.0
        self.must_checkpoint = False
        self.last_activity = time.monotonic()
        self.checkpoints = 0

    # -- the calls ---------------------------------------------------------------------------
    def note(self, op: Any, req: Any, seconds: float) -> None:
        """dispatch's on_change hook: the record of one completed change (built now, while
        the request's validated arguments are at hand), or a checkpoint to take."""
        if not op.replayable:
            self.must_checkpoint = True
            return
        try:
            self.pending.append(
                change_log.record_of(op.name, req.params, req.args, req.attachments)
            )
            self.pending_seconds += seconds
        except Exception:  # a record that cannot be made: the checkpoint covers the change
            log.exception("cannot log %s: a checkpoint is taken instead", op.name)
            self.must_checkpoint = True

    def commit(self) -> None:
        """After a batch that changed the scene, before its replies: make it durable."""
        self.last_activity = time.monotonic()
        records, seconds = self.pending, self.pending_seconds
        self.pending, self.pending_seconds = [], 0.0
        if self.must_checkpoint or self.log is None:
            self.must_checkpoint = False
            self.checkpoint(link=False)
            return
        try:
            self.log.append(records, seconds)
        except OSError:
            log.exception("change log write failed: a checkpoint is taken instead")
            self.checkpoint(link=False)

    def after_replies(self) -> None:
        """After the replies went out: a checkpoint now if the log has grown past its bounds."""
        lg = self.log
        if lg is not None and (
            lg.bytes > LOG_MAX_BYTES or lg.changes > LOG_MAX_CHANGES or lg.seconds > LOG_MAX_SECONDS
        ):
            self.checkpoint(link=True)

    def idle(self) -> None:
        """The host found no request: a checkpoint once idle long enough with changes logged."""
        if (
            self.log is not None
            and self.log.changes
            and time.monotonic() - self.last_activity >= CHECKPOINT_IDLE_S
        ):
            self.checkpoint(link=True)

    def touch(self) -> None:
        self.last_activity = time.monotonic()

    # -- checkpoints -------------------------------------------------------------------------
    def checkpoint(self, link: bool) -> bool:
        """Save the scene as the newest generation with a fresh token, then log after it.

        link: the current log holds every change since its checkpoint, so it may end with a
        record naming the new one (a fallback to an older generation replays on through it);
        False after a change that is not in the log (not replayable, or a failed write)."""
        token = secrets.token_hex(8)
        old = self.log

        def close_old() -> None:
            if old is not None:
                old.close(next_token=token if link else None)

        try:
            journal.save(self.path, token=token, before_rename=close_old)
        except Exception:  # a failed save must not fail calls that already succeeded
            log.exception("journal checkpoint failed")
            return False
        self.log = change_log.ChangeLog(self.path, token)
        self.chain = [token, *self.chain][: journal.GENERATIONS]
        self.checkpoints += 1
        self._drop_old_logs()
        return True

    def _drop_old_logs(self) -> None:
        keep = {change_log.log_path(self.path, t).name for t in self.chain}
        for p in change_log.logs(self.path):
            if p.name not in keep:
                p.unlink(missing_ok=True)

    def close(self) -> None:
        """At shutdown: the log closed (it stays: the next start, or `serve --restore`,
        replays it after its checkpoint; the server stops the process right after)."""
        if self.log is not None:
            self.log.close()
