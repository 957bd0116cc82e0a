"""The layers' import rules, read from the source with ast (no Blender needed).

* no module of blender_bridge/ops imports another one: what several operations share lives
  in a named module of blender_bridge (booleans, in_place, bvh, meshes, scene) or of recipes,
  and an operation that needs another's function finds it in dispatch.REGISTRY;
* recipes/ (the core) never imports bpy (or Blender's other modules), blender_bridge or server;
* server/ never imports bpy (Blender writes to fd 1, which belongs to MCP on stdio).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BLENDER_MODULES = {"bpy", "bmesh", "mathutils", "gpu", "bpy_extras", "aud", "freestyle"}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(source: str, module: str, is_package: bool = False) -> list[tuple[int, str]]:
    """Every module a source imports (line, absolute dotted name), relative imports resolved
    against module, function-level imports included; `from pkg import name` also yields
    pkg.name (name may be a module)."""
    package = module.split(".") if is_package else module.split(".")[:-1]
    out: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.append((node.lineno, mod))
            out += [(node.lineno, f"{mod}.{alias.name}") for alias in node.names]
    return out


def imported(path: Path) -> list[tuple[int, str]]:
    return imports_of(
        path.read_text(encoding="utf-8"), module_name(path), path.name == "__init__.py"
    )


def sources(folder: str) -> list[Path]:
    return sorted(p for p in (ROOT / folder).rglob("*.py") if "__pycache__" not in p.parts)


def violations(folder: str, forbidden) -> list[str]:
    bad = []
    for path in sources(folder):
        for line, mod in imported(path):
            if forbidden(path, mod):
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {mod}")
    return sorted(set(bad))


def _under(mod: str, roots: set[str]) -> bool:
    return any(mod == r or mod.startswith(r + ".") for r in roots)


def test_the_resolver_reads_relative_and_nested_imports():
    src = (
        "from ..dispatch import REGISTRY\n"
        "from . import render\n"
        "def f():\n"
        "    from .surface import swap_mesh\n"
        "    import bpy.types\n"
    )
    names = {m for _, m in imports_of(src, "blender_bridge.ops.cavity")}
    assert {"blender_bridge.dispatch", "blender_bridge.dispatch.REGISTRY"} <= names
    assert {"blender_bridge.ops.render", "blender_bridge.ops.surface", "bpy.types"} <= names
    assert "recipes.meshops" in {m for _, m in imports_of("from .meshops import x", "recipes.a")}


def test_no_op_module_imports_another():
    ops = "blender_bridge.ops"

    def forbidden(path: Path, mod: str) -> bool:
        own = module_name(path)
        return mod.startswith(ops + ".") and not (mod == own or mod.startswith(own + "."))

    assert violations("blender_bridge/ops", forbidden) == []


def test_ops_package_imports_no_op_module():
    # `from . import render` in an op resolves to blender_bridge.ops.render: caught above;
    # here the package itself (blender_bridge/ops/__init__.py) stays empty of imports.
    assert imported(ROOT / "blender_bridge" / "ops" / "__init__.py") == []


@pytest.mark.parametrize(
    "folder,roots",
    [
        ("recipes", BLENDER_MODULES | {"blender_bridge", "server"}),
        ("server", BLENDER_MODULES),
    ],
)
def test_layer_never_imports(folder, roots):
    assert violations(folder, lambda _p, mod: _under(mod, roots)) == []
