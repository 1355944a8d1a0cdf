#!/usr/bin/env python3
"""Benchmark of the robustness engine and of the online talon run (issue 5).

Measures in one run, with warm-up and medians over many repetitions:

* ``cr_talon_us``, ``pcr_talon_us``, ``pgr_talon_us``, ``analyze_talon_us``: one call of
  ``rb.contact_robustness(snap)`` etc. on the settled simulator's talon grasp
  (``TalonSim().settle(...)`` then ``.snapshot()``), preparation (G, K, G_K^R, E) included;
  the same on the reconstructed paper grasp (``*_paper_us``);
* ``naive_pgr_talon_us``: the same PGR by solving all ``3^n`` states one by one with the conic
  solver (``method="exhaustive"``, the GraspIt!-style baseline), the speed-up and the agreement;
* ``pgr_scaling``: PGR time and states solved on seeded random grasps of 4..12 contacts with
  1..3 controllable joints, plus a pruned == exhaustive check on the small ones;
* ``realtime_factor``, ``peak_rss_mb``: ``paper-disturbances`` with CR, PCR and PGR at every 1 ms
  step and a Rerun recording, in a subprocess of its own.

The table goes to stdout, progress to stderr, JSON to ``--json PATH`` (``-`` for stdout).
Exit status 0 whether or not the targets are met (it is a measurement); 2 on bad arguments.

Usage::

    .venv/bin/python scripts/bench.py --json bench.json
    .venv/bin/python scripts/bench.py --quick            # < 1 min, for development
    .venv/bin/python scripts/bench.py --profile pgr      # where the time of one measure goes
"""

from __future__ import annotations

import argparse
import cProfile
import json
import math
import os
import platform
import pstats
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parent.parent

SCENARIO = "paper-disturbances"
"""Scenario of the real-time measurement (the paper's experiment)."""

TALON_SETTLE = 1.0
"""Simulated time the talon holds the block before its snapshot is taken [s]."""

QUICK_DURATION = 2.0
"""Simulated duration of the real-time run with ``--quick`` [s] (the full run: the scenario's)."""

MIN_SAMPLE_NS = 2_000_000
"""Calls are grouped so that one timing sample lasts at least this long [ns]."""

MAX_NUMBER = 1000
"""Most calls grouped in one timing sample [-]."""

AGREE_RTOL = 1e-8
"""Pruned and exhaustive PGR must agree to this relative difference [-]."""

REL_FLOOR = 1e-12
"""Denominator floor of the relative difference, so that two zeros agree [N / unit of sigma]."""

SCALING_CONTACTS = (4, 6, 8, 10, 12)
SCALING_JOINTS = (1, 2, 3)
EXACT_CHECK_CONTACTS = (4, 6)
"""Contact counts on which every random grasp's pruned PGR is checked against exhaustive."""

MAX_GENERATOR_ATTEMPTS = 50
"""Seeds tried (seed, seed + 1, ...) before the generator gives up on a configuration [-]."""

# Random grasp parameters (SI units).
ELLIPSOID_AXES = (0.05, 0.04, 0.03)
"""Semi-axes of the ellipsoid the random contacts lie on [m]."""
FRICTION_RANGE = (0.5, 1.0)
"""Friction coefficients are uniform in this range [-]."""
RANDOM_MAX_FORCE = 20.0
"""Force limit of every random contact [N]."""
OBJECT_WEIGHT = 9.81
"""Weight the random grasps hold (1 kg), along -z [N]."""
JACOBIAN_SCALE = 0.05
"""Standard deviation of the random hand Jacobian's entries [m/rad]."""
SQUEEZES = tuple(np.linspace(0.5, 15.0, 30))
"""Squeeze magnitudes tried, smallest first, to put the random forces inside the cones [N]."""
CONE_MARGIN = 1e-3
"""A random contact force must be this far inside its friction cone and force limit [N]."""


@dataclass(frozen=True)
class Target:
    """A figure, its limit and the direction of the comparison."""

    key: str
    limit: float
    at_most: bool  # True: figure <= limit; False: figure >= limit
    unit: str


TARGETS = (
    Target("pcr_talon_us", 50.0, True, "µs"),
    Target("pgr_talon_us", 1000.0, True, "µs"),
    Target("pgr_speedup_vs_naive", 100.0, False, "x"),
    Target("pgr_n12_ms", 1000.0, True, "ms"),
    Target("realtime_factor", 1.0, False, "x"),
)

REQUIRED_KEYS = (
    "mode",
    "cr_talon_us",
    "pcr_talon_us",
    "pgr_talon_us",
    "analyze_talon_us",
    "cr_paper_us",
    "pcr_paper_us",
    "pgr_paper_us",
    "analyze_paper_us",
    "talon_grasp",
    "naive_pgr_talon_us",
    "pgr_speedup_vs_naive",
    "pgr_naive_rel_diff",
    "pgr_naive_agree",
    "pgr_scaling",
    "pgr_n12_ms",
    "pgr_exact_small_n_agree",
    "pgr_exact_small_n_max_rel_diff",
    "realtime_factor",
    "peak_rss_mb",
    "realtime_sim_duration_s",
    "realtime_wall_s",
    "realtime",
    "targets",
    "targets_missed",
    "timings",
    "notes",
    "machine",
    "git",
    "bench_wall_s",
)
"""Keys every JSON report has (``null`` with an entry in ``notes`` when not measured)."""


