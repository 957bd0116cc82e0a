"""The frame kernels (recipes/native/src/frames.c) against the numpy path they mirror.

The kernels take numpy's operation order (einsum's dot products included), so on this build
the frames come out equal to the bit; the tests allow 1e-12 (a numpy whose einsum or libm
rounds otherwise may differ in the last bits). Also: the tube layout kernel against
recipes.sweep, the BP_NATIVE=0 and no-library fallbacks, and (with the bpy wheel) the bridge's
tube builder with the kernel against the same builder's node tree.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from recipes import frames as F
from recipes import native
from recipes.errors import InvalidInput
from recipes.frames import rotation_minimizing_frames
from recipes.sections import circle, polygon
from recipes.sweep import sweep, tube_faces
from tests.conftest import require_blender

ROOT = Path(__file__).resolve().parents[2]
BOUND = 1e-12

pytestmark = pytest.mark.skipif(
    native.function("bp_frames_transport", native.I64) is None,
    reason="the kernel library is not built (python -m recipes.native)",
)


def numpy_path(fn: Callable[[], object]) -> object:
    """fn() with the kernels switched off (recipes.native reads BP_NATIVE on every call)."""
    old = os.environ.get("BP_NATIVE")
    os.environ["BP_NATIVE"] = "0"
    try:
        assert native.lib() is None
        return fn()
    finally:
        if old is None:
            del os.environ["BP_NATIVE"]
        else:
            os.environ["BP_NATIVE"] = old


def _helix(n: int, turns: float = 10.0) -> np.ndarray:
    t = np.linspace(0.0, turns * 2 * np.pi, n)
    return np.stack([np.cos(t), np.sin(t), 0.05 * t], axis=1)


def _loop(n: int) -> np.ndarray:
    u = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.stack([np.cos(u), np.sin(u), 0.3 * np.sin(3 * u)], axis=1)


def _walk(n: int, seed: int) -> np.ndarray:
    return np.cumsum(np.random.default_rng(seed).normal(size=(n, 3)), axis=0)


SPINES: dict[str, tuple[np.ndarray, bool]] = {
    "helix": (_helix(2000), False),
    "helix_short": (_helix(7, 0.5), False),
    "closed_loop": (_loop(400), True),
    "closed_loop_even_small": (_loop(4), True),
    "closed_triangle": (np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]), True),
    "line_x": (np.stack([np.linspace(0, 5, 50), np.zeros(50), np.zeros(50)], axis=1), False),
    "line_z": (np.stack([np.zeros(50), np.zeros(50), np.linspace(0, 5, 50)], axis=1), False),
    "two_points": (np.array([[0.0, 0, 0], [0, 0, -1]]), False),
    "random_walk": (_walk(500, 1), False),
    "random_walk_closed": (_walk(301, 2), True),
    "hairpin": (np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1e-3, 0], [0, 2e-3, 0]]), False),
}


@pytest.fixture(params=sorted(SPINES))
def spine(request: pytest.FixtureRequest) -> Iterator[tuple[np.ndarray, bool]]:
    yield SPINES[request.param]


@pytest.mark.parametrize("mode", ["spline", "chord"])
def test_kernel_frames_equal_the_numpy_frames(spine: tuple[np.ndarray, bool], mode: str) -> None:
    pts, closed = spine
    fast = rotation_minimizing_frames(pts, closed=closed, tangent_mode=mode)
    ref = numpy_path(lambda: rotation_minimizing_frames(pts, closed=closed, tangent_mode=mode))
    assert isinstance(ref, F.Frames)
    np.testing.assert_array_equal(fast.tangents, ref.tangents)  # no trigonometry: exact
    for a, b in ((fast.normals, ref.normals), (fast.binormals, ref.binormals)):
        assert np.abs(a - b).max() <= BOUND
    assert np.allclose(np.linalg.norm(fast.normals, axis=1), 1.0, atol=1e-12)
    assert np.abs((fast.tangents * fast.normals).sum(1)).max() < 1e-12


def test_given_tangents_and_initial_normal_take_the_kernel_too() -> None:
    pts = _helix(300)
    tan = np.gradient(pts, axis=0)
    r0 = np.array([0.3, -1.0, 0.2])

    def run() -> F.Frames:
        return rotation_minimizing_frames(pts, tangents=tan, initial_normal=r0)

    fast, ref = run(), numpy_path(run)
    assert isinstance(ref, F.Frames)
    assert np.abs(fast.normals - ref.normals).max() <= BOUND
    assert np.abs(fast.binormals - ref.binormals).max() <= BOUND


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("width", [3, 5, 7])
def test_stencil_and_chord_tangents_equal_to_the_bit(closed: bool, width: int) -> None:
    pts = _walk(64, 3)
    for fn in (
        lambda: F.stencil_tangents(pts, closed, width),
        lambda: F._chord_tangents(pts, closed),
    ):
        fast = fn()
        ref = numpy_path(fn)
        np.testing.assert_array_equal(fast, ref)  # type: ignore[arg-type]


def test_the_closed_curve_seam_closes_with_the_kernel() -> None:
    f = rotation_minimizing_frames(_loop(200), closed=True)
    # The holonomy is spread along the loop: the last frame turns smoothly into the first.
    gap = np.degrees(np.arccos(np.clip((f.normals[-1] * f.normals[0]).sum(), -1, 1)))
    step = np.degrees(np.arccos(np.clip((f.normals[1:] * f.normals[:-1]).sum(1), -1, 1)))
    assert gap <= 1.5 * step.max()


@pytest.mark.parametrize(
    ("pts", "closed", "field"),
    [
        (np.array([[0.0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0]]), False, "spine[2]"),
        (np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 0, 0]]), True, "spine[3]"),
    ],
)
def test_repeated_points_are_refused_alike(pts: np.ndarray, closed: bool, field: str) -> None:
    for run in (lambda f: f(), numpy_path):
        with pytest.raises(InvalidInput) as err:
            run(lambda: rotation_minimizing_frames(pts, closed=closed))
        assert err.value.field == field


@pytest.mark.parametrize(("closed", "caps"), [(False, False), (False, True), (True, False)])
def test_tubes_from_kernel_frames_equal_the_numpy_tubes(closed: bool, caps: bool) -> None:
    pts = _loop(300) if closed else _helix(300)
    r = np.linspace(0.2, 0.05, len(pts))

    def tube() -> np.ndarray:
        f = rotation_minimizing_frames(pts, closed=closed)
        return sweep(f, segments=16, radius=r, closed=closed, caps=caps).vertices

    fast, ref = tube(), numpy_path(tube)
    assert isinstance(ref, np.ndarray)
    # Equal float32 positions (frames 1e-12 apart could at most flip one float32 rounding).
    assert np.abs(fast - ref).max() <= np.spacing(np.float32(np.abs(ref).max()))


def _layout(
    n: int,
    k: int,
    closed: bool,
    caps: bool,
    order: int,
    sec: np.ndarray,
    r: np.ndarray,
    threads: int = 1,
) -> tuple[np.ndarray, ...]:
    P = native.P
    fn = native.function(
        "bp_tube_layout", native.I64, P, P, P, P, P, native.I64, P, native.I64, native.I64,
        native.I64, native.I64, native.I64, P, P, P, P, P,
    )  # fmt: skip
    assert fn is not None
    pts = _loop(n) if closed else _helix(n, 1.0)
    f = rotation_minimizing_frames(pts, closed=closed)
    use_caps = caps and not closed
    nq = (n if closed else n - 1) * k
    nc = 4 * nq + 2 * k * use_caps
    out = (
        np.empty((n * k, 3), np.float32), np.empty((n * k + nq, 2), np.int32),
        np.empty(nc, np.int32), np.empty(nc, np.int32), np.empty(nq + 2 * use_caps, np.int32),
    )  # fmt: skip
    f64 = np.float64
    sec = np.ascontiguousarray(sec, f64)
    status = fn(
        native.ptr(f.points, f64), native.ptr(f.normals, f64), native.ptr(f.binormals, f64),
        native.ptr(r, f64), native.ptr(r, f64), n, native.ptr(sec, f64), k, int(closed),
        int(caps), order, threads, *(native.ptr(a, a.dtype) for a in out),
    )  # fmt: skip
    assert status == 0
    ref = sweep(f, section=sec, radius=r, closed=closed, caps=caps)
    return (*out, ref.vertices, ref.face_edges, ref.corner_verts, ref.corner_edges,
            ref.face_starts)  # fmt: skip


@pytest.mark.parametrize(("closed", "caps"), [(False, False), (False, True), (True, False)])
@pytest.mark.parametrize("oval", [False, True])
def test_tube_layout_kernel_is_the_core_sweep(closed: bool, caps: bool, oval: bool) -> None:
    n = 40
    sec = polygon([[1, 0], [0, 0.5], [-1, 0], [0, -0.5]], "s") if oval else circle(12)
    r = np.linspace(0.2, 0.05, n)
    pos, edges, cv, ce, starts, *ref = _layout(n, len(sec), closed, caps, 0, sec, r)
    for got, want in zip((pos, edges, cv, ce, starts), ref, strict=True):
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize(("closed", "caps"), [(False, True), (True, False)])
def test_tube_layout_in_blenders_edge_order_has_the_same_mesh(closed: bool, caps: bool) -> None:
    n, k = 30, 9
    r = np.full(n, 0.1)
    pos, edges, cv, ce, starts, ref_pos, ref_edges, ref_cv, *_ = _layout(
        n, k, closed, caps, 1, circle(k), r
    )
    np.testing.assert_array_equal(pos, ref_pos)
    np.testing.assert_array_equal(cv, ref_cv)
    assert sorted(map(tuple, edges.tolist())) == sorted(map(tuple, ref_edges.tolist()))
    # Each corner's edge joins it to the face's next corner.
    topo = tube_faces(n, k, closed, caps)
    sizes = topo.face_sizes
    nxt = np.arange(len(cv)) + 1
    ends = np.cumsum(sizes)
    nxt[ends - 1] = ends - sizes
    pair = np.sort(np.stack([cv, cv[nxt]], axis=1), axis=1)
    np.testing.assert_array_equal(np.sort(edges[ce], axis=1), pair)
    np.testing.assert_array_equal(starts, topo.face_starts)


def test_bp_native_0_in_a_fresh_process_gives_the_same_frames() -> None:
    code = (
        "import json, numpy as np\n"
        "from recipes import native\n"
        "from recipes.frames import rotation_minimizing_frames\n"
        "t = np.linspace(0, 12, 500)\n"
        "p = np.stack([np.cos(t), np.sin(t), 0.1 * t], 1)\n"
        "f = rotation_minimizing_frames(p)\n"
        "print(json.dumps([native.lib() is None, f.normals.tolist()]))\n"
    )
    env = {**os.environ, "BP_NATIVE": "0"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True,
        cwd=ROOT,
    )  # fmt: skip
    off, normals = json.loads(out.stdout)
    assert off
    t = np.linspace(0, 12, 500)
    fast = rotation_minimizing_frames(np.stack([np.cos(t), np.sin(t), 0.1 * t], 1))
    assert np.abs(np.array(normals) - fast.normals).max() <= BOUND


def test_a_library_without_the_frame_kernels_falls_back(monkeypatch: pytest.MonkeyPatch) -> None:
    pts, closed = SPINES["random_walk_closed"]
    fast = rotation_minimizing_frames(pts, closed=closed)
    monkeypatch.setattr(native, "function", lambda *a, **k: None)
    ref = rotation_minimizing_frames(pts, closed=closed)
    assert np.abs(fast.normals - ref.normals).max() <= BOUND


_BUILDERS = """
import json, sys
import numpy as np
import bpy
import blender_bridge.meshes as M
from recipes.frames import rotation_minimizing_frames
from recipes.sections import circle, polygon
from recipes.sweep import sweep

