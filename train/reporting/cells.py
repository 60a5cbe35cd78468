"""Formatting of the report's Markdown table cells (shared by its sections)."""

from __future__ import annotations

import math


def fmt(v: float, fmt: str) -> str:
    """Format ``v`` with ``fmt``; a NaN or infinity is shown as a dash."""
    return format(v, fmt) if math.isfinite(v) else "–"


def ci(ci: tuple[float, float], fmt: str) -> str:
    """Format an interval as `` [lo, hi]``; empty when an end is not finite."""
    lo, hi = ci
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return ""
    return f" [{format(lo, fmt)}, {format(hi, fmt)}]"


def signed(v: float, fmt: str) -> str:
    """Format a difference with its sign (a typographic minus; no ``-0``); NaN as a dash."""
    if not math.isfinite(v):
        return "–"
    text = format(v, "+" + fmt)
    if float(text) == 0.0:  # no "-0.000" for a tiny negative
        text = format(0.0, "+" + fmt)
    return text.replace("-", "−")


def cell(text: str) -> str:
    """Escape ``|`` so that ``text`` stays in one Markdown table cell."""
    return text.replace("|", "\\|")
