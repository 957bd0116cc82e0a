"""OpenBLAS on one thread for a while: :func:`one_thread`.

OpenBLAS' worker threads do not sleep when a call ends: they spin (sched_yield in a loop) for
about 2^28 cycles, ~0.1 s, waiting for the next call. A small product that OpenBLAS still
splits over threads (growth's noise: (n, 3) @ (3, 12) and (n, 12) @ (12, 3)) therefore leaves
a thread spinning on the other core for the rest of the iteration, where the pair kernel's
walk and the noise worker want it: with 2 cores, 29 % of a growth run's CPU samples were
OpenBLAS' spin loop (`perf record`, benchmarks/RESULTS.md, issue 14). Such products gain
nothing from threads; on one thread no worker is woken, so none spins.

The result does not change: each element of a product is one kernel's dot product whatever
the thread count (OpenBLAS splits the rows and columns among threads, not the sum;
tests/core/test_growth_same.py pins growth's digests through this).

The libraries are found in /proc/self/maps (Linux); elsewhere, or for a BLAS other than
OpenBLAS, :func:`one_thread` changes nothing.
"""

from __future__ import annotations

import ctypes
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

#: set / get symbol names: scipy-openblas (numpy 2 wheels), then OpenBLAS' own (numpy 1.26
#: in Blender 5.0), 64-bit integer builds first
_NAMES = [
    ("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
    ("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"),
    ("openblas_set_num_threads64_", "openblas_get_num_threads64_"),
    ("openblas_set_num_threads", "openblas_get_num_threads"),
]

_found: list[tuple[Any, Any]] | None = None
_lock = threading.Lock()
_depth = [0]
_saved: list[int] = []


def _libraries() -> list[tuple[Any, Any]]:
    """(set, get) of each OpenBLAS loaded in this process (once; libraries loaded later are
    not seen)."""
    global _found
    if _found is None:
        _found = []
        try:
            with open("/proc/self/maps") as f:
                paths = sorted(
                    {
                        line.split(maxsplit=5)[5].strip()
                        for line in f
                        if "openblas" in line.lower() and len(line.split(maxsplit=5)) == 6
                    }
                )
        except OSError:
            paths = []
        for path in paths:
            try:
                lib = ctypes.CDLL(path)
            except OSError:
                continue
            for set_name, get_name in _NAMES:
                setter, getter = getattr(lib, set_name, None), getattr(lib, get_name, None)
                if setter is not None and getter is not None:
                    setter.argtypes, setter.restype = [ctypes.c_int], None
                    getter.argtypes, getter.restype = [], ctypes.c_int
                    _found.append((setter, getter))
                    break
    return _found


@contextmanager
def one_thread() -> Iterator[None]:
    """Every loaded OpenBLAS on one thread inside the block, then as before. Nested and
    concurrent blocks share one switch: the count is restored when the last one ends."""
    libs = _libraries()
    if not libs:
        yield
        return
    with _lock:
        if _depth[0] == 0:
            _saved[:] = [get() for _, get in libs]
            for setter, _ in libs:
                setter(1)
        _depth[0] += 1
    try:
        yield
    finally:
        with _lock:
            _depth[0] -= 1
            if _depth[0] == 0:
                for (setter, _), n in zip(libs, _saved, strict=True):
                    setter(n)
