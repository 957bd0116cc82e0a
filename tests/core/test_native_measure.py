"""mesh_stats by the compiled kernels (recipes/native/src/measure.c) equals the numpy path,
number for number and bit for bit, on test_measure_fast's meshes and on nasty ones.

Both paths are called directly (`measure._native_stats`, `measure._numpy_mesh_stats`), and the
kernel also with its closed-vertex fast case switched off (general_only), so the two kernel
cases are checked against each other too. Equality is `==` on the dicts and on their repr
(which tells -0.0 from 0.0 and shows NaN), and against test_measure_fast's reference.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from recipes import measure, native
from recipes.frames import rotation_minimizing_frames
from recipes.mesh import MeshArrays
from recipes.primitives import unit_icosphere
from recipes.sections import circle
from recipes.sweep import sweep

from .test_measure_fast import (
    CASES,
    CUBE_F,
    CUBE_V,
    _as_blender,
    _cube,
    _tube,
    reference_mesh_stats,
)


@pytest.fixture(scope="module", autouse=True)
def kernels() -> None:
    """The library built (as setup builds it); skip where no compiler can."""
    if native.function("bp_mesh_topology", native.I64) is None:
        if shutil.which("cc") is None and shutil.which("gcc") is None:
            pytest.skip("no C compiler: mesh_stats has only its numpy path here")
        native.build(force=True)
        native._lib, native._tried = None, False
    if native.function("bp_mesh_topology", native.I64) is None:
        pytest.skip("kernel library not loadable (BP_NATIVE=0?)")


def _same(got: dict[str, Any] | None, want: dict[str, Any]) -> None:
    assert got is not None
    assert repr(got) == repr(want)  # bit for bit, signed zeros and NaN included
    if "nan" not in repr(want):
        assert got == want


def _check(mesh: MeshArrays, volume_always: bool = False, reference: bool = True) -> None:
    with np.errstate(all="ignore"):  # NaN and infinities in some
        _check_quiet(mesh, volume_always, reference)


@contextmanager
def _aside(vertices: int) -> Iterator[None]:
    """measure._ASIDE set to vertices: 0 sends every mesh's positions and geometry to the
    worker thread, beside the topology."""
    kept = measure._ASIDE
    measure._ASIDE = vertices
    try:
        yield
    finally:
        measure._ASIDE = kept


def _check_quiet(mesh: MeshArrays, volume_always: bool, reference: bool) -> None:
    want = measure._numpy_mesh_stats(mesh, volume_always=volume_always)
    _same(measure._native_stats(mesh, volume_always=volume_always), want)
    _same(measure._native_stats(mesh, volume_always=volume_always, general_only=True), want)
    with _aside(0):
        _same(measure._native_stats(mesh, volume_always=volume_always), want)
    if reference:
        _same(reference_mesh_stats(mesh, volume_always=volume_always), want)


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("volume_always", [False, True])
def test_the_kernels_equal_numpy_on_test_measure_fasts_meshes(
    name: str, volume_always: bool
) -> None:
    _check(CASES[name], volume_always)


def _faces(v: Any, faces: list[list[int]], edges: Any = None) -> MeshArrays:
    sizes = np.array([len(f) for f in faces], np.int32)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int32) if faces else sizes
    cv = np.array([i for f in faces for i in f], np.int32)
    e = np.zeros((0, 2), np.int32) if edges is None else np.asarray(edges, np.int32)
    return MeshArrays(np.asarray(v, float), cv, starts, sizes, e)


def _cone(n: int, closed: bool = True) -> MeshArrays:
    """n triangles about an apex (valence n), and the base as one n-gon when closed."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    v = np.vstack([[0.0, 0.0, 1.0], np.stack([np.cos(t), np.sin(t), 0 * t], 1)])
    faces = [[0, 1 + i, 1 + (i + 1) % n] for i in range(n)]
    if closed:
        faces.append(list(range(n, 0, -1)))
    return _faces(v, faces)


def _tetra(offset: Any = 0.0) -> tuple[np.ndarray, list[list[int]]]:
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float) + offset
    return v, [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]


