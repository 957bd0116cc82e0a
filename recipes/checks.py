"""Input checks shared by every recipe: each raises InvalidInput naming the field and limit."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import InvalidInput, LimitExceeded

#: Default cap on the vertices one result may hold (configurable per call by the bridge).
DEFAULT_MAX_VERTICES = 5_000_000

#: Largest coordinate magnitude a curve accepts: far beyond any scene (Blender keeps float32
#: coordinates, which lose all useful precision long before), and low enough that squared
#: lengths and the fourth powers of chord lengths in the tangent stencil stay finite in
#: float64 (1e12 ** 4 = 1e48), where 1e300 overflows to inf and NaN.
MAX_COORDINATE = 1e12


def points(
    value: Any, field: str, min_count: int = 1, dims: int = 3, max_abs: float | None = None
) -> np.ndarray:
    """value as a finite float64 array (n, dims) with n >= min_count (and every coordinate
    at most max_abs in magnitude, when given)."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(field, f"must be a list of {dims}D points ({exc})") from None
    if arr.ndim != 2 or arr.shape[1] != dims:
        raise InvalidInput(field, f"must be a list of {dims}D points, got shape {arr.shape}")
    if len(arr) < min_count:
        raise InvalidInput(field, f"needs at least {min_count} points, got {len(arr)}")
    i = first_nonfinite_row(arr)
    if i is not None:
        raise InvalidInput(f"{field}[{i}]", "coordinates must be finite numbers")
    if max_abs is not None:
        i = first_row_beyond(arr, max_abs)
        if i is not None:
            raise InvalidInput(
                f"{field}[{i}]",
                f"coordinates must be below {max_abs:g} in magnitude, got "
                f"{float(np.abs(arr[i]).max()):g}",
            )
    return arr


# The two row rules below pass over the whole array once (20,000 rows of 3 in ~0.02 ms,
# where reducing each row first took ~1 ms) and look for the row that breaks the rule only
# when one does.


def first_nonfinite_row(rows: np.ndarray) -> int | None:
    """The first row of rows (n, k), or element of a 1-D rows, holding a NaN or an
    infinity; None when all are finite."""
    if np.isfinite(rows).all():
        return None
    bad = ~np.isfinite(rows) if rows.ndim == 1 else ~np.isfinite(rows).all(axis=1)
    return int(np.argmax(bad))


def first_row_beyond(rows: np.ndarray, max_abs: float) -> int | None:
    """The first row of finite rows (n, k), or element of a 1-D rows, with a value above
    max_abs in magnitude; None when there is none."""
    if not rows.size or np.abs(rows).max() <= max_abs:
        return None
    big = np.abs(rows) > max_abs
    return int(np.argmax(big if rows.ndim == 1 else big.any(axis=1)))


def number(
    value: Any,
    field: str,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
) -> float:
    """value as a finite float within [lo, hi] (open ends where asked)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidInput(field, f"must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise InvalidInput(field, f"must be finite, got {x}")
    if lo is not None and (x < lo or (lo_open and x == lo)):
        raise InvalidInput(field, f"must be {'>' if lo_open else '>='} {lo:g}, got {x:g}")
    if hi is not None and (x > hi or (hi_open and x == hi)):
        raise InvalidInput(field, f"must be {'<' if hi_open else '<='} {hi:g}, got {x:g}")
    return x


def integer(value: Any, field: str, lo: int | None = None, hi: int | None = None) -> int:
    """value as an int within [lo, hi]."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise InvalidInput(field, f"must be an integer, got {value!r}")
    x = int(value)
    if (lo is not None and x < lo) or (hi is not None and x > hi):
        raise InvalidInput(field, f"must be in {lo}..{hi}, got {x}")
    return x


def positive_array(value: Any, field: str, n: int) -> np.ndarray:
    """value as n finite values > 0 (a scalar is broadcast)."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise InvalidInput(field, f"needs {n} values (one per point), got {arr.size}")
    bad = ~(np.isfinite(arr) & (arr > 0))
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidInput(f"{field}[{i}]", f"must be a finite number > 0, got {arr[i]:g}")
    return arr


def vertex_cap(count: int, cap: int | None, field: str = "result") -> None:
    """Refuse a result of count vertices over cap, before anything large is allocated."""
    cap = DEFAULT_MAX_VERTICES if cap is None else cap
    if count > cap:
        raise LimitExceeded(field, f"would create {count:,} vertices, over the cap of {cap:,}")
