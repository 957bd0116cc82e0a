"""polyline_self_intersections by the compiled kernel (recipes/native/src/intersect.c: box
sweep, float-filtered orientations, the uncertain pairs decided in Python) equals the numpy
path (BP_NATIVE=0: candidate pairs from a cKDTree, every pair decided exactly), pair for pair
and in order, on random, collinear, repeated-point and wavy polylines, open and closed."""

from __future__ import annotations

import numpy as np
import pytest

from recipes import intersect, native


@pytest.fixture(scope="module", autouse=True)
def kernels() -> None:
    if native.function("bp_polyline_crossings", native.I64) is None:
        pytest.skip("kernel library not built")


def _polylines() -> list[np.ndarray]:
    rng = np.random.default_rng(1)
    out = []
    for trial in range(150):
        n = int(rng.integers(2, 60))
        kind = trial % 5
        if kind == 0:
            P = rng.uniform(0, 10, (n, 2))
        elif kind == 1:  # a coarse lattice: collinear triples, repeated points, overlaps
            P = rng.integers(0, 4, (n, 2)).astype(float)
        elif kind == 2:  # all on one line: every pair collinear
            P = np.c_[rng.integers(0, 5, n), np.zeros(n)].astype(float)
        elif kind == 3:  # a wavy loop
            t = np.sort(rng.uniform(0, 2 * np.pi, n))
            P = np.c_[np.cos(t), np.sin(t)] * (1 + 0.3 * rng.standard_normal((n, 1)))
        else:  # points repeated at random places
            P = rng.uniform(0, 1, (n, 2))
            P[rng.integers(0, n, n // 3)] = P[0]
        out.append(P)
    return out


def test_the_kernel_gives_the_numpy_paths_pairs_in_the_same_order(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    found = 0
    for P in _polylines():
        for closed in (True, False):
            got = intersect.polyline_self_intersections(P, closed)
            with monkeypatch.context() as mp:
                mp.setenv("BP_NATIVE", "0")
                assert intersect._native_crossings(P, closed) is None
                want = intersect.polyline_self_intersections(P, closed)
            assert got.dtype == np.int64 and got.shape[1:] == (2,)
            assert np.array_equal(got, want), (P.tolist(), closed)
            found += len(got)
    assert found > 10_000  # the cases do cross, fold and touch


def test_pairs_come_in_lexicographic_order_with_i_below_j() -> None:
    P = np.random.default_rng(5).uniform(0, 10, (40, 2))
    got = intersect.polyline_self_intersections(P)
    assert len(got) > 10 and (got[:, 0] < got[:, 1]).all()
    assert np.array_equal(got, got[np.lexsort((got[:, 1], got[:, 0]))])


def test_a_kernel_answer_that_outgrows_its_first_room_is_asked_again() -> None:
    zigzag = np.c_[np.arange(400) % 2, np.arange(400) * 1e-3].astype(float)  # many crossings
    sure, unsure = intersect._native_crossings(zigzag, True) or (None, None)
    assert sure is not None and len(sure) + len(unsure) > 64
