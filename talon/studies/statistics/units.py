"""From a study's rows (one per ramp) to its units (one per grasp), the sample of every statistic.

A grasp's ramps (its directions) share its contacts and forces: they are not independent samples
of anything. :func:`per_grasp` groups the rows by grasp, keeps the per-grasp columns asked for
(the measures at s = 0, the design variables; each must be one value per grasp), and reduces
the censored ``s_loss`` of the directions to the grasp's least (:func:`.survival.least_event`)
and to its mean with censored ramps at their last ``s`` (a lower bound of the true mean). The
column names are arguments: the function reads rows as mappings and knows no schema.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import ConfigError
from .survival import least_event

__all__ = ["GraspUnits", "per_grasp"]


@dataclass(frozen=True)
class GraspUnits:
    """One value per grasp, grasps in their first row's order.

    Attributes:
        grasps: The grasps' names. Length n.
        columns: Column -> its value per grasp (numbers as floats with NaN for undefined,
            strings as strings). Each of length n.
        least: The least event magnitude over the grasp's directions [scaled units]. Shape (n,).
        least_observed: Whether that least was seen (else censored there). Shape (n,).
        mean_capped: The mean over directions, censored ones at their last ``s`` (a lower bound
            of the mean) [scaled units]. Shape (n,).
        directions: Ramps per grasp. Shape (n,).
        ramps, censored_ramps: Rows in all, and those whose event was not seen.
    """

    grasps: tuple[str, ...]
    columns: Mapping[str, tuple[Any, ...]]
    least: np.ndarray
    least_observed: np.ndarray
    mean_capped: np.ndarray
    directions: np.ndarray
    ramps: int
    censored_ramps: int

    def __getitem__(self, column: str) -> tuple[Any, ...]:
        if column not in self.columns:
            raise ConfigError("column", column, f"must be one of the units' columns: {', '.join(self.columns)}")
        return self.columns[column]


def _same(values: list[Any]) -> bool:
    first = values[0]
    return all((v == first) or (v is None and first is None) or (v != v and first != first) for v in values)


def per_grasp(
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[str],
    *,
    group: str = "grasp",
    event: str = "s_loss",
    end: str = "s_end",
) -> GraspUnits:
    """The study's units: one per value of ``group``.

    Args:
        rows: One mapping per ramp (a row of ``results.csv``).
        columns: The per-grasp columns to keep (measures, design variables); each must hold one
            value per grasp.
        group: The column naming a ramp's grasp.
        event: The event magnitude (``None``: censored).
        end: The ramp's last ``s`` (where a censored event is censored).
    """
    if not rows:
        raise ConfigError("rows", [], "must hold at least one ramp")
    by: dict[Any, list[Mapping[str, Any]]] = {}
    for r in rows:
        for c in (group, event, end, *columns):
            if c not in r:
                raise ConfigError("column", c, f"is not in the rows (they have: {', '.join(r)})")
        by.setdefault(r[group], []).append(r)
    out_cols: dict[str, list[Any]] = {c: [] for c in columns}
    least, seen, mean, ndir = [], [], [], []
    for name, rs in by.items():
        for c in columns:
            values = [r[c] for r in rs]
            if not _same(values):
                raise ConfigError(f"{c} of grasp {name!r}", sorted({str(v) for v in values})[:3],
                                  "must be one value per grasp (a measure at s = 0 or a design variable)")  # fmt: skip
            out_cols[c].append(values[0])
        t = [r[end] if r[event] is None else r[event] for r in rs]
        e = [r[event] is not None for r in rs]
        s, ok = least_event(t, e)
        least.append(s)
        seen.append(ok)
        mean.append(float(np.mean(t)))
        ndir.append(len(rs))
    cols = {
        c: tuple(v if isinstance(v, str) else (np.nan if v is None else float(v)) for v in vs)
        for c, vs in out_cols.items()
    }
    return GraspUnits(
        grasps=tuple(str(k) for k in by),
        columns=cols,
        least=np.asarray(least),
        least_observed=np.asarray(seen),
        mean_capped=np.asarray(mean),
        directions=np.asarray(ndir),
        ramps=len(rows),
        censored_ramps=sum(1 for r in rows if r[event] is None),
    )
