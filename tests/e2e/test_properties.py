"""Property-based: random valid and invalid tool arguments never crash the server or bridge.

Invalid arguments get a validation error naming the field; valid ones build a mesh whose
statistics are consistent; either way the scene holds exactly what succeeded.
"""

from __future__ import annotations

import math

import anyio
import pytest
from hypothesis import HealthCheck, Phase, example, given, settings
from hypothesis import strategies as st
from mcp import Client

from server.app import create_server
from server.config import Settings
from tests.mcp_helpers import call_tools

pytestmark = pytest.mark.blender

finite = st.floats(min_value=-10, max_value=10, allow_nan=False, allow_infinity=False)
anything = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.lists(st.integers(), max_size=3),
)
point = st.tuples(finite, finite, finite).map(list)
spine = st.lists(point, min_size=0, max_size=40)
vessel_args = st.fixed_dictionaries(
    {"spine": spine},
    optional={
        "radius": st.one_of(st.floats(min_value=-1, max_value=2, allow_nan=False), anything),
        "segments": st.one_of(st.integers(-5, 600), anything),
        "closed": st.one_of(st.booleans(), anything),
        "caps": st.one_of(st.none(), st.booleans()),
        "section": st.one_of(st.none(), st.lists(st.tuples(finite, finite).map(list), max_size=8)),
        "name": st.one_of(st.text(min_size=0, max_size=70), anything),
        "builder": st.sampled_from(["geometry_nodes", "numpy", "bogus"]),
    },
)


run = call_tools


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(args=vessel_args)
@example(args={"spine": [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 5.960464477539063e-08]]})
def test_random_build_vessel_arguments_never_crash(clean, args) -> None:
    before = clean.call("scene_info")[0]["count"]
    (res,) = run(clean, [("build_vessel", args)])
    after = clean.call("scene_info")[0]["count"]
    if res.is_error:
        text = res.content[0].text
        # A validation error or a typed error value naming what is wrong, never a bare crash.
        assert "invalid_input" in text or "limit_exceeded" in text or "validation error" in text, (
            text
        )
        assert "Error executing tool build_vessel" not in text or "validation error" in text
        assert after == before  # nothing created
    else:
        s = res.structured_content["stats"]
        assert after == before + 1
        assert s["vertices"] > 0 and math.isfinite(s["area"])
        # watertight also needs every face of non-zero width (recipes/measure.py): a spine
        # step below float32's resolution (Hypothesis found [1, 0, 6e-8] after [1, 0, 0])
        # gives a closed, manifold tube with zero-width faces, honestly not watertight
        closed = s["boundary_edges"] == 0 and s["is_manifold"]
        assert s["watertight"] == (closed and s["degenerate_faces"] == 0)


small = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-3, 40),
    st.floats(-2, 2, allow_nan=False),
    st.text(max_size=6),
    st.lists(st.one_of(st.integers(-2, 5), st.floats(-1, 1, allow_nan=False)), max_size=3),
)
_SCHEMAS: dict[str, list[str]] = {}


def tool_properties(bridge) -> dict[str, list[str]]:
    """Every registered tool with its argument names, read from the server's own schemas."""
    if not _SCHEMAS:

        async def go() -> None:
            srv = create_server(Settings(out_dir=bridge.settings.out_dir), bridge=bridge)
            async with Client(srv) as c:
                for t in (await c.list_tools()).tools:
                    _SCHEMAS[t.name] = sorted(t.input_schema.get("properties", {}))

        anyio.run(go)
    return _SCHEMAS


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
    phases=[Phase.explicit, Phase.reuse, Phase.generate],  # each example runs Blender: no shrinking
)
@given(data=st.data())
def test_random_arguments_to_every_tool_never_crash(clean, data) -> None:
    """Each of the server's tools, with random (mostly invalid) values for its own arguments
    and an unknown one: an error value or a result, and a bridge that still answers."""
    schemas = tool_properties(clean)
    name = data.draw(st.sampled_from(sorted(schemas)), label="tool")
    keys = [*schemas[name], "not_an_argument"]
    args = data.draw(st.dictionaries(st.sampled_from(keys), small, max_size=5), label="args")
    (res,) = run(clean, [(name, args)])
    if res.is_error:
        assert res.content and res.content[0].text
        if "not_an_argument" in args and "validation error" not in res.content[0].text:
            # Past the schema's own checks, our wrapper names the unknown argument.
            assert "not_an_argument" in res.content[0].text
    assert clean.call("ping")[0]["pong"]
