"""The transport kernel (recipes/native/src/transport.c) against the numpy path it mirrors.

propagate.transport_frames runs bp_transport_frames where the kernel library is built, else
propagate._transport_frames_numpy. The kernel takes numpy's operation order (norms summed left
to right, einsum's two-lane dot products, np.cross's products, the sequential cumsum, the C
library's atan2 / cos / sin as this numpy uses), so the frames are compared to the bit:
smooth and rough random walks, straight lines along every axis, sharp and opposite turns,
zero and tiny tangents, the sign change of t_z (any_perpendicular's jump), NaN / inf rows,
strided and integer inputs, an initial normal; then grow_tropism and waypoints.state_machine_path with and
without the kernel, and the BP_NATIVE=0 and no-library fallbacks.
"""

from __future__ import annotations

import numpy as np
import pytest

from recipes import native, propagate, tropism
from recipes.errors import InvalidInput
from recipes.frames import Frames
from recipes.propagate import _transport_frames_numpy, transport_frames

FIELDS = ("points", "tangents", "normals", "binormals")

pytestmark = pytest.mark.skipif(
    native.function("bp_transport_frames", None) is None,
    reason="the kernel library is not built (python -m recipes.native)",
)


def _assert_bits(a: Frames, b: Frames, nan: bool = False) -> None:
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape and x.dtype == y.dtype == np.float64, name
        if nan:
            assert np.array_equal(x, y, equal_nan=True), name
        else:
            diff = float(np.abs(x - y).max()) if x.size else 0.0
            assert x.tobytes() == y.tobytes(), f"{name}: max difference {diff:.3e}"


def _check(tangents, points=None, initial_normal=None, nan: bool = False) -> Frames:
    """The kernel's frames against the numpy path's, for the same input; returns the kernel's."""
    tan = np.asarray(tangents, dtype=np.float64)
    pts = np.cumsum(tan, axis=0) if points is None else points
    fast = transport_frames(pts, tangents, initial_normal)
    ref = _transport_frames_numpy(pts, tangents, initial_normal)
    _assert_bits(fast, ref, nan=nan)
    return fast


