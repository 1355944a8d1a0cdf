"""PGR on seeded random grasps of 4..12 contacts and 1..3 joints, each timed in a child process that is
stopped when a call overruns its cap, with the pruned == exhaustive check on the small ones; and the
joint rows (:func:`bench_joints`): PGR of hands of 3 to 16 joints in CPU time, interleaved in one
process, with the speed-up of the compiled tier over the numpy tier."""

from __future__ import annotations

import statistics
import time
from typing import TYPE_CHECKING, Any

from .config import AGREE_RTOL, SCALING_JOINTS, Config, progress, rel_diff
from .grasps import random_grasp, scaling_joints, scaling_seed
from .timing import timeit

if TYPE_CHECKING:
    from .clock import MjStepClock

CALL_TIMEOUT_S = {False: 15.0, True: 2.0}
"""Longest a single random-grasp PGR call may take before it is stopped (full, quick) [s]."""

GRASP_BUDGET_S = {False: 4.0, True: 1.0}
"""Timed repetitions of one random grasp are cut down to fit this (full, quick) [s]."""

EXHAUSTIVE_TIMEOUT_S = 60.0
"""Longest the exhaustive check of one small random grasp may take [s]."""

JOINT_ROWS = ((8, 3), (8, 5), (8, 8), (10, 16), (12, 16))
"""(contacts, joints) of the joint rows; those whose n the run's ``contacts`` lack are skipped [-]."""

JOINT_RATIO = ((8, 8), (8, 3))
"""The joint rows whose CPU time ratio the report gives (issue 24: at most 20) [-]."""

JOINT_REPEAT = {False: 3, True: 2}
"""Interleaved rounds of the joint rows (full, quick): each round times every grasp once [-]."""

JOINT_TIMEOUT_S = {False: 900.0, True: 120.0}
"""Longest the joint rows' child may take in all (full, quick) [s]."""

NUMPY_TIER_JOINT_ROWS = ((8, 3), (8, 5), (8, 8))
"""Joint rows on which the numpy tier (solver "socp") is timed once, in full runs only [-]."""


