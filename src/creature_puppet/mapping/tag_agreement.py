"""How tag suggestion agrees with a designer's hand-written ``[tags]`` (the leave-one-creature-out
measure of docs/init.md): per hand-written pattern, is the suggested first marker of each joint it
tags one of the pattern's markers."""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass

from ..core.skeleton import Skeleton
from .tags import body_parts

__all__ = ["TagAgreement", "format_tag_agreement", "tag_agreement"]


@dataclass(frozen=True)
class TagAgreement:
    """How a suggestion agrees with a hand-written tag pattern.

    Attributes
    ----------
    pattern : str — the hand-written pattern.
    markers : tuple of str — its markers.
    joints : tuple of str — the joints it tags (the first matching pattern wins, as in a spec).
    suggested : tuple of str — the suggested first marker of each of those joints.
    agrees : bool — every suggested first marker is one of the pattern's markers.
    """

    pattern: str
    markers: tuple[str, ...]
    joints: tuple[str, ...]
    suggested: tuple[str, ...]
    agrees: bool


def tag_agreement(skeleton: Skeleton, tags: dict[str, tuple[str, ...]]) -> list[TagAgreement]:
    """For each pattern of a hand-written ``[tags]`` table that tags a joint of ``skeleton``:
    does the suggestion's first marker of each of its joints appear in the pattern's markers?"""
    first = {skeleton.names[j]: bp.markers[0] for j, bp in enumerate(body_parts(skeleton))}
    owner: dict[str, list[str]] = {p: [] for p in tags}
    for name in skeleton.names:
        if name in tags:
            owner[name].append(name)
            continue
        for pattern in tags:
            if fnmatch.fnmatchcase(name, pattern):
                owner[pattern].append(name)
                break
    out = []
    for pattern, markers in tags.items():
        js = owner[pattern]
        if not js:
            continue
        sug = tuple(first[j] for j in js)
        out.append(TagAgreement(pattern, tuple(markers), tuple(js), sug, all(s in markers for s in sug)))
    return out


def format_tag_agreement(rows: list[TagAgreement]) -> str:
    """Rows of :func:`tag_agreement` as a Markdown table (pattern, hand-written markers, the suggested
    first markers, agrees), with the share that agrees in the last line."""
    lines = ["| hand-written pattern | its markers | suggested first marker | agrees |", "|---|---|---|---|"]
    for r in rows:
        sug = ", ".join(sorted(set(r.suggested)))
        lines.append(f"| `{r.pattern}` | {', '.join(r.markers)} | {sug} | {'yes' if r.agrees else '**no**'} |")
    ok = sum(r.agrees for r in rows)
    lines.append(f"\n{ok} of {len(rows)} groups agree ({100 * ok / max(len(rows), 1):.0f} %).")
    return "\n".join(lines)
