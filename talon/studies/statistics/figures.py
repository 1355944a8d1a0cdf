"""The statistics' figures (matplotlib, headless: :class:`matplotlib.figure.Figure` drawn by the
Agg canvas, no pyplot and no display; matplotlib comes with the ``study`` extra).

* :func:`plot_intervals` (and its two readings :func:`plot_rank_correlations`,
  :func:`plot_partial_correlations`): each measure's ρ as a point with its interval, one row per
  measure, one colour per target or per kind of ρ;
* :func:`plot_survival`: the Kaplan–Meier curves of each measure's terciles, one panel per measure;
* :func:`plot_loss_against_measures`: the target (least ``s_loss``) against each measure, one
  point per grasp, censored ones hollow.

Every function writes one PNG and returns its path. How to read them: ``docs/statistics.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .correlation import IntervalEstimate
from .survival import TercileSurvival

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "DPI",
    "plot_intervals",
    "plot_loss_against_measures",
    "plot_partial_correlations",
    "plot_rank_correlations",
    "plot_survival",
]

DPI = 110
"""Resolution of the PNGs [dots per inch] (the study's other figures use the same)."""
PANEL_SIZE = (4.6, 3.6)
"""Size of one panel of a grid figure [inches]."""
TERCILE_COLOURS = ("tab:red", "tab:orange", "tab:green")
"""Colours of the low, middle and high terciles."""


def _figure(width: float, height: float) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height))


def _grid(fig: Figure, n: int, columns: int = 3) -> list[Axes]:
    cols = min(columns, n)
    rows = math.ceil(n / cols)
    axes = [fig.add_subplot(rows, cols, k + 1) for k in range(n)]
    return axes


def _save(fig: Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)  # PNG by the Agg canvas: no display needed
    return path


# ---------------------------------------------------------------------- intervals
def plot_intervals(
    series: Mapping[str, Mapping[str, IntervalEstimate]],
    path: str | Path,
    *,
    title: str,
    xlabel: str,
    reference: float | None = 0.0,
) -> Path:
    """Each measure's estimate with its interval: one row per measure, one marker per series.

    Args:
        series: Series label (``"least s_loss"``, ``"partial | design"``) -> measure -> estimate.
            The measures' order is that of their first appearance.
        path: The PNG to write.
        title: The figure's title.
        xlabel: Its x-axis label.
        reference: A vertical line (0: no correlation); ``None``: none.
    """
    measures = list(dict.fromkeys(m for s in series.values() for m in s))
    fig = _figure(8.0, 1.2 + 0.55 * max(1, len(measures)) * max(1, len(series)) ** 0.5)
    ax = fig.add_subplot(1, 1, 1)
    k = max(1, len(series))
    offsets = np.linspace(-0.25, 0.25, k) if k > 1 else np.zeros(1)
    for (label, estimates), dy in zip(series.items(), offsets, strict=True):
        ys, xs, lo, hi = [], [], [], []
        for i, m in enumerate(measures):
            e = estimates.get(m)
            if e is None or not math.isfinite(e.statistic):
                continue
            ys.append(i + dy)
            xs.append(e.statistic)
            lo.append(e.statistic - e.low if math.isfinite(e.low) else 0.0)
            hi.append(e.high - e.statistic if math.isfinite(e.high) else 0.0)
        ax.errorbar(xs, ys, xerr=[lo, hi], fmt="o", capsize=3, label=label)
    if reference is not None:
        ax.axvline(reference, color="k", lw=0.8, ls="--")
    ax.set_yticks(range(len(measures)), measures)
    ax.invert_yaxis()
    ax.set_xlabel(xlabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, axis="x", alpha=0.3)
    if len(series) > 1:  # below the axes: the bars may span the whole width
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=min(3, len(series)))
    return _save(fig, path)


def _level(series: Mapping[str, Mapping[str, IntervalEstimate]]) -> str:
    levels = {e.confidence for s in series.values() for e in s.values()}
    units = sorted({e.units for s in series.values() for e in s.values()})
    grasps = f"{units[0]}" if len(units) == 1 else f"{units[0]}–{units[-1]}"
    level = f"{100 * levels.pop():g} %" if len(levels) == 1 else "mixed-level"
    return f"{level} bootstrap intervals over {grasps} grasps"


