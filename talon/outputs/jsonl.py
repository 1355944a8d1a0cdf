"""The JSON-lines file of a run: one JSON object per analysed step, written in batches."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import OutputError
from ..step_record import StepRecord

__all__ = ["JSONL_FLUSH_PERIOD", "JSON_DIGITS", "JsonlWriter"]

JSONL_FLUSH_PERIOD = 0.1
"""Simulated time between two writes of the buffered JSON lines to the file [s]: a run killed
outright (SIGKILL) loses less than this much of them."""


class JsonlWriter:
    """Writes one JSON object per analysed step; the lines reach the file every
    ``flush_period`` of simulated time (and at close).

    Each line has ``step``, ``t`` [s], ``cr``, ``pcr``, ``pgr`` (``null`` when not immobilised),
    ``reason``, ``pgr_states`` (per contact), ``y_star`` (PGR's maximiser), ``contacts`` (pad,
    position [m], normal, force [N], world frame), ``block_position`` [m], ``block_displacement``
    [m], ``disturbance`` (6 numbers [N, N·m]), ``joint_angles`` [rad], ``grip_setpoint`` [rad];
    when a grip controller fills them, ``y_now`` and ``y_target`` (the record's ``y_now`` and
    ``y_star``: the internal force applied now and the one tracked [N]) and ``grip`` (the
    controller's update: ``policy``, ``status``, ``y_now`` and ``y_star`` [N] in the engine's
    coordinates, the ``setpoint`` [rad] it commands from the next step on, the ``limit`` that cut
    it, the ``reason`` it holds); and, when something happened at that step, ``events`` (e.g. a
    measure first reaching zero, the grip controller holding).

    Args:
        path: Output file; its directory is created.
        pad_names: The hand's pads, in the monitor's order.
        flush_period: Simulated time between two writes to the file [s].
    """

    def __init__(self, path: str | Path, *, pad_names: Sequence[str], flush_period: float = JSONL_FLUSH_PERIOD) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.pad_names = tuple(pad_names)
        self._file = open(self.path, "wb", buffering=0)  # noqa: SIM115 - closed by close()
        self._lines: list[str] = []
        self.flush_period = float(flush_period)
        self._flushed_t = -math.inf
        self.lines_written = 0
        self.failed: OutputError | None = None
        self._pad_json = [json.dumps(name) for name in self.pad_names]

    def write(self, r: StepRecord) -> None:
        """Buffer the line of an analysed step (other steps have none).

        Raises:
            OutputError: the file could not be written (e.g. the disk is full).
        """
        sample = r.sample
        if sample is None:
            return
        # Formatted by hand: repr() of finite floats and of lists of them is valid JSON, and this
        # costs a fraction of json.dumps on the nested dict.
        names = self._pad_json
        pos, nor, frc = (_jrows(a) for a in (r.contact_positions, r.contact_normals, r.contact_forces))
        contacts = ",".join(
            f'{{"pad":{names[p]},"position":{pos[k]},"normal":{nor[k]},"force":{frc[k]}}}'
            for k, p in enumerate(r.contact_pads.tolist())
        )
        reason = "null" if sample.reason is None else json.dumps(sample.reason)
        states = json.dumps(list(sample.pgr_states))
        line = (
            f'{{"step":{int(r.step)},"t":{float(r.t)!r},"cr":{_jnum(sample.cr)},'
            f'"pcr":{_jnum(sample.pcr)},"pgr":{_jnum(sample.pgr)},"reason":{reason},'
            f'"pgr_states":{states},"y_star":{_jlist(sample.y_star)},"contacts":[{contacts}],'
            f'"block_position":{_jlist(r.block_position)},"block_displacement":{_jnum(r.displacement)},'
            f'"disturbance":{_jlist(r.disturbance)},"joint_angles":{_jlist(r.joint_angles)},'
            f'"grip_setpoint":{_jnum(r.grip_setpoint)}'
        )
        if r.y_now is not None:
            line += ',"y_now":' + _jlist(r.y_now)
        if r.y_star is not None:
            line += ',"y_target":' + _jlist(r.y_star)
        grip = r.grip
        if grip is not None:
            line += (
                f',"grip":{{"policy":{json.dumps(grip.policy)},"status":{json.dumps(grip.status)},'
                f'"y_now":{_jlist(grip.y_now)},"y_star":{_jlist(grip.y_star)},"setpoint":{_jnum(grip.setpoint)},'
                f'"limit":{json.dumps(grip.limit)},"reason":{json.dumps(grip.reason)}}}'
            )
        if r.events:
            line += ',"events":' + json.dumps(list(r.events), allow_nan=False)
        self._lines.append(line + "}")
        if r.t - self._flushed_t >= self.flush_period:
            self._flushed_t = r.t
            self.flush()

    def flush(self) -> None:
        """Write the buffered lines to the file.

        Raises:
            OutputError: the file could not be written; the lines stay buffered.
        """
        if self.failed is not None:
            raise self.failed
        if not self._lines:
            return
        data = memoryview(("\n".join(self._lines) + "\n").encode("utf-8"))
        try:
            while data:  # an unbuffered write may be partial
                data = data[self._file.write(data) :]
        except OSError as exn:
            self.failed = OutputError("--jsonl", str(self.path), f"could not be written ({exn.strerror or exn})")
            raise self.failed from exn
        self.lines_written += len(self._lines)
        self._lines.clear()

    def close(self) -> None:
        """Write what is buffered and close the file (closed even when writing fails).

        Raises:
            OutputError: the file could not be written.
        """
        if self._file.closed:
            return
        try:
            if self.failed is None:
                self.flush()
        finally:
            self._file.close()


def _jnum(x: float) -> str:
    """A float as JSON: ``null`` when not finite (a measure without a value)."""
    return repr(float(x)) if math.isfinite(x) else "null"


JSON_DIGITS = 9
"""Significant digits of vectors in the JSON lines (positions to 1 nm, forces to 1 µN) [-];
the measures themselves are written exactly (shortest round-trip repr)."""

_VEC_FMT: dict[int, str] = {}


def _vec_fmt(n: int) -> str:
    fmt = _VEC_FMT.get(n)
    if fmt is None:
        fmt = _VEC_FMT[n] = "[" + ",".join([f"%.{JSON_DIGITS}g"] * n) + "]"
    return fmt


def _jlist(a: Any) -> str:
    """A float array as a JSON list (NaN/inf become ``null``)."""
    values = np.asarray(a, dtype=float).reshape(-1).tolist()
    text = _vec_fmt(len(values)) % tuple(values)
    if "n" not in text:  # "nan" and "inf" are the only outputs of %g with an "n"
        return text
    return "[" + ",".join(_jnum(v) for v in values) + "]"


def _jrows(a: np.ndarray) -> list[str]:
    """Each row of a (k, 3) array as a JSON list."""
    fmt = _vec_fmt(3)
    values = np.asarray(a, dtype=float).tolist()
    rows = [fmt % tuple(row) for row in values]
    return [_jlist(v) if "n" in r else r for r, v in zip(rows, values, strict=True)]
