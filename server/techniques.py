"""The technique catalogue and its ranking, under the names the server has always imported.

The data is one TOML file per technique, `server/catalogue/techniques/<slug>.toml` (loaded
and validated by server/catalogue/); the request matching is server/ranking.py.
"""

from __future__ import annotations

from .catalogue import (
    BY_SLUG,
    OPENING_QUESTIONS,
    QUESTION_EN,
    QUESTION_IT,
    TECHNIQUES,
    Call,
    Keyword,
    Param,
    Technique,
)
from .ranking import Match, rank, tokens, tool_names

__all__ = [
    "BY_SLUG",
    "OPENING_QUESTIONS",
    "QUESTION_EN",
    "QUESTION_IT",
    "TECHNIQUES",
    "Call",
    "Keyword",
    "Match",
    "Param",
    "Technique",
    "rank",
    "tokens",
    "tool_names",
]
