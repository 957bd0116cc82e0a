"""Work aside: one worker thread that runs a job beside the caller's, for a second core.

The compiled kernels (recipes/native) and numpy's large ufuncs let go of the GIL, so a job
handed here runs at the same time as the caller's next one: growth's noise beside its pair
search (growth_forces), mesh_stats' positions and geometry beside its topology (measure).
The job is the same function on the same arrays either way, so the result is the same bits
whether it ran aside or inline; only the wall time differs.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

T = TypeVar("T")

_pool: list[ThreadPoolExecutor] = []
_lock = threading.Lock()
_WORKER_NAME = "bp-aside"


def _forget_after_fork() -> None:
    """In a forked child: the parent's worker thread does not exist here, and work handed to
    its pool would wait forever; the next job makes the child's own (and the lock is new,
    in case a parent thread held it at the fork)."""
    global _lock
    _lock = threading.Lock()
    _pool.clear()


if hasattr(os, "register_at_fork"):  # POSIX
    os.register_at_fork(after_in_child=_forget_after_fork)


def cores() -> int:
    """The CPUs this process may run on (its affinity; the machine's count where unknown)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def soon(job: Callable[[], T], aside: bool = True) -> Callable[[], T]:
    """job(), begun now; the returned call waits for it and gives its result (or raises its
    exception). It runs on the worker thread when aside, the process has two cores or more,
    and the caller is not the worker itself (a job waiting on the worker from the worker
    would wait forever); else at once, in the caller. The caller must not change what the
    job reads until it has called the result."""
    if not aside or cores() < 2 or threading.current_thread().name.startswith(_WORKER_NAME):
        try:
            out = job()
        except BaseException as e:
            error = e

            def fail() -> T:
                raise error

            return fail
        return lambda: out
    return _worker().submit(job).result


def _worker() -> ThreadPoolExecutor:
    """The one worker thread of this process (made on first use, kept)."""
    with _lock:
        if not _pool:
            _pool.append(ThreadPoolExecutor(1, thread_name_prefix=_WORKER_NAME))
        return _pool[0]
