"""recipes/aside.py: a job runs beside the caller (or inline) with the same result, errors
reach the caller, and a forked child gets a worker of its own."""

from __future__ import annotations

import multiprocessing
import os
import sys
import threading

import pytest

from recipes import aside


def test_a_job_beside_gives_what_it_gives_inline_and_raises_where_it_raised() -> None:
    names: list[str] = []

    def job() -> int:
        names.append(threading.current_thread().name)
        return 41 + 1

    assert aside.soon(job)() == aside.soon(job, aside=False)() == 42
    if aside.cores() >= 2:
        assert names[0].startswith("bp-aside") and names[1] == threading.current_thread().name

    def fails() -> None:
        raise ValueError("from the job")

    for beside in (True, False):
        result = aside.soon(fails, aside=beside)
        with pytest.raises(ValueError, match="from the job"):
            result()


def test_a_job_the_worker_hands_on_runs_inline_instead_of_waiting_for_itself() -> None:
    assert aside.soon(lambda: aside.soon(lambda: 7)())() == 7


def _child(out: multiprocessing.queues.Queue) -> None:  # type: ignore[name-defined]
    out.put(aside.soon(lambda: os.getpid())())


@pytest.mark.skipif(sys.platform == "win32", reason="no fork")
@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # forking with threads: on purpose
def test_a_forked_child_gets_a_worker_of_its_own() -> None:
    aside.soon(lambda: None)()  # the parent's worker exists now
    ctx = multiprocessing.get_context("fork")
    out = ctx.Queue()
    child = ctx.Process(target=_child, args=(out,))
    child.start()
    child.join(60)
    hung = child.is_alive()
    if hung:
        child.kill()
    assert not hung, "the child's job waited on the parent's (absent) worker thread"
    assert out.get(timeout=5) == child.pid
