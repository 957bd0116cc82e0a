"""Server settings, from environment variables (MCP clients pass env when they launch us)."""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from pathlib import Path


def env_flag(name: str) -> bool:
    """True only for an explicit yes (1, true, yes, on): anything else, unset included, is off."""
    return os.environ.get(name, "").strip().lower() in {"1", "true", "yes", "on"}


def parse_groups(text: str) -> list[str] | None:
    """'kinematic, scene' -> ["kinematic", "scene"]; empty -> None (every group)."""
    groups = [g.strip() for g in text.split(",") if g.strip()]
    return groups or None


@dataclass
class Settings:
    """Where files go, which bridge to use, and the limits of a call.

    BP_OUT_DIR          output directory for exports, previews and logs (default ./out)
    BP_BRIDGE_HOST/PORT/TOKEN  attach to a running bridge instead of starting one
    BP_BLENDER_PYTHON   the Python that has the bpy wheel (default: this interpreter)
    BP_MAX_VERTICES     cap on the vertices of one result (default 5,000,000)
    BP_CALL_TIMEOUT     seconds one bridge call may take (default 300)
    BP_ALLOW_CODE       1/true enables execute_blender_code, arbitrary Python in Blender (default off)
    BP_TOOLS            comma-separated tool groups to list (default all)
    BP_PRESTART         0: `serve` starts Blender at the first call, not at once
    BP_MAX_MESSAGE_BYTES  longest MCP message accepted on stdio; longer ones are refused unread
                        (default 67108864, 64 MiB)
    """

    out_dir: Path = field(
        default_factory=lambda: Path(os.environ.get("BP_OUT_DIR", "out")).resolve()
    )
    bridge_host: str | None = field(default_factory=lambda: os.environ.get("BP_BRIDGE_HOST"))
    bridge_port: int | None = field(
        default_factory=lambda: (
            int(os.environ["BP_BRIDGE_PORT"]) if os.environ.get("BP_BRIDGE_PORT") else None
        )
    )
    bridge_token: str | None = field(default_factory=lambda: os.environ.get("BP_BRIDGE_TOKEN"))
    blender_python: str = field(
        default_factory=lambda: os.environ.get("BP_BLENDER_PYTHON", sys.executable)
    )
    max_vertices: int = field(
        default_factory=lambda: int(os.environ.get("BP_MAX_VERTICES", "5000000"))
    )
    call_timeout: float = field(
        default_factory=lambda: float(os.environ.get("BP_CALL_TIMEOUT", "300"))
    )
    allow_code: bool = field(default_factory=lambda: env_flag("BP_ALLOW_CODE"))
    tool_groups: list[str] | None = field(
        default_factory=lambda: parse_groups(os.environ.get("BP_TOOLS", ""))
    )
    max_message_bytes: int = field(
        default_factory=lambda: int(os.environ.get("BP_MAX_MESSAGE_BYTES", str(64 * 1024 * 1024)))
    )
    #: `serve --restore`: the first bridge reopens the newest readable journal of an earlier
    #: session (server/bridge.py); default off, a new session starts with an empty scene.
    restore_previous: bool = False
    #: `serve`: start the owned Blender at once, while the server loads its tools and the
    #: client initializes and lists them, instead of at the first call (BP_PRESTART=0 turns
    #: it off).
    prestart: bool = False

    @property
    def attach(self) -> bool:
        """True when a running bridge was named: the server must not start its own."""
        return bool(self.bridge_port)

    @property
    def log_dir(self) -> Path:
        return self.out_dir / "logs"
