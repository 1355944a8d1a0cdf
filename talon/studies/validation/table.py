"""The results table of the validation study: one typed row (:class:`ResultRow`) is its schema.

The CSV's columns are the fields of :class:`ResultRow`, in order, and each column is read back
as its field's type: :data:`TABLE_COLUMNS` and :data:`COLUMN_TYPES` are derived from the
dataclass, nowhere stated again. A row in memory is a mapping from column to value (what
:func:`talon.studies.validation.task.run_task` returns, plus its ``wall_time``, which is not a
result and is left out of the table). A censored event or an undefined value (``None``) is an
empty cell; a float is written as its ``repr``, which reads back to the same number.
"""

from __future__ import annotations

import csv
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

__all__ = ["COLUMN_TYPES", "TABLE_COLUMNS", "ResultRow", "read_table", "write_table"]


@dataclass(frozen=True)
class ResultRow:
    """One run of the quasi-static protocol, one row of ``results.csv`` (the fields in column order).

    Magnitudes ``s_*`` are in the study's scaled units (1 N of force, ``L`` N·m of moment);
    ``None`` is a censored event or an undefined value.

    Attributes:
        grasp: Name of the grasp variant, e.g. ``grip2.5deg-mu0.78-lumped``.
        squeeze_deg: Grip set-point beyond contact [deg]; friction: pads' and block's [-].
        contact_model: The contact model the run was on (``"default"``: a factory that did not say).
        direction: Index of the direction in the study's seeded sequence (``-1, -2, -3``: the
            adversarial ones); direction_kind: ``random``, ``min_s_lin``, ``+sv1`` or ``-sv1``.
        u0, u1, u2, u3, u4, u5: The unit direction of the scaled wrench space [-].
        rate: Largest rate of the load between levels [1/s]; cap: the largest ``s``;
            analysis_period: between two updates of a grip controller [s]; refinement: the
            protocol's step and rest tolerances relative to the study's (1, or the quasi-static
            check's 0.5).
        settled: 1 when the grasp came to rest before the first level; settle_time: how long [s].
        length: ``L``, the grasp's characteristic length [m]; contacts: pads touching at s = 0.
        cr, pcr, pgr: The measures at s = 0 [scaled units] (``None``: undefined).
        pcr_anchored, pgr_anchored: PCR and PGR anchored at the measured forces at s = 0
            (``robustness.analyze(..., anchor="measured")``: the preload kept) [scaled units].
        epsilon_l1, sigma_min_g, isotropy_g: The classical metrics at s = 0.
        s_lin, lin_contact, lin_kind: The linear model's first violation along the direction
            (``"friction"``: cone exit, ``"unilateral"``: zero normal force) and its pad.
        fd_rel_error: The force-distribution check's relative error [-] (``None``: not run;
            NaN: a pad came or went during it).
        s_slip, slip_pad: First pad present at s = 0 at its friction cone; s_slide, slide_pad:
            first such pad the object slides against; s_detach, detach_pad: first such pad lost;
            s_new_contact, new_contact_pad: first pad touching that did not at s = 0;
            s_moved, moved_kind: moved 2 mm (``"moved"``) or turned 2° (``"turned"``);
            s_loss, loss_kind: no static equilibrium (``"no_rest"``, ``"left"``).
        s_rest, rest_distance, rest_angle: The largest level held at rest, and the object's
            displacement [m] and rotation [rad] relative to the palm there.
        s_cr0, s_pcr0, s_pgr0: Where each measure, evaluated at every rest state, first reached zero.
        s_end: Last level run; levels, steps: levels and physics steps of the continuation;
            bisection_steps, runs: of the bisections, and holds in all; total_steps: every
            physics step of the task (settling and the force-distribution check included).
        grip_policy: The grip controller (``fixed``, ``optimal``, ``optimal:pgr``).
        setpoint_min, setpoint_max: Range of the grip set-point over the continuation [rad].
        grip_updates, grip_f_max_limited, grip_holds: The controller's updates, those limited
            by the force bound, those that held (``None`` with the fixed grip).
    """

    grasp: str
    squeeze_deg: float
    friction: float
    contact_model: str
    direction: int
    direction_kind: str
    u0: float
    u1: float
    u2: float
    u3: float
    u4: float
    u5: float
    rate: float
    cap: float
    analysis_period: float
    refinement: float
    settled: int
    settle_time: float
    length: float
    contacts: int
    cr: float | None
    pcr: float | None
    pgr: float | None
    pcr_anchored: float | None
    pgr_anchored: float | None
    epsilon_l1: float
    sigma_min_g: float
    isotropy_g: float
    s_lin: float | None
    lin_contact: int | None
    lin_kind: str | None
    fd_rel_error: float | None
    s_slip: float | None
    slip_pad: int | None
    s_slide: float | None
    slide_pad: int | None
    s_detach: float | None
    detach_pad: int | None
    s_new_contact: float | None
    new_contact_pad: int | None
    s_moved: float | None
    moved_kind: str | None
    s_loss: float | None
    loss_kind: str | None
    s_rest: float
    rest_distance: float
    rest_angle: float
    s_cr0: float | None
    s_pcr0: float | None
    s_pgr0: float | None
    s_end: float
    levels: int
    steps: int
    bisection_steps: int
    runs: int
    total_steps: int
    grip_policy: str
    setpoint_min: float
    setpoint_max: float
    grip_updates: int | None
    grip_f_max_limited: int | None
    grip_holds: int | None


def _cell_type(hint: Any) -> type:
    """``str``, ``int`` or ``float``: the type of a field, optional or not."""
    options = typing.get_args(hint) if isinstance(hint, types.UnionType) else (hint,)
    (kind,) = [t for t in options if t is not type(None)]
    if kind not in (str, int, float):
        raise TypeError(f"ResultRow: a column must be str, int or float (or optional); got {hint!r}")
    return kind


TABLE_COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(ResultRow))
"""Columns of the results table, in order (``wall_time`` is left out: it is not a result)."""

COLUMN_TYPES: dict[str, type] = {name: _cell_type(hint) for name, hint in typing.get_type_hints(ResultRow).items()}
"""Type each column is read back as (``str``, ``int`` or ``float``)."""


def write_table(rows: Sequence[Mapping[str, Any]], path: str | Path) -> None:
    """The results table as CSV; a censored event or an undefined value is an empty cell."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(TABLE_COLUMNS)
        for r in rows:
            w.writerow(
                ["" if r.get(c) is None else (repr(r[c]) if isinstance(r[c], float) else r[c]) for c in TABLE_COLUMNS]
            )


def read_table(path: str | Path) -> list[dict[str, Any]]:
    """Rows of a table written by :func:`write_table` (empty cells back to ``None``, every other
    cell as its column's type in :data:`COLUMN_TYPES`; a column the schema does not know as a float)."""
    rows = []
    with open(path, newline="") as f:
        for raw in csv.DictReader(f):
            rows.append({k: None if v == "" else COLUMN_TYPES.get(k, float)(v) for k, v in raw.items()})
    return rows
