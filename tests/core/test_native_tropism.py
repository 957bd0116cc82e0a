"""The compiled tropism loop (recipes/native/src/tropism.c) against the Python loop it mirrors
(tropism._grow_loop_python): the same path bit for bit, for every influence kind and noise
field, and BP_NATIVE=0 (or no library) takes the Python path."""

from __future__ import annotations

import numpy as np
import pytest

from recipes import native, noise, tropism
from recipes.tropism import Attractor, Gravity, Light, NoiseField, Repulsion


def _kernel_or_skip() -> None:
    if native.lib() is None and native.build() is None:
        pytest.skip("no C compiler: only the Python loop exists")
    if native.function("bp_tropism_grow", native.I64) is None:
        pytest.skip("kernel off (BP_NATIVE=0) or a library without bp_tropism_grow")


def _paths(infs, n, w, seed=0, p0=(0.1, 0.2, 0.3), l0=(0.0, 0.0, 1.0), d=0.01):
    """(dirs, pos) from the Python loop and from the kernel, same inputs."""
    parsed = [tropism.parse_influence(inf) for inf in infs]
    start = np.array(p0, float)
    direction = np.array(l0, float) / np.linalg.norm(l0)
    out = []
    for loop in (tropism._grow_loop_python, tropism._grow_loop_native):
        dirs = np.full((n, 3), np.nan)
        pos = np.full((n + 1, 3), np.nan)
        pos[0] = start
        assert loop(parsed, seed, start, direction, n, d, w, dirs, pos) is not False
        out.append((dirs, pos))
    return out


def _assert_bit_identical(infs, n, w, **kw) -> None:
    (d_py, p_py), (d_c, p_c) = _paths(infs, n, w, **kw)
    assert np.isfinite(p_c).all()
    # bit for bit (the walk is chaotic: any round-off difference would grow to ~0.1 units)
    assert d_py.tobytes() == d_c.tobytes()
    assert p_py.tobytes() == p_c.tobytes()


def _cells_per_step(infs, n, w, k=8, freq=3.0, **kw) -> float:
    _, (_, pos) = _paths(infs, n, w, **kw)
    cells = {tuple(c) for c in np.floor(pos * freq * k).astype(np.int64).tolist()}
    return len(cells) / n


@pytest.mark.parametrize("subdivisions", [8, 0, 1, 3, 12, 16])
@pytest.mark.parametrize("mode", ["offset", "curl"])
@pytest.mark.parametrize("seed", [42, 7])
def test_noise_alone_is_bit_identical(subdivisions: int, mode: str, seed: int) -> None:
    _kernel_or_skip()
    n = 300 if (mode == "curl" and subdivisions == 0) else 4000  # exact curl: numpy per step
    _assert_bit_identical([NoiseField(3.0, seed, mode, subdivisions=subdivisions)], n, 0.25)


@pytest.mark.parametrize("subdivisions", [8, 0, 16])
def test_a_walk_entering_a_new_lattice_cell_every_few_steps(subdivisions: int) -> None:
    _kernel_or_skip()
    infs = [NoiseField(3.0, 42, subdivisions=subdivisions)]
    # W 0.05, longer steps: mostly straight, a new lattice cell every step or two
    assert _cells_per_step(infs, 4000, 0.05, d=0.03, k=8) > 0.3
    _assert_bit_identical(infs, 6000, 0.05, d=0.03)
    # far from the origin, negative coordinates (floor division of negative cells)
    _assert_bit_identical(infs, 3000, 0.05, d=0.03, p0=(-700.3, -1.2e3, 25.6), l0=(-1, -2, 0.5))


def test_noise_with_every_other_influence_kind() -> None:
    _kernel_or_skip()
    infs = [
        NoiseField(3.0, None, weight=0.7),
        Gravity(weight=0.6),
        Gravity((1.0, 0.0, -1.0), 0.2),
        Light((1.0, 2.0, 3.0), 0.5),
        Attractor((-1.0, 0.0, 2.0), 0.3),
        Repulsion((0.0, 0.0, 0.5), radius=0.2, falloff=0.5, weight=0.8),
        Repulsion((0.3, 0.0, 0.0), weight=0.2),
        NoiseField(1.3, 5, "curl", 0.4, subdivisions=0),
        NoiseField(5.0, 3, weight=0.3, subdivisions=0),
        NoiseField(2.0, 9, "curl", 0.3, subdivisions=4),
        NoiseField(1.0, 1, weight=0.0),  # weight 0: left out by both
    ]
    for w in (0.25, 0.6, 1.0):
        _assert_bit_identical(infs, 300, w, seed=11)