def _soup(n_faces: int, n_vertices: int, seed: int) -> MeshArrays:
    """Random triangles and quads over few vertices: every kind of non-manifold at once."""
    rng = np.random.default_rng(seed)
    v = rng.integers(0, 4, (n_vertices, 3)).astype(float)  # a coarse grid: many coincide
    faces = [
        list(rng.choice(n_vertices, rng.integers(3, 5), replace=False)) for _ in range(n_faces)
    ]
    edges = rng.integers(0, n_vertices, (n_faces // 3, 2))
    return _faces(v, faces, edges)


def _bench_tube(rings: int) -> MeshArrays:
    """benchmarks/bench_unique.py's tube (32 sides, caps), shorter."""
    t = np.linspace(0, 1, rings)
    pts = np.stack([np.cos(40 * t), np.sin(40 * t), 4 * t], axis=1)
    return sweep(rotation_minimizing_frames(pts), section=circle(32), radius=0.05, caps=True)


def _shuffled(mesh: MeshArrays, seed: int) -> MeshArrays:
    """The same mesh with its vertices numbered at random (no locality left)."""
    perm = np.random.default_rng(seed).permutation(mesh.n_vertices)
    inv = np.argsort(perm).astype(np.int32)
    return replace(
        mesh,
        vertices=mesh.vertices[perm],
        corner_verts=inv[mesh.corner_verts],
        edges=inv[mesh.edges],
    )


def _nasty() -> dict[str, MeshArrays]:
    tv, tf = _tetra()
    tv2, tf2 = _tetra([1.0, 0.0, 0.0])  # shares the position of vertex 1 with the first
    tf2_shared = [[1 if i == 0 else i + 4 for i in f] for f in tf2]  # and its index
    two_tetra = np.vstack([tv, tv2])
    sphere_v, sphere_f = unit_icosphere(2)
    sphere = MeshArrays.from_faces(sphere_v, sphere_f)
    perm = np.random.default_rng(3).permutation(len(sphere_v))
    inv = np.argsort(perm)
    tube = _tube(60)
    needle = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 1e-9], [0, 1, 0]], float)
    signed_zero = CUBE_V.copy() - 0.0
    signed_zero[CUBE_V == 0.0] = -0.0
    nan_cube = CUBE_V.copy()
    nan_cube[3, 1] = np.nan
    tri_v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    n = len(sphere_v)
    return {
        "single_triangle": _faces(tri_v, [[0, 1, 2]]),
        "two_sided_triangle": _faces(tri_v, [[0, 1, 2], [0, 2, 1]]),  # closed, zero volume
        "bowtie_open": _faces(
            np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], float),
            [[0, 1, 2], [0, 3, 4]],
        ),
        "bowtie_closed": _faces(two_tetra, tf + tf2_shared),  # two tetrahedra on one vertex
        "tetra_pair_coincident": _faces(two_tetra, tf + [[i + 4 for i in f] for f in tf2]),
        "non_manifold_fin": _faces(  # a cube with a fin on one edge: 3 faces there
            np.vstack([CUBE_V, [[0.5, -1.0, 0.0], [0.5, -1.0, 1.0]]]),
            [list(f) for f in CUBE_F] + [[0, 1, 9, 8]],
        ),
        "flipped_two": _cube(faces=np.vstack([CUBE_F[:4], CUBE_F[4:, ::-1]])),
        "duplicate_face": _cube(faces=np.vstack([CUBE_F, CUBE_F[:1]])),
        "opposite_duplicate_face": _cube(faces=np.vstack([CUBE_F, CUBE_F[:1, ::-1]])),
        "zero_area_needle": _faces(needle, [[0, 1, 2], [0, 2, 3]]),
        "collapsed_triangle": _faces(tri_v, [[0, 1, 1]]),  # an edge from a vertex to itself
        "repeated_corner_quad": _faces(tri_v, [[0, 1, 1, 2]]),
        "one_and_two_gons": _faces(
            tri_v, [[0], [1, 2], [0, 1, 2]], edges=[[0, 0], [2, 1], [1, 1], [0, 2]]
        ),
        "open_boundary_strip": _faces(
            np.array([[i, j, 0] for i in range(4) for j in range(2)], float),
            [[2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1] for i in range(3)],
        ),
        "cone_12": _cone(12),
        "cone_40": _cone(40),  # valence 40: past the fast case's 16 and the insertion sort
        "cone_300_open": _cone(300, closed=False),
        "big_ngon_prism": MeshArrays.concatenate([_cone(257), _cube(3.0)]),
        "quads_and_ngon": _cube(faces=CUBE_F[:5]),
        "sphere_permuted": MeshArrays.from_faces(sphere_v[perm], inv[sphere_f]),
        "sphere_three_coincide": _faces(  # vertex 0 = n = n + 1, n + 1 a wire's end
            np.vstack([sphere_v, sphere_v[[0, 0]], [[5, 5, 5], [6, 5, 5]]]),
            [list(f) for f in sphere_f] + [[0, 1, n]],  # n a fin's vertex: in the sphere's piece
            edges=[[n + 1, n + 2], [n + 2, n + 3], [n + 3, n + 1]],
        ),
        "tube_reversed_edges": _as_blender(tube, np.array([[40, 1], [1, 40], [5, 5], [5, 5]])),
        "tube_edges_reversed": replace(_as_blender(tube), edges=_as_blender(tube).edges[:, ::-1]),
        "tube_duplicate_edges": _as_blender(tube, _as_blender(tube).edges[:50]),
        "wire_loops_and_loose": _faces(
            np.zeros((6, 3)) + np.arange(6)[:, None], [], edges=[[0, 1], [1, 2], [2, 0], [4, 4]]
        ),
        "signed_zero_cube": MeshArrays.from_faces(signed_zero, CUBE_F),
        "nan_cube": MeshArrays.from_faces(nan_cube, CUBE_F),
        "inf_cube": MeshArrays.from_faces(
            np.where(CUBE_V == 1.0, np.float32(np.inf), CUBE_V), CUBE_F
        ),
        "huge_and_tiny": MeshArrays.from_faces(CUBE_V * 3e38 + 1e-38, CUBE_F),
        "soup_small": _soup(40, 12, 1),
        "soup_large": _soup(3000, 400, 2),
        "empty_with_loose_vertices": MeshArrays(vertices=np.ones((4, 3))),
        "sphere": sphere,
        "tube_64k_as_read": _as_blender(_bench_tube(2000)),
        "tube_64k_vertices_shuffled": _shuffled(_as_blender(_bench_tube(2000)), 4),
    }


