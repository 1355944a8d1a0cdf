"""Where the unmet performance targets of issue 11 have their floor, measured (not timed in tests).

Two questions, each answered by measurement on the same grasps as ``scripts/bench.py``:

1. **How tight could the PGR search's bounds be?** Every state of a grasp is solved by brute force
   (:meth:`robustness.engine.GraspModel.solve_state`), and its value compared with bounds of the
   search's kind ``numerator / sigma_lb``:

   * ``rayleigh``: today's ``D(C) sqrt(rmin)`` (:func:`robustness.kernels.state_bounds`);
   * ``lambda``: the same caps ``D(C)`` with the exact ``sqrt(lambda_min)`` of the scaled
     ``G_C G_C^T`` (LAPACK), the tightest ``sigma`` bound of that kind (the Gram test of the
     two- and three-joint search decides it);
   * ``caps_exact_sigma``: the caps over the state's exact ``sigma``;
   * ``numerator_xK``: ``K`` times the state's exact numerator ``max_y d_min`` with the exact
     ``sqrt(lambda_min)``: what a numerator bound within a factor ``K`` of the truth would leave.

   The states whose bound beats the grasp's PGR are those a search that prunes by that bound
   alone, even knowing the PGR, must examine further (today's search factors each of them); the
   caps' looseness is the median of ``D(C) / numerator``.
2. **What must a PCR call cost at least?** In physics steps (the unit of ``scripts/bench.py``,
   timed beside each sample): the all-stick state's maps and inner problem (``solve_state``) in a
   compiled loop, without Python around it; one compiled call that takes the snapshot's arrays
   and returns arrays of the result's shapes without computing anything (the least a Python
   call into compiled code pays); and the same with today's :class:`robustness.PCRResult` (a
   frozen dataclass) built from them. Also the talon's line search started at its own PGR (the
   states its bounds leave, factored and certified), and from it the cost per state factored:
   multiplied by the states another bound would leave, an estimate (the search's fixed costs are
   spread over its states), not a measurement.

Run it as ``scripts/floors.py``. Usage::

    .venv/bin/python scripts/floors.py                 # the talon (seconds)
    .venv/bin/python scripts/floors.py --n12 --json floors.json   # also 12 contacts, 1-3 joints (minutes)
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path
from typing import Any

import numpy as np

from .clock import MjStepClock
from .grasps import random_grasp, scaling_joints, scaling_seed, talon_snapshot
from .timing import timeit

NUMERATOR_FACTORS = (1.0, 1.5, 2.0, 3.0)
"""Factors ``K`` of the ``numerator_xK`` rows: a numerator bound within ``K`` of the truth [-]."""

EIG_CHUNK = 59049
"""States whose Gram matrices are stacked in one LAPACK call (3^10) [-]."""

CORE_CALLS = 2000
"""Calls of the compiled all-stick solve per call of its compiled loop [-]."""

SAMPLES = 15
"""Timing samples of each figure, each paired with one sample of the unit (each sample lasts at
least :data:`~talon.bench.timing.MIN_SAMPLE_NS`) [-]."""


def state_table(snap: Any, progress: bool = False) -> dict[str, np.ndarray | float]:
    """Per state (C order, contact 0 slowest) of ``snap``: the caps ``D(C)``, the Rayleigh bound,
    the exact ``lambda_min`` of the scaled ``G_C G_C^T``, the exact numerator and ``sigma`` (NaN
    where eq. 12 fails), in the engine's units; and the PGR in the same units."""
    import robustness as rb
    from robustness import kernels
    from robustness.engine import GraspModel
    from robustness.measures import pgr_bounds

    model = GraspModel(snap)
    n = model.n
    S = 3**n
    ub, dmin, _ = pgr_bounds(model)
    pgr = rb.potential_grasp_robustness(snap)
    best = pgr.value / model.scaling.force
    Gs = model.G / model.scale[:, None]
    codes = np.stack(np.unravel_index(np.arange(S), (3,) * n), axis=1).astype(np.int8)
    per = np.zeros((n, 3, 6, 6))  # the scaled G_i G_i^T each contact resists in each state
    for i in range(n):
        cols = Gs[:, 3 * i : 3 * i + 3]
        per[i, 0] = cols @ cols.T
        per[i, 1] = np.outer(cols[:, 2], cols[:, 2])
    lam = np.empty(S)
    for s0 in range(0, S, EIG_CHUNK):
        idx = slice(s0, min(S, s0 + EIG_CHUNK))
        gram = np.zeros((idx.stop - s0, 6, 6))
        for i in range(n):
            gram += per[i, codes[idx, i]]
        lam[idx] = np.linalg.eigvalsh(gram)[:, 0]
    lam = np.maximum(lam, 0.0)
    num = np.full(S, np.nan)
    sig = np.full(S, np.nan)
    candidates = np.flatnonzero(np.isfinite(ub))  # the others surely fail eq. 12
    bar = _bar(len(candidates), f"{n} contacts, {model.q} joint(s): solving states") if progress else None
    for k, s in enumerate(candidates):
        status, sigma, _, value, *_ = model.solve_state(codes[s])
        if status == kernels.OK:
            num[s], sig[s] = value, sigma
        if bar is not None and k % 1000 == 999:
            bar.update(1000)
    if bar is not None:
        bar.update(len(candidates) - bar.n)
        bar.close()
    return {"D": dmin, "rayleigh": ub, "lambda_min": lam, "numerator": num, "sigma": sig, "pgr": best}


