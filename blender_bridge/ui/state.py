"""The add-on's state: the running host, why the last start failed, and the token.

One module-level `addon` holds what the operators, the panel and the handlers share (Blender
calls each of them separately, so there is nowhere else to keep it). Here too: the preferences
as the bridge reads them (`prefs`, with `Defaults` when they are not registered), the
extension's own folder, the token file and the output folder.
"""

from __future__ import annotations

import os
import secrets
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import bpy

from ..timer_host import DEFAULT_HOST, TimerHost

DEFAULT_PORT = 47615  # fixed by default, so the MCP server's settings stay valid across restarts
TOKEN_FILE = "bridge-token"


@dataclass
class AddonState:
    package: str = ""  # the extension's module name, e.g. bl_ext.user_default.blender_procedural
    host: TimerHost | None = None
    error: str = ""  # why the last start failed, shown in the panel
    token: str = ""  # cached: the panel shows it on every redraw
    classes: list[type] = field(default_factory=list)


addon = AddonState()


@dataclass(frozen=True)
class Defaults:
    """What start_bridge uses when the preferences are not registered (tests, scripts)."""

    host: str = DEFAULT_HOST
    port: int = DEFAULT_PORT
    out_dir: str = ""
    max_vertices: int = 5_000_000
    start_with_blender: bool = False


def prefs() -> Any:
    """The extension's preferences, or Defaults when they are not registered."""
    entry = bpy.context.preferences.addons.get(addon.package) if addon.package else None
    return entry.preferences if entry is not None and entry.preferences else Defaults()


def config_dir() -> Path:
    """This extension's own writable folder (token, default output); created on demand."""
    try:
        return Path(bpy.utils.extension_path_user(addon.package, create=True))
    except (ValueError, AttributeError):  # not an extension (a script, a test, Blender < 4.2)
        return Path(bpy.utils.user_resource("CONFIG", path="blender_procedural", create=True))


def load_token(renew: bool = False) -> str:
    """The bridge token, kept in a file only this user can read; made on first use."""
    if addon.token and not renew:
        return addon.token
    path = config_dir() / TOKEN_FILE
    if not renew:
        try:
            addon.token = path.read_text(encoding="utf-8").strip()
        except FileNotFoundError:
            addon.token = ""
        if addon.token:
            return addon.token
    token = secrets.token_urlsafe(32)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    # Also when an older file had wider permissions. Windows' Python before 3.13 (Blender
    # 4.2 to 5.0) has no fchmod, and a file's mode bits mean nothing there: the folder's
    # ACLs (the user's own profile) keep it private.
    if hasattr(os, "fchmod"):
        os.fchmod(fd, 0o600)
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(token)
    addon.token = token
    return token


def output_dir() -> Path:
    """Where exports go: the preference, or an `out` folder in the extension's own folder."""
    chosen = prefs().out_dir
    path = Path(bpy.path.abspath(chosen)) if chosen else config_dir() / "out"
    path.mkdir(parents=True, exist_ok=True)
    return path.resolve()
