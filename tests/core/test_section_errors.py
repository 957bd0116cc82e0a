"""Errors say what is really wrong, naming a field the caller has (issue 11, exact errors)."""

from __future__ import annotations

import numpy as np
import pytest

from recipes import checks, sections
from recipes.errors import InvalidInput
from recipes.frames import rotation_minimizing_frames
from recipes.sweep import sweep


def line(n: int, length: float = 2.0) -> np.ndarray:
    return np.stack([np.zeros(n), np.zeros(n), np.linspace(0, length, n)], axis=1)


@pytest.mark.parametrize(
    "bow_tie",
    [
        [[-1, -1], [1, 1], [1, -1], [-1, 1]],  # signed area exactly 0
        [[0, 0], [2, 2], [2, 0], [0, 3]],  # unequal loops: area not 0
    ],
)
def test_a_self_crossing_section_is_said_to_cross_itself(bow_tie: list) -> None:
    with pytest.raises(InvalidInput) as exc:
        sections.polygon(bow_tie, "section")
    assert exc.value.field == "section"
    assert "crosses itself" in exc.value.message and "edge 0->1" in exc.value.message
    assert "zero area" not in exc.value.message and "on a line" not in exc.value.message


def test_a_bow_tie_section_through_sweep_is_said_to_cross_itself() -> None:
    with pytest.raises(InvalidInput, match="crosses itself") as exc:
        sweep(rotation_minimizing_frames(line(3)), section=[[-1, -1], [1, 1], [1, -1], [-1, 1]])
    assert exc.value.field == "section"


@pytest.mark.parametrize(
    "flat",
    [
        [[0, 0], [1, 0], [2, 0]],
        [[0, 0], [1, 0], [2, 0], [3, 0]],  # its closing edge overlaps the others
        [[0, 0], [1, 1], [3, 3], [2, 2]],  # back and forth along a diagonal
    ],
)
def test_collinear_sections_are_still_zero_area(flat: list) -> None:
    with pytest.raises(InvalidInput, match=r"zero area \(all points on a line\)"):
        sections.polygon(flat, "section")


def test_a_simple_section_still_passes_counter_clockwise() -> None:
    poly = sections.polygon([[0, 0], [0, 1], [1, 1], [1, 0]], "section")
    assert sections.signed_area(poly) == pytest.approx(1.0)


@pytest.mark.parametrize("where", [1, 3])
def test_a_huge_spine_coordinate_names_the_spine_not_initial_normal(where: int) -> None:
    spine = [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 2.0], [1.0, 1.0, 3.0]]
    spine[where][0] = 1e300
    with pytest.raises(InvalidInput) as exc:
        rotation_minimizing_frames(spine)
    assert exc.value.field == f"spine[{where}]"
    assert "below 1e+12 in magnitude" in exc.value.message and "1e+300" in exc.value.message


def test_the_field_name_comes_from_the_caller() -> None:
    with pytest.raises(InvalidInput) as exc:
        rotation_minimizing_frames([[0, 0, 0], [1e300, 0, 0], [0, 1, 1]], field="path")
    assert exc.value.field == "path[1]"
    with pytest.raises(InvalidInput) as exc:
        rotation_minimizing_frames([[0, 0, 0], [0, 0, 0], [0, 1, 1]], field="path")
    assert exc.value.field == "path[1]" and "repeats" in exc.value.message


def test_initial_normal_is_named_only_when_it_was_given() -> None:
    with pytest.raises(InvalidInput) as exc:
        rotation_minimizing_frames(line(4), initial_normal=[0, 0, 1])
    assert exc.value.field == "initial_normal"


def test_large_but_bounded_coordinates_give_the_same_frames() -> None:
    t = np.linspace(0, 6, 50)
    spine = np.stack([np.cos(t), np.sin(t), 0.1 * t], axis=1)
    f0 = rotation_minimizing_frames(spine)
    big = rotation_minimizing_frames(spine * 0.9 * checks.MAX_COORDINATE / np.abs(spine).max())
    assert np.allclose(big.normals, f0.normals, atol=1e-9)


def test_points_max_abs_is_opt_in() -> None:
    assert checks.points([[1e300, 0, 0]], "p").shape == (1, 3)
    with pytest.raises(InvalidInput) as exc:
        checks.points([[0, 0, 0], [0, -2e12, 0]], "p", max_abs=1e12)
    assert exc.value.field == "p[1]" and "2e+12" in exc.value.message


@pytest.mark.parametrize("shape", [(40,), (40, 3), (40, 2)])
def test_the_row_rules_name_the_first_row_that_breaks_them(shape: tuple) -> None:
    """checks.first_nonfinite_row / first_row_beyond: one pass over the whole array, then
    the first breaking row, the same as reducing each row first."""
    rng = np.random.default_rng(7)
    a = rng.uniform(-1, 1, shape)
    assert checks.first_nonfinite_row(a) is None and checks.first_row_beyond(a, 1.0) is None
    assert checks.first_row_beyond(a[:0], 1.0) is None  # no rows
    b = a.copy()
    b[31], b[17] = np.inf, -np.nan  # (a whole row, or one element of a 1-D array)
    assert checks.first_nonfinite_row(b) == 17
    c = a.copy()
    c[29] = -5.0
    c[12] = 1.5
    assert checks.first_row_beyond(c, 2.0) == 29 and checks.first_row_beyond(c, 1.0) == 12
    if len(shape) == 2:  # one coordinate of a row is enough
        d = a.copy()
        d[23, -1] = np.nan
        assert checks.first_nonfinite_row(d) == 23
        d[23, -1] = -3.0
        assert checks.first_row_beyond(d, 2.0) == 23
    with pytest.raises(InvalidInput) as exc:
        checks.points(np.c_[b.reshape(40, -1)[:, :1], np.zeros((40, 2))], "spine")
    assert exc.value.field == "spine[17]" and "finite" in exc.value.message
