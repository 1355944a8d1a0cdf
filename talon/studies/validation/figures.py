"""The figures of the validation study (matplotlib, imported when they are drawn: the ``study``
extra installs it): predicted against simulated magnitudes, and the rank correlations."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["write_figures"]


def write_figures(rows: Sequence[dict[str, Any]], summary: dict[str, Any], out: str | Path) -> list[Path]:
    """``predicted_vs_actual.png`` and ``rank_correlation.png`` in ``out``; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .analysis import first_violation

    out = Path(out)
    # A table of the continuous ramps (before the protocol) lacks the protocol's columns: empty panels.
    protocol = ("s_lin", "s_moved")
    rows = [{**{k: None for k in protocol}, **r, "s_first": first_violation(r)} for r in rows]
    names = list(dict.fromkeys(r["grasp"] for r in rows))
    colours = {g: plt.get_cmap("viridis")(i / max(1, len(names) - 1)) for i, g in enumerate(names)}
    panels = (
        ("s_lin", "s_slip", "s_lin(u), the linear model's first violation", "s_slip (a pad of s = 0 at its cone)"),
        ("cr", "s_first", "CR at s = 0", "min(s_slip, s_detach)"),
        ("pgr", "s_loss", "PGR at s = 0", "s_loss (no static equilibrium)"),
        ("s_cr0", "s_slip", "s where CR at rest reached 0", "s_slip"),
        ("pcr", "s_slip", "PCR at s = 0", "s_slip"),
        ("pgr", "s_moved", "PGR at s = 0", "s_moved (moved 2 mm / turned 2°, not a loss)"),
    )
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    fig, axes = plt.subplots(2, 3, figsize=(15, 9.5))
    for ax, (x, y, xlabel, ylabel) in zip(axes.flat, panels, strict=True):
        lo, hi = math.inf, 0.0
        hidden = sum(1 for r in rows if r[x] is None or not r[x] > 0)
        for g in names:
            rs = [r for r in rows if r["grasp"] == g and r[x] is not None and r[x] > 0]
            seen = [(r[x], r[y]) for r in rs if r[y] is not None and r[y] > 0]
            cens = [(r[x], r["s_end"]) for r in rs if r[y] is None]
            if seen:
                ax.scatter(*zip(*seen, strict=True), s=14, color=colours[g], alpha=0.8, label=g)
            if cens:
                ax.scatter(*zip(*cens, strict=True), s=22, marker="^", facecolors="none", edgecolors=colours[g])
            for a, b in seen + cens:
                lo, hi = min(lo, a, b), max(hi, a, b)
        if hi > 0:
            ax.plot([lo / 1.5, hi * 1.5], [lo / 1.5, hi * 1.5], "k--", lw=1, label="y = x")
            ax.set_xscale("log")
            ax.set_yscale("log")
            for axis in (ax.xaxis, ax.yaxis):
                axis.set_major_locator(LogLocator(base=10, subs=(1.0,) if hi / lo > 300 else (1.0, 2.0, 5.0)))
                axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
                axis.set_minor_formatter(NullFormatter())
        if hidden:
            ax.text(0.02, 0.98, f"{hidden} directions with x <= 0 or undefined not shown", transform=ax.transAxes,
                    va="top", fontsize=8)  # fmt: skip
        ax.set_xlabel(xlabel + " [scaled units]")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.25)
    handles = [plt.Line2D([], [], marker="o", ls="", color=colours[g], label=g) for g in names]
    handles.append(plt.Line2D([], [], ls="--", color="k", label="y = x"))
    fig.legend(handles=handles, loc="lower center", ncol=min(6, len(handles)), fontsize=8)
    fig.suptitle(
        f"[contact model: {', '.join(summary.get('contact_models') or ['default'])}; "
        f"grip: {', '.join(summary.get('grip_policies') or ['fixed'])}]\n"
        "Predicted (x) vs simulated (y), one point per direction; above y = x the measure is conservative. "
        "Hollow triangles: censored (event not seen by the ramp's end, plotted at s_end).",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.06, 1, 0.95))
    p1 = out / "predicted_vs_actual.png"
    fig.savefig(p1, dpi=110)
    plt.close(fig)

    corr = summary["spearman"]
    targets = ("min_s_loss_capped", "mean_s_loss_capped", "min_s_slip_capped", "mean_s_slip_capped")
    cells = [
        [("—" if corr[m][t]["rho"] is None else f"{corr[m][t]['rho']:+.2f} (p={corr[m][t]['p']:.2g})") for t in targets]
        for m in corr
    ]
    fig, (ax_t, ax_s) = plt.subplots(1, 2, figsize=(15, 4.8), gridspec_kw={"width_ratios": [1.5, 1]})
    ax_t.axis("off")
    labels = [t.replace("_capped", "") for t in targets]
    table = ax_t.table(cellText=cells, rowLabels=list(corr), colLabels=labels, loc="center", cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(10)
    table.scale(1, 1.6)
    models = ", ".join(summary.get("contact_models") or ["default"])
    policies = ", ".join(summary.get("grip_policies") or ["fixed"])
    ax_t.set_title(
        f"[{models}; grip: {policies}] Spearman rank correlation across {summary['grasps']} grasps "
        "(censored ramps ranked at the cap)"
    )
    pg = summary["per_grasp"]
    for key, marker, label in (("pgr", "o", "PGR"), ("cr", "s", "CR"), ("epsilon_l1", "^", "ε (L1) × 10")):
        pts = [(g[key] * (10 if key == "epsilon_l1" else 1), g["min_s_loss_capped"]) for g in pg
               if g[key] is not None]  # fmt: skip
        if pts:
            ax_s.scatter(*zip(*pts, strict=True), marker=marker, label=label)
    ax_s.set_xlabel("metric of the grasp at s = 0")
    ax_s.set_ylabel("min over u of s_loss (censored: at the cap)")
    ax_s.set_title("one point per grasp")
    ax_s.grid(True, alpha=0.25)
    ax_s.legend(fontsize=8)
    fig.tight_layout()
    p2 = out / "rank_correlation.png"
    fig.savefig(p2, dpi=110)
    plt.close(fig)
    return [p1, p2]
