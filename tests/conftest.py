"""Shared fixtures: a real headless Blender bridge (the bpy wheel), started once per session."""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Iterator
from pathlib import Path

import pytest

HAS_BPY = importlib.util.find_spec("bpy") is not None


def require_blender() -> None:
    """Skip without the bpy wheel, except in CI (BP_REQUIRE_BLENDER=1), where it must be there."""
    if not HAS_BPY:
        if os.environ.get("BP_REQUIRE_BLENDER") == "1":
            pytest.fail("the bpy wheel is required (BP_REQUIRE_BLENDER=1) but not installed")
        pytest.skip("needs the bpy wheel (make test installs it)")


@pytest.fixture(scope="session")
def out_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("bp_out")


@pytest.fixture(scope="session")
def bridge(out_dir: Path) -> Iterator[object]:
    """A Bridge (server side) owning a real headless Blender child process."""
    require_blender()
    from server.bridge import Bridge
    from server.config import Settings

    b = Bridge(Settings(out_dir=out_dir, bridge_host=None, bridge_port=None, bridge_token=None))
    b.start()
    yield b
    b.stop()


@pytest.fixture
def clean(bridge: object) -> object:
    """The session bridge with an empty scene."""
    bridge.call("clear_scene")  # type: ignore[attr-defined]
    return bridge


def pytest_collection_finish(session: pytest.Session) -> None:
    """Begin the kernels' cross builds once the tests are collected, when any test of
    tests/core/test_native_targets.py is selected: zig's first build for a Windows target
    takes minutes, which then pass while the tests before it run."""
    for item in session.items:
        if item.nodeid.startswith("tests/core/test_native_targets.py::"):
            item.module.start_builds()
            return
