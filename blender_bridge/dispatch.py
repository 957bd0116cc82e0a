"""The dispatch table every host shares: operations by name, run atomically on the main thread.

A host (headless loop, GUI timer) hands each authenticated request frame to `handle`, on
Blender's main thread, and sends back what it returns. `handle` never raises: every failure
becomes an error value {type, message, field}, and a failed mutating operation removes every
datablock it created, so the scene is as it was.

Operations live in `blender_bridge/ops/`, one module per concern, each registering functions
with `@operation`; `load_operations` imports the whole folder (the table is discovered, not
maintained by hand).
"""

from __future__ import annotations

import importlib
import logging
import os
import pkgutil
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import bpy
from pydantic import BaseModel, ValidationError

from recipes import __version__, checks
from recipes.errors import InvalidInput, ToolError

from . import protocol
from .channel import Channel
from .contracts.arrays import join_attachments
from .contracts.base import describe_validation_error

log = logging.getLogger(__name__)


def not_found(name: str, field: str = "name") -> ToolError:
    return ToolError(field, f"no object named {name!r} in the scene", protocol.NOT_FOUND)


@dataclass
class Settings:
    """Per-host settings every operation may read."""

    out_dir: Path = field(default_factory=lambda: Path("out").resolve())
    #: Further folders files may be read from (BP_IMPORT_DIR, os.pathsep-separated).
    import_dirs: list[Path] = field(default_factory=lambda: import_dirs_from_env())
    max_vertices: int = 5_000_000
    version: str = field(default_factory=lambda: __version__)
    allow_code: bool = False  # execute_code runs arbitrary Python: only with --allow-code


def import_dirs_from_env() -> list[Path]:
    """BP_IMPORT_DIR: folders (os.pathsep-separated) a tool may read input files from."""
    raw = os.environ.get("BP_IMPORT_DIR", "")
    return [Path(p).expanduser().resolve() for p in raw.split(os.pathsep) if p.strip()]


#: Seconds between two progress frames at most once the first is sent: an operation may
#: report every iteration, the client needs a few updates a second.
PROGRESS_INTERVAL = 0.25


@dataclass
class Request:
    """What an operation receives: arguments, attachments, settings, a reply area, and the
    channel to its client (progress out, cancellation in)."""

    op: str
    args: dict[str, Any]
    attachments: dict[str, Any]
    settings: Settings
    out_attachments: dict[str, Any] = field(default_factory=dict)
    channel: Channel = field(default_factory=Channel)
    #: The arguments validated by the operation's contract (None for an operation without one).
    params: Any = None
    _last_progress: float = -1.0
    _stoppable: bool = True

    def recipe(self) -> dict[str, Any]:
        """How an object this request creates was made: tool, arguments, project version.

        Arguments are the validated contract's, in JSON form; an array larger than a few
        rows is kept once under the output directory and recorded by reference (file, shape,
        digest), so the recipe stays small and edit_object re-runs it exactly."""
        args = self.args
        if isinstance(self.params, BaseModel):
            args = self.params.model_dump(mode="json", context={"store": self.settings.out_dir})
        return {"tool": self.op, "args": args, "version": self.settings.version}

    @property
    def vertex_cap(self) -> int:
        """The call's vertex cap: its max_vertices argument, never above the host's setting."""
        asked = getattr(self.params, "max_vertices", None)
        if asked is None and self.params is None:
            asked = self.args.get("max_vertices")
        if asked is None:
            return self.settings.max_vertices
        return checks.integer(asked, "max_vertices", 1, self.settings.max_vertices)

    @property
    def roots(self) -> list[Path]:
        """Folders a file argument may name: the output directory, then the import ones."""
        return [self.settings.out_dir, *self.settings.import_dirs]

    def validate(self, model: type[BaseModel], args: dict[str, Any], prefix: str = "") -> Any:
        """args validated by a contract (files under `roots` read), or InvalidInput naming the
        first bad field (prefixed, e.g. "changes.")."""
        try:
            return model.model_validate(args, context={"roots": self.roots})
        except ValidationError as exc:
            message, fname = describe_validation_error(exc, prefix)
            raise InvalidInput(fname or "args", message) from None

    def report(
        self,
        done: float,
        total: float | None = None,
        message: str | None = None,
        stoppable: bool = True,
    ) -> None:
        """Send done of total steps to the client, at most every PROGRESS_INTERVAL s (the last
        step, and a change of `stoppable`, always go out). stoppable=False announces work that
        no cancel check reaches until it ends (a render). Any thread may call it."""
        now = time.monotonic()
        last = total is not None and done >= total
        if last or stoppable != self._stoppable or now - self._last_progress >= PROGRESS_INTERVAL:
            self._last_progress = now
            self._stoppable = stoppable
            self.channel.send(
                {"done": float(done), "total": total, "message": message, "stoppable": stoppable}
            )

    def progress(self, done: float, total: float | None = None, message: str | None = None) -> None:
        """`report`, then `check_cancelled`: a long operation calls this every iteration."""
        self.report(done, total, message)
        self.check_cancelled()

    def check_cancelled(self) -> None:
        """Raise ToolError("cancelled") if the client cancelled this request (or went away)."""
        if threading.current_thread() is threading.main_thread():
            self.channel.poll()
        if self.channel.cancel.is_set():
            raise ToolError(None, f"{self.op} stopped: {self.channel.cancel.reason}; nothing "
                "was changed", protocol.CANCELLED)  # fmt: skip


