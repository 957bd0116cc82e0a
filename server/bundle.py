"""The MCP bundle (.mcpb): one-click install of this server in Claude Desktop.

An MCP bundle is a zip holding a manifest.json (the MCPB manifest spec, github.com/
modelcontextprotocol/mcpb, MANIFEST.md) and the server's files. The client reads
`server.mcp_config` (command, args, env) and launches that as a stdio MCP server, after asking
the user for the `user_config` values (here: the output folder, and whether the code escape
hatch may be enabled — off unless ticked).

What the bundle launches is `blender-procedural serve` from an installed environment, because
the embedded Blender (the bpy wheel, ~400 MB, one per platform and Python 3.13 only) cannot
travel inside a bundle. By default that is the launcher of the environment that builds the
bundle (`make setup`'s .venv), so a bundle built on a machine installs on that machine with
one click; `--executable blender-procedural` builds one that finds the launcher on PATH. The
bundle also carries the sources (server/, recipes/, blender_bridge/) and the README.
"""

from __future__ import annotations

import json
import logging
import shutil
import sys
import sysconfig
import zipfile
from pathlib import Path
from typing import Any

from recipes import __version__

log = logging.getLogger(__name__)

REPO = Path(__file__).resolve().parent.parent
MANIFEST_VERSION = "0.3"
NAME = "blender-procedural"
LAUNCHER = "blender-procedural"
PACKAGES = ("server", "recipes", "blender_bridge")
EXTRA_FILES = ("README.md", "pyproject.toml")
ENTRY_POINT = "server/__main__.py"
#: Fixed time stamp for every zip entry: the same sources give the same bundle bytes.
ZIP_TIME = (2024, 1, 1, 0, 0, 0)
REQUIRED = ("manifest_version", "name", "version", "description", "author", "server")
#: Every top-level key the spec defines (its schema rejects any other).
KNOWN = frozenset(
    {
        "$schema", "manifest_version", "name", "display_name", "version", "description",
        "long_description", "author", "repository", "homepage", "documentation", "support",
        "icon", "icons", "screenshots", "localization", "server", "tools", "tools_generated",
        "prompts", "prompts_generated", "keywords", "license", "privacy_policies",
        "compatibility", "user_config", "_meta",
    }
)  # fmt: skip
PLATFORMS = {"darwin": "darwin", "win32": "win32", "linux": "linux"}


def default_executable() -> str:
    """This environment's blender-procedural launcher (absolute), else the bare name (PATH)."""
    scripts = Path(sysconfig.get_path("scripts"))
    for candidate in (scripts / LAUNCHER, scripts / f"{LAUNCHER}.exe"):
        if candidate.exists():
            return str(candidate)
    return shutil.which(LAUNCHER) or LAUNCHER


def _tools_and_prompts() -> tuple[list[dict[str, str]], list[dict[str, Any]]]:
    """The tools a default server registers (no code escape hatch) and the prompt texts."""
    from .app import load_tools
    from .guidance import prompt_texts
    from .tools.base import TOOLS
    from .tools.code import CODE_TOOL

    load_tools()
    names = [n for n in TOOLS if n != CODE_TOOL]
    tools = [
        {"name": n, "description": (TOOLS[n].description.splitlines() or [n])[0]} for n in names
    ]
    return tools, prompt_texts(names)