def _scaling_child(conn, snap: Any, repeat: int, budget_s: float, exact: bool, clock: MjStepClock | None) -> None:
    """Runs in a forked process: time PGR on ``snap`` (each call paired with a sample of the
    clock's ``mj_step`` when there is one); send ("first", ...), ("timed", ...), ("exact", ...)."""
    import robustness as rb

    try:
        t0 = time.perf_counter_ns()
        r = rb.potential_grasp_robustness(snap)
        first_us = (time.perf_counter_ns() - t0) / 1e3
        conn.send(
            (
                "first",
                {
                    "first_call_ms": first_us / 1e3,
                    "value": r.value,
                    "internal_dim": r.internal_dim,
                    "states_total": r.states_total,
                    "states_checked": r.states_checked,
                    "states_feasible": r.states_feasible,
                    "states_solved": r.states_solved,
                    "states_factored": getattr(r, "states_factored", None),
                },
            )
        )
        k = min(repeat, int(budget_s * 1e6 // max(first_us, 1.0)))
        if k >= 1:
            t = timeit(lambda: rb.potential_grasp_robustness(snap), repeat=k, warmup=0, min_sample_ns=0, clock=clock)
            timed = {"median_ms": t.median_us / 1e3, "min_ms": t.min_us / 1e3, "repeat": k, "warm": True}
            conn.send(("timed", timed | {"steps": t.steps, "unit_us": t.unit_us}))
        else:  # one call is over the budget: the warm-up call is the only sample
            unit = None if clock is None else statistics.median(clock.sample(3))
            timed = {"median_ms": first_us / 1e3, "min_ms": first_us / 1e3, "repeat": 1, "warm": False}
            conn.send(("timed", timed | {"steps": None if unit is None else first_us / unit, "unit_us": unit}))
        if exact:
            t0 = time.perf_counter_ns()
            ex = rb.potential_grasp_robustness(snap, method="exhaustive")
            conn.send(("exact", {"exhaustive_value": ex.value, "exhaustive_ms": (time.perf_counter_ns() - t0) / 1e6}))
    except Exception as exn:  # reported in the row, the benchmark goes on
        conn.send(("error", f"{type(exn).__name__}: {exn}"))
    finally:
        conn.send(("end", None))
        conn.close()


def _mp_context():
    import multiprocessing as mp

    return mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")


def measure_random_grasp(
    snap: Any, repeat: int, quick: bool, exact: bool, clock: MjStepClock | None = None
) -> dict[str, Any]:
    """Time PGR on a random grasp in a child process that is stopped if a call overruns.

    Returns a row: ``value``, ``states_*``, ``median_ms`` (``None`` on a timeout or error, with
    ``timed_out``/``error`` and ``lower_bound_ms``), and the exhaustive check when ``exact``.
    """
    ctx = _mp_context()
    parent, child = ctx.Pipe(duplex=False)
    clock = clock if ctx.get_start_method() == "fork" else None  # a forked child inherits MuJoCo's model and data
    args = (child, snap, repeat, GRASP_BUDGET_S[quick], exact, clock)
    proc = ctx.Process(target=_scaling_child, args=args, daemon=True)
    call_timeout = CALL_TIMEOUT_S[quick]
    proc.start()
    child.close()
    row: dict[str, Any] = {"median_ms": None, "timed_out": False, "error": None}
    waits = {
        "first": call_timeout,
        "timed": GRASP_BUDGET_S[quick] + call_timeout,
        "exact": EXHAUSTIVE_TIMEOUT_S,
    }
    stage = "first"
    try:
        while True:
            if not parent.poll(waits.get(stage, call_timeout)):
                row["timed_out"] = True
                row["timed_out_in"] = stage
                if stage == "first":
                    row["lower_bound_ms"] = 1e3 * call_timeout
                break
            kind, payload = parent.recv()
            if kind == "end":
                break
            if kind == "error":
                row["error"] = payload
                continue
            row.update(payload)
            stage = {"first": "timed", "timed": "exact" if exact else "end", "exact": "end"}[kind]
    except EOFError:
        row["error"] = row["error"] or "worker exited without a result"
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join()
        parent.close()
    if exact and "exhaustive_value" in row:
        d = rel_diff(row.get("value"), row["exhaustive_value"])
        row["exact_rel_diff"] = d
        row["exact_agree"] = d is not None and d <= AGREE_RTOL
    return row


def warm_kernels() -> None:
    """Compile (or load from numba's cache) every PGR kernel in this process, so that the forked
    children that time the random grasps inherit them instead of compiling inside their cap."""
    import robustness as rb

    for q in sorted(set(SCALING_JOINTS)):
        rb.potential_grasp_robustness(random_grasp(4, q, seed=1)[0])


def bench_scaling(cfg: Config, clock: MjStepClock | None = None) -> dict[str, Any]:
    """PGR time and states on seeded random grasps for every (n, q); per-(n, q) medians and worst;
    the joint rows of :func:`bench_joints` under ``"joints"``.

    A grasp whose PGR call overruns the cap is stopped; the other seeds of that (n, q) are then
    skipped, and with ``--quick`` also the larger n of that q (to stay within a minute).
    """
    rows = []
    overran: dict[int, int] = {}  # q -> smallest n that overran (quick mode skips larger n)
    cap = CALL_TIMEOUT_S[cfg.quick]
    warm_kernels()
    for n in cfg.contacts:
        for q in SCALING_JOINTS:
            grasps = []
            skip_rest = None
            if cfg.quick and q in overran:
                skip_rest = (
                    f"not measured (--quick): {overran[q]} contacts with q = {q} already overran the {cap:g} s cap"
                )
            for k in range(cfg.seeds):
                base = scaling_seed(n, q, k)
                joints = scaling_joints(k, q)
                snap, used = random_grasp(n, q, base, joints)
                g: dict[str, Any] = {"seed": used, "base_seed": base, "joints": joints}
                if skip_rest is not None:
                    g.update(median_ms=None, skipped=skip_rest)
                    grasps.append(g)
                    continue
                exact = n in cfg.exact_contacts
                progress(
                    f"pgr_scaling n={n} q={q} seed {used} ({joints} joints){' + exhaustive check' if exact else ''}"
                )
                g.update(measure_random_grasp(snap, cfg.scaling_repeat.get(n, 3), cfg.quick, exact, clock))
                if g.get("timed_out") and g.get("median_ms") is None:
                    skip_rest = f"not measured: seed {used} of this (n, q) overran the {cap:g} s cap"
                    overran.setdefault(q, n)
                grasps.append(g)
            rows.append(_scaling_row(n, q, grasps))
    return {"rows": rows, "joints": bench_joints(cfg)}


def _scaling_row(n: int, q: int, grasps: list[dict[str, Any]]) -> dict[str, Any]:
    times = [g["median_ms"] for g in grasps if g.get("median_ms") is not None]
    steps = [g["steps"] for g in grasps if g.get("steps") is not None]
    bounds = [g["lower_bound_ms"] for g in grasps if g.get("lower_bound_ms") is not None]
    solved = [g["states_solved"] for g in grasps if g.get("states_solved") is not None]
    checked = [g["states_checked"] for g in grasps if g.get("states_checked") is not None]
    factored = [g["states_factored"] / 3**n for g in grasps if g.get("states_factored") is not None]
    worst = max(times) if times else None
    lower = bool(bounds) and (worst is None or max(bounds) > worst)
    return {
        "n": n,
        "q": q,
        "states_total": 3**n,
        "median_ms": statistics.median(times) if times else None,
        "worst_ms": max(bounds) if lower else worst,
        "worst_is_lower_bound": lower,
        "worst_steps": max(steps) if steps and len(steps) == len(times) and not lower else None,
        "states_checked_median": statistics.median(checked) if checked else None,
        "states_solved_median": statistics.median(solved) if solved else None,
        "states_solved_max": max(solved) if solved else None,
        "factored_fraction_max": max(factored) if factored else None,
        "measured": len(times),
        "grasps": grasps,
    }


def exact_summary(scaling: dict[str, Any]) -> tuple[bool | None, float | None, int]:
    """Whether every exhaustive-checked random grasp agreed, the largest rel. diff, how many were checked."""
    checked = [g for r in scaling["rows"] for g in r["grasps"] if "exact_agree" in g]
    if not checked:
        return None, None, 0
    diffs = [g["exact_rel_diff"] for g in checked if g["exact_rel_diff"] is not None]
    return all(g["exact_agree"] for g in checked), (max(diffs) if diffs else None), len(checked)


def _cpu_ms(fn) -> tuple[float, Any]:
    """CPU time of this process for one call of ``fn`` (time.process_time) [ms], and its result."""
    t0 = time.process_time()
    out = fn()
    return 1e3 * (time.process_time() - t0), out


def _joints_child(conn, grasps: list[tuple[tuple[int, int, int], Any, str, int]], rounds: int, numpy_tier: bool):
    """Runs in a forked process: per grasp a first call (its value and counts), then ``rounds``
    rounds timing every grasp once in turn, then the numpy tier once where asked; sends rows."""
    import robustness as rb

    try:
        rows = {}
        for key, snap, joints, used in grasps:
            ms, r = _cpu_ms(lambda snap=snap: rb.potential_grasp_robustness(snap))
            rows[key] = {
                "n": key[0],
                "q": key[1],
                "seed": used,
                "joints": joints,
                "value": r.value,
                "internal_dim": r.internal_dim,
                "states_solved": r.states_solved,
                "states_factored": r.states_factored,
                "first_cpu_ms": ms,
                "cpu_ms_samples": [],
            }
        for _ in range(rounds):
            for key, snap, _, _ in grasps:
                rows[key]["cpu_ms_samples"].append(_cpu_ms(lambda snap=snap: rb.potential_grasp_robustness(snap))[0])
        for key, snap, _, _ in grasps:
            row = rows[key]
            row["cpu_ms"] = statistics.median(row["cpu_ms_samples"] or [row["first_cpu_ms"]])
            if numpy_tier and key[:2] in NUMPY_TIER_JOINT_ROWS:
                ms, r = _cpu_ms(lambda snap=snap: rb.potential_grasp_robustness(snap, solver="socp"))
                row.update(numpy_cpu_ms=ms, numpy_value=r.value, numpy_rel_diff=rel_diff(row["value"], r.value))
                row["speedup_vs_numpy"] = ms / row["cpu_ms"]
            conn.send(("row", row))
    except Exception as exn:  # reported, the benchmark goes on
        conn.send(("error", f"{type(exn).__name__}: {exn}"))
    finally:
        conn.send(("end", None))
        conn.close()


def bench_joints(cfg: Config) -> dict[str, Any]:
    """PGR of seeded random grasps of hands of 3 to 16 joints (:data:`JOINT_ROWS`, ``cfg.seeds``
    grasps each) in one forked child: CPU time per call (``time.process_time``), the median of
    :data:`JOINT_REPEAT` rounds that time every grasp once in turn, so that the ratio of two rows
    is measured in one process under the same load; in full runs also the numpy tier's time on the
    8-contact rows. Returns ``{"rows", "q8_over_q3", "method", "error"}``."""
    todo = [(n, q) for n, q in JOINT_ROWS if n in cfg.contacts]
    out: dict[str, Any] = {"rows": [], "q8_over_q3": None, "error": None}
    out["method"] = (
        f"CPU time (time.process_time) of one forked process, median of {JOINT_REPEAT[cfg.quick]} rounds "
        "that call PGR once on every grasp in turn; q8_over_q3: median over seeds of (8, 8) over median of (8, 3)"
    )
    if not todo:
        return out
    grasps = []
    for n, q in todo:
        for k in range(cfg.seeds):
            joints = scaling_joints(k, q)
            snap, used = random_grasp(n, q, scaling_seed(n, q, k), joints)
            grasps.append(((n, q, k), snap, joints, used))
    progress(f"pgr_joints: {len(grasps)} random grasps of {', '.join(f'n={n} q={q}' for n, q in todo)}")
    ctx = _mp_context()
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_joints_child, args=(child, grasps, JOINT_REPEAT[cfg.quick], not cfg.quick), daemon=True)
    proc.start()
    child.close()
    deadline = time.monotonic() + JOINT_TIMEOUT_S[cfg.quick]
    try:
        while True:
            if not parent.poll(max(deadline - time.monotonic(), 0.0)):
                out["error"] = f"stopped: the joint rows overran {JOINT_TIMEOUT_S[cfg.quick]:g} s"
                break
            kind, payload = parent.recv()
            if kind == "end":
                break
            if kind == "error":
                out["error"] = payload
            else:
                out["rows"].append(payload)
    except EOFError:
        out["error"] = out["error"] or "worker exited without a result"
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join()
        parent.close()
    by = {key: [r["cpu_ms"] for r in out["rows"] if (r["n"], r["q"]) == key] for key in JOINT_RATIO}
    if all(by.values()):
        out["q8_over_q3"] = statistics.median(by[JOINT_RATIO[0]]) / statistics.median(by[JOINT_RATIO[1]])
    return out
