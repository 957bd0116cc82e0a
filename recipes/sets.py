"""Sorted unique values without numpy's hash path.

numpy 2.x answers a plain `np.unique(a)` on integers through a hash table that is ~70x slower
than sorting on this project's machine (5.1 M int64 keys: 7.2 s against 0.10 s for sort +
neighbour compare; benchmarks/RESULTS.md, mesh statistics). With return_inverse or
return_counts numpy sorts anyway, so those calls stay as they are.
"""

from __future__ import annotations

import numpy as np


def unique(a: np.ndarray) -> np.ndarray:
    """The sorted distinct values of a (flattened), as np.unique(a) returns them."""
    s = np.sort(np.asarray(a).ravel())
    if len(s) == 0:
        return s
    keep = np.empty(len(s), dtype=bool)
    keep[0] = True
    np.not_equal(s[1:], s[:-1], out=keep[1:])
    return s[keep]
