"""Every statistic of issue 26's part 2 in one call, and its figures.

:func:`analyse` takes the study's units (:func:`.units.per_grasp`), the predictors to judge (the
measures, and any design predictor such as squeeze × μ to judge them against) and the design
variables, and returns :class:`StudyStatistics`: for each target (the least ``s_loss`` over
directions, its mean) each predictor's ρ, its partial ρ given the design, its ρ's difference
from a reference predictor's, and the Kaplan–Meier curves of the least ``s_loss`` per tercile of
each predictor. :func:`write_figures` draws them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import ConfigError
from .correlation import (
    CONFIDENCE,
    N_RESAMPLES,
    IntervalEstimate,
    partial_rank_correlation,
    rank_correlation,
    rho_difference,
)
from .survival import TercileSurvival, survival_by_tercile
from .units import GraspUnits

__all__ = ["FIGURES", "TARGETS", "StudyStatistics", "analyse", "write_figures"]

TARGETS = ("least s_loss", "mean s_loss")
"""The targets, per grasp: the least ``s_loss`` over its directions (censored: at its censoring
magnitude, ranked above every loss seen) and the mean (censored ramps at their last ``s``)."""
FIGURES = ("rho.png", "partial_rho.png", "kaplan_meier.png", "loss_vs_measure.png")
"""The PNGs :func:`write_figures` writes."""


@dataclass(frozen=True)
class StudyStatistics:
    """The statistics of a study across its grasps.

    Attributes:
        grasps: Units (grasps); ramps, censored_ramps: rows in all and censored.
        rho: Target -> predictor -> Spearman's ρ with its interval.
        partial: Target -> predictor -> partial ρ given ``covariates``.
        versus: Target -> predictor -> ρ(predictor) − ρ(reference) (empty without a reference).
        reference: The predictor the others are compared with (``None``: none).
        covariates: Names of the design variables of the partial ρ.
        survival: Per predictor, the Kaplan–Meier curves of the least ``s_loss`` by tercile.
    """

    grasps: int
    ramps: int
    censored_ramps: int
    rho: Mapping[str, Mapping[str, IntervalEstimate]]
    partial: Mapping[str, Mapping[str, IntervalEstimate]]
    versus: Mapping[str, Mapping[str, IntervalEstimate]]
    reference: str | None
    covariates: tuple[str, ...]
    survival: tuple[TercileSurvival, ...]

    @property
    def censored_fraction(self) -> float:
        """Share of the ramps whose loss was not seen [-]."""
        return self.censored_ramps / self.ramps if self.ramps else float("nan")

    def as_dict(self) -> dict[str, Any]:
        """Plain data (for ``summary.json``)."""

        def table(t: Mapping[str, Mapping[str, IntervalEstimate]]) -> dict[str, Any]:
            return {k: {m: e.as_dict() for m, e in v.items()} for k, v in t.items()}

        return {
            "grasps": self.grasps,
            "ramps": self.ramps,
            "censored_ramps": self.censored_ramps,
            "censored_fraction": self.censored_fraction,
            "rho": table(self.rho),
            "partial": table(self.partial),
            "covariates": list(self.covariates),
            "reference": self.reference,
            "versus_reference": table(self.versus),
            "survival": [s.as_dict() for s in self.survival],
        }


def analyse(
    units: GraspUnits,
    predictors: Mapping[str, Sequence[float | None]],
    covariates: Mapping[str, Sequence[Any]],
    *,
    reference: str | None = None,
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    seed: int = 0,
) -> StudyStatistics:
    """The study's statistics (see the module).

    Args:
        units: The grasps (:func:`.units.per_grasp`).
        predictors: Name -> value per grasp: the measures (``units["pgr"]``) and any design
            predictor to judge them against (``squeeze × μ``).
        covariates: Name -> value per grasp: the design variables of the partial ρ (set-point,
            μ as numbers; hand, object as strings).
        reference: A name of ``predictors`` every other one is compared with
            (:func:`.correlation.rho_difference`).
        confidence: Level of every interval [-].
        n_resamples: Resamples of every bootstrap.
        seed: Seed of every bootstrap (one seed: every predictor's interval from the same
            resamples of grasps).
    """
    if reference is not None and reference not in predictors:
        raise ConfigError("reference", reference, f"must be one of the predictors: {', '.join(predictors)}")
    n = len(units.grasps)
    for name, values in {**predictors, **covariates}.items():
        if len(values) != n:
            raise ConfigError(name, f"{len(values)} values", f"must have one value per grasp ({n})")
    options = {"confidence": confidence, "n_resamples": n_resamples, "seed": seed}
    targets = {TARGETS[0]: units.least, TARGETS[1]: units.mean_capped}
    rho = {t: {m: rank_correlation(x, y, **options) for m, x in predictors.items()} for t, y in targets.items()}
    partial = {
        t: {m: partial_rank_correlation(x, y, covariates, **options) for m, x in predictors.items()}
        for t, y in targets.items()
    }
    versus: dict[str, dict[str, IntervalEstimate]] = {}
    if reference is not None:
        ref = predictors[reference]
        versus = {
            t: {m: rho_difference(x, ref, y, **options) for m, x in predictors.items() if m != reference}
            for t, y in targets.items()
        }
    survival = tuple(
        survival_by_tercile(x, units.least, units.least_observed, name=m, confidence=confidence)
        for m, x in predictors.items()
    )
    return StudyStatistics(
        grasps=n,
        ramps=units.ramps,
        censored_ramps=units.censored_ramps,
        rho=rho,
        partial=partial,
        versus=versus,
        reference=reference,
        covariates=tuple(covariates),
        survival=survival,
    )


def write_figures(
    stats: StudyStatistics, units: GraspUnits, predictors: Mapping[str, Sequence[float | None]], out: str | Path
) -> list[Path]:
    """The :data:`FIGURES` in ``out``: ρ with intervals per predictor (both targets), partial ρ,
    Kaplan–Meier curves per tercile, and the least ``s_loss`` against each predictor."""
    from .figures import plot_loss_against_measures, plot_partial_correlations, plot_rank_correlations, plot_survival

    out = Path(out)
    least = TARGETS[0]
    return [
        plot_rank_correlations(stats.rho, out / FIGURES[0]),
        plot_partial_correlations(
            {f"{t} | {', '.join(stats.covariates)}": v for t, v in stats.partial.items()}, out / FIGURES[1]
        ),
        plot_survival(stats.survival, out / FIGURES[2], xlabel="least s_loss over directions [scaled units]"),
        plot_loss_against_measures(
            predictors, units.least, np.asarray(units.least_observed), out / FIGURES[3], rho=stats.rho[least]
        ),
    ]
