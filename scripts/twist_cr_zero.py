"""Why CR reaches zero in ``paper-disturbances`` with every grip: PCR at the steps where CR is zero.

Runs ``paper-disturbances`` (the scenario unchanged, every 1 ms step analysed, lumped contacts)
with one grip policy and, at every analysed step where CR <= 0, evaluates PCR on the same sensed
snapshot three ways: with the pads' f_max (20 N, the measure the controller tracks), with the
controller's own ceiling f_max - force_margin (19 N), and with the force limit lifted
(f_max = NO_LIMIT). PCR <= 0 with the limit lifted means that no internal force at all keeps
every pad strictly inside its friction cone (and touching); PCR <= 0 only with the limit means the
f_max limit is what makes it infeasible; PCR > 0 means a grip controller could have kept CR above
zero, and this one lagged. PCR optimises around the stiffness model's forces ``t0 = -G_K^R w``; the
measured forces also hold a part the motor cannot move (in ``ker G`` outside ``F_a``), so the script
also searches the set-point changes themselves: the best smallest distance of ``t + A dq_r`` (the
set-point law of ``talon.grip`` from the present forces), with f_max, with f_max - margin and with
the limit lifted. Prints one line per case and the numbers behind them, and writes every step to
``twist_cr_zero_<policy>.json`` in the working directory.

    .venv/bin/python scripts/twist_cr_zero.py optimal
    .venv/bin/python scripts/twist_cr_zero.py fixed
"""

from __future__ import annotations

import argparse
import collections
import json
import tempfile
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

import robustness as rb
from scenarios import get_scenario
from talon.grip import DEFAULT_FORCE_MARGIN, GRIP_POLICIES, setpoint_map
from talon.model import PAD_NAMES
from talon.runner import run_scenario
from talon.summary import MEASURE_ZERO

NO_LIMIT = 1e4
"""A force limit no pad comes near [N]: PCR without the f_max constraint."""
BISECT_TOL = 0.01
"""Precision of the smallest f_max at which PCR is positive [N]."""


REACH = 0.4
"""Set-point changes searched for the best reachable forces [rad] (either way; the actuator's range is
0.75 rad wide)."""
GRID = 801
"""Grid points of that search, refined by a bounded scalar search around the best [-]."""


def reachable(model, limit: float | None) -> tuple[float, float]:
    """The best smallest constraint distance the set-point can give from the *present* forces, by the
    set-point law ``t + A dq_r`` (talon.grip), and the ``dq_r`` that gives it: ``(d [N], dq_r [rad])``.

    PCR optimises around the model's ``t0 = -G_K^R w``; the measured forces also hold a part of
    ``ker G`` outside ``F_a`` (the tangential preload stuck pads keep), which the motor cannot move.
    Each distance is concave in the force, so their minimum is concave in ``dq_r``: one maximum."""
    smap = setpoint_map(model)
    t, a = smap.t.reshape(-1, 3), smap.A[:, 0].reshape(-1, 3)
    snap = model.snapshot
    mu = snap.friction
    fm = None if limit is None else np.full(snap.n_contacts, limit)

    def d(x: float) -> float:
        return float(np.nanmin(rb.constraint_distances(t + a * x, mu, fm)))

    xs = np.linspace(-REACH, REACH, GRID)
    k = int(np.argmax([d(x) for x in xs]))
    h = xs[1] - xs[0]
    res = minimize_scalar(lambda x: -d(x), bounds=(xs[max(k - 1, 0)], xs[min(k + 1, GRID - 1)]), method="bounded",
                          options={"xatol": 1e-9})  # fmt: skip
    best = max((d(xs[k]), xs[k]), (-res.fun, res.x)) if h > 0 else (d(xs[k]), xs[k])
    return float(best[0]), float(best[1])


def pcr_at(snap, limit: float):
    return rb.potential_contact_robustness(snap.replace(max_force=np.full(snap.n_contacts, limit)))


def fmax_needed(snap, hi: float = 1000.0) -> float | None:
    """The smallest force limit [N] for which PCR > 0 (bisection; PCR grows with the limit), or
    None when PCR <= 0 up to ``hi``."""
    v = pcr_at(snap, hi).value
    if v is None or not v > MEASURE_ZERO:
        return None
    lo = 0.5
    while hi - lo > BISECT_TOL:
        mid = 0.5 * (lo + hi)
        v = pcr_at(snap, mid).value
        lo, hi = (lo, mid) if v is not None and v > MEASURE_ZERO else (mid, hi)
    return hi