@dataclass
class Operation:
    name: str
    func: Callable[[Request], dict[str, Any]]
    mutating: bool
    doc: str
    #: The argument contract every request is validated by before the operation runs.
    args: type[BaseModel] | None = None
    #: Whether running the same request on the same scene makes the same change (seeded, no
    #: outside state): the headless journal logs such calls (change_log.py) and takes a full
    #: checkpoint after the others (a file import, open_scene, execute_code).
    replayable: bool = True


REGISTRY: dict[str, Operation] = {}


def operation(
    name: str,
    mutating: bool = False,
    args: type[BaseModel] | None = None,
    replayable: bool = True,
) -> Callable[[Callable[[Request], dict[str, Any]]], Callable[[Request], dict[str, Any]]]:
    """Register an operation. Mutating ones run inside a rollback transaction; with `args`
    (its contract) each request is validated first and the operation reads `req.params`.
    replayable=False: the operation reads outside state (Operation.replayable)."""

    def deco(func: Callable[[Request], dict[str, Any]]) -> Callable[[Request], dict[str, Any]]:
        if name in REGISTRY:
            raise RuntimeError(f"operation {name!r} registered twice")
        REGISTRY[name] = Operation(
            name, func, mutating, (func.__doc__ or "").strip(), args, replayable
        )
        return func

    return deco


def load_operations() -> dict[str, Operation]:
    """Import every module of blender_bridge.ops so that each registers its operations."""
    from . import ops

    for info in pkgutil.iter_modules(ops.__path__):
        importlib.import_module(f"{ops.__name__}.{info.name}")
    return REGISTRY


# Datablock collections a tool may add to; a rollback removes whatever is new in them.
_TRACKED = (
    "objects",
    "meshes",
    "materials",
    "curves",
    "hair_curves",
    "pointclouds",
    "images",
    "node_groups",
    "collections",
    "cameras",
    "lights",
    "worlds",
    "textures",
)


class Transaction:
    """Remembers which datablocks existed; `rollback` removes every one added since."""

    def __init__(self) -> None:
        self.before = {
            kind: {id(b) for b in getattr(bpy.data, kind)}
            for kind in _TRACKED
            if hasattr(bpy.data, kind)
        }
        self.before_scenes = {s.name for s in bpy.data.scenes}

    def rollback(self) -> int:
        removed = 0
        for kind, ids in self.before.items():
            coll = getattr(bpy.data, kind)
            for block in [b for b in coll if id(b) not in ids]:
                try:
                    coll.remove(block)
                    removed += 1
                except (ReferenceError, RuntimeError):  # already gone with its owner
                    pass
        for scene in [s for s in bpy.data.scenes if s.name not in self.before_scenes]:
            bpy.data.scenes.remove(scene)
            removed += 1
        return removed