def plot_rank_correlations(series: Mapping[str, Mapping[str, IntervalEstimate]], path: str | Path) -> Path:
    """Spearman's ρ of each measure with each target (series: target -> measure -> estimate)."""
    return plot_intervals(
        series, path, title=f"Spearman ρ of each measure with the target ({_level(series)})", xlabel="ρ [-]"
    )


def plot_partial_correlations(series: Mapping[str, Mapping[str, IntervalEstimate]], path: str | Path) -> Path:
    """Partial ρ of each measure given the design variables (series: target or covariate set ->
    measure -> estimate)."""
    return plot_intervals(
        series,
        path,
        title=f"Partial Spearman ρ given the design variables ({_level(series)})",
        xlabel="partial ρ [-] (0: the measure adds nothing to the design)",
    )


# ---------------------------------------------------------------------- survival
def plot_survival(results: Sequence[TercileSurvival], path: str | Path, *, xlabel: str = "s [scaled units]") -> Path:
    """The Kaplan–Meier curves of each measure's terciles (one panel per measure), their pointwise
    intervals shaded, censored units as ticks on their curve; the panel's title gives the global
    log-rank p-value, the legend each tercile's range of the measure."""
    fig = _figure(PANEL_SIZE[0] * min(3, max(1, len(results))), PANEL_SIZE[1] * math.ceil(max(1, len(results)) / 3))
    for ax, res in zip(_grid(fig, max(1, len(results))), results, strict=False):
        for curve, colour, (lo, hi) in zip(res.curves, TERCILE_COLOURS, res.ranges, strict=True):
            t = np.concatenate([[0.0], curve.times])
            s = np.concatenate([[1.0], curve.survival])
            ax.step(t, s, where="post", color=colour, label=f"{curve.label.split()[-1]} [{lo:.3g}, {hi:.3g}]")
            band_lo = np.concatenate([[1.0], np.nan_to_num(curve.low, nan=0.0)])
            band_hi = np.concatenate([[1.0], np.nan_to_num(curve.high, nan=1.0)])
            ax.fill_between(t, band_lo, band_hi, step="post", color=colour, alpha=0.12, lw=0)
            if len(curve.censored_at):
                ax.plot(curve.censored_at, curve.at(curve.censored_at), "|", color=colour, ms=8)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("P(still held)")
        p = "—" if not math.isfinite(res.pvalue) else f"{res.pvalue:.2g}"
        ax.set_title(f"{res.measure} terciles; log-rank p = {p}", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, title=res.measure, title_fontsize=7)
    return _save(fig, path)


# ---------------------------------------------------------------------- scatter
def plot_loss_against_measures(
    measures: Mapping[str, Sequence[float | None]],
    time: Sequence[float],
    observed: Sequence[bool],
    path: str | Path,
    *,
    ylabel: str = "least s_loss [scaled units]",
    rho: Mapping[str, IntervalEstimate] | None = None,
) -> Path:
    """The target against each measure, one point per unit (grasp); a censored unit is a hollow
    triangle at its censoring magnitude (its loss lies above). With ``rho``, each panel's title
    gives the measure's ρ and interval.

    Args:
        measures: Name -> value per unit. Shapes (n,).
        time: The target per unit, where censored its censoring magnitude. Shape (n,).
        observed: Whether the unit's event was seen. Shape (n,).
        path: The PNG to write.
        ylabel: The y-axis label.
        rho: Predictor -> its ρ, shown in its panel's title.
    """
    t = np.asarray(time, dtype=float)
    e = np.asarray(observed, dtype=bool)
    fig = _figure(PANEL_SIZE[0] * min(3, max(1, len(measures))), PANEL_SIZE[1] * math.ceil(max(1, len(measures)) / 3))
    for ax, (name, values) in zip(_grid(fig, max(1, len(measures))), measures.items(), strict=False):
        x = np.array([np.nan if v is None else float(v) for v in values], dtype=float)
        ok = np.isfinite(x)
        ax.scatter(x[ok & e], t[ok & e], s=16, color="tab:blue", label="lost")
        ax.scatter(x[ok & ~e], t[ok & ~e], s=26, marker="^", facecolors="none", edgecolors="tab:blue",
                   label="censored (held to here)")  # fmt: skip
        title = name
        if rho is not None and name in rho:
            r = rho[name]
            title += f": ρ = {r.statistic:+.2f} [{r.low:+.2f}, {r.high:+.2f}]"
        if (~ok).any():
            title += f" ({int((~ok).sum())} undefined)"
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(name)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    return _save(fig, path)
