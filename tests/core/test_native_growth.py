"""The growth kernels (recipes/native/src/growth.c) against the numpy code they mirror.

Whole seeded runs of grow_surface and grow_curve (splits, flips, the max_vertices cap,
rebuild_every > 1, weights, boundary stiffness, 2D / 3D / free curves) come out the same to
the bit with the kernels and with BP_NATIVE=0; so does each kernel against its numpy
function on the same inputs (the repulsion pairs in query_pairs' own order, the forces, the
motion rules, a split round and a flip round with their edge table upkeep). The numpy path
stays selectable: BP_NATIVE=0, a library without the kernels, or none at all.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.spatial import Delaunay, cKDTree

import recipes.growth_curve as gc
import recipes.growth_forces as gf
import recipes.growth_surface as gs
from recipes import native
from recipes.meshops import edge_topology

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.skipif(
    native.function("bp_growth_pairs", native.I64) is None,
    reason="the kernel library is not built (python -m recipes.native)",
)


@contextmanager
def numpy_path() -> Iterator[None]:
    """The kernels switched off (recipes.native reads BP_NATIVE on every call)."""
    old = os.environ.get("BP_NATIVE")
    os.environ["BP_NATIVE"] = "0"
    try:
        assert native.lib() is None
        yield
    finally:
        if old is None:
            del os.environ["BP_NATIVE"]
        else:
            os.environ["BP_NATIVE"] = old


def both(fn: Callable[[], Any]) -> tuple[Any, Any]:
    """(kernel result, numpy result) of fn()."""
    fast = fn()
    with numpy_path():
        plain = fn()
    return fast, plain


def _grid(n: int = 20, seed: int = 0, z: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float)), -1)
    g = g.reshape(-1, 2) + rng.uniform(-0.2, 0.2, (n * n, 2))
    tri = Delaunay(g).simplices
    a, b, c = g[tri[:, 0]], g[tri[:, 1]], g[tri[:, 2]]
    cw = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0] < 0
    tri[cw] = tri[cw][:, [0, 2, 1]]
    height = z * np.sin(g[:, 0] / 3.0) * np.cos(g[:, 1] / 4.0)
    return np.c_[g, height], tri


def _circle(n: int = 60, seed: int = 0, dim: int = 2) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    rng = np.random.default_rng(seed)
    P = np.c_[np.cos(t), np.sin(t)] * (1 + 0.01 * rng.standard_normal((n, 1)))
    if dim == 3:
        P = np.c_[P, 0.05 * np.sin(3 * t)]
    return P


def _same_array(a: np.ndarray, b: np.ndarray) -> None:
    assert a.dtype == b.dtype and a.shape == b.shape
    assert np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes()


def _stats_equal(a: dict[str, Any], b: dict[str, Any]) -> None:
    assert json.dumps(a, sort_keys=True, default=float) == json.dumps(
        b, sort_keys=True, default=float
    )


SURFACE_RUNS: list[dict[str, Any]] = [
    {"iterations": 30, "noise": 0.1},
    {"iterations": 25, "noise": 0.3, "seed": 5, "smoothing": 0.3, "growth_rate": 0.04},
    {"iterations": 20, "rebuild_every": 3, "noise": 0.2, "seed": 2},
    {"iterations": 20, "boundary_stiffness": 0.7, "direction": (0, 0, 1),
     "direction_strength": 0.2, "noise": 0.1},
    {"iterations": 40, "max_vertices": 700, "noise": 0.1},  # stops inside a split round
    {"iterations": 15, "split": False, "noise": 0.2},
    {"iterations": 15, "repulsion": 0.0, "smoothing": 0.0},
    {"iterations": 20, "growth_rate": 0.0, "noise": 0.5, "seed": 9},
]  # fmt: skip


@pytest.mark.parametrize("kw", SURFACE_RUNS)
def test_surface_runs_are_the_numpy_runs_to_the_bit(kw: dict[str, Any]) -> None:
    V, F = _grid(z=0.5 if kw.get("seed") == 5 else 0.0)
    if kw.get("boundary_stiffness"):
        kw = {**kw, "weights": np.linspace(0.2, 1.0, len(V))}
    fast, plain = both(lambda: gs.grow_surface(V, F, **kw))
    _same_array(fast.mesh.vertices, plain.mesh.vertices)
    _same_array(fast.mesh.corner_verts, plain.mesh.corner_verts)
    _same_array(fast.weights, plain.weights)
    _stats_equal(fast.stats, plain.stats)
    if kw.get("split", True) and kw.get("iterations", 0) >= 20:
        assert fast.stats["splits"] > 0 and fast.stats["flips"] > 0


def test_the_input_arrays_are_left_as_they_were() -> None:
    V, F = _grid(14)
    V0, F0 = V.copy(), F.astype(np.int64)
    F64 = F0.copy()
    gs.grow_surface(V, F64, iterations=12, noise=0.2)  # the flip rounds work in place
    _same_array(V, V0)
    _same_array(F64, F0)


CURVE_RUNS: list[tuple[int, dict[str, Any]]] = [
    (2, {"iterations": 150}),
    (2, {"iterations": 100, "noise": 0.5, "seed": 4}),
    (2, {"iterations": 80, "rebuild_every": 4}),
    (2, {"iterations": 200, "max_vertices": 150}),
    (3, {"iterations": 80, "noise": 0.3}),  # 3D input kept on its plane
    (3, {"iterations": 60, "plane": None, "noise": 0.3, "seed": 1}),  # free 3D motion
]


@pytest.mark.parametrize(("dim", "kw"), CURVE_RUNS)
def test_curve_runs_are_the_numpy_runs_to_the_bit(dim: int, kw: dict[str, Any]) -> None:
    P = _circle(dim=dim)
    fast, plain = both(lambda: gc.grow_curve(P, **kw))
    _same_array(fast.points, plain.points)
    _same_array(fast.weights, plain.weights)
    _same_array(fast.source_index, plain.source_index)
    _stats_equal(fast.stats, plain.stats)
    assert fast.stats["splits"] > 0


def _grown(iterations: int = 12, seed: int = 0) -> tuple[np.ndarray, np.ndarray, float]:
    """A surface part way through growth (splits and flips pending), its rest length."""
    V, F = _grid(seed=seed, z=0.3)
    r = gs.grow_surface(V, F, iterations=iterations, noise=0.2, seed=seed)
    return (r.mesh.vertices.astype(np.float64), r.mesh.corner_verts.reshape(-1, 3)
            .astype(np.int64), float(r.stats["rest_length"]))  # fmt: skip


def _point_sets() -> list[tuple[np.ndarray, float]]:
    rng = np.random.default_rng(3)
    X, _, L = _grown()
    flat = np.c_[rng.random((900, 2)), np.zeros(900)]
    dup = np.repeat(rng.random((200, 3)), 4, axis=0)  # identical points: leaves of any size
    line = np.c_[np.linspace(0, 1, 500), np.zeros(500), np.zeros(500)]
    return [(rng.random((1200, 3)), 0.1), (X, 1.6 * L), (X, 4.0 * L), (flat, 0.04),
            (dup, 0.2), (line, 0.01), (rng.random((5, 3)), 2.0), (rng.random((40, 3)), 1e-9)]  # fmt: skip


def test_the_pair_walk_is_query_pairs_in_its_order() -> None:
    assert gf._pairs_native_ok()
    for pts, r in _point_sets():
        tree = cKDTree(pts)
        got = gf._tree_pairs(tree, r, 0, None)
        assert got is not None
        want = tree.query_pairs(r, output_type="ndarray").astype(np.int64).reshape(-1, 2)
        _same_array(got, want)


def test_the_pair_walk_drops_mesh_edges_and_curve_neighbours_as_numpy_does() -> None:
    X, F, L = _grown()
    E, _, _ = edge_topology(F, len(X))
    r = 2.0 * L
    pairs = cKDTree(X).query_pairs(r, output_type="ndarray").astype(np.int64)
    free = ~gf._linked(pairs, E[:, 0] * np.int64(len(X)) + E[:, 1], len(X))
    got = gf._native_pairs(X, r, 1, E)
    assert got is not None and len(got) < len(pairs)
    _same_array(got, np.stack([pairs[:, 0][free], pairs[:, 1][free]], axis=1))
    P = np.c_[_circle(200), np.zeros(200)]
    pairs = np.sort(cKDTree(P).query_pairs(0.2, output_type="ndarray"), axis=1).astype(np.int64)
    gap = pairs[:, 1] - pairs[:, 0]
    got = gf._native_pairs(P, 0.2, 2, None)
    assert got is not None
    _same_array(got, pairs[(gap != 1) & (gap != len(P) - 1)])


def test_the_tree_build_is_cKDTrees() -> None:
    assert gf._pairs_native_ok() and gf._build_ok
    for pts, _ in _point_sets():
        own = gf._kdtree_native(pts)
        assert own is not None
        tree = cKDTree(pts)
        nodes = np.frombuffer(tree.__getstate__()[0], dtype=np.int64).reshape(-1, 9)
        _same_array(own[0], tree.indices.astype(np.int64))
        _same_array(own[1][:, gf._NODE_FIELDS], nodes[:, gf._NODE_FIELDS])
        _same_array(own[2], tree.mins)
        _same_array(own[3], tree.maxes)


def test_pairs_from_the_own_tree_scipys_tree_and_with_the_repulsion_agree(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    X, F, L = _grown()
    E, _, _ = edge_topology(F, len(X))
    for mode, edges in ((1, E), (0, None), (2, None)):
        built = gf._built_pairs(X, 1.7 * L, mode, edges)
        scipy_tree = gf._tree_pairs(cKDTree(X), 1.7 * L, mode, edges)
        assert built is not None and scipy_tree is not None
        _same_array(built, scipy_tree)
        both_ = gf._native_pairs_repulsion(X, 1.7 * L, mode, edges, 1.5 * L, 0.5)
        assert both_ is not None
        _same_array(both_[0], built)
        with numpy_path():
            _same_array(both_[1], gf._repulsion_forces(X, built, 1.5 * L, 0.5))
    monkeypatch.setattr(gf, "_build_ok", False)  # scipy's tree, the kernel's walk
    got = gf._native_pairs_repulsion(X, 1.7 * L, 1, E, 1.5 * L, 0.5)
    assert got is not None
    _same_array(got[0], gf._built_pairs(X, 1.7 * L, 1, E))
    bad = X.copy()
    bad[3, 1] = np.nan
    assert gf._built_pairs(bad, 1.0, 0, None) is None  # cKDTree raises: the numpy path's error


def test_a_failed_check_keeps_the_numpy_pairs(monkeypatch: pytest.MonkeyPatch) -> None:
    V, F = _grid(12)
    fast = gs.grow_surface(V, F, iterations=10, noise=0.1)
    monkeypatch.setattr(gf, "_pairs_ok", False)
    assert gf._native_pairs(V, 1.0, 0, None) is None
    plain = gs.grow_surface(V, F, iterations=10, noise=0.1)
    _same_array(fast.mesh.vertices, plain.mesh.vertices)
    _stats_equal(fast.stats, plain.stats)


def test_a_small_output_buffer_is_grown_and_the_walk_rerun() -> None:
    pts, r = _point_sets()[0]
    tree = cKDTree(pts)
    old = gf._pairs_per_point[0]
    try:
        gf._pairs_per_point[0] = 1e-6
        got = gf._tree_pairs(tree, r, 0, None)
    finally:
        gf._pairs_per_point[0] = old
    assert got is not None
    _same_array(got, tree.query_pairs(r, output_type="ndarray").astype(np.int64))


def test_the_forces_and_motion_rules_are_the_numpy_functions_to_the_bit() -> None:
    rng = np.random.default_rng(7)
    X, F, L = _grown()
    E, _, _ = edge_topology(F, len(X))
    s, lo = 1.5 * L, 0.6 * L
    rest = L * rng.uniform(0.8, 1.3, len(E))
    pairs = gf._native_pairs(X, 1.6 * L, 1, E)
    assert pairs is not None and len(pairs) > 0
    w = rng.uniform(0, 1, len(X))
    calls: list[Callable[[], Any]] = [
        lambda: gf._spring_forces(X, E, rest, 0.5),
        lambda: gf._repulsion_forces(X, pairs, 1.5 * L, 0.5),
        lambda: gf._repulsion_forces(X, pairs[:0], 1.5 * L, 0.5),
        lambda: gf._repulsion_forces(X, pairs, 1e-9, 0.5),  # no pair near: zeros
        lambda: gf._smoothing_forces(X, E, 0.3),
        lambda: gf._smoothing_forces(X, E[: len(E) // 2], 0.3),  # vertices of no edge
        lambda: gf._grow_rest_edges(rest, 0.05, w, E, 1.25 * s),
        lambda: gf._grow_rest_edges(rest, 0.0, w, E, 1.25 * s),
    ]
    for fn in calls:
        fast, plain = both(fn)
        _same_array(fast, plain)
    for scale in (0.05, 0.3, 1.0):  # few, some, many short edges for the limiter
        V = rng.normal(size=X.shape) * scale * L
        V[rng.random(len(V)) < 0.1] = 0.0
        (va, fa), (vb, fb) = both(lambda V=V: gf._limit_short(X, V.copy(), E, lo))
        assert fa == fb
        _same_array(va, vb)
        ca, cb = both(lambda V=V: gf._clamp(V.copy(), 0.1 * L))
        _same_array(ca, cb)
        force = rng.normal(size=X.shape) * scale
        sa, sb = both(lambda V=V, force=force: gf._step(V, force, w, 0.2, 0.5, 0.1 * L))
        _same_array(sa, sb)


def _rounds_equal(a: tuple[Any, ...] | None, b: tuple[Any, ...] | None) -> None:
    assert (a is None) == (b is None)
    if a is None or b is None:
        return
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        if isinstance(x, np.ndarray):
            _same_array(x, y)
        elif isinstance(x, list):
            for p, q in zip(x, y, strict=True):
                _same_array(p, q)
        else:
            assert x == y


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_split_round_and_a_flip_round_are_the_numpy_rounds(seed: int) -> None:
    X, F, L = _grown(iterations=10 + 3 * seed, seed=seed)
    rng = np.random.default_rng(seed)
    X = X + rng.normal(size=X.shape) * 0.15 * L  # edges long enough to split, bad angles
    E, FE, count = edge_topology(F, len(X))
    s, lo = 1.5 * L, 0.6 * L
    rest = np.full(len(E), L)
    extra = [rng.normal(size=X.shape), rng.random(len(X)), rng.random(len(X))]
    for room in (10**6, 7, 0):
        fast, plain = both(lambda room=room: gs._split_surface(X, F, E, FE, rest, extra, s, lo,
                                                               room, count))  # fmt: skip
        _rounds_equal(fast, plain)
    fast = gs._split_surface(X, F, E, FE, rest, extra, s, lo, 10**6, count)
    assert fast is not None and fast[7] > 0
    with numpy_path():
        flips_np = gs._flip_surface(X, F, E, FE, count, rest, s, lo, None)
    flips_k = gs._flip_native(X, F, E, FE, count, rest, s, lo, None)
    _rounds_equal(flips_k, flips_np)
    assert flips_k is not None and flips_k[5] > 0
    # a round restricted to the faces the one before changed
    F2, E2, FE2, count2, rest2, _, faces = flips_k
    with numpy_path():
        again_np = gs._flip_surface(X, F2, E2, FE2, count2, rest2, s, lo,
                                    np.unique(FE2[faces].ravel()))  # fmt: skip
    _rounds_equal(gs._flip_native(X, F2, E2, FE2, count2, rest2, s, lo, faces), again_np)


def test_the_edge_table_upkeep_is_update_edges() -> None:
    P, I64 = native.P, native.I64
    fn = native.function("bp_growth_update_edges", I64, *([P, I64, P, I64, P, I64, I64, P, P, P,
                         I64, P, P, P, I64, P, P, P, P]))  # fmt: skip
    assert fn is not None
    X, F, L = _grown()
    E, FE, count = edge_topology(F, len(X))
    rest = np.arange(len(E), dtype=np.float64)
    res = gs._split_surface(X + 0.2 * L, F, E, FE, rest, [], 1.2 * L, 0.5 * L, 10**6)
    assert res is not None
    X2, F2 = res[0], res[1]
    changed = res[9]
    n2 = len(X2)
    E2, _, _ = edge_topology(F2, n2)
    n64 = np.int64(n2)
    old = E[:, 0] * n64 + E[:, 1]
    new = E2[:, 0] * n64 + E2[:, 1]
    keep = np.isin(old, new)
    added = new[~np.isin(new, old)][::-1].copy()  # unsorted on purpose
    new_rest = np.arange(len(added), dtype=np.float64) + 0.5
    for cnt in (count, None):
        want = gs._update_edges(E, FE, F2, n2, keep, added, rest, new_rest, changed)
        total = int(keep.sum()) + len(added)
        got = (np.empty((total, 2), np.int64), np.empty((len(F2), 3), np.int64),
               np.empty(total, np.int64), np.empty(total))  # fmt: skip
        k8 = keep.astype(np.uint8)
        assert fn(E.ctypes.data, len(E), FE.ctypes.data, len(FE), F2.ctypes.data, len(F2), n2,
                  k8.ctypes.data, added.ctypes.data, new_rest.ctypes.data, len(added),
                  rest.ctypes.data, None if cnt is None else cnt.ctypes.data,
                  changed.ctypes.data, len(changed), *(a.ctypes.data for a in got)) == total  # fmt: skip
        for a, b in zip(got, want, strict=True):
            _same_array(a, b)


def test_without_the_library_the_numpy_path_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    V, F = _grid(12)
    fast = gs.grow_surface(V, F, iterations=12, noise=0.1)
    monkeypatch.setattr(native, "_lib", None)
    monkeypatch.setattr(native, "_tried", True)
    assert native.lib() is None and gf._native_pairs(V, 1.0, 0, None) is None
    assert gs._flip_native(V, F, *edge_topology(F, len(V)), np.ones(1), 1.5, 0.5, None) is gs._NUMPY
    plain = gs.grow_surface(V, F, iterations=12, noise=0.1)
    _same_array(fast.mesh.vertices, plain.mesh.vertices)
    _stats_equal(fast.stats, plain.stats)


def _digest(r: Any) -> str:
    h = hashlib.sha256()
    for a in (r.mesh.vertices, r.mesh.corner_verts, r.weights):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(json.dumps(r.stats, sort_keys=True, default=float).encode())
    return h.hexdigest()


def test_bp_native_0_in_a_fresh_process_gives_the_same_run() -> None:
    code = (
        "import sys, json, hashlib, numpy as np\n"
        f"sys.path.insert(0, {str(ROOT)!r})\n"
        "from recipes import native\n"
        "from tests.core.test_native_growth import _grid, _digest\n"
        "import recipes.growth_surface as gs\n"
        "assert native.lib() is None\n"
        "V, F = _grid(14)\n"
        "print(_digest(gs.grow_surface(V, F, iterations=15, noise=0.2)))\n"
    )
    env = {**os.environ, "BP_NATIVE": "0"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         cwd=ROOT, check=True)  # fmt: skip
    V, F = _grid(14)
    assert out.stdout.strip() == _digest(gs.grow_surface(V, F, iterations=15, noise=0.2))


def _walk_config(threads: int, min_points: int) -> None:
    """bp_growth_walk_config: the walk on `threads` threads from `min_points` points on (-1:
    the defaults)."""
    config = native.function("bp_growth_walk_config", native.I64, native.I64, native.I64)
    assert config is not None
    config(threads, min_points)


@pytest.mark.parametrize("threads", [2, 3, 4])
def test_the_walk_on_threads_gives_the_pairs_and_forces_of_the_walk_alone(threads: int) -> None:
    X, F, L = _grown()
    E, _, _ = edge_topology(F, len(X))
    cases = [(pts, r, 0, None) for pts, r in _point_sets()]
    cases += [(X, 1.7 * L, 1, E), (X, 1.7 * L, 2, None), (X, 4.0 * L, 1, E)]
    try:
        for pts, r, mode, edges in cases:
            got = []
            for t in (1, threads):
                _walk_config(t, 0)
                pairs = gf._built_pairs(pts, r, mode, edges)
                scipy_tree = gf._tree_pairs(cKDTree(pts), r, mode, edges)
                both_ = gf._native_pairs_repulsion(pts, r, mode, edges, 0.9 * r, 0.5)
                alone = gf._native_pairs_repulsion(pts, r, mode, edges, 0.9 * r, 0.5, False)
                assert pairs is not None and scipy_tree is not None
                assert both_ is not None and alone is not None
                _same_array(scipy_tree, pairs)
                _same_array(both_[0], pairs)
                assert alone[0].shape == (0, 2)  # not kept: the forces alone
                _same_array(alone[1], both_[1])
                got.append((pairs, both_[1]))
            _same_array(got[1][0], got[0][0])
            _same_array(got[1][1], got[0][1])
            with numpy_path():
                _same_array(got[1][1], gf._repulsion_forces(pts, got[0][0], 0.9 * r, 0.5))
    finally:
        _walk_config(-1, -1)


def test_growth_with_the_walk_on_threads_is_bit_identical() -> None:
    V, F = _grid(40, seed=2, z=0.3)
    try:
        _walk_config(1, 0)
        alone = gs.grow_surface(V, F, iterations=8, noise=0.2, seed=2)
        _walk_config(2, 0)
        threaded = gs.grow_surface(V, F, iterations=8, noise=0.2, seed=2)
    finally:
        _walk_config(-1, -1)
    assert threaded.stats["splits"] > 0
    _same_array(threaded.mesh.vertices, alone.mesh.vertices)
    _same_array(threaded.mesh.corner_verts, alone.mesh.corner_verts)
    _stats_equal(threaded.stats, alone.stats)


def test_the_noise_on_the_worker_thread_is_the_noise_inline(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    V, F = _grid(30, seed=4, z=0.3)
    P = _circle(80, seed=4)
    runs = []
    for aside in (10**9, 0):  # inline, then on the worker for every size
        monkeypatch.setattr(gf, "_NOISE_ASIDE", aside)
        runs.append((gs.grow_surface(V, F, iterations=6, noise=0.3, seed=4),
                     gc.grow_curve(P, iterations=40, noise=0.3, seed=4)))  # fmt: skip
    (s0, c0), (s1, c1) = runs
    _same_array(s1.mesh.vertices, s0.mesh.vertices)
    _stats_equal(s1.stats, s0.stats)
    _same_array(c1.points, c0.points)
    _stats_equal(c1.stats, c0.stats)


def _remesh_in_rounds(
    X: np.ndarray, F: np.ndarray, extra: list[np.ndarray], s: float, lo: float, max_vertices: int
) -> tuple[Any, ...]:
    """grow_surface's remeshing of one iteration, round by round (the kernels per round)."""
    E, FE, count = edge_topology(F, len(X))
    rest = np.linspace(0.8, 1.2, len(E)) * (s / 1.5)
    stats = {"flips": 0, "splits": 0, "short_splits": 0}
    F = F.copy()
    F, E, FE, count, rest = gs._flips(X, F, E, FE, count, rest, s, lo, stats)
    changed, capped = [], False
    for _ in range(gs._MAX_SPLIT_ROUNDS):
        res = gs._split_surface(X, F, E, FE, rest, extra, s, lo, max_vertices - len(X), count)
        if res is None:
            break
        X, F, E, FE, count, rest, extra, k, short, faces = res
        changed.append(faces)
        stats["splits"] += k
        stats["short_splits"] += short
        if len(X) >= max_vertices:
            capped = True
            break
    if changed:
        faces = gs.unique(np.concatenate(changed))
        F, E, FE, count, rest = gs._flips(X, F, E, FE, count, rest, s, lo, stats, faces=faces)
    return X, F, E, FE, count, rest, extra, stats, capped  # fmt: skip