@dataclass(frozen=True)
class Config:
    """How hard to measure."""

    quick: bool
    repeat: int  # samples of the fast measures
    warmup: int
    naive_repeat: int
    seeds: int  # random grasps per (n, q)
    contacts: tuple[int, ...]
    scaling_repeat: dict[int, int]  # n -> samples
    exact_contacts: tuple[int, ...]
    realtime_duration: float | None  # None: the scenario's own

    @classmethod
    def make(cls, quick: bool) -> Config:
        if quick:
            return cls(True, 11, 2, 1, 1, (4, 6, 8, 10), {4: 5, 6: 5, 8: 3, 10: 3}, (4, 6), QUICK_DURATION)
        return cls(False, 51, 3, 3, 3, SCALING_CONTACTS, {4: 9, 6: 9, 8: 7, 10: 5, 12: 3}, EXACT_CHECK_CONTACTS, None)


# ------------------------------------------------------------------------------ timing
@dataclass(frozen=True)
class Timing:
    """Per-call wall times of a function [µs]: median, min and max over ``repeat`` samples."""

    median_us: float
    min_us: float
    max_us: float
    repeat: int
    number: int  # calls per sample

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def timeit(fn: Callable[[], Any], *, repeat: int, warmup: int = 1, min_sample_ns: int = MIN_SAMPLE_NS) -> Timing:
    """Time ``fn()`` like :mod:`timeit`: ``warmup`` calls, then ``repeat`` samples, each of
    ``number`` calls (chosen so that a sample lasts ``min_sample_ns``); per-call statistics."""
    if repeat < 1:
        raise ValueError(f"repeat must be >= 1, got {repeat}")
    for _ in range(warmup):
        fn()
    t0 = time.perf_counter_ns()
    fn()
    once = max(time.perf_counter_ns() - t0, 1)
    number = max(1, min(MAX_NUMBER, math.ceil(min_sample_ns / once))) if once < min_sample_ns else 1
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter_ns()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter_ns() - t0) / number / 1e3)
    return Timing(statistics.median(samples), min(samples), max(samples), repeat, number)


def rel_diff(a: float | None, b: float | None) -> float | None:
    """``|a - b| / max(|a|, |b|, REL_FLOOR)``; 0 when both are ``None``, ``None`` when one is."""
    if a is None and b is None:
        return 0.0
    if a is None or b is None:
        return None
    return abs(a - b) / max(abs(a), abs(b), REL_FLOOR)


def progress(msg: str) -> None:
    print(f"[bench] {msg}", file=sys.stderr, flush=True)


# ------------------------------------------------------------------------------ grasps
def talon_snapshot() -> tuple[Any, str, str | None]:
    """The settled simulator's talon grasp, or the reconstructed paper grasp if MuJoCo fails.

    Returns:
        ``(snapshot, source, note)`` with ``source`` "simulator" or "paper reconstruction".
    """
    import robustness as rb

    try:
        from talon.sim import TalonSim

        sim = TalonSim()
        sim.settle(TALON_SETTLE)
        return sim.snapshot(), "simulator", None
    except Exception as exn:  # the model cannot load: fall back, and say why
        note = f"talon model unavailable ({type(exn).__name__}: {exn}); timed the reconstructed paper grasp"
        return rb.load_snapshot(rb.paper_grasp_path()), "paper reconstruction", note


