"""Matching a modeling request against the catalogue's keywords (English and Italian).

`tokens` turns text into lower-case, accent-free word stems; `rank` scores every technique by
the keywords of its data file (server/catalogue/techniques/<slug>.toml) that occur in the
request. Used by `suggest_technique` (server/tools/guidance.py) and the prompts.
"""

from __future__ import annotations

import re
import unicodedata
from dataclasses import dataclass, field

from .catalogue import TECHNIQUES, Keyword, Technique

# English and Italian words that carry no technique.
_STOP_WORDS = (
    "a an the of with along on to for and in into by from that this is it "
    "di del della dello dei degli delle da dal con su sul sulla un una uno il lo la i gli le "
    "e ed per nel nella al alla che"
)
_STOP = frozenset(_STOP_WORDS.split())


def _stem(word: str) -> str:
    """A crude stem shared by English and Italian plurals: 'chambers'/'chamber', 'camere'/
    'camera', 'eliche'/'elica', 'vasi'/'vaso' meet; good enough for keyword spotting."""
    w = word
    if len(w) > 4 and w.endswith("ies"):
        w = w[:-3] + "y"
    elif len(w) > 3 and w.endswith("s") and not w.endswith("ss"):
        w = w[:-1]
    if len(w) > 3 and w[-1] in "aeio":
        w = w[:-1]
    if len(w) > 3 and w.endswith(("ch", "gh")) and word[-1] in "aeio":
        w = w[:-1]  # Italian -che/-ghe plurals of -ca/-ga: 'eliche' -> 'elic'
    return w


def tokens(text: str) -> list[str]:
    """Lower-case, accent-free word stems of text, stop words dropped."""
    plain = unicodedata.normalize("NFKD", text.lower())
    plain = "".join(c for c in plain if not unicodedata.combining(c))
    return [_stem(w) for w in re.findall(r"[a-z0-9]+", plain) if w not in _STOP]


@dataclass
class Match:
    technique: Technique
    score: float
    matched: list[str] = field(default_factory=list)
    order: int = 0  # position in the catalogue, for ties


def _find(seq: list[str], sub: list[str]) -> list[tuple[int, int]]:
    n = len(sub)
    return [(i, i + n) for i in range(len(seq) - n + 1) if seq[i : i + n] == sub]


def rank(request: str, techniques: tuple[Technique, ...] = TECHNIQUES) -> list[Match]:
    """Techniques whose keywords occur in the request, best first.

    A keyword scores its weight times its number of words (a phrase is stronger evidence than
    a word); a keyword whose every occurrence lies inside a longer matched keyword of the same
    technique does not count again ('helix' inside 'double helix'). Ties keep catalogue order.
    """
    toks = tokens(request)
    out: list[Match] = []
    for order, tech in enumerate(techniques):
        hits: list[tuple[Keyword, list[tuple[int, int]]]] = []
        seen: set[tuple[str, ...]] = set()
        for k in tech.keywords:
            kt = tokens(k.text)
            if not kt or tuple(kt) in seen:
                continue
            spans = _find(toks, kt)
            if spans:
                seen.add(tuple(kt))
                hits.append((k, spans))
        score, matched = 0.0, []
        for k, spans in hits:
            covered = all(
                any(a <= s and e <= b and (b - a) > (e - s) for _, other in hits for a, b in other)
                for s, e in spans
            )
            if covered:
                continue
            score += k.weight * len(tokens(k.text))
            matched.append(k.text)
        if score > 0:
            out.append(Match(tech, score, matched, order))
    out.sort(key=lambda m: (-m.score, m.order))
    return out


def tool_names(techniques: tuple[Technique, ...] = TECHNIQUES) -> list[str]:
    """Every tool the catalogue names (example and fallback calls included), sorted."""
    names = {t for tech in techniques for t in tech.tools}
    names |= {c.tool for tech in techniques for c in (*tech.example, *tech.fallback)}
    return sorted(names)
