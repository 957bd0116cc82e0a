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
import shutil
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from blender_bridge import change_log, journal, protocol

from .bridge_client import BridgeClient, BridgeConnectionError, BridgeError
from .config import Settings

log = logging.getLogger(__name__)

START_TIMEOUT = 120.0  # seconds for a cold `import bpy` plus factory reset on a slow machine
REPO_ROOT = Path(__file__).resolve().parent.parent


# Secrets of the server's own front door that the Blender child never needs: it gets only its
# own bridge token (BP_TOKEN). A passphrase read from another variable (--oauth-passphrase-env)
# is removed from the server's environment once read (server/http.py).
CHILD_ENV_DROPPED = ("BP_HTTP_TOKEN", "BP_OAUTH_PASSPHRASE", "BP_BRIDGE_TOKEN")


def child_env(token: str, base: dict[str, str] | None = None) -> dict[str, str]:
    """The Blender child's environment: ours less the server's secrets, plus its token and a
    PYTHONPATH that finds this checkout's packages."""
    env = {k: v for k, v in (os.environ if base is None else base).items()}
    for name in CHILD_ENV_DROPPED:
        env.pop(name, None)
    env["BP_TOKEN"] = token
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO_ROOT), env.get("PYTHONPATH")]))
    return env


def private_log(path: Path) -> int:
    """Open a log file for appending, created 0600 (and set so if it existed): a scene's names
    and paths are the user's, not other local users'."""
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW, 0o600)
    os.fchmod(fd, 0o600)
    return fd