def _world_grasp_matrix(positions: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """Wrench about ``origin`` of world-frame contact forces. Shape (6, 3n)."""
    n = positions.shape[0]
    G = np.zeros((6, 3 * n))
    for i, p in enumerate(positions - origin):
        G[:3, 3 * i : 3 * i + 3] = np.eye(3)
        G[3:, 3 * i : 3 * i + 3] = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
    return G


def _balanced_forces(positions, normals, mu, wrench) -> np.ndarray | None:
    """Contact forces (n, 3) with ``G f = -wrench``, strictly inside the cones and force limits.

    ``f = -G^+ w + s (I - G^+ G) N``: the least-norm balance plus a squeeze ``s`` along the inward
    normals projected on the internal forces; the smallest ``s`` in ``SQUEEZES`` that works.
    """
    G = _world_grasp_matrix(positions, np.zeros(3))
    Gp = np.linalg.pinv(G)
    particular = -Gp @ wrench
    internal = normals.reshape(-1) - Gp @ (G @ normals.reshape(-1))
    for s in SQUEEZES:
        f = (particular + s * internal).reshape(-1, 3)
        fn = np.einsum("ij,ij->i", f, normals)
        ft = np.linalg.norm(f - fn[:, None] * normals, axis=1)
        inside = (fn > CONE_MARGIN) & (mu * fn - ft > CONE_MARGIN)
        if np.all(inside) and np.all(np.linalg.norm(f, axis=1) < RANDOM_MAX_FORCE - CONE_MARGIN):
            return f
    return None


def _draw_grasp(n: int, q: int, rng: np.random.Generator, joints: str) -> Any | None:
    import robustness as rb

    axes = np.array(ELLIPSOID_AXES)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    positions = axes * u  # on the ellipsoid (x/a)^2 + (y/b)^2 + (z/c)^2 = 1
    normals = -positions / axes**2  # inward: minus the gradient
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    mu = rng.uniform(*FRICTION_RANGE, size=n)
    J = rng.normal(scale=JACOBIAN_SCALE, size=(3 * n, q))
    Rq = None
    if joints == "finite":
        A = rng.normal(size=(q, q))
        # R_q of the order of J^T K J (unit contact stiffness), so that compliance matters.
        Rq = (A @ A.T + q * np.eye(q)) / q * float(np.mean(np.sum(J**2, axis=0)))
    wrench = np.array([0.0, 0.0, -OBJECT_WEIGHT, 0.0, 0.0, 0.0])
    forces = _balanced_forces(positions, normals, mu, wrench)
    if forces is None:
        return None
    return rb.GraspSnapshot(
        positions=positions,
        normals=normals,
        forces=forces,
        friction=mu,
        max_force=np.full(n, RANDOM_MAX_FORCE),
        stiffness=np.ones((n, 2)),
        reference_point=np.zeros(3),
        hand_jacobian=J,
        joint_stiffness=Rq,
        wrench=wrench,
    )


def grasp_rank(snapshot: Any) -> int:
    """Rank of the snapshot's grasp matrix G (6 for an immobilising contact set)."""
    import robustness as rb

    frames = rb.contact_frames(snapshot.normals)
    G = rb.grasp_matrix(snapshot.positions, frames, snapshot.reference_point)
    return int(np.linalg.matrix_rank(G))


def random_grasp(n: int, q: int, seed: int, joints: str = "rigid") -> tuple[Any, int]:
    """A seeded random grasp of ``n`` contacts and a ``q``-joint hand that immobilises the object.

    Contacts lie on an ellipsoid about the origin with inward normals, ``mu ~ U(0.5, 1)``,
    ``f_max = 20 N``, unit stiffness, a random hand Jacobian, rigid (``joints="rigid"``) or
    finite (``"finite"``) joint stiffness; the forces balance a 1 kg weight with a squeeze and lie
    inside the friction cones. When a draw fails (rank G < 6, or no squeeze puts the forces
    inside the cones) the next seed is tried.

    Returns:
        ``(snapshot, seed_used)``.
    """
    if joints not in ("rigid", "finite"):
        raise ValueError(f"joints must be 'rigid' or 'finite', got {joints!r}")
    for s in range(seed, seed + MAX_GENERATOR_ATTEMPTS):
        snap = _draw_grasp(n, q, np.random.default_rng(s), joints)
        if snap is not None and grasp_rank(snap) == 6:
            return snap, s
    raise RuntimeError(f"no immobilised random grasp for n={n}, q={q} in seeds {seed}..{s}")


def scaling_seed(n: int, q: int, k: int) -> int:
    """Base seed of the ``k``-th random grasp of ``n`` contacts and ``q`` joints."""
    return 100_000 * n + 10_000 * q + 1_000 * k


def scaling_joints(k: int, q: int) -> str:
    """Joint stiffness of the ``k``-th random grasp with ``q`` joints: rigid and finite alternate."""
    return "rigid" if (k + q) % 2 == 1 else "finite"


# ------------------------------------------------------------------------------ engine timings
MEASURE_FUNCS = {
    "cr": "contact_robustness",
    "pcr": "potential_contact_robustness",
    "pgr": "potential_grasp_robustness",
    "analyze": "analyze",
}
"""Short name -> function of :mod:`robustness` timed on a snapshot."""


def _grasp_info(snap: Any, source: str, note: str | None) -> dict[str, Any]:
    import robustness as rb

    a = rb.analyze(snap)
    pgr = a.pgr
    return {
        "source": source,
        "note": note,
        "n_contacts": snap.n_contacts,
        "n_joints": snap.n_joints,
        "joints": "rigid" if snap.joint_stiffness is None else "finite",
        "cr": a.cr.value,
        "pcr": None if a.pcr is None else a.pcr.value,
        "pgr": None if pgr is None else pgr.value,
        "pgr_states": None if pgr is None or pgr.value is None else list(pgr.states),
        "states_total": None if pgr is None else pgr.states_total,
        "states_checked": None if pgr is None else pgr.states_checked,
        "states_solved": None if pgr is None else pgr.states_solved,
    }


def time_measures(snap: Any, cfg: Config, label: str) -> dict[str, Timing]:
    """Median per-call time of CR, PCR, PGR and analyze on one snapshot (preparation included)."""
    import robustness as rb

    out = {}
    for short, name in MEASURE_FUNCS.items():
        fn = getattr(rb, name)
        progress(f"{short}_{label}: {cfg.repeat} samples")
        out[short] = timeit(lambda fn=fn: fn(snap), repeat=cfg.repeat, warmup=cfg.warmup)
    return out


def time_naive(snap: Any, cfg: Config) -> tuple[Timing, float | None, float | None]:
    """The exhaustive (GraspIt!-style) PGR: its time and value, and the pruned PGR's value."""
    import robustness as rb

    progress(f"naive PGR (3^{snap.n_contacts} states, conic solver each): 1 + {cfg.naive_repeat} calls")
    naive = rb.potential_grasp_robustness(snap, method="exhaustive").value  # also the warm-up
    ours = rb.potential_grasp_robustness(snap).value
    t = timeit(
        lambda: rb.potential_grasp_robustness(snap, method="exhaustive"),
        repeat=cfg.naive_repeat,
        warmup=0,
        min_sample_ns=0,
    )
    return t, naive, ours


# ------------------------------------------------------------------------------ scaling
CALL_TIMEOUT_S = {False: 15.0, True: 2.0}
"""Longest a single random-grasp PGR call may take before it is stopped (full, quick) [s]."""

GRASP_BUDGET_S = {False: 4.0, True: 1.0}
"""Timed repetitions of one random grasp are cut down to fit this (full, quick) [s]."""

EXHAUSTIVE_TIMEOUT_S = 60.0
"""Longest the exhaustive check of one small random grasp may take [s]."""


def _scaling_child(conn, snap: Any, repeat: int, budget_s: float, exact: bool) -> None:
    """Runs in a forked process: time PGR on ``snap``; send ("first", ...), ("timed", ...), ("exact", ...)."""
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
                },
            )
        )
        k = min(repeat, int(budget_s * 1e6 // max(first_us, 1.0)))
        if k >= 1:
            t = timeit(lambda: rb.potential_grasp_robustness(snap), repeat=k, warmup=0, min_sample_ns=0)
            conn.send(("timed", {"median_ms": t.median_us / 1e3, "min_ms": t.min_us / 1e3, "repeat": k, "warm": True}))
        else:  # one call is over the budget: the warm-up call is the only sample
            conn.send(("timed", {"median_ms": first_us / 1e3, "min_ms": first_us / 1e3, "repeat": 1, "warm": False}))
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


def measure_random_grasp(snap: Any, repeat: int, quick: bool, exact: bool) -> dict[str, Any]:
    """Time PGR on a random grasp in a child process that is stopped if a call overruns.

    Returns a row: ``value``, ``states_*``, ``median_ms`` (``None`` on a timeout or error, with
    ``timed_out``/``error`` and ``lower_bound_ms``), and the exhaustive check when ``exact``.
    """
    ctx = _mp_context()
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_scaling_child, args=(child, snap, repeat, GRASP_BUDGET_S[quick], exact), daemon=True)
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


def bench_scaling(cfg: Config) -> dict[str, Any]:
    """PGR time and states on seeded random grasps for every (n, q); per-(n, q) medians and worst.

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
                g.update(measure_random_grasp(snap, cfg.scaling_repeat.get(n, 3), cfg.quick, exact))
                if g.get("timed_out") and g.get("median_ms") is None:
                    skip_rest = f"not measured: seed {used} of this (n, q) overran the {cap:g} s cap"
                    overran.setdefault(q, n)
                grasps.append(g)
            rows.append(_scaling_row(n, q, grasps))
    return {"rows": rows}


def _scaling_row(n: int, q: int, grasps: list[dict[str, Any]]) -> dict[str, Any]:
    times = [g["median_ms"] for g in grasps if g.get("median_ms") is not None]
    bounds = [g["lower_bound_ms"] for g in grasps if g.get("lower_bound_ms") is not None]
    solved = [g["states_solved"] for g in grasps if g.get("states_solved") is not None]
    checked = [g["states_checked"] for g in grasps if g.get("states_checked") is not None]
    worst = max(times) if times else None
    lower = bool(bounds) and (worst is None or max(bounds) > worst)
    return {
        "n": n,
        "q": q,
        "states_total": 3**n,
        "median_ms": statistics.median(times) if times else None,
        "worst_ms": max(bounds) if lower else worst,
        "worst_is_lower_bound": lower,
        "states_checked_median": statistics.median(checked) if checked else None,
        "states_solved_median": statistics.median(solved) if solved else None,
        "states_solved_max": max(solved) if solved else None,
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


# ------------------------------------------------------------------------------ real time
def realtime_child(out_path: str, rrd_path: str, duration: float | None, show_progress: bool) -> None:
    """Runs in a subprocess of its own: the scenario, its wall time and the process's peak RSS."""
    from scenarios import get_scenario
    from talon.runner import run_scenario

    rss_before = _max_rss_mb()
    t0 = time.perf_counter()
    s = run_scenario(get_scenario(SCENARIO), rrd_path=rrd_path, duration=duration, progress=show_progress)
    call_wall = time.perf_counter() - t0
    out = {
        "scenario": s.scenario,
        "sim_duration_s": s.sim_duration,
        "steps": s.steps,
        "analysed_steps": s.analysed,
        "loop_wall_s": s.wall_time,
        "realtime_factor": s.real_time_factor,
        "call_wall_s": call_wall,
        "realtime_factor_incl_setup": s.sim_duration / call_wall,
        "step_cost_us": 1e6 * s.step_cost,
        "analysis_cost_us": 1e6 * s.analysis_cost,
        "peak_rss_mb": _max_rss_mb(),
        "rss_before_run_mb": rss_before,
        "rrd_bytes": Path(rrd_path).stat().st_size if Path(rrd_path).exists() else None,
        "final": {m: ms.final for m, ms in s.measures.items()},
        "minimum": {m: ms.minimum for m, ms in s.measures.items()},
        "stopped_early": s.stopped_early,
    }
    Path(out_path).write_text(json.dumps(_clean(out)))


def _max_rss_mb() -> float:
    """Peak resident set size of this process [MiB] (ru_maxrss is KiB on Linux, bytes on macOS)."""
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / (1024.0 * 1024.0) if sys.platform == "darwin" else rss / 1024.0


REALTIME_TIMEOUT_S = 3600.0
"""The real-time subprocess is stopped after this long (something is badly wrong) [s]."""


def bench_realtime(cfg: Config) -> dict[str, Any]:
    """Run the scenario in a subprocess (its own RSS), recording to a temporary .rrd."""
    with tempfile.TemporaryDirectory(prefix="bench_rt_") as tmp:
        out, rrd = Path(tmp) / "summary.json", Path(tmp) / f"{SCENARIO}.rrd"
        cmd = [sys.executable, str(Path(__file__).resolve()), "--realtime-child", str(out), "--realtime-rrd", str(rrd)]
        if cfg.realtime_duration is not None:
            cmd += ["--realtime-duration", str(cfg.realtime_duration)]
        if sys.stderr.isatty():
            cmd.append("--realtime-progress")
        what = "the full scenario" if cfg.realtime_duration is None else f"{cfg.realtime_duration:g} s"
        progress(f"realtime: {SCENARIO}, {what}, CR+PCR+PGR every step, recording to .rrd (subprocess)")
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, cwd=REPO, stdout=subprocess.PIPE, timeout=REALTIME_TIMEOUT_S, check=False)
        except subprocess.TimeoutExpired:
            return {"error": f"timed out after {REALTIME_TIMEOUT_S:g} s"}
        process_wall = time.perf_counter() - t0
        if proc.returncode != 0 or not out.exists():
            return {"error": f"scenario subprocess exited with status {proc.returncode}"}
        res = json.loads(out.read_text())
        res["process_wall_s"] = process_wall
        res["duration_override_s"] = cfg.realtime_duration
        return res


