"""What a running operation tells its client, and hears from it: progress and cancellation.

An operation runs on Blender's main thread until it returns, so a long one (differential
growth, space colonization, a Cycles render) reports through its request's `Channel`:

- `send(payload)` sends a progress frame tagged with the request id (protocol.py), which
  the server turns into MCP progress notifications;
- `cancel` is a `CancelToken` that the host sets when the client sends a cancel frame for the
  request, or when the client's connection drops (nobody is waiting for the answer any more).
  Operations check it between iterations (`Request.check_cancelled`) and fail with the error
  type "cancelled"; the dispatch transaction then removes whatever they created.

Some work cannot be stopped from Python once started: a render is one C call, and Blender
offers no way to cancel it in background mode (checked with the bpy 5.2 wheel: SIGINT, a
simulated signal and exceptions raised from render handlers all leave the render running
to its end; the break flag Cycles polls is not exposed). An operation reports such a phase
with `stoppable=False` in its progress; a client that must stop it then replaces the bridge
process instead of waiting (server/bridge.py), restoring the scene from the journal.
"""

from __future__ import annotations

import threading
from typing import Any


class CancelToken:
    """Set once when the request is to stop; readable from any thread."""

    def __init__(self) -> None:
        self._event = threading.Event()
        self.reason = ""

    def cancel(self, reason: str = "cancelled by the client") -> None:
        if not self._event.is_set():
            self.reason = reason
            self._event.set()

    def is_set(self) -> bool:
        return self._event.is_set()


class Channel:
    """A request's way back to its client. Hosts subclass `send` and `poll`; this base class
    sends nothing and hears nothing (direct calls, tests)."""

    def __init__(self) -> None:
        self.cancel = CancelToken()

    def send(self, payload: dict[str, Any]) -> None:
        """Send one progress payload {done, total, message} (any thread may call it)."""

    def poll(self) -> None:
        """Read what the client sent meanwhile (a cancel frame) where no thread of the host's
        does it; called from the main thread between an operation's iterations."""
