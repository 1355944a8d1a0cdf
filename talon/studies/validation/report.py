"""The findings of the validation study as a few lines of text (``talon validate``'s output)."""

from __future__ import annotations

from typing import Any

__all__ = ["format_report"]


def format_report(summary: dict[str, Any]) -> str:
    """The findings in a few lines of text (the command's output)."""
    models = ", ".join(summary.get("contact_models") or ["default"])
    policies = ", ".join(summary.get("grip_policies") or ["fixed"])
    lines = [f"{summary['ramps']} runs over {summary['grasps']} grasps, contact model: {models}, grip: {policies}"]
    p1 = summary["proposition_1"]
    lines.append(
        f"Proposition 1 (min(s_slip, s_detach) >= CR): {p1['violations']} violations in "
        f"{p1['directions']} directions -> {'holds' if p1['holds'] else 'FAILS'}"
    )
    lm = summary.get("linear_model")
    if lm:
        lines.append(
            f"Stiffness model: median s_slip / s_lin(u) {_f(lm['slip_over_lin_median'])}; "
            f"smallest min(s_slip, s_detach) / CR {_f(lm['min_first_over_cr'])}"
        )
    lm2 = summary.get("loss_vs_moved")
    if lm2:
        lines.append(
            f"Moved 2 mm / 2 deg in {lm2['moved']} runs, of which {lm2['moved_not_lost']} came to rest (not a loss); "
            f"lost (no static equilibrium) in {lm2['lost']}"
        )
    unsettled = sum(g.get("not_settled") or 0 for g in summary["per_grasp"])
    if unsettled:
        lines.append(
            f"WARNING: {unsettled} runs did not come to rest before the first level (settled = 0): the rest criterion "
            "is not met, their events are not those of a quasi-static protocol"
        )
    ps = summary["pgr_safe"]
    lines.append(f"PGR below every loss magnitude in {ps['grasps_with_pgr_below_every_loss']} of {ps['grasps']} grasps")
    fd = summary["force_distribution"]
    if fd["median_rel_error"] is not None:
        lines.append(
            f"Force distribution dt = -G_K^R dw: median relative error {fd['median_rel_error']:.3g}, "
            f"max {fd['max_rel_error']:.3g}"
        )
    qs = summary.get("quasi_static")
    if qs:
        refinement = qs.get("refinement", 0.5)
        bisection = qs.get("bisection_tol")
        tolerance = f"{100 * qs['tolerance']:.0f} %" + ("" if bisection is None else f" or {2 * bisection:g}")
        lines.append(
            f"Quasi-static check ({len(qs['ramps'])} runs, step and rest tolerances x {refinement:g}): largest change "
            f"{100 * qs['max_relative_change']:.1f} %, {qs.get('failed_events', 0)} events beyond tolerance -> "
            f"{'quasi-static' if qs['quasi_static'] else 'NOT quasi-static'} (tolerance {tolerance})"
        )
    lines.append("")
    hdr = (
        f"{'grasp':<26}{'CR':>8}{'PCR':>8}{'PGR':>8}{'eps':>8}{'viol':>6}{'min 1st/CR':>11}{'slip/lin':>9}"
        f"{'min lin/CR':>11}{'min loss':>10}{'loss/PGR':>10}{'cens':>6}"
    )
    lines.append(hdr)
    for g in summary["per_grasp"]:
        lines.append(
            f"{g['grasp']:<26}{_f(g['cr']):>8}{_f(g['pcr']):>8}{_f(g['pgr']):>8}{_f(g['epsilon_l1']):>8}"
            f"{g['prop1_violations']:>6}{_f(g.get('min_first_over_cr', g['min_slip_over_cr'])):>11}"
            f"{_f(_lin(g, 'median')):>9}{_f(_lin_cr(g)):>11}{_f(g['min_s_loss']):>10}"
            f"{_f(g['min_loss_over_pgr']):>10}{g['loss_censored']:>6}"
        )
    return "\n".join(lines)


def _lin(g: dict[str, Any], key: str) -> float | None:
    """A statistic of ``s_slip / s_lin(u)`` of a grasp (``None`` for a summary that predates it)."""
    return ((g.get("linear_model") or {}).get("slip_over_lin") or {}).get(key)


def _lin_cr(g: dict[str, Any]) -> float | None:
    """``min_u s_lin(u) / CR`` of a grasp: how far the linear model's worst direction is above CR."""
    s = (g.get("linear_model") or {}).get("min_s_lin")
    return None if s is None or g["cr"] is None or not g["cr"] > 0 else s / g["cr"]


def _f(x: float | None) -> str:
    return "—" if x is None else f"{x:.3g}"
