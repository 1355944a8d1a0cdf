"""Statistics across a study's grasps that stay honest with few units, dependent ramps and censored losses.

The package, one concept per module:

* :mod:`.units`: the study's rows (one per ramp) reduced to its units (one per grasp);
* :mod:`.analysis`: every statistic below for a study in one call (:func:`analyse`), and its
  figures (:func:`write_figures`);
* :mod:`.correlation`: Spearman's ρ with bootstrap intervals over grasps, the paired difference
  of two measures' ρ, and the partial ρ given the design variables;
* :mod:`.survival`: censored ``s_loss`` as survival data: Kaplan–Meier curves per tercile of a
  measure and log-rank tests between them;
* :mod:`.sensitivity`: a conclusion recomputed under alternative settings (loss definition,
  thresholds, characteristic length);
* :mod:`.figures`: the PNGs (ρ with intervals, partial ρ, Kaplan–Meier curves, ``s_loss``
  against each measure), headless.

Each function takes one value per unit (a grasp) and returns a frozen result with an
``as_dict()`` for ``summary.json``. The methods, their assumptions and how to read the figures:
``docs/statistics.md``. scipy does the statistics; matplotlib (the ``study`` extra) draws.
"""

from __future__ import annotations

from .analysis import FIGURES, TARGETS, StudyStatistics, analyse, write_figures
from .correlation import (
    CONFIDENCE,
    N_RESAMPLES,
    IntervalEstimate,
    design_matrix,
    partial_rank_correlation,
    rank_correlation,
    rank_correlations,
    rho_difference,
)
from .figures import (
    plot_intervals,
    plot_loss_against_measures,
    plot_partial_correlations,
    plot_rank_correlations,
    plot_survival,
)
from .sensitivity import Alternative, SensitivityReport, one_at_a_time, ranking, sensitivity
from .survival import (
    LogRank,
    SurvivalCurve,
    TercileSurvival,
    censored_fraction,
    kaplan_meier,
    least_event,
    log_rank,
    survival_by_tercile,
    terciles,
)
from .units import GraspUnits, per_grasp

__all__ = [
    "CONFIDENCE",
    "FIGURES",
    "N_RESAMPLES",
    "TARGETS",
    "Alternative",
    "GraspUnits",
    "IntervalEstimate",
    "LogRank",
    "SensitivityReport",
    "StudyStatistics",
    "SurvivalCurve",
    "TercileSurvival",
    "analyse",
    "censored_fraction",
    "design_matrix",
    "kaplan_meier",
    "least_event",
    "log_rank",
    "one_at_a_time",
    "partial_rank_correlation",
    "per_grasp",
    "plot_intervals",
    "plot_loss_against_measures",
    "plot_partial_correlations",
    "plot_rank_correlations",
    "plot_survival",
    "rank_correlation",
    "rank_correlations",
    "ranking",
    "rho_difference",
    "sensitivity",
    "survival_by_tercile",
    "terciles",
    "write_figures",
]