NASTY = _nasty()


@pytest.mark.parametrize("name", sorted(NASTY))
@pytest.mark.parametrize("volume_always", [False, True])
def test_the_kernels_equal_numpy_on_nasty_meshes(name: str, volume_always: bool) -> None:
    _check(NASTY[name], volume_always, reference="nan" not in name and "inf" not in name)


@pytest.mark.parametrize("name", sorted(CASES) + sorted(NASTY))
def test_the_topologys_own_shell_count_is_bp_mesh_shells_without_zero_width_faces(
    name: str,
) -> None:
    """bp_mesh_topology's ninth result (the pieces with a face and no bad edge) is what
    bp_mesh_shells counts from the same pieces when no face is of zero width: _native_stats
    takes it where no face is of zero width and no vertices coincide."""
    mesh = CASES.get(name) or NASTY[name]
    P, I64 = native.P, native.I64
    topology = native.function("bp_mesh_topology", I64, I64, I64, P, P, I64, P, I64, P, I64,
                               P, P, P)  # fmt: skip
    shells = native.function("bp_mesh_shells", I64, I64, I64, P, P, P, P, P)
    nv, nf = len(mesh.vertices), len(mesh.face_sizes)
    part, bad, out = np.empty(nv, np.int32), np.empty(nv, np.uint8), np.zeros(9, np.int64)
    status = topology(
        nv, nf, mesh.face_starts.ctypes.data, mesh.face_sizes.ctypes.data,
        len(mesh.corner_verts), mesh.corner_verts.ctypes.data, len(mesh.edges),
        mesh.edges.ctypes.data, 0, part.ctypes.data, bad.ctypes.data, out.ctypes.data,
    )  # fmt: skip
    if status < 0:  # a layout the kernels decline (the numpy path answers)
        return
    none = np.zeros(nf, np.uint8)
    got = shells(nv, nf, mesh.face_starts.ctypes.data, mesh.corner_verts.ctypes.data,
                 part.ctypes.data, none.ctypes.data, bad.ctypes.data)  # fmt: skip
    assert out[8] == got