# ------------------------------------------------------------------------------ report
def machine_info() -> dict[str, Any]:
    """Python, library versions, platform, CPUs and the BLAS-related environment."""
    from importlib import metadata

    versions = {}
    for pkg in ("numpy", "scipy", "clarabel", "qpsolvers", "mujoco", "rerun-sdk"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    cpu_model = None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu_model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    env = ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    return {
        "python": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "numpy": np.__version__,
        "versions": versions,
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu_model": cpu_model,
        "cpu_count": os.cpu_count(),
        "cpu_usable": usable,
        "env": {k: os.environ.get(k) for k in env},
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }


BENCHMARKED_PATHS = ("robustness", "talon", "scenarios")
"""The code whose speed the benchmark measures (others may edit it while it runs)."""


def git_info() -> dict[str, Any]:
    """Commit of the tree, and the benchmarked paths that differ from it (others edit concurrently)."""

    def git(*args: str) -> str | None:
        try:
            p = subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, timeout=10, check=False)
        except (OSError, subprocess.TimeoutExpired):
            return None
        return p.stdout.rstrip("\n") if p.returncode == 0 else None  # keep the leading status column

    status = git("status", "--porcelain", "--", *BENCHMARKED_PATHS)
    modified = [line[3:] for line in status.splitlines()] if status else []
    return {
        "commit": git("rev-parse", "HEAD"),
        "subject": git("log", "-1", "--format=%s"),
        "dirty": bool(modified) if status is not None else None,
        "modified": modified,
    }