def _bar(total: int, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="state", unit_scale=True, file=sys.stderr, leave=False)


def bound_fractions(table: dict[str, Any]) -> dict[str, Any]:
    """The fraction of states whose bound of each kind (module docstring) beats the PGR, and the
    looseness of the caps (median and 10th percentile of ``D(C) / numerator`` over the states of
    positive numerator)."""
    D, lam, num, sig, best = table["D"], table["lambda_min"], table["numerator"], table["sigma"], table["pgr"]
    S = D.shape[0]
    ok = np.isfinite(num)
    fin = np.isfinite(table["rayleigh"])
    root = np.sqrt(lam)
    with np.errstate(invalid="ignore"):  # D = inf with lambda_min = 0: the all-detached state
        caps_lambda = np.where(fin, D * root, -np.inf)
    bounds = {
        "rayleigh": np.where(fin, table["rayleigh"], -np.inf),
        "lambda": caps_lambda,
        "caps_exact_sigma": np.where(ok, D / np.where(ok, sig, 1.0), -np.inf),
    }
    for K in NUMERATOR_FACTORS:
        bounds[f"numerator_x{K:g}"] = np.where(ok, K * np.where(ok, num, 0.0) * root, -np.inf)
    counts = {k: int(np.count_nonzero(b > best)) for k, b in bounds.items()}  # a search must examine these
    pos = ok & (num > 0.0)
    ratio = D[pos] / num[pos]
    return {
        "states": S,
        "pgr": best,
        "states_eq12": int(ok.sum()),
        "beats_pgr": counts,
        "fraction": {k: c / S for k, c in counts.items()},
        "caps_over_numerator_median": float(np.median(ratio)) if ratio.size else None,
        "caps_over_numerator_p10": float(np.percentile(ratio, 10)) if ratio.size else None,
    }


def search_at_pgr(model: Any) -> tuple[np.ndarray, np.ndarray, float, int]:
    """The line search's bounds ``(ub, rmin)`` of ``model`` (a :class:`robustness.engine.GraspModel`
    of at most one joint), a start just below its PGR (engine units) and how many states the
    search factors from there: the search knowing the answer."""
    from robustness import kernels
    from robustness.measures import pgr_bounds
    from robustness.tolerances import INNER_ATOL

    ub, _, rmin = pgr_bounds(model)
    grasp = model.kernel_data
    start = float(np.nextafter(kernels.line_search(ub, rmin, -np.inf, grasp, INNER_ATOL)[1], -np.inf))
    return ub, rmin, start, int(kernels.line_search(ub, rmin, start, grasp, INNER_ATOL)[7])


def core_timings(snap: Any, clock: MjStepClock) -> dict[str, Any]:
    """In physics steps, each sample paired with one of the unit (:func:`talon.bench.timing.timeit`
    does the pairing): a compiled call with the
    snapshot's arrays that computes nothing, the same with today's result object, the compiled
    all-stick solve in a compiled loop (PCR's core without Python around it), and the talon's
    line search started at its own PGR (:func:`search_at_pgr`), also per state factored."""
    from numba import njit

    from robustness import PCRResult, kernels
    from robustness.distances import CONSTRAINT_NAMES
    from robustness.engine import GraspModel
    from robustness.results import Binding
    from robustness.tolerances import INNER_ATOL

    model = GraspModel(snap)
    grasp = model.kernel_data
    solve = kernels.state_solver(model.q)  # compiled: called from the compiled loop below
    search = kernels.line_search

    @njit
    def loop(code, grasp, calls, atol):
        acc = 0.0
        for _ in range(calls):
            acc += solve(code, grasp, atol)[1]
        return acc

    @njit
    def nothing(normals, positions, reference, jacobian, forces, stiffness, wrench, friction, max_force):
        n = normals.shape[0]
        return 0, 1.0, np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(1), 0.5, 3

    def call(s):
        """One compiled call with the snapshot's arrays, returning arrays of the result's shapes."""
        return nothing(
            s.normals, s.positions, s.reference_point, s.hand_jacobian, s.forces, s.stiffness, s.wrench,
            s.friction, s.max_force,
        )  # fmt: skip

    def api(s):
        """A PCR call that computes nothing: :func:`call`, then today's result object."""
        _, value, p, world, d, y, d_min, flat = call(s)
        i, k = divmod(flat, 3)
        b = Binding(i, CONSTRAINT_NAMES[k], d_min)
        return PCRResult(value, True, None, 1.0, d_min, b, d, p, y_star=y, forces_star_world=world, internal_dim=1)

    code = np.zeros(model.n, dtype=np.int8)
    ub, rmin, start, factored = search_at_pgr(model)

    def steps(fn, per_call: int = 1, **kw) -> float:
        """``fn``'s paired figure in physics steps (:func:`~talon.bench.timing.timeit`), per one of its ``per_call``."""
        return timeit(fn, repeat=SAMPLES, clock=clock, **kw).steps / per_call

    line = steps(lambda: search(ub, rmin, start, grasp, INNER_ATOL), min_sample_ns=0)  # one search a sample, as cold
    return {
        "pcr_call_steps": steps(lambda: call(snap)),
        "pcr_api_floor_steps": steps(lambda: api(snap)),
        "pcr_core_steps": steps(lambda: loop(code, grasp, CORE_CALLS, INNER_ATOL), CORE_CALLS),
        "line_search_at_pgr_steps": line,
        "line_search_at_pgr_factored": factored,
        "steps_per_factored_state": line / max(factored, 1),
    }


