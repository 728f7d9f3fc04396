"""Formatting shared by the report's sections and templates (no computation)."""

from __future__ import annotations

import html
import math

from pipeline.design.build import SIG
from pipeline.core.numbers import round_sig
from pipeline.design.massprops import round_vec


def na(why: str) -> str:
    """The report's phrase for a missing input."""
    return f"not available: {why}"


def fmt(x, digits: int = 4) -> str:
    """Number formatting of both templates: ``digits`` significant digits, "–" for None,
    yes/no for booleans."""
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if not math.isfinite(x):
            return str(x)
        return f"{x:.{digits}g}"
    return str(x)


def passed_word(p: bool | None) -> str:
    """info (None), pass, FAIL."""
    return "info" if p is None else ("pass" if p else "FAIL")


def stored(x: float) -> float:
    """``x`` to the :data:`pipeline.design.build.SIG` significant digits the generated
    files carry (the report's numbers are those of params.yaml and massprops.json)."""
    return round_sig(x, SIG)


def stored_vec(v) -> list[float]:
    """A vector as the generated files carry it (|x| < 1e-12 written as 0)."""
    return round_vec(v, SIG)


__all__ = ["fmt", "md_text", "na", "passed_word", "stored", "stored_vec"]


def md_text(text) -> str:
    """Text from the input files (names, descriptions, labels) as Markdown shows it:
    ``&``, ``<`` and ``>`` as HTML entities, since a Markdown viewer passes raw HTML
    through (the HTML report is escaped by its template engine)."""
    return html.escape(str(text), quote=False)

