"""Statistics of the validation study: per-grasp findings, the rank correlations across grasps,
the quasi-static check and the ramp that strains the paper's claims most.

Every function reads rows of the results table (mappings with the columns of
:class:`~.table.ResultRow`) and returns plain data, as written to ``summary.json``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .design import (
    BISECTION_TOL,
    CONE_RTOL,
    FD_HOLD,
    FD_MAGNITUDE,
    FD_RISE,
    LOSS_ANGLE,
    LOSS_DISTANCE,
    NO_REST_TIME,
    PROP1_ATOL,
    QUASI_STATIC_REFINEMENT,
    QUASI_STATIC_RTOL,
    REST_ANGULAR_SPEED,
    REST_FORCE_RATE,
    REST_PAD_SPEED,
    REST_SPEED,
    REST_WINDOW,
    SETTLE_MAX,
    SLIDE_SPEED,
    STEP_FLOOR,
    STEP_RATIO,
)

__all__ = ["QS_EVENTS", "first_violation", "linear_model_report", "quasi_static_report", "summarise", "worst_row"]


def _ratio(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None or not b > 0 else a / b


def first_violation(r: dict[str, Any]) -> float | None:
    """``min(s_slip, s_detach)`` of a row (what Proposition 1 bounds below by CR), ``None`` when both are censored."""
    s = [r[k] for k in ("s_slip", "s_detach") if r.get(k) is not None]
    return min(s) if s else None


QS_EVENTS = ("s_slip", "s_slide", "s_detach", "s_new_contact", "s_moved", "s_loss")
"""The events the quasi-static check compares."""


def quasi_static_report(base: Sequence[dict], refined: Sequence[dict]) -> dict[str, Any]:
    """Change of every event when the protocol's step and rest tolerances are refined, per run
    checked; an event passes when it changed by less than ``max(QUASI_STATIC_RTOL s, 2 BISECTION_TOL)``."""
    by_key = {(r["grasp"], r["direction"]): r for r in base}
    checks = []
    worst = 0.0
    failed = 0
    for h in refined:
        b = by_key[(h["grasp"], h["direction"])]
        entry: dict[str, Any] = {"grasp": h["grasp"], "direction": h["direction"],
                                 "direction_kind": h.get("direction_kind") or "random"}  # fmt: skip
        for name in QS_EVENTS:
            x, y = b.get(name), h.get(name)
            if x is None and y is None:
                entry[name] = None  # censored in both
            elif x is None or y is None:
                entry[name] = "censored in one run only"
                failed += 1
            else:
                change = abs(y - x)
                allowed = max(QUASI_STATIC_RTOL * abs(x), 2.0 * BISECTION_TOL)
                entry[name] = change / x if x > 0 else change
                worst = max(worst, change / max(abs(x), 2.0 * BISECTION_TOL / QUASI_STATIC_RTOL))
                if not change < allowed:
                    failed += 1
                    entry.setdefault("failed", []).append(name)
        checks.append(entry)
    return {
        "tolerance": QUASI_STATIC_RTOL,
        "bisection_tol": BISECTION_TOL,
        "refinement": QUASI_STATIC_REFINEMENT,
        "quasi_static": failed == 0,
        "failed_events": failed,
        "max_relative_change": worst,
        "ramps": checks,
    }


def _median(xs: Sequence[float]) -> float | None:
    return float(np.median(xs)) if len(xs) else None


def linear_model_report(rs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Does the physics follow the stiffness model? ``s_event / s_lin(u)`` per direction, and how
    well the random directions sample the linear model's worst one (one grasp's rows)."""
    out: dict[str, Any] = {}
    for name, get in (("slip", lambda r: r.get("s_slip")), ("first", first_violation)):
        ratios = [get(r) / r["s_lin"] for r in rs if get(r) is not None and r.get("s_lin")]
        out[f"{name}_over_lin"] = {
            "median": _median(ratios),
            "min": min(ratios) if ratios else None,
            "max": max(ratios) if ratios else None,
            "directions": len(ratios),
        }
    worst = [r for r in rs if r.get("direction_kind") == "min_s_lin" and r.get("s_lin") is not None]
    randoms = [r for r in rs if (r.get("direction_kind") or "random") == "random" and r.get("s_lin") is not None]
    out["min_s_lin"] = worst[0]["s_lin"] if worst else None
    if worst and randoms:
        u = np.array([worst[0][f"u{i}"] for i in range(6)])
        U = np.array([[r[f"u{i}"] for i in range(6)] for r in randoms])
        out["nearest_random_deg"] = float(np.degrees(np.arccos(np.clip(U @ u, -1.0, 1.0)).min()))
        out["sampled_min_over_true"] = _ratio(min(r["s_lin"] for r in randoms), worst[0]["s_lin"])
    else:
        out["nearest_random_deg"] = out["sampled_min_over_true"] = None
    return out


