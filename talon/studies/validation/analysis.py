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
    CONE_RTOL,
    FD_HOLD,
    FD_MAGNITUDE,
    FD_RISE,
    LOSS_ANGLE,
    LOSS_DISTANCE,
    PROP1_ATOL,
    QUASI_STATIC_RTOL,
    SETTLE_MAX,
    SLIDE_SPEED,
)

__all__ = ["quasi_static_report", "summarise", "worst_row"]


def _ratio(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None or not b > 0 else a / b


def quasi_static_report(base: Sequence[dict], half: Sequence[dict]) -> dict[str, Any]:
    """Relative change of s_slip, s_detach and s_loss when the rate is halved, per checked ramp."""
    by_key = {(r["grasp"], r["direction"]): r for r in base}
    checks = []
    worst = 0.0
    ok = True
    for h in half:
        b = by_key[(h["grasp"], h["direction"])]
        entry: dict[str, Any] = {"grasp": h["grasp"], "direction": h["direction"]}
        for name in ("s_slip", "s_detach", "s_loss"):
            x, y = b[name], h[name]
            if x is None and y is None:
                entry[name] = None  # censored at both rates
            elif x == 0.0 and y == 0.0:
                entry[name] = 0.0  # present at s = 0 at both rates
            elif x == 0.0 or y == 0.0:
                entry[name] = "at s = 0 at one rate only"
                ok = False
            elif x is None or y is None:
                entry[name] = "censored at one rate only"
                ok = False
            else:
                change = abs(y - x) / x
                entry[name] = change
                worst = max(worst, change)
                ok = ok and change < QUASI_STATIC_RTOL
        checks.append(entry)
    return {"tolerance": QUASI_STATIC_RTOL, "quasi_static": ok, "max_relative_change": worst, "ramps": checks}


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
            {"direction": r["direction"], "s_slip": r["s_slip"], "cr": cr, "shortfall": cr - r["s_slip"],
             "ratio": r["s_slip"] / cr}
            for r in rs
            if r["s_slip"] is not None and cr is not None and r["s_slip"] < cr - PROP1_ATOL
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
                "directions": len(rs),
                "slip_censored": len(rs) - len(slips),
                "loss_censored": len(rs) - len(losses),
                "prop1_violations": len(violations),
                "prop1_worst": min(violations, key=lambda v: v["ratio"]) if violations else None,
                "violations": violations,
                "min_slip_over_cr": _ratio(min(slips) if slips else None, cr),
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
    metrics = ("cr", "pcr", "pgr", "epsilon_l1", "sigma_min_g", "isotropy_g")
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
            "fd_magnitude": FD_MAGNITUDE,
            "fd_rise_s": FD_RISE,
            "fd_hold_s": FD_HOLD,
        },
        "proposition_1": {
            "claim": "every disturbance with |dw| < CR keeps every contact inside its friction cone",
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
        "per_grasp": per_grasp,
        "spearman": corr,
        "quasi_static": quasi_static_report(rows, half) if half else None,
    }


def worst_row(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The direction that strains the paper's claims most.

    The largest violation of Proposition 1 (``s_slip < CR − PROP1_ATOL``, smallest
    ``s_slip / CR``); without one, the smallest ``s_loss / PGR``; without any loss, the
    smallest ``s_slip / CR``.
    """

    def key(r: dict, a: str, b: str) -> float:
        x = _ratio(r[a], r[b])
        return math.inf if x is None else x

    violations = [
        r for r in rows if r["s_slip"] is not None and r["cr"] is not None and r["s_slip"] < r["cr"] - PROP1_ATOL
    ]
    if violations:
        return min(violations, key=lambda r: key(r, "s_slip", "cr"))
    loss = min(rows, key=lambda r: key(r, "s_loss", "pgr"))
    return loss if key(loss, "s_loss", "pgr") < math.inf else min(rows, key=lambda r: key(r, "s_slip", "cr"))