class Probe:
    """A sink: at each analysed step with CR <= 0, PCR with f_max, f_max - margin and no limit."""

    def __init__(self) -> None:
        self.rows: list[dict] = []
        self.analysed = 0

    def write(self, r) -> None:
        s = r.sample
        if s is None:
            return
        self.analysed += 1
        if not (s.cr <= MEASURE_ZERO or s.cr != s.cr):
            return
        snap = s.model.snapshot
        fmax = float(np.max(snap.max_force))
        row = {
            "t": r.t,
            "moment": float(np.linalg.norm(r.disturbance[3:])),
            "force": float(np.linalg.norm(r.disturbance[:3])),
        }
        row["cr"] = s.cr
        name = [PAD_NAMES[int(p)] for p in s.pad_index]  # snapshot contact -> pad
        crb = s.cr_result.binding
        row["cr_binding"] = None if crb is None else f"{name[crb.contact]}:{crb.constraint}"
        for key, lim in (("pcr", fmax), ("pcr_margin", fmax - DEFAULT_FORCE_MARGIN), ("pcr_nolimit", NO_LIMIT)):
            res = s.pcr_result if key == "pcr" else pcr_at(snap, lim)
            row[key] = res.value
            y = None if res.y_star is None else np.asarray(res.y_star).reshape(-1)
            row[key + "_y"] = None if y is None or y.size != 1 else float(y[0])
            if key == "pcr" and res.distances is not None:
                d = np.asarray(res.distances, dtype=float)  # (n, 3): d_c, d_f, d_max at y*
                # The constraints within 1e-6 N of the smallest: those active at the max-min optimum.
                dmin = np.nanmin(d)
                row["pcr_active"] = sorted(
                    f"{name[i]}:{('unilateral', 'friction', 'max_force')[j]}"
                    for i, j in zip(*np.nonzero(np.abs(d - dmin) <= 1e-6), strict=True)
                )
        row["fmax_needed"] = fmax_needed(snap)
        row["d_now"] = s.cr_result.d_min
        row["reach_d"], row["reach_dq"] = reachable(s.model, fmax)
        row["reach_d_margin"], row["reach_dq_margin"] = reachable(s.model, fmax - DEFAULT_FORCE_MARGIN)
        row["reach_d_nolimit"], row["reach_dq_nolimit"] = reachable(s.model, None)
        g = r.grip
        row["y_now"] = None if r.y_now is None else float(r.y_now[0])
        row["limit"] = None if g is None else g.limit
        row["peak_pad"] = float(np.max(np.linalg.norm(r.contact_forces, axis=1)))
        self.rows.append(row)

    def close(self) -> None:
        pass


def main(policy: str) -> None:
    probe = Probe()
    with tempfile.TemporaryDirectory() as tmp:  # the recording is not needed
        scenario = get_scenario("paper-disturbances")
        run_scenario(scenario, Path(tmp) / "run.rrd", progress=False, grip_policy=policy, sinks=[probe])
    rows = probe.rows
    print(f"policy {policy}: {len(rows)} of {probe.analysed} analysed steps with CR <= {MEASURE_ZERO:g}")
    cases = collections.Counter()
    for r in rows:
        if r["pcr"] is not None and r["pcr"] > MEASURE_ZERO:
            cases["PCR > 0 (a controller could keep CR > 0: lag)"] += 1
        elif r["pcr_nolimit"] is not None and r["pcr_nolimit"] > MEASURE_ZERO:
            cases["PCR <= 0 with f_max, > 0 without (the f_max limit makes it infeasible)"] += 1
        else:
            cases["PCR <= 0 even without f_max (no internal force keeps every pad in its cone)"] += 1
    for k, v in cases.items():
        print(f"  {v:5d}  {k}")
    reach = collections.Counter(
        "reachable d > 0 with f_max" if r["reach_d"] > MEASURE_ZERO
        else "reachable d > 0 only with f_max lifted" if r["reach_d_nolimit"] > MEASURE_ZERO
        else "reachable d <= 0 even with f_max lifted" for r in rows
    )  # fmt: skip
    print("  from the present forces (t + A dq_r):", dict(reach))
    print("  CR binding:", dict(collections.Counter(r["cr_binding"] for r in rows)))
    print("  PCR active constraints at y*:", dict(collections.Counter(tuple(r.get("pcr_active", ())) for r in rows)))
    phases = collections.Counter(
        ("twist" if r["moment"] > 0 else "force" if r["force"] > 0 else "undisturbed", r["pcr"] is not None
         and r["pcr"] > MEASURE_ZERO) for r in rows
    )  # fmt: skip
    print("  (disturbance, PCR > 0):", dict(phases))
    print("  controller limit:", dict(collections.Counter(r["limit"] for r in rows)))
    for key in ("t", "moment", "force", "pcr", "pcr_margin", "pcr_nolimit", "pcr_y", "pcr_nolimit_y", "y_now",
                "peak_pad", "fmax_needed", "d_now", "reach_d", "reach_dq", "reach_d_margin", "reach_d_nolimit",
                "reach_dq_nolimit"):  # fmt: skip
        v = [r[key] for r in rows if r[key] is not None]
        if v:
            print(f"  {key:14s} min {min(v):.4g}  max {max(v):.4g}")
    out = Path(f"twist_cr_zero_{policy.replace(':', '_')}.json")
    out.write_text(json.dumps(rows, indent=0))
    print(f"  every step: {out}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", nargs="?", default="optimal", choices=GRIP_POLICIES,
                        help="the grip policy of the run (default: optimal)")  # fmt: skip
    main(parser.parse_args().policy)