def test_the_nasty_meshes_are_what_they_say() -> None:
    s = {k: measure.mesh_stats(m) for k, m in NASTY.items()}
    assert s["bowtie_closed"]["non_manifold_vertices"] == 1
    assert s["bowtie_closed"]["boundary_edges"] == 0 and s["bowtie_closed"]["volume"] is None
    assert s["bowtie_open"]["non_manifold_vertices"] == 1
    assert s["non_manifold_fin"]["non_manifold_edges"] == 1
    assert s["flipped_two"]["inconsistent_edges"] > 0
    assert s["opposite_duplicate_face"]["non_manifold_edges"] == 4
    assert s["zero_area_needle"]["degenerate_faces"] >= 1
    assert s["collapsed_triangle"]["degenerate_faces"] == 1
    assert s["tetra_pair_coincident"]["coincident_vertices"] == 1
    assert s["tetra_pair_coincident"]["closed_shells"] == 2  # coincide across pieces only
    assert s["sphere_three_coincide"]["coincident_vertices"] == 2
    assert s["sphere_three_coincide"]["wire_edges"] == 3
    assert s["sphere_three_coincide"]["closed_shells"] == 0  # 0 and n coincide in one piece
    assert s["tube_reversed_edges"]["wire_edges"] == 2  # 1-13 once, 5-5 once
    assert s["tube_duplicate_edges"]["wire_edges"] == 0
    assert s["wire_loops_and_loose"]["wire_edges"] == 4
    assert s["wire_loops_and_loose"]["loose_vertices"] == 2
    assert s["sphere"]["watertight"] and s["sphere_permuted"]["watertight"]
    assert s["cone_40"]["watertight"] and not s["cone_300_open"]["watertight"]


def test_signed_zeros_of_the_bounds_are_numpys() -> None:
    v = np.array([[0.0, -0.0, 1.0], [-0.0, 0.0, 1.0], [0.0, 0.0, -0.0], [-0.0, -0.0, 0.0]])
    for order in ([0, 1, 2, 3], [3, 2, 1, 0], [1, 3, 0, 2]):
        m = MeshArrays.from_faces(v[order], np.array([[0, 1, 2], [0, 2, 3]]))
        _same(measure._native_stats(m), measure._numpy_mesh_stats(m))


def test_inputs_the_kernels_decline_go_to_numpy() -> None:
    cube = _cube()
    bad_index = replace(cube, corner_verts=np.where(cube.corner_verts == 7, 8, cube.corner_verts))
    negative = replace(cube, corner_verts=np.where(cube.corner_verts == 7, -1, cube.corner_verts))
    bad_edge = replace(cube, edges=np.array([[0, 9]]))
    gap = replace(cube, face_starts=cube.face_starts + 1)
    no_corner = MeshArrays(CUBE_V, np.arange(3), np.array([0, 3]), np.array([3, 0]))
    for m in (bad_index, negative, bad_edge, gap, no_corner):
        assert measure._native_stats(m) is None
        with _aside(0):  # the geometry, beside the topology, checks the layout itself
            assert measure._native_stats(m) is None
    doubles = _cube()
    doubles.vertices = doubles.vertices.astype(np.float64)  # not MeshArrays' own dtype
    assert measure._native_stats(doubles) is None
    assert measure.mesh_stats(doubles) == measure._numpy_mesh_stats(doubles)
    for m in (bad_index, negative, no_corner):  # numpy's answer, here its error, as before
        with pytest.raises((IndexError, ValueError)):
            measure._numpy_mesh_stats(m)
        with pytest.raises((IndexError, ValueError)):
            measure.mesh_stats(m)


def test_mesh_stats_takes_the_kernels_and_bp_native_0_the_numpy_path(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    mesh = CASES["tube_as_read"]
    want = measure._numpy_mesh_stats(mesh)

    def refuse(*args: Any, **kw: Any) -> None:
        raise AssertionError("numpy path taken")

    with monkeypatch.context() as mp:
        mp.setattr(measure, "_numpy_mesh_stats", refuse)
        assert measure.mesh_stats(mesh) == want
    monkeypatch.setenv("BP_NATIVE", "0")
    monkeypatch.setattr(native, "_lib", None)
    monkeypatch.setattr(native, "_tried", False)
    assert measure._native_stats(mesh) is None
    assert measure.mesh_stats(mesh) == want