def _changed_paths(start: dict[str, Any], end: dict[str, Any]) -> list[str]:
    """Benchmarked paths (robustness/, talon/, scenarios/) that differ between two :func:`git_info`."""
    changed = set(start["modified"]) ^ set(end["modified"])
    if start["commit"] and end["commit"] and start["commit"] != end["commit"]:
        try:
            p = subprocess.run(
                ["git", "diff", "--name-only", start["commit"], end["commit"], "--", *BENCHMARKED_PATHS],
                cwd=REPO,
                capture_output=True,
                text=True,
                timeout=10,
                check=False,
            )
            changed |= set(p.stdout.split()) if p.returncode == 0 else {"(unknown: git diff failed)"}
        except (OSError, subprocess.TimeoutExpired):
            changed.add("(unknown: git diff failed)")
    return sorted(changed)


def _clean(x: Any) -> Any:
    """JSON-safe copy: non-finite floats -> None, numpy scalars -> Python."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def evaluate_targets(report: dict[str, Any]) -> dict[str, Any]:
    """Each target figure, its limit and whether it is met (``met`` false when not measured)."""
    out = {}
    for t in TARGETS:
        v = report.get(t.key)
        measured = v is not None
        if t.key == "pgr_n12_ms" and report.get("pgr_n12_is_lower_bound"):
            met = False  # only a lower bound is known, and it is over the limit
        elif measured:
            met = v <= t.limit if t.at_most else v >= t.limit
        else:
            met = False
        out[t.key] = {
            "value": v,
            "limit": t.limit,
            "comparison": "<=" if t.at_most else ">=",
            "unit": t.unit,
            "met": bool(met),
            "measured": measured,
        }
    return out


def build_report(
    cfg: Config,
    *,
    talon: dict[str, Timing] | None,
    talon_grasp: dict[str, Any] | None,
    paper: dict[str, Timing] | None,
    paper_grasp: dict[str, Any] | None,
    naive: tuple[Timing, float | None, float | None] | None,
    scaling: dict[str, Any] | None,
    realtime: dict[str, Any] | None,
    wall_s: float | None,
    notes: dict[str, str] | None = None,
    load_start: list[float] | None = None,
    git_start: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The JSON report: every key of ``REQUIRED_KEYS`` (``None`` plus a note when not measured)."""
    notes = dict(notes or {})
    r: dict[str, Any] = {"mode": "quick" if cfg.quick else "full"}
    timings: dict[str, Any] = {}
    for label, tm in (("talon", talon), ("paper", paper)):
        for short in MEASURE_FUNCS:
            key = f"{short}_{label}_us"
            t = None if tm is None else tm.get(short)
            r[key] = None if t is None else t.median_us
            if t is not None:
                timings[key] = t.to_dict()
            elif key not in notes:
                notes[key] = "not measured"
    r["talon_grasp"] = talon_grasp
    r["paper_grasp"] = paper_grasp
    if naive is not None:
        t, v_naive, v_ours = naive
        timings["naive_pgr_talon_us"] = t.to_dict()
        r["naive_pgr_talon_us"] = t.median_us
        pgr = r.get("pgr_talon_us")
        r["pgr_speedup_vs_naive"] = t.median_us / pgr if pgr else None
        fastest = timings.get("pgr_talon_us", {}).get("min_us")
        r["pgr_speedup_vs_naive_of_minima"] = t.min_us / fastest if fastest else None
        d = rel_diff(v_naive, v_ours)
        r["pgr_naive_value"], r["pgr_pruned_value"] = v_naive, v_ours
        r["pgr_naive_rel_diff"] = d
        r["pgr_naive_agree"] = d is not None and d <= AGREE_RTOL
    else:
        for key in ("naive_pgr_talon_us", "pgr_speedup_vs_naive", "pgr_naive_rel_diff", "pgr_naive_agree"):
            r[key] = None
            notes.setdefault(key, "not measured")
    r["pgr_scaling"] = scaling
    r["pgr_n12_ms"], r["pgr_n12_is_lower_bound"] = None, False
    if scaling is not None:
        n12 = [row for row in scaling["rows"] if row["n"] == 12]
        worst = [row["worst_ms"] for row in n12 if row["worst_ms"] is not None]
        if worst:
            r["pgr_n12_ms"] = max(worst)
            r["pgr_n12_is_lower_bound"] = any(
                row["worst_is_lower_bound"] and row["worst_ms"] == r["pgr_n12_ms"] for row in n12
            )
        else:
            notes.setdefault("pgr_n12_ms", "not measured: no 12-contact grasp in this run (--quick stops at 10)")
        agree, maxdiff, count = exact_summary(scaling)
        r["pgr_exact_small_n_agree"], r["pgr_exact_small_n_max_rel_diff"] = agree, maxdiff
        r["pgr_exact_small_n_checked"] = count
    else:
        r["pgr_exact_small_n_agree"] = r["pgr_exact_small_n_max_rel_diff"] = None
        r["pgr_exact_small_n_checked"] = 0
        notes.setdefault("pgr_scaling", "not measured")
        notes.setdefault("pgr_n12_ms", "not measured")
    if r["pgr_n12_is_lower_bound"]:
        notes["pgr_n12_ms"] = "a 12-contact PGR call overran the cap and was stopped: the figure is a lower bound"
    notes.setdefault(
        "pgr_n12_ms_definition", "worst per-grasp median PGR time over every 12-contact random grasp (all q, seeds)"
    )
    rt = realtime or {}
    r["realtime"] = realtime
    r["realtime_factor"] = rt.get("realtime_factor")
    r["peak_rss_mb"] = rt.get("peak_rss_mb")
    r["realtime_sim_duration_s"] = rt.get("sim_duration_s")
    r["realtime_wall_s"] = rt.get("loop_wall_s")
    if realtime is None:
        notes.setdefault("realtime_factor", "not measured")
    elif "error" in realtime:
        notes["realtime_factor"] = f"scenario run failed: {realtime['error']}"
    elif cfg.realtime_duration is not None:
        notes["realtime_factor"] = f"--quick: {cfg.realtime_duration:g} s simulated instead of the scenario's duration"
    notes.setdefault("peak_rss_mb", "ru_maxrss of the scenario's own subprocess [MiB]")
    r["timings"] = timings
    r["targets"] = evaluate_targets(r)
    r["targets_missed"] = [k for k, v in r["targets"].items() if v["measured"] and not v["met"]]
    r["targets_not_measured"] = [k for k, v in r["targets"].items() if not v["measured"]]
    r["notes"] = notes
    r["config"] = {k: v for k, v in asdict(cfg).items() if k != "scaling_repeat"} | {
        "scaling_repeat": {str(k): v for k, v in cfg.scaling_repeat.items()},
        "call_timeout_s": CALL_TIMEOUT_S[cfg.quick],
        "grasp_budget_s": GRASP_BUDGET_S[cfg.quick],
    }
    r["machine"] = machine_info() | {"load_average_start": load_start}
    r["git"] = git_info()
    if git_start is not None:
        r["git"]["at_start"] = git_start
        changed = _changed_paths(git_start, r["git"])
        r["git"]["changed_during_run"] = changed
        if changed:
            notes["git"] = (
                f"benchmarked code changed during the run ({', '.join(changed)}): the in-process figures use "
                "the code imported at the start, the real-time subprocess the code of its own start"
            )
    r["bench_wall_s"] = wall_s
    missing = [k for k in REQUIRED_KEYS if k not in r]
    if missing:  # a programming error in this script
        raise AssertionError(f"report lacks keys {missing}")
    return _clean(r)


