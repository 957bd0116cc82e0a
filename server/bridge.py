"""The server's bridge: a headless Blender child it owns, or a running bridge it attaches to.

The child is `python -m blender_bridge` on a free port with a fresh token (passed in its
environment). Its stdout and stderr go to a log file, never to our stdout, which belongs to
MCP (Blender writes to fd 1). When the child dies, the call that hit the crash gets a clear
error and the next call finds a fresh bridge.
"""

from __future__ import annotations

import json
import logging
import os
import secrets
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from blender_bridge import protocol

from .bridge_client import BridgeClient, BridgeConnectionError, BridgeError
from .config import Settings

log = logging.getLogger(__name__)

START_TIMEOUT = 120.0  # seconds for a cold `import bpy` plus factory reset on a slow machine
REPO_ROOT = Path(__file__).resolve().parent.parent


class BridgeProcess:
    """A headless bridge child process."""

    def __init__(self, settings: Settings) -> None:
        self.settings = settings
        self.proc: subprocess.Popen[bytes] | None = None
        self.token = ""
        self.port = 0
        self.starts = 0
        self.restored = -1  # objects the last start reopened from the journal (-1: none)
        # One journal per server session, so two servers sharing an output folder never mix.
        self.journal = (
            settings.out_dir / "journal" / f"session-{os.getpid()}-{secrets.token_hex(4)}.blend"
        )

    def start(self) -> None:
        s = self.settings
        s.log_dir.mkdir(parents=True, exist_ok=True)
        self.token = secrets.token_urlsafe(32)
        ready = Path(tempfile.mkdtemp(prefix="bp_ready_")) / "ready.json"
        env = dict(os.environ, BP_TOKEN=self.token)
        env.pop("BP_BRIDGE_TOKEN", None)
        # The bridge imports our packages: make sure it finds this checkout's.
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO_ROOT), env.get("PYTHONPATH")]))
        log_path = s.log_dir / "bridge.log"
        with open(log_path, "ab") as logf:
            self.proc = subprocess.Popen(
                [
                    s.blender_python,
                    "-m",
                    "blender_bridge",
                    "--port",
                    "0",
                    "--ready-file",
                    str(ready),
                    "--out-dir",
                    str(s.out_dir),
                    "--max-vertices",
                    str(s.max_vertices),
                    *(["--allow-code"] if s.allow_code else []),
                    "--journal",
                    str(self.journal),
                    *(["--restore"] if self.starts else []),
                ],
                stdin=subprocess.DEVNULL,
                stdout=logf,
                stderr=subprocess.STDOUT,
                env=env,
                cwd=str(s.out_dir),
                start_new_session=True,
            )
        self.starts += 1
        deadline = time.monotonic() + START_TIMEOUT
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise BridgeError(
                    None,
                    f"the headless Blender exited with code {self.proc.returncode} while starting; see {log_path}",
                    protocol.BRIDGE_CRASHED,
                )
            if ready.exists():
                try:
                    info = json.loads(ready.read_text())
                    self.port = int(info["port"])
                    self.restored = int(info.get("restored", -1))
                    break
                except (ValueError, KeyError):
                    pass  # written but not yet complete
            time.sleep(0.05)
        else:
            self.stop()
            raise BridgeError(
                None,
                f"the headless Blender did not start in {START_TIMEOUT:g} s; see {log_path}",
                protocol.TIMEOUT,
            )
        ready.unlink(missing_ok=True)
        ready.parent.rmdir()
        log.info("bridge started: pid %d port %d", self.proc.pid, self.port)

    def alive(self, grace: float = 0.0) -> bool:
        """Whether the child runs; with grace, wait that long for a dying one to exit (a
        killed process closes its socket a moment before it can be reaped)."""
        if self.proc is None:
            return False
        if grace:
            try:
                self.proc.wait(timeout=grace)
            except subprocess.TimeoutExpired:
                return True
        return self.proc.poll() is None

    def stop(self) -> None:
        if self.proc is None:
            return
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        self.proc = None


