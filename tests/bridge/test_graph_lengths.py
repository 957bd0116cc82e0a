"""connect_points' statistics in float64 from the input points (the mesh holds float32), and
the Voronoi foam's cells per seed, against a real headless Blender.

Independent answers: an O(n^2) Prim over the complete graph in float64, a brute-force pair
scan, and the seeds' own cells.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.distance import pdist, squareform

from recipes import scatter
from tests.bridge.test_graph_tools import prim_mst_length
from tests.core.test_voronoi_cells import boxed_pair
from tests.mcp_helpers import call_tools

pytestmark = pytest.mark.blender


def test_emst_and_plexus_lengths_are_float64_of_the_input_points(clean) -> None:
    pts = np.random.default_rng(12).random((200, 3))  # float64, not float32-representable
    assert not np.array_equal(pts.astype(np.float32).astype(np.float64), pts)
    res, _ = clean.call("connect_points", {"points": pts.tolist(), "mode": "mst", "name": "T"})
    g = res["graph"]
    assert (g["nodes"], g["edges"], g["is_tree"]) == (200, 199, True)
    assert g["total_length"] == pytest.approx(prim_mst_length(pts), rel=1e-12)

    d = squareform(pdist(pts))
    res, _ = clean.call(
        "connect_points", {"points": pts.tolist(), "mode": "plexus", "d_max": 0.2, "name": "P"}
    )
    ii, jj = np.nonzero(np.triu(d < 0.2, 1))
    assert res["graph"]["edges"] == len(ii)
    assert res["graph"]["total_length"] == pytest.approx(d[ii, jj].sum(), rel=1e-12)


def test_the_300_seed_foam_has_a_cell_per_seed_and_warns_of_an_empty_one(clean) -> None:
    pts = scatter.in_ellipsoid(300, np.zeros(3), 1.0, 7)
    res, _ = clean.call(
        "connect_points", {"points": pts.tolist(), "mode": "voronoi", "clip": "sphere",
                           "gap": 0.02, "name": "Foam"},
    )  # fmt: skip
    c, s = res["connect"], res["stats"]
    assert c["cells"] == 300 and c["cells_dropped"] == 0 and s["closed_shells"] == 300
    assert s["watertight"]

    # A pair 0.01 m apart boxed in by six seeds 0.02 m away: gap 0.03 empties the pair's cells.
    seeds = boxed_pair()
    args = {"points": seeds.tolist(), "mode": "voronoi", "clip_min": [0, 0, 0],
            "clip_max": [1, 1, 1], "gap": 0.03, "name": "Pair"}  # fmt: skip
    (out,) = call_tools(clean, [("connect_points", args)])
    assert not out.is_error
    c = out.structured_content["connect"]
    assert c["cells"] == len(seeds) - 2 and c["cells_dropped"] == 2
    assert c["dropped_seeds"] == [64, 65]
    text = out.content[0].text
    assert "WARNING: 2 seed(s) have no cell" in text and "[64, 65]" in text