def _unit_rows(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=1, keepdims=True)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("n", [1, 2, 3, 17, 1000, 20_000])
def test_random_walks_match_to_the_bit(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    smooth = np.cumsum(rng.normal(size=(n, 3)) * 0.05, axis=0) + rng.normal(size=3)
    _check(smooth)  # a smooth walk, tangents not unit
    _check(_unit_rows(smooth))  # the same, unit (as grow_tropism passes them)
    _check(rng.normal(size=(n, 3)) * rng.uniform(1e-3, 1e3, size=(n, 1)))  # rough, any length


@pytest.mark.parametrize("seed", range(4))
def test_initial_normal_matches(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    tan = np.cumsum(rng.normal(size=(500, 3)) * 0.1, axis=0) + np.array([0.0, 0.0, 1.0])
    given = rng.normal(size=3)
    f = _check(tan, initial_normal=given)
    _check(tan, initial_normal=[1, 0, 0])
    _check(tan, initial_normal=np.array([[0.0], [1.0], [0.0]]))  # any shape of 3 values
    # the first normal is the given one projected off the first tangent
    t0 = f.tangents[0]
    r0 = given - (given @ t0) * t0
    assert np.allclose(f.normals[0], r0 / np.linalg.norm(r0), atol=1e-14)


@pytest.mark.parametrize(
    "direction",
    [(0, 0, 1), (0, 0, -1), (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (1, 2, 3), (3, -2, -1)],
)
def test_straight_lines(direction) -> None:
    tan = np.tile(np.asarray(direction, dtype=np.float64), (257, 1))
    f = _check(tan)
    assert np.ptp(f.normals, axis=0).max() < 1e-13  # no twist along a straight line
    _check(tan * 1e-6)  # short steps: the same unit tangents
    _check(tan, initial_normal=(0.3, -0.7, 0.2))


def test_near_z_switches_the_up_axis() -> None:
    # abs(t0_z) < 0.9 picks world Z as the first normal's seed, else world X
    for tz in (0.9 - 1e-12, 0.9, 0.9 + 1e-12, -0.9, 0.95, -0.999):
        t0 = np.array([np.sqrt(1 - tz * tz), 0.0, tz])
        _check(np.vstack([t0, t0, [0.0, 1.0, 0.0]]))


def test_sharp_and_opposite_turns() -> None:
    rng = np.random.default_rng(7)
    t = _unit_rows(rng.normal(size=(400, 3)))
    flips = np.repeat(t[::4], 4, axis=0) * np.resize([1.0, -1.0], (400, 1))  # exact reversals
    _check(flips)
    _check(np.resize([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]], (50, 3)))  # along Z, reversed
    _check(np.resize([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], (60, 3)))
    # right angles, and turns just short of / beyond the half-turn threshold 1 + a.b < 1e-12
    _check(np.resize(np.eye(3), (99, 3)))
    for eps in (1e-3, 1e-6, 1e-7, 1e-8, 1e-9, 1e-12, 0.0):
        a = np.array([1.0, 0.0, 0.0])
        b = np.array([-np.cos(eps), np.sin(eps), 0.0])
        c = np.array([-np.cos(eps), 0.0, -np.sin(eps)])
        _check(np.vstack([a, b, a, c, -a, a, b]))


def test_zero_tiny_and_huge_tangents() -> None:
    rng = np.random.default_rng(3)
    t = rng.normal(size=(300, 3))
    t[::7] = 0.0  # zero-length steps
    t[3::11] *= 1e-14  # below the 1e-12 floor of _normalize
    t[5::13] *= 1e150
    t[1::17] = [0.0, 0.0, -0.0]
    t[2::19, 2] = -0.0  # t_z = -0: any_perpendicular takes the + branch
    t[4::23, 2] = 0.0
    _check(t)
    _check(np.zeros((5, 3)), initial_normal=(0, 1, 0))  # all zero
    z = np.zeros((20, 3))
    z[0] = (0.0, 0.0, 1.0)
    _check(z)  # one direction, then zero tangents


def test_tz_sign_changes() -> None:
    # any_perpendicular jumps where t_z changes sign: the walk crosses the equator often
    u = np.linspace(0.0, 40 * np.pi, 5000)
    tan = np.stack([np.cos(u), np.sin(u), 0.3 * np.sin(7 * u)], axis=1)
    _check(tan)
    tan[::3, 2] = 0.0
    _check(tan)


def test_nan_and_inf_rows_propagate_alike() -> None:
    rng = np.random.default_rng(11)
    t = rng.normal(size=(100, 3))
    t[10] = np.nan
    t[20, 1] = np.inf
    t[30, 2] = -np.inf
    t[40, 0] = np.nan
    with np.errstate(invalid="ignore"):  # the numpy path's NaN / inf division
        _check(t, nan=True)


def test_inputs_of_other_layouts() -> None:
    rng = np.random.default_rng(5)
    base = rng.normal(size=(300, 6))
    strided = base[:, ::2]  # not contiguous
    assert not strided.flags.c_contiguous
    _check(strided)
    _check(np.asfortranarray(base[:, :3]))
    _check(rng.integers(-3, 4, size=(200, 3)))  # integers (zero rows among them)
    _check(rng.normal(size=(50, 3)).tolist())
    f = _check(rng.normal(size=(50, 3)).astype(np.float32))
    assert f.tangents.dtype == np.float64


def test_points_are_passed_through() -> None:
    rng = np.random.default_rng(9)
    pts = rng.normal(size=(40, 3))
    tan = rng.normal(size=(40, 3))
    f = transport_frames(pts, tan)
    assert f.points is pts  # float64 already: not copied, as the numpy path


def test_frames_are_orthonormal_and_right_handed() -> None:
    rng = np.random.default_rng(2)
    tan = np.cumsum(rng.normal(size=(10_000, 3)) * 0.05, axis=0) + np.array([1.0, 0.0, 0.0])
    f = _check(tan)
    for a, b in (("tangents", "normals"), ("tangents", "binormals"), ("normals", "binormals")):
        assert np.abs(np.einsum("ij,ij->i", getattr(f, a), getattr(f, b))).max() < 1e-14
    for name in ("tangents", "normals", "binormals"):
        assert np.abs(np.linalg.norm(getattr(f, name), axis=1) - 1.0).max() < 1e-14
    assert np.allclose(np.cross(f.normals, f.binormals), f.tangents, atol=1e-14)


def test_a_parallel_initial_normal_is_refused_on_both_paths() -> None:
    tan = np.tile([0.0, 0.0, 2.0], (10, 1))
    for fn in (transport_frames, _transport_frames_numpy):
        with pytest.raises(InvalidInput):
            fn(np.zeros((10, 3)), tan, (0.0, 0.0, 5.0))
        with pytest.raises(InvalidInput):
            fn(np.zeros((10, 3)), tan, (np.nan, 0.0, 0.0))


def test_unsupported_shapes_take_the_numpy_path() -> None:
    with pytest.raises(IndexError):
        transport_frames(np.zeros((0, 3)), np.zeros((0, 3)))
    with pytest.raises(IndexError):
        _transport_frames_numpy(np.zeros((0, 3)), np.zeros((0, 3)))


def _noise_walk(w: float, k: int) -> Frames:
    return tropism.grow_tropism(
        (0, 0, 0), (0, 0, 1), 20_000, 0.01, w, [tropism.NoiseField(3.0, 42, subdivisions=k)]
    )


@pytest.mark.parametrize(("w", "k"), [(0.25, 8), (0.05, 8), (0.25, 0), (0.05, 0)])
def test_grow_tropism_matches_bp_native_0(monkeypatch, w: float, k: int) -> None:
    fast = _noise_walk(w, k)
    monkeypatch.setenv("BP_NATIVE", "0")
    assert native.lib() is None
    _assert_bits(fast, _noise_walk(w, k))


def test_grow_tropism_straight_and_initial_normal(monkeypatch) -> None:
    def grow() -> list[Frames]:
        return [
            tropism.grow_tropism((1, 2, 3), (1, 1, 0), 500, 0.1, 0.0, []),
            tropism.grow_tropism(
                (0, 0, 0),
                (0, 0, -1),
                2000,
                0.02,
                0.3,
                [tropism.Gravity()],
                initial_normal=(1, 1, 0),
            ),
        ]

    fast = grow()
    monkeypatch.setenv("BP_NATIVE", "0")
    for a, b in zip(fast, grow(), strict=True):
        _assert_bits(a, b)


def test_state_machine_path_matches_bp_native_0(monkeypatch) -> None:
    from recipes import waypoints

    plan = [(2.0, (1, 0, 0)), (1.5, (-1, 0, 0)), (3.0, (0, 1, 1), 1), (1.0, (0, 0, -1), 20)]

    def path() -> Frames:
        return waypoints.state_machine_path(plan, step_length=0.05, fillet_steps=6, end_distance=1)

    fast = path()
    monkeypatch.setenv("BP_NATIVE", "0")
    _assert_bits(fast, path())


def test_bp_native_0_runs_the_numpy_path(monkeypatch) -> None:
    calls: list[int] = []
    real = propagate._transport_frames_numpy
    monkeypatch.setattr(
        propagate, "_transport_frames_numpy", lambda *a: calls.append(1) or real(*a)
    )
    tan = np.random.default_rng(0).normal(size=(100, 3))
    fast = transport_frames(np.zeros((100, 3)), tan)
    assert calls == []  # the kernel ran
    monkeypatch.setenv("BP_NATIVE", "0")
    slow = transport_frames(np.zeros((100, 3)), tan)
    assert calls == [1]
    _assert_bits(fast, slow)


def test_without_the_library_the_numpy_path_runs(monkeypatch) -> None:
    tan = np.random.default_rng(1).normal(size=(100, 3))
    fast = transport_frames(np.zeros((100, 3)), tan)
    calls: list[int] = []
    real = propagate._transport_frames_numpy
    monkeypatch.setattr(
        propagate, "_transport_frames_numpy", lambda *a: calls.append(1) or real(*a)
    )
    monkeypatch.setattr(native, "_lib", None)
    monkeypatch.setattr(native, "_tried", True)
    assert native.function("bp_transport_frames", None) is None
    _assert_bits(fast, transport_frames(np.zeros((100, 3)), tan))
    assert calls == [1]
