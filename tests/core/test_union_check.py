"""recipes.union.union_problems on measured numbers with known verdicts."""

from __future__ import annotations

import numpy as np

from recipes.union import union_problems

PARTS = np.array([1.0, 0.5])


def stats(**kw):
    st = {"watertight": True, "volume": 1.2, "boundary_edges": 0, "non_manifold_edges": 0,
          "inconsistent_edges": 0, "parts": 1}  # fmt: skip
    st.update(kw)
    return st


def test_a_real_union_has_no_problem():
    assert union_problems(stats(), PARTS, 1) == []
    # The sum and the largest part are both allowed exactly.
    assert union_problems(stats(volume=1.5), PARTS, 1) == []
    assert union_problems(stats(volume=1.0), PARTS, 1) == []


def test_open_or_empty_results():
    (p,) = union_problems(stats(watertight=False, boundary_edges=4), PARTS, 1)
    assert p.startswith("not closed (4 boundary")
    assert union_problems(stats(volume=None), PARTS, 1) == ["volume None is not positive"]
    assert union_problems(stats(volume=-1.0), PARTS, 1) == ["volume -1.0 is not positive"]


def test_volume_outside_the_bounds():
    (p,) = union_problems(stats(volume=1.6), PARTS, 1)
    assert "exceeds the parts' sum 1.5" in p
    (p,) = union_problems(stats(volume=0.9), PARTS, 1)
    assert "below the largest part's" in p


def test_unmerged_pieces_counted_by_solid_pieces_when_given():
    (p,) = union_problems(stats(parts=2), PARTS, 1)
    assert p.startswith("2 pieces where the graph has 1 connected component(s)")
    # Two shells, one of them an enclosed void: one solid piece, a union.
    assert union_problems(stats(parts=2, solid_pieces=1), PARTS, 1) == []
    assert union_problems(stats(parts=2), PARTS, 2) == []
