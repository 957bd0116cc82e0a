"""Seeded growth runs are the same, bit for bit, as with the plain code they replaced.

The edge table after a split or flip round is updated (growth_surface._update_edges), not
rebuilt, and the forces gather coordinate columns instead of (n, 3) rows. Here the plain
versions (a rebuild by meshops.edge_topology, rest lengths looked up by key; forces with
row gathers, np.einsum and np.linalg.norm) are patched in and whole seeded runs compared:
vertices, faces, weights and every stat equal. The digests pin the runs as the code gave
them before the change (this platform's numpy; recomputed by the same script if numpy's
arithmetic order ever changes).
"""

from __future__ import annotations

import hashlib
import json
import sys
from typing import Any

import numpy as np
import pytest
from scipy.spatial import Delaunay

import recipes.growth_curve as gc
import recipes.growth_forces as gf
import recipes.growth_surface as gs
from recipes.meshops import edge_topology


def _rebuild_edges(E, FE, F, n, keep, new_keys, rest, new_rest, changed):
    n64 = np.int64(n)
    keys = np.concatenate([E[keep, 0] * n64 + E[keep, 1], new_keys])
    vals = np.concatenate([rest[keep], new_rest])
    E2, FE2, count2 = edge_topology(F, n)
    o = np.argsort(keys, kind="stable")
    pos = np.searchsorted(keys[o], E2[:, 0] * n64 + E2[:, 1])
    return E2, FE2, count2, vals[o][pos]


def _spring_rows(X, E, rest, k):
    d = X[E[:, 1]] - X[E[:, 0]]
    ln = np.sqrt(np.einsum("ij,ij->i", d, d))
    f = d * (k * (ln - rest) / np.maximum(ln, 1e-300))[:, None]
    n = len(X)
    out = np.empty_like(X)
    for c in range(3):
        out[:, c] = np.bincount(E[:, 0], f[:, c], n) - np.bincount(E[:, 1], f[:, c], n)
    return out


def _repulsion_rows(X, pairs, R, k):
    n = len(X)
    out = np.zeros_like(X)
    if len(pairs) == 0 or k == 0:
        return out
    d = X[pairs[:, 1]] - X[pairs[:, 0]]
    ln = np.linalg.norm(d, axis=1)
    near = (ln < R) & (ln > 1e-300)
    if not near.any():
        return out
    p, d, ln = pairs[near], d[near], ln[near]
    f = d * (k * (R - ln) / ln)[:, None]
    for c in range(3):
        out[:, c] = np.bincount(p[:, 1], f[:, c], n) - np.bincount(p[:, 0], f[:, c], n)
    return out


def _lengths_rows(X, E):
    d = X[E[:, 1]] - X[E[:, 0]]
    return np.sqrt(np.einsum("ij,ij->i", d, d))


def _grid(n: int = 24, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float)), -1)
    g = g.reshape(-1, 2) + rng.uniform(-0.2, 0.2, (n * n, 2))
    tri = Delaunay(g).simplices
    a, b, c = g[tri[:, 0]], g[tri[:, 1]], g[tri[:, 2]]
    cw = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0] < 0
    tri[cw] = tri[cw][:, [0, 2, 1]]
    return np.c_[g, np.zeros(len(g))], tri


def _circle(n: int = 60) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    rng = np.random.default_rng(0)
    return np.c_[np.cos(t), np.sin(t)] * (1 + 0.01 * rng.standard_normal((n, 1)))


def _digest(*arrays: np.ndarray, stats: dict[str, Any]) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(json.dumps(stats, sort_keys=True, default=float).encode())
    return h.hexdigest()[:16]


# The first two were pinned with a stats key that leaked out of the loop ("_flipped", an
# internal flag left set when the last iteration's post-split flips flipped); these are the
# same runs of that older code with the key left out, and the loop no longer leaks it.
SURFACE_RUNS: list[tuple[dict[str, Any], str]] = [
    ({"iterations": 25, "noise": 0.1}, "fce63bca7ef64185"),
    ({"iterations": 20, "noise": 0.3, "seed": 3, "smoothing": 0.3}, "fcf33b9f510ff0b2"),
    ({"iterations": 15, "split": False}, "c75857dac203abd1"),
]
CURVE_RUNS: list[tuple[dict[str, Any], str]] = [
    ({"iterations": 120}, "b85cd77b1c389a5c"),
    ({"iterations": 80, "noise": 0.5, "seed": 2}, "2a7eea609a126453"),
]


def _surface(kw: dict[str, Any]) -> str:
    V, F = _grid()
    r = gs.grow_surface(V, F, **kw)
    return _digest(r.mesh.vertices, r.mesh.corner_verts, r.weights, stats=r.stats)


def _curve(kw: dict[str, Any]) -> str:
    r = gc.grow_curve(_circle(), **kw)
    return _digest(r.points, r.weights, r.source_index, stats=r.stats)


def _plain(mp: pytest.MonkeyPatch) -> None:
    mp.setattr(gs, "_update_edges", _rebuild_edges)
    for mod in (gs, gc):
        mp.setattr(mod, "_spring_forces", _spring_rows)
        mp.setattr(mod, "_repulsion_forces", _repulsion_rows)
    mp.setattr(gf, "_lengths", _lengths_rows)


@pytest.mark.parametrize(("kw", "want"), SURFACE_RUNS)
def test_surface_runs_equal_the_plain_code(
    kw: dict[str, Any], want: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    fast = _surface(kw)
    with monkeypatch.context() as mp:
        _plain(mp)
        plain = _surface(kw)
    assert fast == plain
    _pinned(plain, want)


def _pinned(digest: str, want: str) -> None:
    """The digests were pinned on Linux: glibc's libm. Windows' (the Universal CRT) gives
    other last bits in the same runs (checked under wine: fast == plain there too)."""
    if sys.platform != "win32":
        assert digest == want


@pytest.mark.parametrize(("kw", "want"), CURVE_RUNS)
def test_curve_runs_equal_the_plain_code(
    kw: dict[str, Any], want: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    fast = _curve(kw)
    with monkeypatch.context() as mp:
        _plain(mp)
        plain = _curve(kw)
    assert fast == plain
    _pinned(plain, want)
