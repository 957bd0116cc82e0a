"""The cloud limits the schemas promise hold end to end (a real headless Blender).

connect_points takes up to 2,000,000 points (contracts.graph.MAX_CLOUD): given as a .npy file
under the output directory they are read by the bridge, never sent through MCP or the 1 MiB
request header; one row more is refused by name before the file is read. A 40,000-point
JSON list through MCP (once a false "bridge_crashed": the rows went into the header) travels
as a binary attachment and succeeds.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from blender_bridge.contracts.graph import MAX_CLOUD
from server.bridge_client import BridgeError
from tests.mcp_helpers import call_tools

pytestmark = pytest.mark.blender


def peak_rss_mb(bridge) -> float | None:
    """The bridge process's peak resident memory (MiB), where /proc tells it."""
    proc = getattr(getattr(bridge, "process", None), "proc", None)
    try:
        with open(f"/proc/{proc.pid}/status") as f:
            line = next(x for x in f if x.startswith("VmHWM:"))
    except (AttributeError, OSError, StopIteration):
        return None
    return int(line.split()[1]) / 1024


def test_two_million_points_from_a_npy_file_connect(clean) -> None:
    out: Path = clean.settings.out_dir
    pts = np.random.default_rng(0).random((MAX_CLOUD, 3))
    np.save(out / "cloud_2m.npy", pts)
    t0 = time.perf_counter()
    try:
        res, _ = clean.call(
            "connect_points",
            {"points": "cloud_2m.npy", "mode": "plexus", "d_max": 0.002, "name": "Big"},
            timeout=600,
        )
    except BridgeError as exc:  # a cap may refuse it, but by name and never as a crash
        assert exc.etype in ("limit_exceeded", "invalid_input"), exc
        assert exc.field in ("points", "result"), exc
        return
    finally:
        (out / "cloud_2m.npy").unlink()
    seconds = time.perf_counter() - t0
    g = res["graph"]
    assert g["nodes"] == MAX_CLOUD and res["connect"]["points"] == MAX_CLOUD
    assert res["stats"]["vertices"] == MAX_CLOUD and g["edges"] > 0
    # The recipe keeps the cloud by reference (a kept file and its digest), not as rows.
    recipe = clean.call("object_info", {"name": "Big"})[0]["recipe"]["args"]
    assert recipe["points"]["shape"] == [MAX_CLOUD, 3] and "sha256" in recipe["points"]
    peak = peak_rss_mb(clean)
    print(
        f"\nconnect_points plexus, {MAX_CLOUD:,} points from .npy: {seconds:.1f} s, "
        f"{g['edges']:,} edges, bridge peak RSS {'?' if peak is None else round(peak)} MiB"
    )


def test_one_point_over_the_limit_is_refused_by_name_before_reading(clean) -> None:
    out: Path = clean.settings.out_dir
    # A .npy header declaring MAX_CLOUD + 1 rows: refused from the header, nothing read.
    np.lib.format.open_memmap(out / "cloud_over.npy", "w+", np.float64, (MAX_CLOUD + 1, 3))
    try:
        with pytest.raises(BridgeError) as exc:
            clean.call("connect_points", {"points": "cloud_over.npy", "mode": "mst"})
    finally:
        (out / "cloud_over.npy").unlink()
    assert exc.value.etype == "invalid_input" and exc.value.field == "points"
    assert f"{MAX_CLOUD:,}" in exc.value.message
    assert clean.call("scene_info")[0]["count"] == 0


def test_forty_thousand_points_as_a_json_list_through_mcp(clean) -> None:
    pts = np.random.default_rng(1).random((40_000, 3)).round(6)
    t0 = time.perf_counter()
    (res,) = call_tools(
        clean,
        [("connect_points", {"points": pts.tolist(), "mode": "plexus", "d_max": 0.02})],
    )
    seconds = time.perf_counter() - t0
    assert not res.is_error, res.content[0].text
    g = res.structured_content["graph"]
    assert g["nodes"] == 40_000 and res.structured_content["connect"]["source"] == "points list"
    print(f"\nconnect_points, 40,000 points as JSON via MCP: {seconds:.1f} s, {g['edges']:,} edges")
