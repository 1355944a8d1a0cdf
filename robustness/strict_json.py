"""A strict reading of JSON text for the snapshot file format.

Python's :mod:`json` accepts ``NaN``, ``Infinity`` and numbers beyond the float range (``1e400``
becomes ``inf``), and a key given twice in one object silently keeps the last value. Here:

* :func:`parse_strict_json` parses the text, keeping every number that is not a finite float as
  an :class:`Unrepresentable` (so that validation names its field) and every object as a
  :class:`JsonObject`, which remembers the keys given more than once;
* :func:`check_keys` and :func:`strict_numbers` check the parsed values: no key twice, no unknown
  key, numbers that are JSON numbers (not strings or booleans), finite, nested at most
  :data:`MAX_DEPTH` lists deep; :func:`describe` names a value's kind in the messages.

Every error is a :class:`~robustness.errors.SnapshotError` naming the field.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from .errors import SnapshotError, did_you_mean, short_repr

__all__ = [
    "MAX_DEPTH",
    "JsonObject",
    "Unrepresentable",
    "check_keys",
    "describe",
    "parse_strict_json",
    "strict_numbers",
]

MAX_DEPTH = 3
"""Deepest nesting of lists accepted in a numeric field (a matrix has two levels) [-]."""

_INT_DIGITS = 400
"""Longest integer literal converted exactly; longer ones exceed the float range anyway."""

_FLOAT_MAX = float(np.finfo(float).max)


class JsonObject(dict):
    """A parsed JSON object that remembers the keys given more than once.

    Attributes:
        duplicates: ``(key, first value, later value)`` of each repeated key, in the text's order.
    """

    duplicates: list

    @classmethod
    def from_pairs(cls, pairs: list) -> JsonObject:
        """The object of the ``(key, value)`` pairs (``json``'s ``object_pairs_hook``)."""
        obj = cls()
        obj.duplicates = []
        for key, value in pairs:
            if key in obj:
                obj.duplicates.append((key, obj[key], value))
            obj[key] = value
        return obj


class Unrepresentable:
    """A JSON number (or NaN/Infinity) that is not a finite float, kept as text so that validation
    names its field.

    Attributes:
        text: The literal (abbreviated beyond 40 characters).
        why: Why it is not a number here, e.g. ``"beyond the float range"``.
    """

    def __init__(self, text: str, why: str) -> None:
        self.text = text if len(text) <= 40 else f"{text[:20]}...({len(text)} characters)"
        self.why = why

    def __repr__(self) -> str:
        return f"{self.text} ({self.why})"


def parse_strict_json(text: str, name: str = "(text)") -> Any:
    """Parse JSON text strictly into plain Python values (see the module docstring).

    Args:
        text: The JSON text.
        name: What the text is (a file path), for the message.

    Raises:
        SnapshotError: the text is not JSON, or is nested too deeply for the parser.
    """
    try:
        return json.loads(
            text,
            object_pairs_hook=JsonObject.from_pairs,
            parse_int=_parse_int,
            parse_constant=_parse_constant,
            parse_float=_parse_float,
        )
    except json.JSONDecodeError as exn:
        raise SnapshotError("(file)", name, f"must be valid JSON (line {exn.lineno}: {exn.msg})") from exn
    except RecursionError as exn:
        raise SnapshotError("(file)", name, "must be JSON nested less deeply") from exn


def _parse_int(text: str) -> int | Unrepresentable:
    digits = len(text) - (text[0] == "-")
    if digits > _INT_DIGITS or abs(value := int(text)) > _FLOAT_MAX:
        return Unrepresentable(text, "beyond the float range")
    return value


def _parse_float(text: str) -> float | Unrepresentable:
    value = float(text)
    if not math.isfinite(value):
        return Unrepresentable(text, "beyond the float range")
    return value


def _parse_constant(text: str) -> Unrepresentable:
    return Unrepresentable(text, "not a finite number")


def check_keys(obj: dict, allowed: set, prefix: str) -> None:
    """No key of a JSON object (at path ``prefix``, e.g. ``"contacts[2]."``) given twice (see
    :class:`JsonObject`) or outside ``allowed``.

    Raises:
        SnapshotError: naming the first repeated or unknown key; for an unknown key, its value
            (as :func:`describe` shows it), the nearest allowed key when one is close
            (``did you mean 'friction'?``) and every allowed key.
    """
    for key, first, second in getattr(obj, "duplicates", ()):
        raise SnapshotError(
            f"{prefix}{key}", f"{describe(first)} and then {describe(second)}", "each key may appear only once"
        )
    unknown = sorted(set(obj) - allowed)
    if unknown:
        key = unknown[0]
        hint = did_you_mean(key, sorted(allowed))
        raise SnapshotError(
            f"{prefix}{key}",
            describe(obj[key]),
            f"unknown field{f' ({hint})' if hint else ''}; allowed: {', '.join(sorted(allowed))}",
        )


def describe(value: Any) -> str:
    """A JSON value as the message shows it: its kind for the values that are not numbers, in
    JSON's spelling (``null``, ``true``; never Python's ``None``, ``True``)."""
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, str):
        return f"a string ({json.dumps(value)[:60]})"
    if value is None:
        return "null"
    if isinstance(value, dict):
        return "an object"
    return repr(value) if not isinstance(value, list) else f"a list {short_repr(_as_json(value), 60)}"


_SHOWN_ITEMS = 12
"""Items of a list a message shows before ``...`` [-]."""


def _as_json(value: Any, depth: int = 0) -> str:
    """A parsed JSON value written back as JSON text, bounded: at most :data:`_SHOWN_ITEMS` items
    per list and :data:`MAX_DEPTH` + 1 levels (a value nested 900 lists deep must not recurse)."""
    if isinstance(value, list):
        if depth > MAX_DEPTH:
            return "[...]"
        items = [_as_json(v, depth + 1) for v in value[:_SHOWN_ITEMS]]
        return "[" + ", ".join(items + (["..."] if len(value) > _SHOWN_ITEMS else [])) + "]"
    if isinstance(value, dict):
        return "{...}"
    if value is None or isinstance(value, (bool, str)):
        return json.dumps(value)[:60]
    return repr(value)


def strict_numbers(value: Any, name: str, where: str = "") -> Any:
    """``value`` (a JSON number or nested lists of them) as floats.

    Args:
        value: A parsed JSON value (or a numpy array, read as its nested lists).
        name: The field's path, for the message.
        where: The index path inside the field so far (``"[1][2]"``), for the message.

    Raises:
        SnapshotError: naming ``name`` for anything else: a string, a boolean, null, an object,
            NaN/Infinity, a number beyond the float range, lists nested deeper than
            :data:`MAX_DEPTH`.
    """
    if isinstance(value, list):
        if where.count("[") >= MAX_DEPTH:  # a matrix is two levels deep: no deep recursion
            raise SnapshotError(name, f"lists nested deeper than {MAX_DEPTH} at {where}", "must be numbers")
        return [strict_numbers(v, name, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        at = f" at {where}" if where else ""
        if isinstance(value, np.ndarray):
            return strict_numbers(value.tolist(), name, where)
        if isinstance(value, Unrepresentable):
            raise SnapshotError(name, f"{value!r}{at}", "must be a finite number")
        raise SnapshotError(name, f"{describe(value)}{at}", "must be a number (a JSON number, not in quotes)")
    x = float(value)
    if not math.isfinite(x):
        raise SnapshotError(name, f"{x!r}{f' at {where}' if where else ''}", "must be finite (no NaN or inf)")
    return x