class BridgeProcess:
    """A headless bridge child process."""

    def __init__(self, settings: Settings) -> None:
        self.settings = settings
        self.proc: subprocess.Popen[bytes] | None = None
        self.token = ""
        self.port = 0
        self.starts = 0
        self.restored = -1  # objects the last start reopened from the journal (-1: none)
        self.restore: dict[str, Any] = {}  # journal.Restored of the last start, as a dict
        # One journal per server session, so two servers sharing an output folder never mix.
        self.journal = (
            settings.out_dir / "journal" / f"session-{os.getpid()}-{secrets.token_hex(4)}.blend"
        )
        self.previous: Path | None = None  # the earlier session's journal `serve --restore` took

    def _adopt_previous(self) -> bool:
        """For `serve --restore`: copy the newest readable journal of an earlier session in as
        this session's journal (the original stays where it was)."""
        folder = journal.private_dir(self.journal.parent)
        found = journal.newest_readable(folder, exclude=self.journal)
        if found is not None:
            # The checkpoint and its session's change logs (the changes after it), under
            # this session's name: NAME.<token>.log follows the file carrying <token>.
            head = found.with_name(found.name.split(".", 1)[0] + found.suffix)
            copies = [(found, self.journal)] + [
                (p, change_log.log_path(self.journal, p.name.split(".")[1]))
                for p in change_log.logs(head)
            ]
            for src, dst in copies:
                tmp = folder / f".{self.journal.stem}.{secrets.token_hex(4)}.adopt"
                shutil.copy2(src, tmp)
                os.chmod(tmp, 0o600)
                os.replace(tmp, dst)
            self.previous = found
            log.info("serve --restore: reopening %s", found)
        else:
            log.warning("serve --restore: no readable journal of an earlier session in %s", folder)
        return found is not None

    def start(self) -> None:
        """Start the child; when it cannot start from its journal (it died while reopening it),
        the journal is moved aside and it starts once more from an empty scene: a damaged
        journal never turns into a restart loop."""
        restore = bool(self.starts)
        if not self.starts:
            folder = journal.private_dir(self.journal.parent)
            if self.settings.restore_previous:
                restore = self._adopt_previous()
            # Earlier sessions' journals: the newest few are kept for `serve --restore`.
            pruned = journal.prune(folder, exclude=self.journal)
            if pruned:
                log.info("pruned %d old journal file(s) from %s", len(pruned), folder)
        try:
            self._start(restore)
            if self.previous is not None and self.starts == 1:
                log.info("serve --restore: %s", self.restored_text())
        except BridgeError as exc:
            if not restore or exc.etype != protocol.BRIDGE_CRASHED:
                raise
            aside = [
                str(journal.set_aside(self.journal, g))
                for g in range(journal.GENERATIONS)
                if journal.generation_path(self.journal, g).exists()
            ] + [str(journal.set_aside_file(p)) for p in change_log.logs(self.journal)]
            log.error("bridge died reopening its journal (%s); moved aside: %s", exc, aside)
            self._start(False)
            self.restore["damaged"] = aside + list(self.restore.get("damaged", []))

    def _start(self, restore: bool) -> None:
        s = self.settings
        journal.private_dir(s.log_dir)
        self.token = secrets.token_urlsafe(32)
        ready_dir = Path(tempfile.mkdtemp(prefix="bp_ready_"))
        ready = ready_dir / "ready.json"
        log_path = s.log_dir / "bridge.log"
        try:
            logfd = private_log(log_path)
            try:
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
                        *(["--restore"] if restore else []),
                        "--parent-pid",  # it stops once this process is gone
                        str(os.getpid()),
                    ],
                    stdin=subprocess.DEVNULL,
                    stdout=logfd,
                    stderr=subprocess.STDOUT,
                    env=child_env(self.token),
                    cwd=str(s.out_dir),
                    start_new_session=True,
                )
            finally:
                os.close(logfd)
            self.starts += 1
            self._wait_ready(ready, log_path)
        finally:
            # Whatever happened, the ready folder goes (it leaked on every failed start).
            shutil.rmtree(ready_dir, ignore_errors=True)
        log.info("bridge started: pid %d port %d", self.proc.pid, self.port)

    def _wait_ready(self, ready: Path, log_path: Path) -> None:
        assert self.proc is not None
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
                    self.restore = dict(info.get("restore") or {})
                    return
                except (ValueError, KeyError):
                    pass  # written but not yet complete
            time.sleep(0.05)
        self.stop()
        raise BridgeError(
            None,
            f"the headless Blender did not start in {START_TIMEOUT:g} s; see {log_path}",
            protocol.TIMEOUT,
        )

    def restored_text(self) -> str:
        """What the last start reopened: which journal file, saved when, and what was damaged."""
        r = self.restore
        damaged = r.get("damaged") or []
        aside = (
            f" {len(damaged)} damaged journal file(s) were moved aside (kept, not deleted): "
            + ", ".join(damaged)
            + "."
            if damaged
            else ""
        )
        if self.restored < 0:
            return "the scene is empty (nothing had been saved)." + aside
        when = (
            time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(float(r["saved_at"])))
            if r.get("saved_at")
            else "an unknown time"
        )
        gen = r.get("generation") or 0
        replayed, logged = int(r.get("replayed") or 0), int(r.get("logged") or 0)
        error = r.get("replay_error")
        if r.get("complete", gen == 0):
            which = "the last completed change"
        elif error is None:
            which = f"{gen} save(s) before the last" + (
                f" and {replayed} change(s) after it" if replayed else ""
            )
        else:
            which = f"{replayed} of the {logged} change(s) logged after its save"
        source = f"from {r.get('path')} saved at {when}"
        if gen:
            source += f" ({gen} save(s) before the last: the newer ones were damaged)"
        if logged:
            source += f", then {replayed} later change(s) replayed from the change log"
        if error is not None:
            source += f"; replaying the next one failed ({error})"
        return (
            f"the scene was restored as it was after {which} ({self.restored} object(s)), "
            f"{source}.{aside}"
        )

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

    def warm_up(self) -> threading.Thread:
        """Start the owned Blender in the background (`serve` does, while it loads the
        tools and the client initializes): the first call then waits only for what is left
        of the start. A failed start is only logged here; the first call starts it again
        and reports it."""

        def go() -> None:
            try:
                self._ensure()
            except Exception as exc:
                log.warning("starting Blender ahead of the first call failed: %s", exc)

        thread = threading.Thread(target=go, name="bp-warm-up", daemon=True)
        thread.start()
        return thread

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
        if self.process is None:
            return "the scene is empty (nothing had been saved)."
        return self.process.restored_text()

    def restored_text(self) -> str | None:
        """What the owned bridge's last start reopened from a journal (a restart after a
        crash, or `serve --restore`), with the file and when it was saved; None when it
        started empty or the bridge is attached."""
        if self.process is None or self.process.restored < 0:
            return None
        return self.process.restored_text()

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