class Bridge:
    """What the tools call: `call(op, args)`, with crash detection and restart."""

    def __init__(self, settings: Settings) -> None:
        self.settings = settings
        self.process: BridgeProcess | None = None if settings.attach else BridgeProcess(settings)
        self.client: BridgeClient | None = None
        self._lock = threading.Lock()
        # One call at a time, restarts included: the connection serializes calls anyway, and
        # a call that arrives while another replaces the bridge must wait for the new one
        # instead of meeting the old one half-stopped.
        self._call_lock = threading.Lock()
        self.restarts = 0

    def _ensure(self) -> BridgeClient:
        with self._lock:
            if self.process is not None and not self.process.alive():
                if self.client is not None:
                    self.client.close()
                    self.client = None
                self.process.start()
            if self.client is None:
                s = self.settings
                if self.process is not None:
                    self.client = BridgeClient(
                        "127.0.0.1", self.process.port, self.process.token, s.call_timeout
                    )
                else:
                    self.client = BridgeClient(
                        s.bridge_host or "127.0.0.1",
                        int(s.bridge_port or 0),
                        s.bridge_token or "",
                        s.call_timeout,
                    )
            return self.client

    def start(self) -> dict[str, Any]:
        """Start (or reach) the bridge now and return its ping."""
        result, _ = self.call("ping")
        return result

    def call(
        self,
        op: str,
        args: dict[str, Any] | None = None,
        attachments: dict[str, Any] | None = None,
        timeout: float | None = None,
        on_progress: Callable[[dict[str, Any]], None] | None = None,
        cancelled: Callable[[], bool] | None = None,
        retry: bool = False,
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Run op (see BridgeClient.call for progress and cancellation); a bridge that dies
        meanwhile, or does not stop an operation that timed out or was cancelled, is replaced
        (an owned one), with the scene restored from the journal.

        retry: op is read-only and idempotent, so when it meets a dead bridge that is then
        restarted it is sent once more, to the fresh bridge, instead of failing with
        bridge_crashed (a second crash is reported as usual). Leave it False for anything
        that changes the scene: the caller must learn that the change may not have happened.
        """
        with self._call_lock:
            return self._call(op, args, attachments, timeout, on_progress, cancelled, retry)

    def _call(
        self,
        op: str,
        args: dict[str, Any] | None,
        attachments: dict[str, Any] | None,
        timeout: float | None,
        on_progress: Callable[[dict[str, Any]], None] | None,
        cancelled: Callable[[], bool] | None,
        retry: bool = False,
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        if self.process is not None and self.process.starts and not self.process.alive():
            # It died between calls (killed, out of memory): restart now, and say so, since
            # the scene this call would work on is gone (a read-only call just goes on).
            code = self.process.proc.returncode if self.process.proc else None
            self.restarts += 1
            self._ensure()
            if not retry:
                raise BridgeError(
                    None,
                    f"the headless Blender had crashed (exit code {code}) since the last call; "
                    f"it has been restarted: {self._restored_text()} Retry the call.",
                    protocol.BRIDGE_CRASHED,
                )
            log.warning("bridge had died (exit code %s); restarted, sending %s to it", code, op)
            retry = False
        client = self._ensure()
        try:
            return client.call(op, args, attachments, timeout, on_progress, cancelled)
        except BridgeConnectionError as exc:
            # BRIDGE_CRASHED from the client means the connection broke, which a dead bridge
            # explains; any other type is a frame the bridge sent and we refused, so it lives.
            lost = exc.etype == protocol.BRIDGE_CRASHED
            with self._lock:
                client.close()
                self.client = None
                died = self.process is not None and not self.process.alive(
                    grace=2.0 if lost else 0.0
                )
            if died:
                log.warning("bridge died during %s; restarting", op)
                self._restart()
                if retry and self.process is not None and self.process.alive():
                    log.warning("sending the read-only %s again, to the fresh bridge", op)
                    return self._call(op, args, attachments, timeout, on_progress, cancelled)
                raise BridgeError(
                    None,
                    f"the headless Blender crashed during {op}; it has been restarted: "
                    f"{self._restored_text()} {op} did not complete; retry it if needed.",
                    protocol.BRIDGE_CRASHED,
                ) from None
            if lost:
                raise self._connection_error(client, op, exc) from None
            raise BridgeError(exc.field, exc.message, exc.etype) from None
        except BridgeError as exc:
            stuck = exc.etype in (protocol.TIMEOUT, protocol.CANCELLED) and not exc.stopped
            if stuck and self.process is not None:
                # The child is stuck in the operation (no cancel check reached): replace it
                # now, restoring the journal, so the next call gets an answer at once.
                with self._lock:
                    self.process.stop()
                    self.client = None
                log.warning("%s did not stop (%s); replacing the bridge", op, exc.etype)
                self._restart()
                raise BridgeError(
                    None,
                    f"{exc.message}; the bridge was restarted: {self._restored_text()}",
                    exc.etype,
                    stopped=False,
                ) from None
            if stuck:
                raise BridgeError(
                    None,
                    f"{exc.message}; the attached Blender is still running it and answers "
                    "again once it finishes",
                    exc.etype,
                    stopped=False,
                ) from None
            raise

    def _connection_error(
        self, client: BridgeClient, op: str, exc: BridgeConnectionError
    ) -> BridgeError:
        """The error for a connection that broke while the bridge did not die: bridge_crashed
        only when an attached bridge no longer accepts connections (its process is not ours
        to watch); otherwise protocol_error, and the next call reconnects."""
        if self.process is not None:
            pid = self.process.proc.pid if self.process.proc else None
            return BridgeError(
                exc.field,
                f"{exc.message}; the bridge itself is still running (pid {pid}), so nothing "
                f"was restarted and the next call reconnects. {op} may not have completed.",
                protocol.PROTOCOL,
            )
        where = f"{client.host}:{client.port}"
        if not client.reachable():
            return BridgeError(
                exc.field,
                f"{exc.message}; the attached Blender at {where} no longer accepts "
                "connections: it quit or crashed. Start its bridge again.",
                protocol.BRIDGE_CRASHED,
            )
        return BridgeError(
            exc.field,
            f"{exc.message}; the attached Blender at {where} still accepts connections, so "
            f"the next call reconnects. {op} may not have completed.",
            protocol.PROTOCOL,
        )

    def _restart(self) -> None:
        """Start a fresh child (it reopens the journal); a failed start is logged, and the
        next call tries again."""
        self.restarts += 1
        try:
            self._ensure()
        except BridgeError as start_exc:
            log.error("bridge restart failed: %s", start_exc)

    def _restored_text(self) -> str:
        n = self.process.restored if self.process is not None else -1
        if n < 0:
            return "the scene is empty (nothing had been saved)."
        return f"the scene was restored as it was after the last completed change ({n} object(s))."

    def stop(self) -> None:
        with self._lock:
            if self.client is not None:
                try:
                    self.client.call("shutdown", timeout=5) if self.process is not None else None
                except BridgeError:
                    pass
                self.client.close()
                self.client = None
            if self.process is not None:
                self.process.stop()
