"""Censored magnitudes as survival data: Kaplan–Meier curves and log-rank tests (scipy).

A ramp whose block is not lost by its cap is *right-censored*: its ``s_loss`` is only known to
exceed the ramp's last ``s``. Scoring it at the cap biases every statistic downwards; survival
methods use it for what it is. Here the "time" is the disturbance magnitude ``s`` and a unit
"survives" ``s`` when it is still held there.

* :func:`kaplan_meier`: the Kaplan–Meier estimate of ``S(s) = P(s_loss > s)`` with its pointwise
  interval and the median's interval (:func:`scipy.stats.ecdf` on :class:`scipy.stats.CensoredData`);
* :func:`survival_by_tercile`: the units split into terciles of a measure, one curve per tercile,
  and the log-rank test (:func:`scipy.stats.logrank`) of every pair of terciles;
* :func:`least_event`: a grasp's least ``s_loss`` over its directions as one censored value.

The tests assume independent units and censoring independent of the event (a fixed cap is).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations
from typing import Any

import numpy as np

from ...errors import ConfigError
from .correlation import CONFIDENCE

__all__ = [
    "CI_METHOD",
    "TERCILE_NAMES",
    "LogRank",
    "SurvivalCurve",
    "TercileSurvival",
    "censored_fraction",
    "kaplan_meier",
    "least_event",
    "log_rank",
    "survival_by_tercile",
    "terciles",
]

CI_METHOD = "log-log"
"""Pointwise interval of the Kaplan–Meier curve (:meth:`scipy.stats.EmpiricalDistributionFunction.confidence_interval`:
the log-log transform keeps it inside [0, 1])."""
TERCILE_NAMES = ("low", "middle", "high")
"""Labels of the terciles, lowest values of the measure first."""


@dataclass(frozen=True)
class SurvivalCurve:
    """A Kaplan–Meier estimate of ``S(s) = P(s_loss > s)``.

    Attributes:
        label: What the curve is of (``"PGR high"``).
        times: The distinct magnitudes seen, events and censorings [scaled units]. Shape (k,).
        survival: ``S`` just after each of them [-]. Shape (k,).
        low, high: Its pointwise interval at ``confidence`` [-] (NaN where undefined). Shape (k,).
        confidence: Level of the intervals [-].
        units: Units in the curve; events: those lost; censored: those not.
        median: Least ``s`` with ``S(s) <= 0.5`` (``inf``: not reached).
        median_low, median_high: The median's interval, where the pointwise interval's bounds
            first reach 0.5 (``inf``: not reached).
        censored_at: The magnitudes of the censored units, sorted [scaled units]. Shape (censored,).
    """

    label: str
    times: np.ndarray
    survival: np.ndarray
    low: np.ndarray
    high: np.ndarray
    confidence: float
    units: int
    events: int
    censored: int
    median: float
    median_low: float
    median_high: float
    censored_at: np.ndarray

    def at(self, s: float | np.ndarray) -> np.ndarray:
        """``S`` at magnitudes ``s`` (a step function, right-continuous; 1 before the first)."""
        k = np.searchsorted(self.times, np.asarray(s, dtype=float), side="right")
        return np.where(k == 0, 1.0, self.survival[np.maximum(k - 1, 0)])

    def as_dict(self) -> dict[str, Any]:
        """Plain data (for ``summary.json``; ``inf`` as ``None``)."""

        def num(v: float) -> float | None:
            return None if not math.isfinite(v) else float(v)

        return {
            "label": self.label,
            "units": self.units,
            "events": self.events,
            "censored": self.censored,
            "median": num(self.median),
            "median_low": num(self.median_low),
            "median_high": num(self.median_high),
            "confidence": self.confidence,
            "times": [float(t) for t in self.times],
            "survival": [float(p) for p in self.survival],
        }


@dataclass(frozen=True)
class LogRank:
    """The log-rank test of two groups (:func:`scipy.stats.logrank`, two-sided).

    Attributes:
        a, b: The groups' labels.
        statistic: The standardised difference of observed and expected events in ``a`` [-]
            (negative: ``a`` loses fewer than expected, it holds longer).
        pvalue: Its two-sided p-value [-].
    """

    a: str
    b: str
    statistic: float
    pvalue: float


@dataclass(frozen=True)
class TercileSurvival:
    """Kaplan–Meier curves of the units in each tercile of a measure and the tests between them.

    Attributes:
        measure: The measure's name.
        ranges: ``(min, max)`` of the measure in each tercile, low first.
        curves: One :class:`SurvivalCurve` per tercile, low first.
        pairwise: The log-rank test of each pair of terciles (low–middle, low–high, middle–high).
        pvalue: The terciles' global p-value: the least pairwise p-value times the number of
            pairs (Bonferroni), at most 1 [-].
        left_out: Units without a defined measure (not in any tercile).
    """

    measure: str
    ranges: tuple[tuple[float, float], ...]
    curves: tuple[SurvivalCurve, ...]
    pairwise: tuple[LogRank, ...]
    pvalue: float
    left_out: int

    def as_dict(self) -> dict[str, Any]:
        """Plain data (for ``summary.json``)."""
        return {
            "measure": self.measure,
            "ranges": [list(r) for r in self.ranges],
            "curves": [c.as_dict() for c in self.curves],
            "pairwise": [{"a": t.a, "b": t.b, "statistic": t.statistic, "pvalue": t.pvalue} for t in self.pairwise],
            "pvalue": self.pvalue,
            "left_out": self.left_out,
        }


# ---------------------------------------------------------------------- input
def _data(time: Sequence[float], observed: Sequence[bool]) -> tuple[np.ndarray, np.ndarray]:
    """The magnitudes and event flags as arrays, checked. Shapes (n,), (n,)."""
    t = np.asarray(time, dtype=float)
    e = np.asarray(observed, dtype=bool)
    if t.shape != e.shape or t.ndim != 1:
        raise ConfigError("time, observed", f"shapes {t.shape}, {e.shape}", "must be two sequences of one length")
    if len(t) == 0:
        raise ConfigError("time", [], "must hold at least one unit")
    if not np.all(np.isfinite(t)) or np.any(t < 0):
        raise ConfigError("time", t[~(np.isfinite(t) & (t >= 0))][:3].tolist(), "must be finite and >= 0")
    return t, e


def _censored(t: np.ndarray, e: np.ndarray) -> Any:
    from scipy.stats import CensoredData

    return CensoredData(uncensored=t[e], right=t[~e])


def censored_fraction(observed: Sequence[bool]) -> float:
    """Fraction of the units whose event was not seen (right-censored) [-]."""
    e = np.asarray(observed, dtype=bool)
    return float(np.count_nonzero(~e) / len(e)) if len(e) else math.nan


def least_event(time: Sequence[float], observed: Sequence[bool]) -> tuple[float, bool]:
    """The least of a grasp's ``s_loss`` over its directions, as one censored value.

    Observed when the least observed value is at most every censoring magnitude (a censored
    direction then lost, if at all, later); otherwise censored at the least censoring magnitude
    (the least is only known to exceed it).

    Args:
        time: Per direction, ``s_loss`` where observed, else the ramp's last ``s``. Shape (n,).
        observed: Per direction, whether the loss was seen. Shape (n,).
    Returns:
        ``(s, observed)``.
    """
    t, e = _data(time, observed)
    first_seen = t[e].min() if e.any() else math.inf
    first_cens = t[~e].min() if (~e).any() else math.inf
    return (float(first_seen), True) if first_seen <= first_cens else (float(first_cens), False)


# ---------------------------------------------------------------------- Kaplan–Meier
def _first_at_or_below(times: np.ndarray, values: np.ndarray, level: float) -> float:
    hit = np.flatnonzero(values <= level)  # NaN compares False
    return float(times[hit[0]]) if len(hit) else math.inf


def kaplan_meier(
    time: Sequence[float], observed: Sequence[bool], *, confidence: float = CONFIDENCE, label: str = ""
) -> SurvivalCurve:
    """The Kaplan–Meier curve of censored magnitudes (:func:`scipy.stats.ecdf`).

    Args:
        time: Per unit, the magnitude of its event where observed, else where it was censored
            [scaled units]. Shape (n,).
        observed: Per unit, whether its event was seen. Shape (n,).
        confidence: Level of the pointwise interval (:data:`CI_METHOD`) and the median's.
        label: The curve's label.
    """
    from scipy.stats import ecdf

    if not 0.0 < confidence < 1.0:
        raise ConfigError("confidence", confidence, "must be in (0, 1), e.g. 0.95")
    t, e = _data(time, observed)
    sf = ecdf(_censored(t, e)).sf
    times, surv = np.asarray(sf.quantiles, dtype=float), np.asarray(sf.probabilities, dtype=float)
    if e.any():
        with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
            # scipy warns where the interval is undefined (S = 0 or 1 at the tail): NaN there, as documented.
            warnings.filterwarnings("ignore", "The confidence interval is undefined", RuntimeWarning)
            ci = sf.confidence_interval(confidence_level=confidence, method=CI_METHOD)
            low, high = np.asarray(ci.low.evaluate(times)), np.asarray(ci.high.evaluate(times))
    else:  # no event: S = 1 throughout, with no sampling variance to speak of
        low, high = surv.copy(), surv.copy()
    return SurvivalCurve(
        label=label,
        times=times,
        survival=surv,
        low=low,
        high=high,
        confidence=confidence,
        units=len(t),
        events=int(e.sum()),
        censored=int((~e).sum()),
        median=_first_at_or_below(times, surv, 0.5),
        median_low=_first_at_or_below(times, low, 0.5),
        median_high=_first_at_or_below(times, high, 0.5),
        censored_at=np.sort(t[~e]),
    )


def log_rank(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray], names: tuple[str, str]) -> LogRank:
    """The two-sided log-rank test of groups ``a`` and ``b``, each ``(time, observed)``."""
    from scipy.stats import logrank

    with np.errstate(invalid="ignore", divide="ignore"):
        res = logrank(_censored(*a), _censored(*b))
    return LogRank(a=names[0], b=names[1], statistic=float(res.statistic), pvalue=float(res.pvalue))


# ---------------------------------------------------------------------- terciles
def terciles(values: Sequence[float]) -> np.ndarray:
    """The tercile (0 low, 1 middle, 2 high) of each value by its average rank: three groups of
    near-equal size, tied values always in one group. Shape (n,), ints."""
    from scipy.stats import rankdata

    v = np.asarray(values, dtype=float)
    r = rankdata(v)  # 1..n
    return np.minimum((3 * (r - 1) / len(v)).astype(int), 2)


def survival_by_tercile(
    measure: Sequence[float | None],
    time: Sequence[float],
    observed: Sequence[bool],
    *,
    name: str = "measure",
    confidence: float = CONFIDENCE,
) -> TercileSurvival:
    """Kaplan–Meier curves of the units in each tercile of a measure, and the log-rank tests.

    If the measure predicts the loss, the high tercile's curve lies above the low one's (its
    grasps hold to larger disturbances) and the log-rank tests reject.

    Args:
        measure: The measure per unit (``None``/NaN: left out). Shape (n,).
        time: The ``s_loss`` per unit, where censored its censoring magnitude. Shape (n,).
        observed: Whether the unit's loss was seen. Shape (n,).
        name: The measure's name (the curves' labels).
    """
    m = np.array([np.nan if v is None else float(v) for v in measure], dtype=float)
    t, e = _data(time, observed)
    if len(m) != len(t):
        raise ConfigError("measure", f"{len(m)} values", f"must have one value per unit, as time ({len(t)})")
    keep = np.isfinite(m)
    if keep.sum() < len(TERCILE_NAMES):
        raise ConfigError(name, f"{int(keep.sum())} defined values", f"needs at least {len(TERCILE_NAMES)}")
    m, t, e = m[keep], t[keep], e[keep]
    g = terciles(m)
    groups = [(t[g == k], e[g == k]) for k in range(len(TERCILE_NAMES))]
    if any(len(gt) == 0 for gt, _ in groups):
        raise ConfigError(
            name, f"{len(set(m.tolist()))} distinct values", "needs values that split into three terciles"
        )
    curves = tuple(
        kaplan_meier(gt, ge, confidence=confidence, label=f"{name} {TERCILE_NAMES[k]}")
        for k, (gt, ge) in enumerate(groups)
    )
    pairs = tuple(
        log_rank(groups[i], groups[j], (TERCILE_NAMES[i], TERCILE_NAMES[j]))
        for i, j in combinations(range(len(TERCILE_NAMES)), 2)
    )
    finite = [p.pvalue for p in pairs if math.isfinite(p.pvalue)]
    pvalue = min(1.0, len(pairs) * min(finite)) if finite else math.nan
    ranges = tuple((float(m[g == k].min()), float(m[g == k].max())) for k in range(len(TERCILE_NAMES)))
    return TercileSurvival(
        measure=name, ranges=ranges, curves=curves, pairwise=pairs, pvalue=pvalue, left_out=int((~keep).sum())
    )
