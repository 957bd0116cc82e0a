"""The headless bridge's journal: the scene saved after every completed change.

Written atomically (a temporary file, then a rename), so a crash in the middle of a save
leaves the previous journal intact. When the server restarts a crashed bridge it passes
--restore, and the new bridge reopens the last saved scene: every object completed before the
crash is still there.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import bpy

log = logging.getLogger(__name__)


def save(path: Path) -> None:
    """Save the current scene to path atomically (copy=True: the session keeps no filepath)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.blend")
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp), copy=True, check_existing=False, compress=False)
    os.replace(tmp, path)


def restore(path: Path) -> int:
    """Reopen the journal if it exists; return the number of objects restored (-1: none)."""
    if not path.exists():
        return -1
    bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False)
    n = len(bpy.context.scene.objects)
    log.info("restored %d object(s) from %s", n, path)
    return n