def summarise(rows: Sequence[dict[str, Any]], half: Sequence[dict[str, Any]] = ()) -> dict[str, Any]:
    """Per-grasp findings and the rank correlations across grasps (see the README)."""
    from scipy.stats import spearmanr

    grasps: dict[str, list[dict]] = {}
    for r in rows:
        grasps.setdefault(r["grasp"], []).append(r)
    per_grasp = []
    for name, rs in grasps.items():
        r0 = rs[0]
        slips = [r["s_slip"] for r in rs if r["s_slip"] is not None]
        losses = [r["s_loss"] for r in rs if r["s_loss"] is not None]
        # For ranks only: a censored ramp at its end (>= every value seen below its cap).
        slips_c = [r["s_end"] if r["s_slip"] is None else r["s_slip"] for r in rs]
        losses_c = [r["s_end"] if r["s_loss"] is None else r["s_loss"] for r in rs]
        cr, pgr = r0["cr"], r0["pgr"]
        violations = [
            {"direction": r["direction"], "s_slip": r["s_slip"], "s_detach": r.get("s_detach"), "cr": cr,
             "shortfall": cr - first_violation(r), "ratio": first_violation(r) / cr}
            for r in rs
            if first_violation(r) is not None and cr is not None and first_violation(r) < cr - PROP1_ATOL
        ]  # fmt: skip
        firsts = [first_violation(r) for r in rs if first_violation(r) is not None]
        moved_not_lost = [
            r for r in rs
            if r.get("s_moved") is not None and (r["s_loss"] is None or r["s_loss"] > r["s_moved"] + BISECTION_TOL)
        ]  # fmt: skip
        fd = [r["fd_rel_error"] for r in rs if r["fd_rel_error"] is not None and r["fd_rel_error"] == r["fd_rel_error"]]
        online = {
            name_: [r[a] / r[b] for r in rs if r[a] is not None and r[b] is not None and r[b] > 0]
            for name_, a, b in (("cr0_over_slip", "s_cr0", "s_slip"), ("pcr0_over_slip", "s_pcr0", "s_slip"),
                                ("pgr0_over_loss", "s_pgr0", "s_loss"))
        }  # fmt: skip
        per_grasp.append(
            {
                "grasp": name,
                "squeeze_deg": r0["squeeze_deg"],
                "friction": r0["friction"],
                "contacts": r0["contacts"],
                **{k: r0[k] for k in ("cr", "pcr", "pgr", "epsilon_l1", "sigma_min_g", "isotropy_g", "length")},
                **{k: r0.get(k) for k in ("pcr_anchored", "pgr_anchored")},  # absent from older tables
                "directions": len(rs),
                "slip_censored": len(rs) - len(slips),
                "loss_censored": len(rs) - len(losses),
                "prop1_violations": len(violations),
                "prop1_worst": min(violations, key=lambda v: v["ratio"]) if violations else None,
                "violations": violations,
                "min_slip_over_cr": _ratio(min(slips) if slips else None, cr),
                "min_first_over_cr": _ratio(min(firsts) if firsts else None, cr),
                "linear_model": linear_model_report(rs),
                "moved_not_lost": len(moved_not_lost),
                "moved": sum(1 for r in rs if r.get("s_moved") is not None),
                "new_contact": sum(1 for r in rs if r.get("s_new_contact") is not None),
                "not_settled": sum(1 for r in rs if r.get("settled") == 0),
                "max_rest_distance_mm": max(
                    (1e3 * r["rest_distance"] for r in rs if r.get("rest_distance") is not None), default=None
                ),
                "max_rest_angle_deg": max(
                    (math.degrees(r["rest_angle"]) for r in rs if r.get("rest_angle") is not None), default=None
                ),
                "min_s_slip": min(slips) if slips else None,
                "min_s_loss": min(losses) if losses else None,
                "mean_s_loss": float(np.mean(losses)) if losses else None,
                "mean_s_slip": float(np.mean(slips)) if slips else None,
                "min_loss_over_pgr": _ratio(min(losses) if losses else None, pgr),
                "min_loss_over_pcr": _ratio(min(losses) if losses else None, r0["pcr"]),
                "pgr_below_every_loss": None if pgr is None else bool(pgr <= min(losses_c)),
                "min_s_loss_capped": min(losses_c),
                "mean_s_loss_capped": float(np.mean(losses_c)),
                "min_s_slip_capped": min(slips_c),
                "mean_s_slip_capped": float(np.mean(slips_c)),
                "fd_rel_error_median": float(np.median(fd)) if fd else None,
                "fd_rel_error_max": float(np.max(fd)) if fd else None,
                **{f"{k}_median": (float(np.median(v)) if v else None) for k, v in online.items()},
            }
        )
    metrics = ("cr", "pcr", "pgr", "pcr_anchored", "pgr_anchored", "epsilon_l1", "sigma_min_g", "isotropy_g")
    targets = ("min_s_loss_capped", "mean_s_loss_capped", "min_s_slip_capped", "mean_s_slip_capped")
    corr: dict[str, dict[str, Any]] = {}
    for m in metrics:
        corr[m] = {}
        for t in targets:
            pairs = [(g[m], g[t]) for g in per_grasp if g[m] is not None and g[t] is not None]
            if len(pairs) < 3 or len({p[0] for p in pairs}) < 2 or len({p[1] for p in pairs}) < 2:
                corr[m][t] = {"rho": None, "p": None, "grasps": len(pairs)}
                continue
            res = spearmanr([p[0] for p in pairs], [p[1] for p in pairs])
            corr[m][t] = {"rho": float(res.statistic), "p": float(res.pvalue), "grasps": len(pairs)}
    total_dirs = sum(g["directions"] for g in per_grasp)
    n_viol = sum(g["prop1_violations"] for g in per_grasp)
    fd_all = [
        r["fd_rel_error"] for r in rows if r["fd_rel_error"] is not None and r["fd_rel_error"] == r["fd_rel_error"]
    ]
    return {
        "ramps": len(rows),
        "grasps": len(per_grasp),
        "contact_models": sorted({str(r.get("contact_model") or "default") for r in rows}),
        "grip_policies": sorted({str(r.get("grip_policy") or "fixed") for r in rows}),
        "constants": {
            "cone_rtol": CONE_RTOL,
            "slide_speed_m_s": SLIDE_SPEED,
            "loss_distance_m": LOSS_DISTANCE,
            "loss_angle_deg": math.degrees(LOSS_ANGLE),
            "analysis_period_s": rows[0]["analysis_period"],
            "rate_per_s": rows[0]["rate"],
            "prop1_atol": PROP1_ATOL,
            "cap": rows[0]["cap"],
            "settle_max_s": SETTLE_MAX,
            "step_ratio": STEP_RATIO,
            "step_floor": STEP_FLOOR,
            "bisection_tol": BISECTION_TOL,
            "no_rest_time_s": NO_REST_TIME,
            "rest_speed_m_s": REST_SPEED,
            "rest_angular_speed_rad_s": REST_ANGULAR_SPEED,
            "rest_pad_speed_m_s": REST_PAD_SPEED,
            "rest_force_rate_n_s": REST_FORCE_RATE,
            "rest_window_s": REST_WINDOW,
            "fd_magnitude": FD_MAGNITUDE,
            "fd_rise_s": FD_RISE,
            "fd_hold_s": FD_HOLD,
        },
        "proposition_1": {
            "claim": "every disturbance with |dw| < CR keeps every contact inside its friction cone: "
            "min(s_slip, s_detach) >= CR",
            "violations": n_viol,
            "directions": total_dirs,
            "holds": n_viol == 0,
        },
        "pgr_safe": {
            "claim": "PGR is a safe (conservative) estimate of the disturbance that loses the grasp",
            "grasps_with_pgr_below_every_loss": sum(1 for g in per_grasp if g["pgr_below_every_loss"]),
            "grasps": len(per_grasp),
        },
        "force_distribution": {
            "median_rel_error": float(np.median(fd_all)) if fd_all else None,
            "max_rel_error": float(np.max(fd_all)) if fd_all else None,
            "undefined": len(rows) - len(fd_all),
        },
        "linear_model": {
            "claim": "the simulated events follow the stiffness model: s_event / s_lin(u) near 1",
            "slip_over_lin_median": _median(
                [
                    g["linear_model"]["slip_over_lin"]["median"]
                    for g in per_grasp
                    if g["linear_model"]["slip_over_lin"]["median"] is not None
                ]
            ),
            "min_first_over_cr": min(
                (g["min_first_over_cr"] for g in per_grasp if g["min_first_over_cr"] is not None), default=None
            ),
        },
        "loss_vs_moved": {
            "moved": sum(g["moved"] for g in per_grasp),
            "moved_not_lost": sum(g["moved_not_lost"] for g in per_grasp),
            "lost": sum(g["directions"] - g["loss_censored"] for g in per_grasp),
        },
        "per_grasp": per_grasp,
        "spearman": corr,
        "quasi_static": quasi_static_report(rows, half) if half else None,
    }


def worst_row(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The direction that strains the paper's claims most.

    The largest violation of Proposition 1 (``min(s_slip, s_detach) < CR − PROP1_ATOL``,
    smallest ratio to CR); without one, the smallest ``s_loss / PGR``; without any loss, the
    smallest ``s_slip / CR``.
    """

    def key(r: dict, a: str, b: str) -> float:
        x = _ratio(r[a], r[b])
        return math.inf if x is None else x

    violations = [
        r for r in rows
        if first_violation(r) is not None and r["cr"] is not None and first_violation(r) < r["cr"] - PROP1_ATOL
    ]  # fmt: skip
    if violations:
        return min(violations, key=lambda r: first_violation(r) / r["cr"])
    loss = min(rows, key=lambda r: key(r, "s_loss", "pgr"))
    return loss if key(loss, "s_loss", "pgr") < math.inf else min(rows, key=lambda r: key(r, "s_slip", "cr"))
