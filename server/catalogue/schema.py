"""The shape of the catalogue's data files, checked at load: unknown keys are refused everywhere.

- `techniques/<slug>.toml`: one technique (`TechniqueFile`); its slug is the file's name.
- `references.toml`: the full references techniques cite by key (`{ ref = "wang-2008" }`).
- `index.toml`: the catalogue's order (ranking ties keep it) and its opening questions.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

Text = Annotated[str, Field(min_length=1)]
Slug = Annotated[str, Field(pattern=r"^[a-z0-9]+(-[a-z0-9]+)*$")]
ToolName = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$")]
Family = Literal["spine", "profiles", "influences", "graph"]


class _Data(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class KeywordGroup(_Data):
    """Request keywords (words or phrases) that point at the technique equally strongly."""

    weight: float = Field(1.0, gt=0, allow_inf_nan=False)
    words: list[Text] = Field(min_length=1)


class Keywords(_Data):
    """English and Italian keywords, in order (the index page shows the first few)."""

    en: list[KeywordGroup] = Field(min_length=1)
    it: list[KeywordGroup] = Field(min_length=1)


class ParamRow(_Data):
    """One parameter: its name in the tool, unit, typical value and meaning."""

    name: Text
    unit: Text
    typical: Text
    meaning: Text


class CallRow(_Data):
    """A tool call. An argument `{ "$generate" = "<name>", ... }` is computed at load by
    server/catalogue/geometry.py's generator of that name with the other keys as arguments."""

    tool: ToolName
    args: dict[str, Any]
    note: str = ""


class SourceRow(_Data):
    """A citation: a key of references.toml, or a section of the modeling guide (the
    catalogue); `detail` adds the measured fact or the page cited."""

    ref: str | None = None
    catalogue: str | None = None
    detail: str = ""

    @model_validator(mode="after")
    def _one_kind(self) -> SourceRow:
        if (self.ref is None) == (self.catalogue is None):
            raise ValueError("give exactly one of 'ref' and 'catalogue'")
        return self


class TechniqueFile(_Data):
    """techniques/<slug>.toml."""

    title: Text
    section: Text = Field(description="the guide's heading (Sez. n where it numbers them)")
    family: Family = Field(description="which opening question leads here")
    summary: Text
    tools: list[ToolName] = Field(min_length=1)
    notes: list[Text] = Field(default_factory=list)
    sources: list[SourceRow] = Field(min_length=1)
    keywords: Keywords
    parameters: list[ParamRow] = Field(min_length=1)
    example: list[CallRow] = Field(min_length=1)
    fallback: list[CallRow] = Field(
        default_factory=list, description="a first version with the tools that exist today"
    )


class OpeningQuestion(_Data):
    family: Family
    question: Text
    techniques: list[Slug] = Field(min_length=1)


class IndexFile(_Data):
    """index.toml."""

    techniques: list[Slug] = Field(min_length=1, description="every technique, in order")
    question_en: Text
    question_it: Text
    opening: list[OpeningQuestion] = Field(min_length=1)


class ReferencesFile(_Data):
    """references.toml: key -> full reference."""

    references: dict[Slug, Text] = Field(min_length=1)