def write_json(report: dict[str, Any], path: str) -> None:
    """Write the report to ``path`` (``-``: stdout)."""
    text = json.dumps(_clean(report), indent=1, allow_nan=False)
    if path == "-":
        sys.stdout.write(text + "\n")
    else:
        Path(path).write_text(text + "\n")


# ------------------------------------------------------------------------------ table
def _num(v: Any, spec: str = ".1f") -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if isinstance(v, float) and (abs(v) >= 1e6 or (v != 0 and abs(v) < 1e-3)):
        return format(v, ".3g")
    return format(v, spec)


def format_table(r: dict[str, Any]) -> str:
    """The readable report: headline figures with targets, scaling table, machine."""
    tg = r["targets"]
    lines = [f"scripts/bench.py ({r['mode']} run)", ""]
    head = f"{'figure':<28}{'value':>14}{'(min)':>12}  {'unit':<5}{'target':>12}  met"
    lines += [head, "-" * len(head)]

    def row(key: str, unit: str, spec: str = ".1f", value: Any = None) -> None:
        v = r.get(key) if value is None else value
        target, mark = "", ""
        if key in tg:
            t = tg[key]
            target = f"{'≤' if t['comparison'] == '<=' else '≥'} {t['limit']:g}"
            mark = "✓" if t["met"] else ("✗" if t["measured"] else "–")
        shown = _num(v, spec)
        if key == "pgr_n12_ms" and r.get("pgr_n12_is_lower_bound") and v is not None:
            shown = "> " + shown
        t_min = r["timings"].get(key, {}).get("min_us")
        lo = "" if t_min is None else _num(t_min, spec)
        lines.append(f"{key:<28}{shown:>14}{lo:>12}  {unit:<5}{target:>12}  {mark}")

    for label in ("talon", "paper"):
        for short in ("cr", "pcr", "pgr", "analyze"):
            row(f"{short}_{label}_us", "µs")
    row("naive_pgr_talon_us", "µs", ".0f")
    row("pgr_speedup_vs_naive", "x")
    row("pgr_naive_agree", "")
    row("pgr_naive_rel_diff", "", ".2e")
    row("pgr_n12_ms", "ms")
    row("pgr_exact_small_n_agree", "")
    row("realtime_factor", "x", ".2f")
    row("realtime_sim_duration_s", "s", ".2f")
    row("realtime_wall_s", "s", ".2f")
    row("peak_rss_mb", "MiB")
    g = r.get("talon_grasp") or {}
    if g:
        lines += [
            "",
            f"talon grasp ({g['source']}): {g['n_contacts']} contacts, {g['n_joints']} joint(s), {g['joints']} joints; "
            f"CR {_num(g['cr'], '.4g')}, PCR {_num(g['pcr'], '.4g')}, PGR {_num(g['pgr'], '.4g')}; "
            f"PGR checked {g['states_checked']} / solved {g['states_solved']} of {g['states_total']} states",
        ]
    sc = r.get("pgr_scaling")
    if sc:
        lines += [
            "",
            "pgr_scaling (seeded random grasps; per (n, q): median and worst of the per-grasp medians)",
            f"{'n':>3}{'q':>3}{'states':>9}{'median ms':>12}{'worst ms':>12}{'checked':>10}{'solved':>9}"
            f"{'grasps':>8}{'reps':>6}  exact",
        ]
        for x in sc["rows"]:
            ex = [gr["exact_agree"] for gr in x["grasps"] if "exact_agree" in gr]
            exact = "" if not ex else ("✓" if all(ex) else "✗") + f" ({len(ex)})"
            errors = [gr for gr in x["grasps"] if gr.get("error")]
            worst = _num(x["worst_ms"], ".2f")
            if x["worst_is_lower_bound"]:
                worst = "> " + worst
            lines.append(
                f"{x['n']:>3}{x['q']:>3}{x['states_total']:>9}{_num(x['median_ms'], '.2f'):>12}{worst:>12}"
                f"{_num(x['states_checked_median'], '.0f'):>10}{_num(x['states_solved_median'], '.0f'):>9}"
                f"{x['measured']:>6}/{len(x['grasps'])}{_reps(x):>6}  {exact}"
                + (f"  errors: {len(errors)}" if errors else "")
            )
        for x in sc["rows"]:
            for gr in x["grasps"]:
                if gr.get("error"):
                    lines.append(f"  n={x['n']} q={x['q']} seed {gr['seed']}: {gr['error']}")
        lines.append("reps: timed calls per grasp after one warm-up call; *: one call over the budget, timed cold")
    missed = r["targets_missed"]
    lines += ["", "targets missed: " + (", ".join(missed) if missed else "none")]
    if r["targets_not_measured"]:
        lines.append("targets not measured: " + ", ".join(r["targets_not_measured"]))
    for k, v in r["notes"].items():
        lines.append(f"note {k}: {v}")
    m, gi = r["machine"], r["git"]
    lines += [
        "",
        f"machine: Python {m['python']}, numpy {m['numpy']}, {m['platform']}, {m['cpu_count']} CPUs "
        f"({m['cpu_model']}), OPENBLAS_CORETYPE={m['OPENBLAS_CORETYPE']}",
        f"load average (1, 5, 15 min): at start {_load(m.get('load_average_start'))}, "
        f"at end {_load(m.get('load_average'))}",
        f"git: {gi['commit']}" + (f" (+ uncommitted changes in {', '.join(gi['modified'])})" if gi["dirty"] else ""),
        f"benchmark wall time: {_num(r['bench_wall_s'], '.1f')} s",
    ]
    return "\n".join(lines)


