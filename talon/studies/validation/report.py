"""The findings of the validation study as a few lines of text (``talon validate``'s output)."""

from __future__ import annotations

from typing import Any

__all__ = ["format_report"]


def format_report(summary: dict[str, Any]) -> str:
    """The findings in a few lines of text (the command's output)."""
    models = ", ".join(summary.get("contact_models") or ["default"])
    policies = ", ".join(summary.get("grip_policies") or ["fixed"])
    lines = [f"{summary['ramps']} ramps over {summary['grasps']} grasps, contact model: {models}, grip: {policies}"]
    p1 = summary["proposition_1"]
    lines.append(
        f"Proposition 1 (|dw| < CR keeps every pad in its cone): {p1['violations']} violations in "
        f"{p1['directions']} directions -> {'holds' if p1['holds'] else 'FAILS'}"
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
        lines.append(
            f"Quasi-static check ({len(qs['ramps'])} ramps at half the rate): largest change "
            f"{100 * qs['max_relative_change']:.1f} % -> "
            f"{'quasi-static' if qs['quasi_static'] else 'NOT quasi-static'} "
            f"(tolerance {100 * qs['tolerance']:.0f} %)"
        )
    lines.append("")
    hdr = (
        f"{'grasp':<26}{'CR':>8}{'PCR':>8}{'PGR':>8}{'eps':>8}{'viol':>6}{'min slip/CR':>12}{'min loss':>10}"
        f"{'loss/PGR':>10}{'cens':>6}"
    )
    lines.append(hdr)
    for g in summary["per_grasp"]:
        lines.append(
            f"{g['grasp']:<26}{_f(g['cr']):>8}{_f(g['pcr']):>8}{_f(g['pgr']):>8}{_f(g['epsilon_l1']):>8}"
            f"{g['prop1_violations']:>6}{_f(g['min_slip_over_cr']):>12}{_f(g['min_s_loss']):>10}"
            f"{_f(g['min_loss_over_pgr']):>10}{g['loss_censored']:>6}"
        )
    return "\n".join(lines)


def _f(x: float | None) -> str:
    return "—" if x is None else f"{x:.3g}"
