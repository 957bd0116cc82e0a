"""The local pool: N headless bridges (one Blender each), one thread feeding each.

Each bridge is the server's own `Bridge` (restarted when its Blender dies, as for the MCP
server); `run_with_retry` runs a variant that met a dead bridge once more. Ctrl-C: the first
stops handing out variants and lets those in flight finish (their records are written); a
second kills the Blenders at once.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from blender_bridge import protocol
from recipes import aside

from ..bridge import Bridge
from ..bridge_client import BridgeClient, BridgeError
from .variant import OnAttempt, Plan, pool_settings, run_with_retry

log = logging.getLogger(__name__)

#: What a pool hands each finished variant to: its record and, from a remote worker, the
#: bytes of its files by path in the batch folder (empty when the worker wrote them itself).
OnRecord = Callable[[dict[str, Any], dict[str, bytes]], None]


def default_workers() -> int:
    """One worker per core this process may use."""
    return aside.cores()


class WorkerBridge(Bridge):
    """A pool's bridge: like the server's, and once killed by a stopping batch, not restarted
    (a restart would leave a Blender behind that no one stops)."""

    killed = False

    def _ensure(self) -> BridgeClient:
        if self.killed:
            raise BridgeError(None, "the batch was stopped", protocol.CANCELLED)
        return super()._ensure()

    def kill(self) -> None:
        """Kill its Blender now (a second Ctrl-C): no shutdown call, no restart."""
        self.killed = True
        proc = self.process.proc if self.process is not None else None
        if proc is not None and proc.poll() is None:
            proc.kill()


def failed_record(plan: Plan, etype: str, message: str, worker: str) -> dict[str, Any]:
    """The record of a variant that did not reach run_variant's own error handling."""
    return {
        "variant": plan.index,
        "name": plan.name,
        "key": plan.key,
        "status": "failed",
        "params": plan.params,
        "results": {},
        "files": {},
        "preview": None,
        "error": {"type": etype, "message": message, "field": None},
        "seconds": 0.0,
        "attempts": 1,
        "worker": worker,
    }


class LocalPool:
    """`workers` headless bridges writing under `root` (the bridges' output folder)."""

    backend = "local"

    def __init__(
        self, root: Path, workers: int, timeout_s: float, on_attempt: OnAttempt | None = None
    ) -> None:
        self.settings = pool_settings(root, timeout_s)
        self.bridges = [WorkerBridge(self.settings) for _ in range(max(1, workers))]
        self.on_attempt = on_attempt

    @property
    def workers(self) -> int:
        return len(self.bridges)

    @property
    def root(self) -> Path:
        """The bridges' output folder: a batch folder must lie inside it."""
        return self.settings.out_dir

    def run(self, plans: Sequence[Plan], on_record: OnRecord, stop: threading.Event) -> None:
        """Run plans on the bridges (started on their first variant); on_record is called in
        this thread, in the order variants finish. Raises KeyboardInterrupt after a Ctrl-C,
        once the variants in flight are recorded."""
        todo: queue.SimpleQueue[Plan] = queue.SimpleQueue()
        for p in plans:
            todo.put(p)
        done: queue.SimpleQueue[dict[str, Any] | None] = queue.SimpleQueue()

        def work(k: int) -> None:
            bridge, name = self.bridges[k], f"local-{k}"
            while not stop.is_set():
                try:
                    plan = todo.get_nowait()
                except queue.Empty:
                    break
                try:
                    rec = run_with_retry(bridge, self.settings, plan, name, self.on_attempt)
                except Exception as exc:  # a bug here must not stop the other variants
                    log.exception("variant %s", plan.name)
                    rec = failed_record(plan, protocol.INTERNAL, repr(exc), name)
                if not (bridge.killed and rec["status"] != "ok"):
                    done.put(rec)
            done.put(None)

        threads = [
            threading.Thread(target=work, args=(k,), name=f"batch-{k}", daemon=True)
            for k in range(min(self.workers, len(plans)))
        ]
        for t in threads:
            t.start()
        live, interrupts = len(threads), 0
        while live:
            try:
                try:
                    item = done.get(timeout=0.2)
                except queue.Empty:
                    continue
                if item is None:
                    live -= 1
                else:
                    on_record(item, {})
            except KeyboardInterrupt:
                interrupts += 1
                stop.set()
                if interrupts > 1:
                    for b in self.bridges:
                        b.kill()
                    break
        for t in threads:
            t.join(timeout=30)
        if interrupts:
            raise KeyboardInterrupt

    def close(self) -> None:
        """Stop every Blender (a graceful shutdown; a killed one is just reaped) and remove
        their scene journals: a batch's scenes are its files, and a journal left in a server's
        output folder could be taken for a session to restore."""
        for b in self.bridges:
            try:
                b.stop()
            except Exception:  # stopping the others matters more
                log.exception("stopping a bridge")
            if b.process is not None:
                j = b.process.journal
                for p in j.parent.glob(f"{j.stem}*"):
                    p.unlink(missing_ok=True)
