"""recipes.blas_threads: OpenBLAS on one thread inside the block, as before after it, and the
same product bits either way."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from recipes import blas_threads


def _counts() -> list[int]:
    return [get() for _, get in blas_threads._libraries()]


def test_numpys_openblas_is_found_and_set_to_one_thread_inside_the_block() -> None:
    np.ones((64, 3)) @ np.ones((3, 12))  # numpy's BLAS is loaded by now
    if not blas_threads._libraries():
        pytest.skip("no OpenBLAS loaded in this process (another BLAS: nothing to switch)")
    before = _counts()
    with blas_threads.one_thread():
        assert _counts() == [1] * len(before)
        with blas_threads.one_thread():  # nested: still one, and not restored early
            assert _counts() == [1] * len(before)
        assert _counts() == [1] * len(before)
    assert _counts() == before


def test_the_product_is_the_same_on_one_thread() -> None:
    rng = np.random.default_rng(5)
    x, k = rng.normal(size=(60_000, 3)), rng.normal(size=(3, 12))
    s = np.sin(x @ k)
    a, b = x @ k, s @ k.T
    with blas_threads.one_thread():
        assert np.array_equal(x @ k, a)
        assert np.array_equal(s @ k.T, b)


def test_concurrent_blocks_restore_the_count_when_the_last_ends() -> None:
    if not blas_threads._libraries():
        pytest.skip("no OpenBLAS loaded in this process")
    before = _counts()
    inside, release = threading.Event(), threading.Event()

    def hold() -> None:
        with blas_threads.one_thread():
            inside.set()
            release.wait(10)

    t = threading.Thread(target=hold)
    t.start()
    assert inside.wait(10)
    with blas_threads.one_thread():
        pass
    assert _counts() == [1] * len(before)  # the other block still holds it
    release.set()
    t.join(10)
    assert _counts() == before