def manifest(executable: str | None = None) -> dict[str, Any]:
    """The manifest.json content; executable is the blender-procedural launcher to run."""
    command = executable or default_executable()
    platforms = (
        [PLATFORMS[sys.platform]]
        if Path(command).is_absolute() and sys.platform in PLATFORMS
        else sorted(PLATFORMS.values())
    )
    tools, prompts = _tools_and_prompts()
    return {
        "manifest_version": MANIFEST_VERSION,
        "name": NAME,
        "display_name": "Blender Procedural",
        "version": __version__,
        "description": "Typed, verifiable procedural-modeling tools in a real headless Blender.",
        "long_description": (
            "Build tubes along curves (rotation-minimizing frames), shells, helices, growth "
            "and graph structures as typed tool calls; every result comes back with measured "
            "mesh statistics (watertight, volume, area) and can be rendered, edited by "
            "re-running its recorded call with changed arguments, and exported. Needs the "
            "server installed with its embedded Blender (`make setup`)."
        ),
        "author": {"name": "Blender Procedural contributors"},
        "license": "GPL-3.0-or-later",
        "keywords": ["blender", "3d", "procedural", "modeling", "mesh", "anatomy"],
        "server": {
            "type": "python",
            "entry_point": ENTRY_POINT,
            "mcp_config": {
                "command": command,
                "args": ["serve"],
                "env": {
                    "BP_OUT_DIR": "${user_config.out_dir}",
                    "BP_ALLOW_CODE": "${user_config.allow_code}",
                },
            },
        },
        "user_config": {
            "out_dir": {
                "type": "directory",
                "title": "Output folder",
                "description": "Where exports, previews and logs are written; file paths "
                "given to the tools are confined to it.",
                "required": True,
                "default": "${HOME}/BlenderProcedural",
            },
            "allow_code": {
                "type": "boolean",
                "title": "Allow Python code execution",
                "description": "Enables execute_blender_code, which runs arbitrary Python in "
                "Blender with your rights. Leave off unless you need the escape hatch.",
                "required": False,
                "default": False,
            },
        },
        "tools": tools,
        "tools_generated": True,  # the code tool, and tools added in later versions
        "prompts": prompts,
        "compatibility": {"platforms": platforms, "runtimes": {"python": ">=3.11"}},
    }


def check_manifest(m: dict[str, Any], files: set[str] | None = None) -> list[str]:
    """Problems with a manifest (empty when it is fine); files: the bundle's entries."""
    problems = [f"missing required key {k!r}" for k in REQUIRED if k not in m]
    problems += [f"unknown top-level key {k!r}" for k in sorted(set(m) - KNOWN)]
    if not isinstance(m.get("author"), dict) or not m["author"].get("name"):
        problems.append("author must be an object with a name")
    server = m.get("server") or {}
    if server.get("type") not in {"python", "node", "binary", "uv"}:
        problems.append(f"server.type {server.get('type')!r} is not python/node/binary/uv")
    if not server.get("entry_point"):
        problems.append("server.entry_point is required")
    elif files is not None and server["entry_point"] not in files:
        problems.append(f"server.entry_point {server['entry_point']!r} is not in the bundle")
    cfg = server.get("mcp_config") or {}
    if not isinstance(cfg.get("command"), str) or not cfg["command"]:
        problems.append("server.mcp_config.command is required")
    if not all(isinstance(a, str) for a in cfg.get("args", [])):
        problems.append("server.mcp_config.args must be strings")
    if not all(isinstance(v, str) for v in (cfg.get("env") or {}).values()):
        problems.append("server.mcp_config.env values must be strings")
    for key, opt in (m.get("user_config") or {}).items():
        for need in ("type", "title", "description"):
            if need not in opt:
                problems.append(f"user_config.{key} needs {need!r}")
    for p in m.get("prompts") or []:
        if "name" not in p or "text" not in p:
            problems.append(f"prompt {p.get('name')!r} needs a name and a text")
    return problems


def _sources() -> list[tuple[Path, str]]:
    """(file, name in the zip) for every source file of the bundle, sorted."""
    out = []
    for pkg in PACKAGES:
        for f in sorted((REPO / pkg).rglob("*")):
            if f.is_file() and "__pycache__" not in f.parts and f.suffix in {".py", ".toml"}:
                out.append((f, f.relative_to(REPO).as_posix()))
    out += [(REPO / n, n) for n in EXTRA_FILES if (REPO / n).exists()]
    return out


def build(out_dir: Path, executable: str | None = None) -> Path:
    """Write <out_dir>/blender-procedural-<version>.mcpb and return its path."""
    m = manifest(executable)
    sources = _sources()
    problems = check_manifest(m, {name for _, name in sources})
    if problems:
        raise ValueError("invalid manifest: " + "; ".join(problems))
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{NAME}-{m['version']}.mcpb"
    tmp = path.with_suffix(".mcpb.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        entries = [("manifest.json", json.dumps(m, indent=2, ensure_ascii=False).encode())]
        entries += [(name, f.read_bytes()) for f, name in sources]
        for name, data in entries:
            info = zipfile.ZipInfo(name, ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            z.writestr(info, data)
    tmp.replace(path)
    log.info(
        "wrote %s (%d files, launches %s serve)",
        path,
        len(sources) + 1,
        m["server"]["mcp_config"]["command"],
    )
    return path