def format_report(report: dict[str, Any]) -> str:
    rows = report["grasps"]
    names = list(rows)
    kinds = list(next(iter(rows.values()))["fraction"])
    out = ["Fraction of the 3^n states whose bound beats the PGR (what a search pruning by it must examine):", ""]
    out.append("| bound | " + " | ".join(names) + " |")
    out.append("|---|" + "---|" * len(names))
    for k in kinds:
        cells = [f"{rows[g]['fraction'][k]:.4f} ({rows[g]['beats_pgr'][k]})" for g in names]
        out.append(f"| {k} | " + " | ".join(cells) + " |")
    cells = [f"{rows[g]['caps_over_numerator_median']:.3g}" for g in names]
    out.append("| median D(C) / numerator | " + " | ".join(cells) + " |")
    core = report.get("core")
    if core:
        per = core["steps_per_factored_state"]
        out += [
            "",
            f"Talon, in physics steps (unit median {report['unit_us']:.1f} µs, each sample paired):",
            f"  one compiled call with the snapshot's arrays, computing nothing: {core['pcr_call_steps']:.3f} steps",
            f"  the same and today's PCRResult built from what it returns: {core['pcr_api_floor_steps']:.3f} steps",
            f"  PCR's compiled core (all-stick solve in a compiled loop): {core['pcr_core_steps']:.3f} steps",
            f"  line search started at its own PGR: {core['line_search_at_pgr_steps']:.2f} steps, "
            f"{core['line_search_at_pgr_factored']} states factored, "
            f"{core['steps_per_factored_state']:.4f} steps per state",
            "  estimated cost of that search with each bound (states it leaves x steps per state): "
            + ", ".join(f"{k} {c * per:.2f}" for k, c in rows[names[0]]["beats_pgr"].items()),
        ]
    return "\n".join(out)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="floors.py",
        description="Measure where the unmet targets of the benchmark have their floor: how tight the PGR "
        "search's bounds could be (every state solved by brute force), what a PCR call costs at least (the API's "
        "own call and the compiled core) and the talon's line search knowing the answer, in physics steps.",
    )
    p.add_argument("--n12", action="store_true", help="also the first 12-contact grasp of 1, 2, 3 joints (minutes)")
    p.add_argument("--json", metavar="PATH", help="write the report as JSON to PATH ('-' for stdout)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    if args.json not in (None, "-") and not Path(args.json).resolve().parent.is_dir():
        p.error(f"--json: the directory of {args.json!r} does not exist")  # before minutes of work, not after
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from robustness.runtime import single_threaded_blas

    single_threaded_blas()
    snap, source, note = talon_snapshot()
    clock = MjStepClock()
    clock.sample(5)  # warm
    grasps = {f"talon ({source})": snap}
    if args.n12:
        for q in (1, 2, 3):
            s, _ = random_grasp(12, q, scaling_seed(12, q, 0), scaling_joints(0, q))
            grasps[f"12 contacts, {q} joint(s)"] = s
    report: dict[str, Any] = {"grasps": {}, "note": note}
    for name, s in grasps.items():
        report["grasps"][name] = bound_fractions(state_table(s, progress=not args.no_progress))
    report["core"] = core_timings(snap, clock)
    report["unit_us"] = statistics.median(clock.samples)
    print(format_report(report))
    if args.json:
        text = json.dumps(report, indent=2)
        if args.json == "-":
            print(text)
        else:
            Path(args.json).write_text(text + "\n", encoding="utf-8")
    return 0
