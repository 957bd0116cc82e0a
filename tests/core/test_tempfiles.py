"""Staged files (blender_bridge/tempfiles.py, which imports no bpy): written through a fresh
folder, published over the target only as the plain file written, on every platform (the
POSIX-only checks, a symlink swap and the folder's mode, are in tests/bridge/test_security.py)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from blender_bridge import tempfiles


def test_a_staged_file_is_published_over_the_target_and_nothing_is_left(tmp_path: Path) -> None:
    target = tmp_path / "out.stl"
    target.write_bytes(b"old")
    with tempfiles.staged(target) as tmp:
        assert tmp.parent.parent == tmp_path and tmp.name == "out.stl" and tmp.exists()
        tmp.write_bytes(b"mesh")
        tempfiles.publish(tmp, target)
    assert target.read_bytes() == b"mesh"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.stl"]


def test_a_staged_file_with_a_second_link_is_never_published(tmp_path: Path) -> None:
    """A hard link planted beside it would let someone else's name see what is published."""
    target = tmp_path / "out.glb"
    with pytest.raises(OSError, match="no longer the plain file"), tempfiles.staged(target) as tmp:
        tmp.write_bytes(b"mesh")
        os.link(tmp, tmp_path / "planted")
        tempfiles.publish(tmp, target)
    assert not target.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["planted"]