def arrays(me):
    out = {}
    for a in me.attributes:
        width, prop, dt = {"FLOAT_VECTOR": (3, "vector", np.float32),
                           "INT32_2D": (2, "value", np.int32),
                           "BOOLEAN": (1, "value", bool)}.get(a.data_type, (1, "value", np.int32))
        buf = np.empty(len(a.data) * width, dt)
        a.data.foreach_get(prop, buf)
        out[a.name] = buf
    for prop in ("loop_start", "loop_total"):
        buf = np.empty(len(me.polygons), np.int32)
        me.polygons.foreach_get(prop, buf)
        out[prop] = buf
    return out

CASES = [(False, False, False, 60), (False, True, False, 60), (True, False, False, 41),
         (False, True, True, 2)]
report = []
checked_base = M._array_base
for copy, closed, caps, oval, n in [(False, *c) for c in CASES] + [(True, *c) for c in CASES]:
    # copy: the array layouts "cannot be checked", so the kernel fills buffers foreach_set copies
    M._array_base = (lambda *a: None) if copy else checked_base
    t = np.linspace(0, 6, n, endpoint=not closed)
    z = 0.1 * np.sin(3 * t) if closed else 0.2 * t
    f = rotation_minimizing_frames(np.stack([np.cos(t), np.sin(t), z], 1), closed=closed)
    sec = polygon([[1, 0], [0, 0.5], [-1, 0], [0, -0.5]], "s") if oval else circle(12)
    r = np.linspace(0.2, 0.05, n)
    args = (f.points, f.normals, f.binormals, r, r, sec, closed, caps)
    a = M._tube_mesh_direct(M._tube_layout_kernel(), "direct", *args)
    b = M._tube_mesh_nodes("nodes", *args)
    A, B = arrays(a), arrays(b)
    core = sweep(f, section=sec, radius=r, closed=closed, caps=caps)
    report.append({
        "names": sorted(A) == sorted(B),
        "same": all(np.array_equal(A[k], B[k]) for k in B if k != "position"),
        "positions_vs_nodes": float(np.abs(A["position"] - B["position"]).max()),
        "positions_are_sweeps": bool(np.array_equal(A["position"], core.vertices.ravel())),
        "valid": not a.validate(verbose=False),
        "default_is_the_kernel": bool(np.array_equal(
            arrays(M.tube_mesh("t", *args))["position"], core.vertices.ravel())),
    })
