"""The technique catalogue, loaded from its data files: one TOML file per technique.

Each technique of the modeling guide (the "Blender Procedural" skill, written in Italian; its
"ANALISI RICHIESTA" table maps request keywords to techniques) is one file,
`server/catalogue/techniques/<slug>.toml`: what the technique is, its parameters (units,
typical values), where the numbers come from, the tool(s) that build it and a ready example
call, with English and Italian keywords. `references.toml` holds the full references the files
cite by key; `index.toml` the catalogue's order and its opening questions. The shape of every
file is `server/catalogue/schema.py`, checked at load: an unknown key, a missing field or a
reference that does not exist is refused with the file and the field named (CatalogueError).

Units are metres and degrees, as in every tool. Tool names are the server's; whether a tool
exists is decided at run time from the server's registered tool list (server/guidance.py).
`fallback` calls use only tools that exist today (build_vessel) to get a first version.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from blender_bridge.contracts.base import describe_validation_error

from .geometry import GENERATE, GENERATORS
from .schema import CallRow, IndexFile, ReferencesFile, SourceRow, TechniqueFile

__all__ = [
    "BY_SLUG",
    "CATALOGUE",
    "OPENING_QUESTIONS",
    "QUESTION_EN",
    "QUESTION_IT",
    "TECHNIQUES",
    "Call",
    "Catalogue",
    "CatalogueError",
    "Keyword",
    "Param",
    "Technique",
    "load",
    "load_technique",
]

# --- what the rest of the server uses ----------------------------------------------------------


@dataclass(frozen=True)
class Param:
    """One parameter of a technique: its name in the tool, unit, typical value, meaning."""

    name: str
    unit: str
    typical: str
    meaning: str


@dataclass(frozen=True)
class Call:
    """A tool call: the tool's name and its arguments, JSON-ready."""

    tool: str
    args: dict[str, Any]
    note: str = ""


@dataclass(frozen=True)
class Keyword:
    """A request keyword (a word or a phrase) and how strongly it points at the technique."""

    text: str
    weight: float = 1.0


@dataclass(frozen=True)
class Technique:
    slug: str
    title: str
    section: str
    summary: str
    keywords_en: tuple[Keyword, ...]
    keywords_it: tuple[Keyword, ...]
    tools: tuple[str, ...]
    example: tuple[Call, ...]
    parameters: tuple[Param, ...]
    sources: tuple[str, ...]
    notes: tuple[str, ...] = ()
    fallback: tuple[Call, ...] = ()
    family: str = "spine"  # which opening question leads here: spine/profiles/influences/graph

    @property
    def uri(self) -> str:
        return f"technique://{self.slug}"

    @property
    def keywords(self) -> tuple[Keyword, ...]:
        return self.keywords_en + self.keywords_it


@dataclass(frozen=True)
class Catalogue:
    techniques: tuple[Technique, ...]
    question_en: str
    question_it: str
    #: (family, question, technique slugs) for each opening question.
    opening: tuple[tuple[str, str, tuple[str, ...]], ...]


class CatalogueError(ValueError):
    """A data file that does not load: names the file and, where there is one, the field."""

    def __init__(self, file: str, field: str | None, message: str) -> None:
        super().__init__(f"{file}: {message}")
        self.file = file
        self.field = field


# --- loading -----------------------------------------------------------------------------------

ROOT: Traversable = files(__name__)
M = TypeVar("M", bound=BaseModel)


def _read(path: Traversable, model: type[M]) -> M:
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise CatalogueError(str(path), None, f"cannot be read as TOML: {exc}") from exc
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        message, field = describe_validation_error(exc)
        raise CatalogueError(str(path), field, message) from exc