def handle(
    header: dict[str, Any],
    attachments: dict[str, Any],
    settings: Settings,
    after_mutation: Callable[[str], None] | None = None,
    channel: Channel | None = None,
    on_change: Callable[[Operation, Request, float], None] | None = None,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Run one request; return (reply header, reply attachments). Never raises.

    after_mutation: a host's hook, called with the operation's name after a mutating
    operation succeeded (the GUI host pushes one undo step per tool call with it).
    on_change: the same moment, with the operation, the request (its validated arguments)
    and its seconds: the headless host's journal logs the change with it.
    channel: the host's way to send this request's progress frames and to hear its cancel
    frame; a request cancelled before it starts is not run.
    """
    rid = header.get("id")
    name = header.get("op")
    op = REGISTRY.get(name) if isinstance(name, str) else None
    if op is None:
        known = ", ".join(sorted(REGISTRY))
        return protocol.error_header(
            rid, protocol.UNKNOWN_OP, f"unknown operation {name!r}; known: {known}", "op"
        ), {}
    assert isinstance(name, str)  # op is not None only for a registered (string) name
    args = header.get("args") or {}
    if not isinstance(args, dict):
        return protocol.error_header(
            rid, protocol.INVALID_INPUT, "args must be an object", "args"
        ), {}
    req = Request(
        op=name, args=args, attachments=attachments, settings=settings,
        channel=channel if channel is not None else Channel(),
    )  # fmt: skip
    txn = Transaction() if op.mutating else None
    t0 = time.perf_counter()
    try:
        req.check_cancelled()
        prepare(req, op)
        result = op.func(req)
    except Exception as exc:
        if txn is not None:
            txn.rollback()
        return _error_reply(rid, name, exc), {}
    result = dict(result or {})
    result.setdefault("elapsed_ms", round((time.perf_counter() - t0) * 1e3, 3))
    if op.mutating:
        # The change is made and stays: a failed hook must not fail the call.
        if after_mutation is not None:
            try:
                after_mutation(name)
            except Exception:
                log.exception("after_mutation hook failed for %s", name)
        if on_change is not None:
            try:
                on_change(op, req, time.perf_counter() - t0)
            except Exception:
                log.exception("on_change hook failed for %s", name)
    return {"id": rid, "ok": True, "result": result}, req.out_attachments


def prepare(req: Request, op: Operation) -> None:
    """Validate a request by its operation's contract: arrays sent as attachments back in
    place, files read, every rule checked before any work (InvalidInput otherwise)."""
    if op.args is None:
        return
    try:
        args = join_attachments(req.args, req.attachments)
    except KeyError as exc:
        raise InvalidInput(
            "args", f"names attachment {exc} that the request does not carry"
        ) from None
    req.params = req.validate(op.args, args)


def _error_reply(rid: Any, name: str, exc: Exception) -> dict[str, Any]:
    """The error value of an operation's failure: a ToolError as it says (field, message,
    type); what bpy raises, by its type, as Blender's refusal: RuntimeError (an operator or
    RNA call that failed) and ReferenceError (a datablock used after removal) — our own code
    raises ToolError, never these; anything else is our bug: internal_error, logged."""
    if isinstance(exc, ToolError):
        return protocol.error_header(rid, exc.etype, exc.message, exc.field)
    if isinstance(exc, (RuntimeError, ReferenceError)):
        log.warning("operation %s: Blender refused: %s", name, exc)
        return protocol.error_header(rid, protocol.BLENDER_ERROR, f"Blender refused: {exc}")
    log.error("operation %s failed:\n%s", name, traceback.format_exc())
    return protocol.error_header(rid, protocol.INTERNAL, f"{type(exc).__name__}: {exc}")