print("RESULT" + json.dumps(report))
"""


@pytest.mark.blender
def test_the_bridge_tube_builder_with_the_kernel_equals_its_node_tree() -> None:
    require_blender()
    out = subprocess.run(
        [sys.executable, "-c", _BUILDERS], capture_output=True, text=True, cwd=ROOT,
        timeout=300,
    )  # fmt: skip
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("RESULT")]
    assert lines, out.stdout[-2000:] + out.stderr[-2000:]
    cases = json.loads(lines[-1][len("RESULT") :])
    assert len(cases) == 8
    for case in cases:
        assert case["names"] and case["same"] and case["valid"], case
        assert case["default_is_the_kernel"], case
        assert case["positions_are_sweeps"], case
        assert case["positions_vs_nodes"] < 1e-6, case


@pytest.mark.parametrize(("closed", "caps"), [(False, True), (True, False)])
@pytest.mark.parametrize("order", [0, 1])
def test_a_large_tube_laid_out_by_threads_is_the_same(closed: bool, caps: bool, order: int) -> None:
    n, k = 3201, 32  # over 100k vertices: the kernel splits the rings among threads
    sec, r = circle(k), np.linspace(0.2, 0.05, n)
    one = _layout(n, k, closed, caps, order, sec, r, threads=1)
    many = _layout(n, k, closed, caps, order, sec, r, threads=3)
    for a, b in zip(one, many, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(many[0], many[5])  # positions: the core's sweep


@pytest.mark.parametrize("closed", [False, True])
def test_long_curves_split_among_threads_give_the_same_frames(
    closed: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    pts = _loop(20001) if closed else _helix(20000)
    ref = numpy_path(lambda: rotation_minimizing_frames(pts, closed=closed))
    assert isinstance(ref, F.Frames)
    runs = []
    for threads in (1, 2, 3):
        monkeypatch.setattr(F, "kernel_threads", lambda threads=threads: threads)
        runs.append(rotation_minimizing_frames(pts, closed=closed))
    for f in runs:
        np.testing.assert_array_equal(f.tangents, runs[0].tangents)
        np.testing.assert_array_equal(f.normals, runs[0].normals)
        assert np.abs(f.normals - ref.normals).max() <= BOUND
        assert np.abs(f.binormals - ref.binormals).max() <= BOUND