@pytest.mark.parametrize(
    "infs",
    [
        [Gravity((1.0, 0.0, -1.0), 2.0)],
        [Light((1.0, 1.0, 1.0))],
        [Attractor((0.5, -0.5, 1.0)), Gravity()],
        [Repulsion((0.1, 0.2, 0.8), radius=0.1, falloff=0.3)],
        # the tip reaches the attractor: g vanishes there and the blend keeps L
        [Attractor((0.1, 0.2, 0.5))],
        # exactly opposite influences: G cancels to zero
        [Gravity((0.0, 0.0, 1.0)), Gravity((0.0, 0.0, -1.0))],
    ],
)
def test_the_other_influence_kinds_alone(infs) -> None:
    _kernel_or_skip()
    for w in (0.3, 1.0):
        _assert_bit_identical(infs, 800, w)


def test_grow_tropism_takes_the_kernel_and_matches_bp_native_0(monkeypatch) -> None:
    _kernel_or_skip()
    args = ((0, 0, 0), (0, 0, 1), 5000, 0.01, 0.25, [NoiseField(3.0, 42)])
    calls = []
    python = tropism._grow_loop_python
    monkeypatch.setattr(tropism, "_grow_loop_python", lambda *a: calls.append(1) or python(*a))
    with_kernel = tropism.grow_tropism(*args)
    assert calls == []  # the kernel ran
    monkeypatch.setenv("BP_NATIVE", "0")
    assert native.lib() is None
    fallback = tropism.grow_tropism(*args)
    assert calls == [1]  # the Python loop ran
    for name in ("points", "tangents", "normals"):
        assert getattr(with_kernel, name).tobytes() == getattr(fallback, name).tobytes()


def test_without_the_library_the_python_loop_runs(monkeypatch) -> None:
    monkeypatch.setattr(native, "_lib", None)
    monkeypatch.setattr(native, "_tried", True)
    assert native.function("bp_tropism_grow", native.I64) is None
    infs = [NoiseField(3.0, 42)]
    dirs = np.empty((100, 3))
    pos = np.zeros((101, 3))
    args = (infs, 0, np.zeros(3), np.array([0.0, 0.0, 1.0]), 100, 0.01, 0.25, dirs, pos)
    assert tropism._grow_loop_native(*args) is False
    frames = tropism.grow_tropism((0, 0, 0), (0, 0, 1), 100, 0.01, 0.25, infs)
    assert np.isfinite(frames.points).all() and len(frames.points) == 101


def test_the_kernel_tables_are_the_fields_own() -> None:
    perms, mats, freq, scale = noise.kernel_tables(2.5, 9, "offset", 8)
    assert perms.shape == (3, 512) and perms.dtype == np.int64 and perms.flags.c_contiguous
    assert mats is not None and mats.shape == (512, 8, 24) and mats.flags.c_contiguous
    assert (freq, scale) == (2.5, noise.LatticeNoise(2.5, 9).scale)
    _, curl, _, _ = noise.kernel_tables(2.5, 9, "curl", 4)
    assert curl is not None and curl.shape == (3, 64, 8, 24)
    assert noise.kernel_tables(2.5, 9, "offset", 0)[1] is None


def test_a_walk_beyond_exact_cell_indices_is_left_to_python() -> None:
    _kernel_or_skip()
    infs = [NoiseField(3.0, 42)]
    dirs = np.empty((10, 3))
    pos = np.zeros((11, 3))
    far = np.array([1e15, 0.0, 0.0])  # x 3 x 8 lattice cells per unit > 2^52
    args = (infs, 0, far, np.array([0.0, 0.0, 1.0]), 10, 0.01, 0.25, dirs, pos)
    assert tropism._grow_loop_native(*args) is False
    frames = tropism.grow_tropism(far, (0, 0, 1), 10, 0.01, 0.25, infs)
    assert np.isfinite(frames.points).all()
