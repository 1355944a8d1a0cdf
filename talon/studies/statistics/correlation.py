"""Rank correlations across grasps with bootstrap confidence intervals.

Every function here takes one value per *unit* (a grasp of the study: the units are what the
bootstrap resamples, so they must be independent) and returns an :class:`IntervalEstimate`: the
statistic on the sample and its bootstrap interval (:func:`scipy.stats.bootstrap`, seeded).
Resampling is paired: a resample draws whole units, every variable of a unit together.

* :func:`rank_correlation`: Spearman's ρ of a measure with a target (``s_loss``);
* :func:`rho_difference`: ρ(a, y) − ρ(b, y) of two measures on the same units, the paired
  comparison of their predictive power;
* :func:`partial_rank_correlation`: ρ of a measure with the target once the design variables
  (set-point, μ, object, hand) are accounted for: every numeric variable is rank-transformed,
  a categorical one becomes one-hot columns, and the correlation is that of the least-squares
  residuals of rank(x) and rank(y) on the design.

A unit with an undefined value (``None`` or NaN) in any variable of a statistic is left out of it
(the estimate's ``units`` says how many remained).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import ConfigError

__all__ = [
    "CONFIDENCE",
    "MIN_UNITS",
    "N_RESAMPLES",
    "IntervalEstimate",
    "design_matrix",
    "partial_rank_correlation",
    "rank_correlation",
    "rank_correlations",
    "rho_difference",
]

CONFIDENCE = 0.95
"""Confidence level of every interval [-]."""
N_RESAMPLES = 9999
"""Bootstrap resamples of every interval (scipy's default) [-]."""
MIN_UNITS = 4
"""Fewest units (grasps) a correlation is computed on [-]."""
BATCH = 1000
"""Resamples evaluated at once (bounds the memory of a bootstrap) [-]."""
METHODS = ("BCa", "percentile", "basic")
"""The bootstrap intervals :func:`scipy.stats.bootstrap` offers (``BCa``: bias-corrected and
accelerated, the default)."""


@dataclass(frozen=True)
class IntervalEstimate:
    """A statistic of the sample and its bootstrap confidence interval.

    Attributes:
        statistic: The value on the whole sample (ρ, a difference of ρ, a partial ρ) [-].
        low, high: The interval's bounds [-] (NaN when the bootstrap distribution is degenerate).
        confidence: Its level [-], e.g. 0.95.
        units: Units (grasps) the statistic was computed on.
        resamples: Bootstrap resamples drawn.
        method: The interval's method (``BCa``, ``percentile`` or ``basic``): the one asked for,
            or ``percentile`` where resamples left the statistic undefined or BCa was undefined.
        seed: Seed of the resampling.
        undefined_resamples: Resamples where the statistic was undefined (a constant variable,
            or a measure the design determines, in that resample); the interval is that of the
            others, conditional on the statistic being defined.
    """

    statistic: float
    low: float
    high: float
    confidence: float
    units: int
    resamples: int
    method: str
    seed: int
    undefined_resamples: int = 0

    def excludes(self, value: float = 0.0) -> bool:
        """Whether ``value`` lies outside the interval (False when the interval is undefined)."""
        return bool(value < self.low or value > self.high)

    def as_dict(self) -> dict[str, Any]:
        """Plain data (for ``summary.json``)."""
        return {
            "statistic": self.statistic,
            "low": self.low,
            "high": self.high,
            "confidence": self.confidence,
            "units": self.units,
            "resamples": self.resamples,
            "method": self.method,
            "seed": self.seed,
            "undefined_resamples": self.undefined_resamples,
        }


# ---------------------------------------------------------------------- helpers
def _numeric(name: str, values: Sequence[Any]) -> np.ndarray:
    """Values as floats, ``None`` as NaN. Shape (n,)."""
    try:
        return np.array([np.nan if v is None else float(v) for v in values], dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(name, list(values)[:3], "must be numbers (None or NaN: undefined)") from None


def _check_lengths(arrays: Mapping[str, Sequence[Any]]) -> int:
    lengths = {name: len(v) for name, v in arrays.items()}
    n = next(iter(lengths.values()))
    for name, m in lengths.items():
        if m != n:
            raise ConfigError(name, f"{m} values", f"must have one value per unit, as the others ({n})")
    return n


def _check_options(confidence: float, n_resamples: int, method: str) -> None:
    if not 0.0 < confidence < 1.0:
        raise ConfigError("confidence", confidence, "must be in (0, 1), e.g. 0.95")
    if n_resamples < 1:
        raise ConfigError("n_resamples", n_resamples, "must be an integer >= 1")
    if method not in METHODS:
        raise ConfigError("method", method, f"must be one of: {', '.join(METHODS)}")


def _ranks(v: np.ndarray) -> np.ndarray:
    """Average ranks along the last axis (ties share their mean rank, as in Spearman's ρ)."""
    from scipy.stats import rankdata

    return rankdata(v, axis=-1)


def _pearson(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pearson correlation along the last axis (NaN where either is constant). Shape a.shape[:-1]."""
    a = a - a.mean(axis=-1, keepdims=True)
    b = b - b.mean(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (a * b).sum(axis=-1) / np.sqrt((a * a).sum(axis=-1) * (b * b).sum(axis=-1))


def _spearman(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Spearman's ρ along the last axis: Pearson's correlation of the average ranks."""
    return _pearson(_ranks(x), _ranks(y))


def _bootstrap(
    statistic: Callable[[np.ndarray], np.ndarray],
    n: int,
    *,
    confidence: float,
    n_resamples: int,
    method: str,
    seed: int,
) -> IntervalEstimate:
    """Bootstrap a statistic of unit indices: paired resampling of units, since the statistic
    indexes every variable with the same resampled indices. ``statistic`` maps indices of shape
    (..., m) to values of shape (...)."""
    from scipy.stats import DegenerateDataWarning, bootstrap

    index = np.arange(n)
    value = float(statistic(index))
    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        # BCa is undefined on a degenerate bootstrap distribution (scipy warns, gives NaN): see below.
        warnings.simplefilter("ignore", DegenerateDataWarning)
        res = bootstrap(
            (index,),
            lambda i, axis=-1: statistic(i),
            batch=BATCH,
            n_resamples=n_resamples,
            confidence_level=confidence,
            method=method,
            rng=np.random.default_rng(seed),
        )
    ci = res.confidence_interval
    low, high = float(ci.low), float(ci.high)
    dist = np.asarray(res.bootstrap_distribution)
    defined = dist[np.isfinite(dist)]
    if len(defined) and np.all(defined == value):  # every resample gives the statistic
        low = high = value
    elif len(defined) and not (len(defined) == len(dist) and math.isfinite(low) and math.isfinite(high)):
        # Some resamples leave the statistic undefined (a constant rank residual in a small design),
        # or BCa's jackknife does: the percentile interval of the resamples where it is defined.
        low, high = (float(q) for q in np.quantile(defined, [(1 - confidence) / 2, (1 + confidence) / 2]))
        method = "percentile"
    return IntervalEstimate(
        statistic=value, low=low, high=high, confidence=confidence, units=n, resamples=n_resamples, method=method,
        seed=seed, undefined_resamples=int(len(dist) - len(defined)),
    )  # fmt: skip


def _defined(*arrays: np.ndarray) -> np.ndarray:
    """Mask of the units defined in every array. Shape (n,)."""
    return np.logical_and.reduce([np.isfinite(a) for a in arrays])


def _enough(name: str, n: int) -> None:
    if n < MIN_UNITS:
        raise ConfigError(name, f"{n} units with defined values", f"needs at least {MIN_UNITS}")


# ---------------------------------------------------------------------- correlations
def rank_correlation(
    x: Sequence[float | None],
    y: Sequence[float | None],
    *,
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    method: str = "BCa",
    seed: int = 0,
) -> IntervalEstimate:
    """Spearman's ρ of ``x`` with ``y`` over the units, with its bootstrap interval.

    Args:
        x: One value per unit (a grasp's measure). Shape (n,).
        y: One value per unit (its least ``s_loss``). Shape (n,).
        confidence: Level of the interval [-].
        n_resamples: Bootstrap resamples (:func:`scipy.stats.bootstrap`).
        method: The interval's method (``BCa``, ``percentile``, ``basic``).
        seed: Seed of the resampling.
    """
    _check_lengths({"x": x, "y": y})
    _check_options(confidence, n_resamples, method)
    xs, ys = _numeric("x", x), _numeric("y", y)
    keep = _defined(xs, ys)
    xs, ys = xs[keep], ys[keep]
    _enough("x, y", len(xs))
    return _bootstrap(
        lambda i: _spearman(xs[i], ys[i]), len(xs), confidence=confidence,
        n_resamples=n_resamples, method=method, seed=seed,
    )  # fmt: skip


def rank_correlations(
    measures: Mapping[str, Sequence[float | None]], y: Sequence[float | None], **options: Any
) -> dict[str, IntervalEstimate]:
    """:func:`rank_correlation` of every measure (name -> values per unit) with ``y``."""
    return {name: rank_correlation(x, y, **options) for name, x in measures.items()}


def rho_difference(
    a: Sequence[float | None],
    b: Sequence[float | None],
    y: Sequence[float | None],
    *,
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    method: str = "BCa",
    seed: int = 0,
) -> IntervalEstimate:
    """ρ(a, y) − ρ(b, y) over the units where a, b and y are all defined, with the bootstrap
    interval of the difference (each resample draws the same units for both measures).

    An interval that excludes 0 says, at its level, that ``a`` ranks the units by ``y`` better
    (above 0) or worse (below 0) than ``b`` does.

    Args:
        a: A measure, one value per unit. Shape (n,).
        b: The measure it is compared with, one value per unit. Shape (n,).
        y: The target (a grasp's least ``s_loss``). Shape (n,).
        confidence: Level of the interval [-].
        n_resamples: Bootstrap resamples.
        method: The interval's method.
        seed: Seed of the resampling.
    """
    _check_lengths({"a": a, "b": b, "y": y})
    _check_options(confidence, n_resamples, method)
    av, bv, yv = _numeric("a", a), _numeric("b", b), _numeric("y", y)
    keep = _defined(av, bv, yv)
    av, bv, yv = av[keep], bv[keep], yv[keep]
    _enough("a, b, y", len(yv))
    return _bootstrap(
        lambda i: _spearman(av[i], yv[i]) - _spearman(bv[i], yv[i]), len(yv),
        confidence=confidence, n_resamples=n_resamples, method=method, seed=seed,
    )  # fmt: skip


# ---------------------------------------------------------------------- partial correlation
def _is_categorical(values: Sequence[Any]) -> bool:
    return any(isinstance(v, str | bool | np.str_ | np.bool_) for v in values)


def design_matrix(covariates: Mapping[str, Sequence[Any]], index: np.ndarray) -> np.ndarray:
    """The design of a partial rank correlation on the units ``index``.

    A constant column, then each covariate in order: a numeric one as its average ranks over
    those units, a categorical one (strings or booleans: hand, object) as one column per level
    but the first (one-hot, the levels those of all units). ``index`` may hold a stack of
    resamples. Shape index.shape + (1 + columns,).
    """
    idx = np.asarray(index)
    columns = [np.ones(idx.shape)]
    for name, values in covariates.items():
        if _is_categorical(values):
            labels = np.asarray([str(v) for v in values], dtype=object)
            picked = labels[idx]
            columns += [(picked == level).astype(float) for level in sorted(set(labels))[1:]]
        else:
            columns.append(_ranks(_numeric(name, values)[idx]))
    return np.stack(columns, axis=-1)


def _residuals(v: np.ndarray, design: np.ndarray) -> np.ndarray:
    """``v`` less its least-squares fit on the columns of ``design`` (rank-deficient designs
    allowed: a level absent from a resample is a zero column; the pseudo-inverse drops it).
    Shapes: v (..., m), design (..., m, p); returns (..., m)."""
    coef = np.linalg.pinv(design) @ v[..., None]  # (..., p, 1)
    return v - (design @ coef)[..., 0]


def partial_rank_correlation(
    x: Sequence[float | None],
    y: Sequence[float | None],
    covariates: Mapping[str, Sequence[Any]],
    *,
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    method: str = "BCa",
    seed: int = 0,
) -> IntervalEstimate:
    """Spearman's partial ρ of ``x`` with ``y`` given the covariates, with its bootstrap interval.

    rank(x) and rank(y) are each regressed by least squares on :func:`design_matrix` (ranks of the
    numeric covariates, one-hot of the categorical ones); the statistic is the Pearson correlation
    of the two residuals. With one numeric covariate z it equals
    ``(ρ_xy − ρ_xz ρ_yz) / sqrt((1 − ρ_xz²)(1 − ρ_yz²))`` of the sample's Spearman ρs. Every
    resample ranks and regresses again.

    Args:
        x: A measure, one value per unit. Shape (n,).
        y: The target, one value per unit. Shape (n,).
        covariates: Name -> one value per unit (set-point, μ: numbers; hand, object: strings).
        confidence: Level of the interval [-].
        n_resamples: Bootstrap resamples.
        method: The interval's method.
        seed: Seed of the resampling.
    """
    if not covariates:
        raise ConfigError("covariates", {}, "must name at least one design variable")
    _check_lengths({"x": x, "y": y, **covariates})
    _check_options(confidence, n_resamples, method)
    xv, yv = _numeric("x", x), _numeric("y", y)
    numeric = [_numeric(k, v) for k, v in covariates.items() if not _is_categorical(v)]
    keep = _defined(xv, yv, *numeric)
    xv, yv = xv[keep], yv[keep]
    cov = {k: [c for c, ok in zip(v, keep, strict=True) if ok] for k, v in covariates.items()}
    _enough("x, y, covariates", len(xv))

    def statistic(i: np.ndarray) -> np.ndarray:
        design = design_matrix(cov, i)  # (..., m, p)
        return _pearson(_residuals(_ranks(xv[i]), design), _residuals(_ranks(yv[i]), design))

    return _bootstrap(statistic, len(xv), confidence=confidence, n_resamples=n_resamples, method=method, seed=seed)
