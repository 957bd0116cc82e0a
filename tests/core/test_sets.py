"""recipes.sets.unique equals np.unique (the values it replaces on hot paths)."""

from __future__ import annotations

import numpy as np
import pytest

from recipes.sets import unique


@pytest.mark.parametrize("n", [0, 1, 2, 1000, 100_000])
def test_unique_equals_numpys(n) -> None:
    rng = np.random.default_rng(n)
    a = rng.integers(-50, 50 + n, size=(n, 2))
    got, want = unique(a), np.unique(a)
    assert got.dtype == want.dtype and np.array_equal(got, want)


def test_unique_of_floats_keeps_each_value_once() -> None:
    a = np.array([3.0, -0.0, 0.0, 1.5, 3.0, -2.0])
    assert unique(a).tolist() == np.unique(a).tolist() == [-2.0, 0.0, 1.5, 3.0]
