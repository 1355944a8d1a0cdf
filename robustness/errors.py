"""The one root error of the robustness engine and its specific subclasses, which keep their
data as attributes as well as in their message (a caller need not parse text)."""

from __future__ import annotations

import reprlib
from typing import Any


class FieldError(Exception):
    """An error about one named input: its message reads ``field: got value; allowed``.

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
        super().__init__(f"{field}: got {short_repr(value)}; {allowed}")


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
