"""The graph tools through MCP (in-memory client over the real headless Blender): schemas,
a scatter -> connect -> sweep workflow by object names, typed errors, the demo's calls."""

from __future__ import annotations

import json

import anyio
import pytest
from mcp import Client

from server.app import create_server, load_tools
from server.config import Settings
from server.tools.base import TOOLS
from server.tools.graph import demo_calls
from tests.mcp_helpers import call_tools

pytestmark = pytest.mark.blender

GRAPH_TOOLS = {
    "scatter_points",
    "connect_points",
    "space_colonization",
    "sweep_graph",
    "build_coronary_tree",
}


run = call_tools


def test_graph_tools_are_listed_with_typed_schemas(clean) -> None:
    async def go() -> dict:
        srv = create_server(Settings(out_dir=clean.settings.out_dir), bridge=clean)
        async with Client(srv) as c:
            return {t.name: t for t in (await c.list_tools()).tools}

    tools = anyio.run(go)
    assert set(tools) >= GRAPH_TOOLS
    for name in GRAPH_TOOLS:
        assert tools[name].output_schema and tools[name].description
    text = json.dumps(tools["connect_points"].input_schema)
    for word in ("plexus", "delaunay", "voronoi", "mst", "d_max", "clip_min", "gap"):
        assert word in text
    sweep = json.dumps(tools["sweep_graph"].input_schema)
    assert "murray_exponent" in sweep and "Murray 1926" in sweep


def test_scatter_connect_sweep_by_object_names(clean) -> None:
    a, b, c = run(
        clean,
        [
            ("scatter_points", {"count": 40, "seed": 2, "name": "Cloud"}),
            ("connect_points", {"points_object": "Cloud", "mode": "mst", "name": "Veins"}),
            ("sweep_graph", {"graph_object": "Veins", "leaf_radius": 0.01, "segments": 6}),
        ],
    )
    assert not (a.is_error or b.is_error or c.is_error), (a, b, c)
    assert a.structured_content["points"]["count"] == 40
    g = b.structured_content["graph"]
    assert (g["nodes"], g["edges"], g["components"], g["is_tree"]) == (40, 39, 1, True)
    assert "39 edges" in b.content[0].text
    s, w = c.structured_content["stats"], c.structured_content["sweep"]
    assert s["watertight"] and s["parts"] == 1 and w["joined"]
    assert w["murray_residual_max"] < 1e-12 and "joined by MANIFOLD" in c.content[0].text


def test_typed_errors_name_the_field_and_change_nothing(clean) -> None:
    run(clean, [("scatter_points", {"count": 10, "name": "Cloud"})])
    before = clean.call("scene_info")[0]["objects"]
    bad = [
        (
            "space_colonization",
            {"attractors_object": "Cloud", "roots": [[0, 0, 0]], "influence_radius": 0.1,
             "kill_distance": 0.2},
        ),
        ("connect_points", {"points_object": "Cloud", "mode": "plexus", "d_max": -1}),
        ("connect_points", {"points_object": "Nope", "mode": "mst"}),
        ("sweep_graph", {"graph_object": "Cloud"}),
    ]  # fmt: skip
    results = run(clean, bad)
    assert all(r.is_error for r in results)
    # A limit in the schema (d_max > 0) is refused by the SDK's own validation, which names
    # the argument in its text; the rest come back as {type, message, field}.
    assert "d_max" in results[1].content[0].text
    fields = [r.structured_content["error"]["field"] for i, r in enumerate(results) if i != 1]
    assert fields == ["kill_distance", "points_object", "graph_object"]
    assert clean.call("scene_info")[0]["objects"] == before


def test_demo_calls_pass_the_tools_own_schemas() -> None:
    load_tools()
    calls = demo_calls()
    names = [n for n, _ in calls]
    assert "build_coronary_tree" in names and "connect_points" in names
    for name, args in calls:
        assert name in TOOLS, name
        TOOLS[name].args(**args)
    tree = next(a for n, a in calls if n == "build_coronary_tree")
    assert ("heart" in tree) == ("build_heart" in TOOLS)


def test_demo_graph_scene_runs_end_to_end(clean) -> None:
    calls = [c for c in demo_calls() if c[0] != "render_preview"]
    calls = [
        (n, {**a, "attractor_count": 300, "segments": 8} if n == "build_coronary_tree" else a)
        for n, a in calls
    ]
    results = run(clean, calls)
    for (name, _), r in zip(calls, results, strict=True):
        assert not r.is_error, (name, r.content[0].text)
    tree = next(r for (n, _), r in zip(calls, results, strict=True) if n == "build_coronary_tree")
    assert tree.structured_content["stats"]["watertight"]
    foam = results[-1].structured_content
    assert foam["stats"]["watertight"] and foam["connect"]["cells"] == 120