@pytest.mark.parametrize("threads", [1, 3])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_the_remeshing_in_one_call_is_the_rounds_one_by_one(seed: int, threads: int) -> None:
    _walk_config(threads, 0)  # the flip tests on `threads` threads at any size
    try:
        _remesh_case(seed)
    finally:
        _walk_config(-1, -1)


def _remesh_case(seed: int) -> None:
    X, F, L = _grown(iterations=6 + 4 * seed, seed=seed)
    rng = np.random.default_rng(seed)
    X = X + rng.normal(size=X.shape) * (0.1 + 0.05 * seed) * L  # long edges, bad angles
    s, lo = 1.5 * L, 0.6 * L
    extra = [rng.normal(size=X.shape), rng.random(len(X)), rng.random(len(X))]
    assert gs._topology_ok()
    for cap in (10**6, len(X) + 5, len(X) + 40, len(X)):  # the cap inside a round, and none
        want = _remesh_in_rounds(X, F, extra, s, lo, cap)
        E, FE, _ = edge_topology(F, len(X))
        rest = np.linspace(0.8, 1.2, len(E)) * (s / 1.5)
        got = gs._topology_native(X, F.copy(), E, FE, rest, extra, s, lo, cap)
        assert got is not gs._NUMPY
        for a, b in zip(got[:6], want[:6], strict=True):
            _same_array(a, b)
        for a, b in zip(got[6], want[6], strict=True):
            _same_array(a, b)
        stats = want[7]
        assert got[7:10] == (stats["flips"], stats["splits"], stats["short_splits"])
        assert got[10] == want[8]
        if cap == 10**6:
            assert stats["splits"] > 0 and stats["flips"] > 0


