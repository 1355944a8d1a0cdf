"""Does a conclusion survive other reasonable choices? Recompute it under alternative settings.

A study's conclusion ("PGR ranks the grasps better than the design variables") rests on choices
the physics does not fix: the loss definition (how far the block may move or turn), the
threshold of an event, the characteristic length ``L`` that scales moments. :func:`sensitivity`
takes a function that builds the study's table for a setting (re-reading events from stored
trajectories, re-scaling, or re-running) and a function that draws the conclusion from a table,
and reports the conclusion under the baseline and each alternative, and whether they agree.
:func:`one_at_a_time` builds the usual alternatives: each setting changed alone.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from ...errors import ConfigError
from .correlation import IntervalEstimate

__all__ = ["Alternative", "SensitivityReport", "one_at_a_time", "ranking", "sensitivity"]

T = TypeVar("T")
C = TypeVar("C")


@dataclass(frozen=True)
class Alternative(Generic[C]):
    """The conclusion under one setting.

    Attributes:
        name: The alternative's name (``"loss_distance=0.001"``).
        setting: The whole setting the table was built with (the baseline's, some changed).
        conclusion: What ``conclude`` drew from that table.
        agrees: Whether it agrees with the baseline's conclusion.
    """

    name: str
    setting: Mapping[str, Any]
    conclusion: C
    agrees: bool


@dataclass(frozen=True)
class SensitivityReport(Generic[C]):
    """A conclusion under the baseline setting and under each alternative.

    Attributes:
        baseline: The baseline's setting.
        conclusion: The baseline's conclusion.
        alternatives: One :class:`Alternative` per alternative setting, in the order given.
    """

    baseline: Mapping[str, Any]
    conclusion: C
    alternatives: tuple[Alternative[C], ...]

    @property
    def robust(self) -> bool:
        """Whether every alternative agrees with the baseline."""
        return all(a.agrees for a in self.alternatives)

    @property
    def disagreeing(self) -> tuple[str, ...]:
        """Names of the alternatives that do not agree."""
        return tuple(a.name for a in self.alternatives if not a.agrees)

    def as_dict(self, show: Callable[[C], Any] = lambda c: c) -> dict[str, Any]:
        """Plain data (for ``summary.json``); ``show`` turns a conclusion into plain data."""
        return {
            "baseline": dict(self.baseline),
            "conclusion": show(self.conclusion),
            "robust": self.robust,
            "alternatives": [
                {"name": a.name, "setting": dict(a.setting), "conclusion": show(a.conclusion), "agrees": a.agrees}
                for a in self.alternatives
            ],
        }


def one_at_a_time(baseline: Mapping[str, Any], options: Mapping[str, Sequence[Any]]) -> dict[str, dict[str, Any]]:
    """Alternatives that each change one setting of the baseline to one of its other values.

    Args:
        baseline: Setting name -> baseline value (``{"loss_distance": 2e-3, "length": 0.05}``).
        options: Setting name -> the other values to try (the baseline's value is skipped).
    Returns:
        ``"name=value"`` -> the whole setting, in the order of ``options``.
    """
    out: dict[str, dict[str, Any]] = {}
    for key, values in options.items():
        if key not in baseline:
            raise ConfigError(key, list(values), f"must be a setting of the baseline: {', '.join(baseline)}")
        for v in values:
            if v != baseline[key]:
                out[f"{key}={v:g}" if isinstance(v, float) else f"{key}={v}"] = {**baseline, key: v}
    return out


def sensitivity(
    table_of: Callable[[Mapping[str, Any]], T],
    conclude: Callable[[T], C],
    baseline: Mapping[str, Any],
    alternatives: Mapping[str, Mapping[str, Any]],
    *,
    agree: Callable[[C, C], bool] = operator.eq,
) -> SensitivityReport[C]:
    """The conclusion drawn from the table of the baseline setting and of each alternative.

    Args:
        table_of: Setting -> the study's table under it (rows, per-grasp values: whatever
            ``conclude`` reads).
        conclude: Table -> the conclusion (a ranking, a sign, a yes or no).
        baseline: The setting the study's headline uses.
        alternatives: Name -> setting (e.g. :func:`one_at_a_time`).
        agree: Whether an alternative's conclusion agrees with the baseline's (default ``==``).
    """
    base = conclude(table_of(baseline))
    rows = []
    for name, setting in alternatives.items():
        c = conclude(table_of(setting))
        rows.append(Alternative(name=name, setting=dict(setting), conclusion=c, agrees=bool(agree(c, base))))
    return SensitivityReport(baseline=dict(baseline), conclusion=base, alternatives=tuple(rows))


def ranking(estimates: Mapping[str, IntervalEstimate]) -> tuple[str, ...]:
    """The measures from the largest estimate to the smallest (undefined ones last), a common
    conclusion to test: ``ranking(rank_correlations(...))[0]`` is the best predictor."""
    defined = [k for k, e in estimates.items() if e.statistic == e.statistic]
    undefined = [k for k in estimates if k not in defined]
    return tuple(sorted(defined, key=lambda k: -estimates[k].statistic)) + tuple(undefined)
