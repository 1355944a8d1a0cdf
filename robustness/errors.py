"""The one root error of the robustness engine and its specific subclasses, which keep their
data as attributes as well as in their message (a caller need not parse text)."""

from __future__ import annotations

import difflib
import reprlib
from collections.abc import Iterable
from typing import Any

__all__ = [
    "MISSING",
    "FieldError",
    "MissingDataError",
    "RobustnessError",
    "SnapshotError",
    "SolverError",
    "did_you_mean",
    "short_repr",
]

SUGGESTION_CUTOFF = 0.6
"""Smallest :class:`difflib.SequenceMatcher` ratio of a near miss [-] (``difflib``'s default:
``paper-disturbance`` -> ``paper-disturbances``, ``frction`` -> ``friction``)."""


class _Missing:
    """The value of a :class:`FieldError` about a field that was not given at all."""

    def __repr__(self) -> str:
        return "MISSING"


MISSING: Any = _Missing()
"""``value`` of a :class:`FieldError` for a required field that is absent (the message then
reads ``field: allowed``, without a ``got`` that would show Python's ``None``)."""


class FieldError(Exception):
    """An error about one named input: its message reads ``field: got value; allowed``
    (``field: allowed`` when ``value`` is :data:`MISSING`).

    The project's input errors (here, in :mod:`talon` and :mod:`scenarios`) derive from it.

    Attributes:
        field: Name or path of the offending input, e.g. ``contacts[2].friction``.
        value: The offending value (as given; abbreviated in the message).
        allowed: What would have been accepted.
    """

    def __init__(self, field: str, value: Any, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field}: {allowed}" if value is MISSING else f"{field}: got {short_repr(value)}; {allowed}")


class RobustnessError(Exception):
    """Root of every error raised by :mod:`robustness`."""


class SnapshotError(FieldError, RobustnessError, ValueError):
    """A grasp snapshot field is invalid (``field`` is its path in the snapshot file format)."""


class MissingDataError(RobustnessError):
    """A measure needs a snapshot field that was not given (e.g. ``max_force`` for PCR/PGR)."""

    def __init__(self, field: str, needed_by: str) -> None:
        self.field = field
        self.needed_by = needed_by
        super().__init__(f"{field} is required by {needed_by} but the snapshot has none")


class SolverError(RobustnessError):
    """A conic or linear solver failed on a problem that should have a solution."""


_REPR = reprlib.Repr()
_REPR.maxlevel = 4  # a value nested 900 lists deep (valid JSON) must not recurse in repr
_REPR.maxlist = _REPR.maxtuple = 12
_REPR.maxdict = 8
_REPR.maxstring = _REPR.maxother = 100


def short_repr(value: Any, limit: int = 100) -> str:
    """``value`` as an error message shows it: a string as it is, anything else through a bounded
    ``repr`` (at most 12 list items, 4 levels deep), cut to ``limit`` characters with ``...``."""
    text = value if isinstance(value, str) else _REPR.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def did_you_mean(word: Any, choices: Iterable[str]) -> str:
    """``"did you mean 'x'?"`` for the choice closest to ``word``, or ``""`` when none is near.

    Args:
        word: What the user wrote (anything that is not a string has no suggestion).
        choices: The accepted spellings.

    Returns:
        The suggestion (the closest choice by :func:`difflib.get_close_matches`, ratio at least
        :data:`SUGGESTION_CUTOFF`), or an empty string.
    """
    if not isinstance(word, str):
        return ""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=SUGGESTION_CUTOFF)
    return f"did you mean {close[0]!r}?" if close else ""
