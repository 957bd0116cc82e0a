"""Lean JSON schemas for tools/list: every rule of a contract, none of pydantic's noise.

A model's generated schema repeats a `title` on every property, writes each 3-vector as
`prefixItems` of three equal items, wraps every optional field in `anyOf [..., null]` and puts
nested models behind `$ref`s; across 28 tools that was ~190 kB (~50,000 tokens) that every
conversation paid before its first call. What stays here: types, units (in the short
descriptions), limits, enums, defaults and required fields, nested models inlined with
`additionalProperties: false`. The output schema lists the result's top-level fields and their
types; the full result model is in the `tool://NAME` resource.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel

_DROP = {"title", "examples", "discriminator"}

#: The whole default tools/list, serialized compactly, may take this many bytes (~10,000
#: tokens), the tools that later issues add included; no single tool more than TOOL_BUDGET.
LISTING_BUDGET = 40_000
TOOL_BUDGET = 3_000
#: Room kept in LISTING_BUDGET for the tools planned after these (composition, inspection,
#: batch, L-systems: about 15 tools at ~800 bytes each).
RESERVED_FOR_LATER = 12_000


def input_schema(model: type[BaseModel]) -> dict[str, Any]:
    """The lean schema of an argument model (an object with its fields)."""
    raw = model.model_json_schema(mode="validation")
    defs = raw.pop("$defs", {})
    return _lean(raw, defs)


def output_schema(model: type[BaseModel]) -> dict[str, Any]:
    """The result's top-level fields with their JSON types (nested objects as "object"),
    and the error record a failed call carries instead."""
    raw = model.model_json_schema(mode="serialization")
    defs = raw.pop("$defs", {})
    props = {name: {"type": _types(node, defs)} for name, node in raw["properties"].items()}
    # A failed call's structured content is {"error": {type, message, field}} and clients
    # (the TypeScript SDK's, the Inspector) check it against this schema too: so no field is
    # required, and "error" is one of the fields.
    props["error"] = {"type": "object"}
    return {"type": "object", "properties": props}


def _resolve(node: dict[str, Any], defs: dict[str, Any]) -> dict[str, Any]:
    ref = node.get("$ref")
    if ref is None:
        return node
    merged = {**defs[ref.rsplit("/", 1)[-1]], **{k: v for k, v in node.items() if k != "$ref"}}
    return _resolve(merged, defs)


def _types(node: dict[str, Any], defs: dict[str, Any]) -> str | list[str]:
    """The JSON type(s) a node admits, shallowly."""
    node = _resolve(node, defs)
    found: list[str] = []
    for alt in node.get("anyOf", node.get("oneOf", [])):
        t = _types(alt, defs)
        for name in [t] if isinstance(t, str) else t:
            if name not in found:
                found.append(name)
    if not found:
        t = node.get("type")
        if t is None:
            found = ["object"] if "properties" in node else ["string", "number", "object"]
        else:
            found = [t] if isinstance(t, str) else list(t)
    return found[0] if len(found) == 1 else found


def _lean(node: Any, defs: dict[str, Any]) -> Any:
    if isinstance(node, list):
        return [_lean(n, defs) for n in node]
    if not isinstance(node, dict):
        return node
    node = _resolve(node, defs)
    out: dict[str, Any] = {}
    for key, value in node.items():
        if key in _DROP or (key == "default" and value is None):
            continue
        if key == "properties":
            out[key] = {name: _lean(v, defs) for name, v in value.items()}
        else:
            out[key] = _lean(value, defs)
    alts = out.pop("anyOf", None)
    if alts is not None:
        alts = [a for a in alts if a != {"type": "null"}]
        if len(alts) == 1:
            out = {**alts[0], **out}
        else:
            out["anyOf"] = alts
    items = out.pop("prefixItems", None)
    if items is not None:
        if all(i == items[0] for i in items):
            out["items"] = items[0]
            out["minItems"] = out["maxItems"] = len(items)
        else:
            out["prefixItems"] = items
    return out


def strip_titles(node: Any) -> Any:
    """A schema without pydantic's generated titles (for the tool:// manual)."""
    if isinstance(node, list):
        return [strip_titles(n) for n in node]
    if not isinstance(node, dict):
        return node
    return {
        k: (
            {name: strip_titles(v) for name, v in val.items()}
            if k in ("properties", "$defs")
            else strip_titles(val)
        )
        for k, val in node.items()
        if k != "title"
    }
