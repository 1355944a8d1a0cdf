"""The benchmark's targets, read from the data file ``targets.toml`` beside this module, and their evaluation."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from typing import Any

TARGETS_FILE = "targets.toml"
"""The data file of the targets, in the package :mod:`talon.bench`."""

COMPARISONS = ("<=", ">=")
"""How a figure may be compared with its limit."""


@dataclass(frozen=True)
class Target:
    """A figure, its limit and the direction of the comparison."""

    key: str
    limit: float
    at_most: bool  # True: figure <= limit; False: figure >= limit
    unit: str
    measures: str = ""  # what the figure is


def load_targets(text: str | None = None) -> tuple[Target, ...]:
    """The targets of ``text`` (TOML; default: the package's :data:`TARGETS_FILE`), in file order.

    Raises:
        ValueError: a target lacks a field or has a comparison other than ``<=`` or ``>=``.
    """
    if text is None:
        text = resources.files(__package__).joinpath(TARGETS_FILE).read_text(encoding="utf-8")
    out = []
    for k, entry in enumerate(tomllib.loads(text).get("target", [])):
        missing = [f for f in ("key", "comparison", "limit", "unit") if f not in entry]
        if missing:
            raise ValueError(f"{TARGETS_FILE}: target {k} lacks {', '.join(missing)}")
        if entry["comparison"] not in COMPARISONS:
            got = entry["comparison"]
            raise ValueError(f"{TARGETS_FILE}: target {entry['key']!r}: comparison must be '<=' or '>=', got {got!r}")
        out.append(
            Target(
                str(entry["key"]),
                float(entry["limit"]),
                entry["comparison"] == "<=",
                str(entry["unit"]),
                str(entry.get("measures", "")),
            )
        )
    return tuple(out)


TARGETS = load_targets()
"""The targets of issue 11 (and the memory target of issue 9), on ratios measured in one run."""

N12_TIME_KEYS = ("pgr_n12_ms", "pgr_n12_us", "pgr_n12_steps")
"""Figures that are only a lower bound when a 12-contact call overran its cap."""


def evaluate_targets(report: dict[str, Any]) -> dict[str, Any]:
    """Each target figure, its limit and whether it is met (``met`` false when not measured)."""
    out = {}
    for t in TARGETS:
        v = report.get(t.key)
        measured = v is not None
        if t.key in N12_TIME_KEYS and report.get("pgr_n12_is_lower_bound"):
            met = False  # only a lower bound is known, and it is over the limit
        elif measured:
            met = v <= t.limit if t.at_most else v >= t.limit
        else:
            met = False
        out[t.key] = {
            "value": v,
            "limit": t.limit,
            "comparison": "<=" if t.at_most else ">=",
            "unit": t.unit,
            "met": bool(met),
            "measured": measured,
        }
    return out
