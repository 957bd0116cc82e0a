"""Files Blender must write to disk before we can send them (renders, screenshots)."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from typing import Any


def written_bytes(write: Callable[[str], Any], suffix: str, prefix: str) -> tuple[bytes, Any]:
    """Call write(path) on a fresh temporary path, return (the file's bytes, what write
    returned); the file is removed in every case. Blender's render and screenshot operators
    only write files, and in background mode a render result's pixels are not readable."""
    fd, path = tempfile.mkstemp(suffix=suffix, prefix=prefix)
    os.close(fd)
    try:
        status = write(path)
        with open(path, "rb") as f:
            return f.read(), status
    finally:
        try:
            os.remove(path)
        except OSError:
            pass