def test_where_numpys_arccos_is_not_acos_the_rounds_run(monkeypatch: pytest.MonkeyPatch) -> None:
    V, F = _grid(seed=6, z=0.3)
    one_call = gs.grow_surface(V, F, iterations=15, noise=0.2, seed=6)
    monkeypatch.setattr(gs, "_acos_ok", [False])
    X = V.astype(np.float64)
    E, FE, _ = edge_topology(F, len(X))
    assert gs._topology_native(X, F, E, FE, np.ones(len(E)), [], 1.0, 0.4, 10**6) is gs._NUMPY
    rounds = gs.grow_surface(V, F, iterations=15, noise=0.2, seed=6)
    _same_array(one_call.mesh.vertices, rounds.mesh.vertices)
    _same_array(one_call.mesh.corner_verts, rounds.mesh.corner_verts)
    _stats_equal(one_call.stats, rounds.stats)


def test_two_growths_on_two_threads_are_each_the_run_alone() -> None:
    """The kernels keep no state between calls: two runs at once (ctypes lets go of the GIL)
    give what each gives alone."""
    import threading

    inputs = [_grid(24, seed=s, z=0.3) for s in (7, 8)]
    alone = [gs.grow_surface(V, F, iterations=12, noise=0.2, seed=s)
             for (V, F), s in zip(inputs, (7, 8), strict=True)]  # fmt: skip
    got: list[Any] = [None, None]

    def run(i: int) -> None:
        V, F = inputs[i]
        got[i] = gs.grow_surface(V, F, iterations=12, noise=0.2, seed=7 + i)

    for _ in range(3):
        threads = [threading.Thread(target=run, args=(i,)) for i in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        for a, b in zip(got, alone, strict=True):
            _same_array(a.mesh.vertices, b.mesh.vertices)
            _same_array(a.mesh.corner_verts, b.mesh.corner_verts)
            _stats_equal(a.stats, b.stats)