def _resolve(value: Any, field: str, file: str) -> Any:
    """value with every `{ "$generate" = name, ...}` table replaced by its generated list."""
    if isinstance(value, dict):
        if GENERATE in value:
            kwargs = {k: v for k, v in value.items() if k != GENERATE}
            gen = GENERATORS.get(value[GENERATE])
            if gen is None:
                known = ", ".join(sorted(GENERATORS))
                raise CatalogueError(
                    file, field, f"{field}: unknown generator {value[GENERATE]!r} (known: {known})"
                )
            try:
                return gen(**kwargs)
            except (TypeError, ValueError) as exc:
                raise CatalogueError(file, field, f"{field}: {exc}") from exc
        return {k: _resolve(v, f"{field}.{k}", file) for k, v in value.items()}
    if isinstance(value, list):
        return [_resolve(v, f"{field}.{i}", file) for i, v in enumerate(value)]
    return value


def _calls(rows: list[CallRow], field: str, file: str) -> tuple[Call, ...]:
    return tuple(
        Call(row.tool, _resolve(row.args, f"{field}.{i}.args", file), row.note)
        for i, row in enumerate(rows)
    )


def _source(row: SourceRow, field: str, file: str, references: Mapping[str, str]) -> str:
    if row.ref is not None:
        if row.ref not in references:
            raise CatalogueError(
                file, f"{field}.ref", f"{field}.ref: {row.ref!r} is not in references.toml"
            )
        text = references[row.ref]
    else:
        text = f"Catalogue (Blender Procedural skill), section '{row.catalogue}'"
    return f"{text}: {row.detail}" if row.detail else text


def load_technique(path: Traversable, references: Mapping[str, str]) -> Technique:
    """One technique file, validated; its slug is the file's name without `.toml`."""
    file = str(path)
    slug = path.name.removesuffix(".toml")
    f = _read(path, TechniqueFile)
    return Technique(
        slug=slug,
        title=f.title,
        section=f.section,
        summary=f.summary,
        keywords_en=tuple(Keyword(w, g.weight) for g in f.keywords.en for w in g.words),
        keywords_it=tuple(Keyword(w, g.weight) for g in f.keywords.it for w in g.words),
        tools=tuple(f.tools),
        example=_calls(f.example, "example", file),
        parameters=tuple(Param(p.name, p.unit, p.typical, p.meaning) for p in f.parameters),
        sources=tuple(
            _source(s, f"sources.{i}", file, references) for i, s in enumerate(f.sources)
        ),
        notes=tuple(f.notes),
        fallback=_calls(f.fallback, "fallback", file),
        family=f.family,
    )


def load(root: Traversable | Path = ROOT) -> Catalogue:
    """Every data file under root (default: this package), checked against each other: the
    index lists exactly the technique files, opening questions name existing techniques."""
    references = _read(root / "references.toml", ReferencesFile).references
    index_path = root / "index.toml"
    index = _read(index_path, IndexFile)
    folder = root / "techniques"
    paths = {p.name.removesuffix(".toml"): p for p in folder.iterdir() if p.name.endswith(".toml")}
    listed = index.techniques
    missing = [s for s in listed if s not in paths]
    unlisted = sorted(set(paths) - set(listed))
    twice = sorted({s for s in listed if listed.count(s) > 1})
    for problem, slugs in (
        ("no file techniques/<slug>.toml for", missing),
        ("not listed (add them, in order)", unlisted),
        ("listed more than once", twice),
    ):
        if slugs:
            raise CatalogueError(
                str(index_path), "techniques", f"techniques: {problem}: {', '.join(slugs)}"
            )
    techniques = tuple(load_technique(paths[s], references) for s in listed)
    for i, q in enumerate(index.opening):
        for j, slug in enumerate(q.techniques):
            if slug not in paths:
                field = f"opening.{i}.techniques.{j}"
                raise CatalogueError(str(index_path), field, f"{field}: no technique {slug!r}")
    return Catalogue(
        techniques=techniques,
        question_en=index.question_en,
        question_it=index.question_it,
        opening=tuple((q.family, q.question, tuple(q.techniques)) for q in index.opening),
    )


CATALOGUE = load()
TECHNIQUES: tuple[Technique, ...] = CATALOGUE.techniques
BY_SLUG: dict[str, Technique] = {t.slug: t for t in TECHNIQUES}
QUESTION_EN = CATALOGUE.question_en
QUESTION_IT = CATALOGUE.question_it
OPENING_QUESTIONS = CATALOGUE.opening