def _reps(row: dict[str, Any]) -> str:
    """Fewest timed repetitions of a scaling row's grasps; ``*``: a single cold call (no warm-up)."""
    timed = [g for g in row["grasps"] if g.get("median_ms") is not None]
    if not timed:
        return "—"
    return f"{min(g['repeat'] for g in timed)}" + ("*" if any(not g["warm"] for g in timed) else "")


def _load(la: list[float] | None) -> str:
    return "—" if not la else " ".join(f"{x:.2f}" for x in la)


# ------------------------------------------------------------------------------ main
def profile(measure: str, calls: int) -> str:
    """cProfile of ``calls`` calls of one measure on the talon grasp: top functions by own time."""
    import io

    import robustness as rb

    snap, source, _ = talon_snapshot()
    fn = getattr(rb, MEASURE_FUNCS[measure])
    for _ in range(3):
        fn(snap)
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(calls):
        fn(snap)
    prof.disable()
    buf = io.StringIO()
    buf.write(f"{calls} calls of {MEASURE_FUNCS[measure]} on the talon grasp ({source})\n")
    st = pstats.Stats(prof, stream=buf)
    st.sort_stats("tottime").print_stats(25)
    st.sort_stats("cumulative").print_stats(25)
    return buf.getvalue()


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="scripts/bench.py",
        description="Benchmark CR/PCR/PGR on the talon grasp, the exhaustive baseline, PGR scaling on random "
        "grasps and the real-time factor of the paper's scenario; print a table, optionally write JSON.",
    )
    p.add_argument("--json", metavar="PATH", help="write the JSON report to PATH ('-': stdout, table to stderr)")
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"< 1 min: fewer repetitions, one seed, scaling up to 10 contacts, {QUICK_DURATION:g} s of the scenario",
    )
    p.add_argument(
        "--profile",
        choices=tuple(MEASURE_FUNCS),
        help="print a cProfile of one measure on the talon grasp and exit (no benchmark)",
    )
    p.add_argument("--profile-calls", type=_positive_int, default=200, metavar="N", help="calls profiled (200)")
    # Internal: the real-time measurement's own subprocess.
    p.add_argument("--realtime-child", metavar="OUT", help=argparse.SUPPRESS)
    p.add_argument("--realtime-rrd", help=argparse.SUPPRESS)
    p.add_argument("--realtime-duration", type=float, help=argparse.SUPPRESS)
    p.add_argument("--realtime-progress", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.json is not None and args.json != "-":
        parent = Path(args.json).resolve().parent
        if not parent.is_dir():
            p.error(f"--json: directory {str(parent)!r} does not exist")
    return args


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {v}")
    return v


def run(cfg: Config) -> dict[str, Any]:
    """Every measurement of the benchmark, then the report."""
    import robustness as rb

    t_start = time.perf_counter()
    load_start = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    git_start = git_info()
    snap, source, note = talon_snapshot()
    notes = {} if note is None else {"talon_grasp": note}
    progress(f"talon grasp: {source}, {snap.n_contacts} contacts")
    talon_grasp = _grasp_info(snap, source, note)
    talon = time_measures(snap, cfg, "talon")
    paper_snap = rb.load_snapshot(rb.paper_grasp_path())
    paper_grasp = _grasp_info(paper_snap, "paper reconstruction", None)
    paper = time_measures(paper_snap, cfg, "paper")
    naive = time_naive(snap, cfg)
    scaling = bench_scaling(cfg)
    realtime = bench_realtime(cfg)
    return build_report(
        cfg,
        talon=talon,
        talon_grasp=talon_grasp,
        paper=paper,
        paper_grasp=paper_grasp,
        naive=naive,
        scaling=scaling,
        realtime=realtime,
        wall_s=time.perf_counter() - t_start,
        notes=notes,
        load_start=load_start,
        git_start=git_start,
    )


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from robustness.runtime import single_threaded_blas

    single_threaded_blas()  # as the talon command and scenario runs do (see robustness/runtime.py)
    if args.realtime_child is not None:
        realtime_child(args.realtime_child, args.realtime_rrd, args.realtime_duration, args.realtime_progress)
        return 0
    if args.profile is not None:
        print(profile(args.profile, args.profile_calls))
        return 0
    report = run(Config.make(args.quick))
    table = format_table(report)
    print(table, file=sys.stderr if args.json == "-" else sys.stdout)
    if args.json is not None:
        write_json(report, args.json)
        if args.json != "-":
            progress(f"wrote {args.json}")
    if report["targets_missed"]:
        progress("targets missed: " + ", ".join(report["targets_missed"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
