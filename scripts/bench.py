#!/usr/bin/env python3
"""Benchmark of the robustness engine and of the online talon run, in physics steps (issues 5, 11).

Every cost is also reported in **physics steps**: over the wall time of one ``mujoco.mj_step`` of
the settled talon scene with MuJoCo's soft contacts (:data:`MJSTEP_SCENE`), timed beside it. Ratios
measured in one process travel between machines better than microseconds; the targets are checked
on the ``*_steps`` keys (and on the speed-up, the factored fraction and the memory growth), the
microseconds stay as information. "Beside" matters: on a shared 2-core machine the speed of both
drifts twofold within seconds (``mj_step`` 12.5 µs in one process, 23-27 µs in the next, the same
in every MjData of a process), so each timed sample of a figure is paired with one sample of the
unit timed just before it and the figure in steps is the median of those ratios (``steps_paired``
lists them; the scenario's and the random grasps' subprocesses time the unit themselves).
``mj_step_us``, the run's median of the unit, divides the figures that are not paired.

Measures in one run, with warm-up and medians over many repetitions:

* ``mj_step_us``: the unit (see above), sampled at the start and at the end of the run;

* ``cr_talon_us``, ``pcr_talon_us``, ``pgr_talon_us``, ``analyze_talon_us``: one call of
  ``rb.contact_robustness(snap)`` etc. on the settled simulator's talon grasp
  (``TalonSim().settle(...)`` then ``.snapshot()``), preparation (G, K, G_K^R, E) included;
  the same on the reconstructed paper grasp (``*_paper_us``);
* ``naive_pgr_talon_us``: the same PGR by solving all ``3^n`` states one by one with the conic
  solver (``method="exhaustive"``, the GraspIt!-style baseline), the speed-up and the agreement;
* ``pgr_scaling``: PGR time and states solved on seeded random grasps of 4..12 contacts with
  1..3 controllable joints, plus a pruned == exhaustive check on the small ones;
* ``realtime_factor``, ``peak_rss_mb``, ``monitor_step_us``, ``recorder_step_us``:
  ``paper-disturbances`` with CR, PCR and PGR at every 1 ms step and a Rerun recording, in a
  subprocess of its own (wall time per step, and the part of it spent in the recorder's methods;
  ``recorder_close_step_us``: its close, the last flush, per step);
* ``rss_growth_mb_per_sim_min`` (full run only): ``hold`` for 10 simulated minutes with the measures
  every 10 ms, in a subprocess; the slope of its resident set size over simulated time after the
  first simulated minute;
* ``pgr_n12_factored_fraction``: the largest fraction of the ``3^12`` states whose ``G K G^T`` the
  search factored, over the 12-contact random grasps (``PGRResult.states_factored``).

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

MJSTEP_SCENE = REPO / "models" / "talon_scene.xml"
"""The scene whose ``mj_step`` is the unit of every ``*_steps`` figure: today's talon scene with
MuJoCo's soft contacts (``models/talon_scene.xml`` at commit e7741d6). When the default scene
changes, this must keep pointing at that soft-contact scene (the ``soft`` model), so that the unit
stays the same; its SHA-256 is in the report (``mj_step.scene_sha256``)."""

MJSTEP_KEYFRAME = "grasp"
"""Keyframe the unit's scene starts from (the grasp pose and its grip set-point)."""

MJSTEP_PER_SAMPLE = 200
"""``mj_step`` calls per timing sample of the unit [-]."""

RSS_SCENARIO = "hold"
"""Scenario of the memory measurement (issue 9)."""
RSS_DURATION = 600.0
"""Simulated duration of the memory measurement [s]."""
RSS_ANALYSIS_PERIOD = 0.01
"""Time between two analyses in the memory measurement [s]."""
RSS_WARMUP = 60.0
"""The memory growth is taken after this much simulated time [s]."""
RSS_SAMPLE_EVERY = 1.0
"""Simulated time between two samples of the resident set size [s]."""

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
    Target("pcr_talon_steps", 0.5, True, "steps"),
    Target("pgr_talon_steps", 5.0, True, "steps"),
    Target("monitor_step_steps", 10.0, True, "steps"),
    Target("recorder_step_steps", 1.0, True, "steps"),
    Target("pgr_n12_steps", 5000.0, True, "steps"),
    Target("pgr_n12_factored_fraction", 0.05, True, "-"),
    Target("pgr_speedup_vs_naive", 1000.0, False, "x"),
    Target("rss_growth_mb_per_sim_min", 1.0, True, "MiB/min"),
)
"""The targets of issue 11 (and the memory target of issue 9), on ratios measured in one run."""

STEP_FIGURES = {
    "cr_talon_steps": "cr_talon_us",
    "pcr_talon_steps": "pcr_talon_us",
    "pgr_talon_steps": "pgr_talon_us",
    "analyze_talon_steps": "analyze_talon_us",
    "naive_pgr_talon_steps": "naive_pgr_talon_us",
    "pgr_n12_steps": "pgr_n12_us",
    "monitor_step_steps": "monitor_step_us",
    "recorder_step_steps": "recorder_step_us",
    "recorder_close_step_steps": "recorder_close_step_us",
}
"""Figure in physics steps -> the figure in microseconds it is ``/ mj_step_us`` of."""

REQUIRED_KEYS = (
    "mode",
    "mj_step_us",
    "mj_step",
    *STEP_FIGURES,
    "pgr_n12_us",
    "pgr_n12_factored_fraction",
    "monitor_step_us",
    "recorder_step_us",
    "rss_growth_mb_per_sim_min",
    "rss",
    "steps_of_minima",
    "steps_paired",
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
    mj_step_samples: int = 51  # timing samples of mj_step (each MJSTEP_PER_SAMPLE calls), at start and at end
    rss_duration: float | None = None  # simulated time of the memory run; None: not measured
    rss_warmup: float = RSS_WARMUP
    rss_sample_every: float = RSS_SAMPLE_EVERY

    @classmethod
    def make(cls, quick: bool) -> Config:
        if quick:
            return cls(True, 11, 2, 1, 1, (4, 6, 8, 10), {4: 5, 6: 5, 8: 3, 10: 3}, (4, 6), QUICK_DURATION, 21)
        return cls(
            False,
            51,
            3,
            3,
            3,
            SCALING_CONTACTS,
            {4: 9, 6: 9, 8: 7, 10: 5, 12: 3},
            EXACT_CHECK_CONTACTS,
            None,
            51,
            RSS_DURATION,
        )


# ------------------------------------------------------------------------------ timing
@dataclass(frozen=True)
class Timing:
    """Per-call wall times of a function [µs]: median, min and max over ``repeat`` samples; with
    a clock, each sample's ratio to the ``mj_step`` sample timed just before it, in physics steps."""

    median_us: float
    min_us: float
    max_us: float
    repeat: int
    number: int  # calls per sample
    steps: float | None = None  # median of the per-sample ratios [physics steps]
    unit_us: float | None = None  # median of the paired mj_step samples [µs]
    samples_us: tuple[float, ...] = ()
    unit_samples_us: tuple[float, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def timeit(
    fn: Callable[[], Any],
    *,
    repeat: int,
    warmup: int = 1,
    min_sample_ns: int = MIN_SAMPLE_NS,
    clock: MjStepClock | None = None,
) -> Timing:
    """Time ``fn()`` like :mod:`timeit`: ``warmup`` calls, then ``repeat`` samples, each of
    ``number`` calls (chosen so that a sample lasts ``min_sample_ns``); per-call statistics.

    With a ``clock``, one sample of the unit is timed just before each sample of ``fn``, and the
    figure in physics steps is the median of the per-sample ratios: the speed of this machine
    drifts (twofold within seconds, see the module docstring), so a unit timed minutes apart
    from the figure would divide it by a speed it did not run at."""
    if repeat < 1:
        raise ValueError(f"repeat must be >= 1, got {repeat}")
    for _ in range(warmup):
        fn()
    t0 = time.perf_counter_ns()
    fn()
    once = max(time.perf_counter_ns() - t0, 1)
    number = max(1, min(MAX_NUMBER, math.ceil(min_sample_ns / once))) if once < min_sample_ns else 1
    samples, units = [], []
    for _ in range(repeat):
        if clock is not None:
            units += clock.sample(1)
        t0 = time.perf_counter_ns()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter_ns() - t0) / number / 1e3)
    paired = clock is not None
    return Timing(
        statistics.median(samples),
        min(samples),
        max(samples),
        repeat,
        number,
        statistics.median(t / u for t, u in zip(samples, units, strict=True)) if paired else None,
        statistics.median(units) if paired else None,
        tuple(samples),
        tuple(units),
    )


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


class MjStepClock:
    """``mujoco.mj_step`` of the unit's scene (:data:`MJSTEP_SCENE`), settled, ready to be timed.

    The scene is loaded with MuJoCo directly (not through :class:`talon.sim.TalonSim`, whose step
    also reads sensors), put in its ``grasp`` keyframe and stepped for ``TALON_SETTLE`` so that
    the block rests in the claw; :meth:`sample` then times blocks of plain ``mj_step`` calls.
    """

    def __init__(self, scene: Path = MJSTEP_SCENE) -> None:
        import hashlib

        import mujoco

        self._mj = mujoco
        self.scene = Path(scene)
        self.model = mujoco.MjModel.from_xml_path(str(self.scene))
        self.data = mujoco.MjData(self.model)
        key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, MJSTEP_KEYFRAME)
        if key >= 0:
            mujoco.mj_resetDataKeyframe(self.model, self.data, key)
        for _ in range(int(round(TALON_SETTLE / self.model.opt.timestep))):
            mujoco.mj_step(self.model, self.data)
        self.sha256 = hashlib.sha256(self.scene.read_bytes()).hexdigest()
        self.samples: list[float] = []  # per-call times [µs]

    def sample(self, count: int, per_sample: int = MJSTEP_PER_SAMPLE) -> list[float]:
        """``count`` samples of ``per_sample`` calls each; per-call times [µs] (also kept)."""
        mj_step, m, d = self._mj.mj_step, self.model, self.data
        out = []
        for _ in range(count):
            t0 = time.perf_counter_ns()
            for _ in range(per_sample):
                mj_step(m, d)
            out.append((time.perf_counter_ns() - t0) / per_sample / 1e3)
        self.samples += out
        return out

    def summary(self, start: list[float], end: list[float]) -> dict[str, Any]:
        """The unit's figures: the pooled median and the medians of the two batches [µs]."""
        pooled = start + end
        return {
            "median_us": statistics.median(pooled),
            "min_us": min(pooled),
            "max_us": max(pooled),
            "median_start_us": statistics.median(start),
            "median_end_us": statistics.median(end) if end else None,
            "samples": len(pooled),
            "steps_per_sample": MJSTEP_PER_SAMPLE,
            "scene": str(self.scene.relative_to(REPO) if self.scene.is_relative_to(REPO) else self.scene),
            "scene_sha256": self.sha256,
            "timestep_s": float(self.model.opt.timestep),
            "contacts_at_end": int(self.data.ncon),
        }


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


def time_measures(snap: Any, cfg: Config, label: str, clock: MjStepClock | None = None) -> dict[str, Timing]:
    """Median per-call time of CR, PCR, PGR and analyze on one snapshot (preparation included),
    each sample paired with one of ``mj_step`` when a clock is given (see :func:`timeit`)."""
    import robustness as rb

    out = {}
    for short, name in MEASURE_FUNCS.items():
        fn = getattr(rb, name)
        progress(f"{short}_{label}: {cfg.repeat} samples")
        out[short] = timeit(lambda fn=fn: fn(snap), repeat=cfg.repeat, warmup=cfg.warmup, clock=clock)
    return out


def time_naive(snap: Any, cfg: Config, clock: MjStepClock | None = None) -> tuple[Timing, float | None, float | None]:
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
        clock=clock,
    )
    return t, naive, ours


# ------------------------------------------------------------------------------ scaling
CALL_TIMEOUT_S = {False: 15.0, True: 2.0}
"""Longest a single random-grasp PGR call may take before it is stopped (full, quick) [s]."""

GRASP_BUDGET_S = {False: 4.0, True: 1.0}
"""Timed repetitions of one random grasp are cut down to fit this (full, quick) [s]."""

EXHAUSTIVE_TIMEOUT_S = 60.0
"""Longest the exhaustive check of one small random grasp may take [s]."""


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
                g.update(measure_random_grasp(snap, cfg.scaling_repeat.get(n, 3), cfg.quick, exact, clock))
                if g.get("timed_out") and g.get("median_ms") is None:
                    skip_rest = f"not measured: seed {used} of this (n, q) overran the {cap:g} s cap"
                    overran.setdefault(q, n)
                grasps.append(g)
            rows.append(_scaling_row(n, q, grasps))
    return {"rows": rows}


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


# ------------------------------------------------------------------------------ real time
RECORDER_CLASS = "Recorder"
"""Class of :mod:`talon.outputs.recorder` whose methods make up the recording's share of a step."""

RECORDER_NOT_PER_STEP = ("__init__", "close", "__exit__")
"""Its methods that run before or after the loop (not part of a step's wall time)."""


class MethodClock:
    """Wall time spent in the methods of one class (outermost calls only, so a method that
    calls another is not counted twice), installed by replacing the class's functions."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.calls = 0
        self.methods: list[str] = []
        self._depth = 0

    def install(self, cls: type, skip: tuple[str, ...] = ("__init__",)) -> None:
        """Time every function of ``cls`` except the dunders; the methods in ``skip`` are not
        timed, and neither is what they call (the constructor's own set-up calls, say)."""
        import functools
        import inspect

        for name, fn in list(vars(cls).items()):
            if not inspect.isfunction(fn) or (name.startswith("__") and name not in skip):
                continue
            counted = name not in skip

            @functools.wraps(fn)
            def timed(*args, _fn=fn, _counted=counted, **kwargs):
                if self._depth:
                    return _fn(*args, **kwargs)
                self._depth += 1
                t0 = time.perf_counter()
                try:
                    return _fn(*args, **kwargs)
                finally:
                    if _counted:
                        self.seconds += time.perf_counter() - t0
                        self.calls += 1
                    self._depth -= 1

            setattr(cls, name, timed)
            if counted:
                self.methods.append(name)


class LoopUnit:
    """The unit timed inside a loop: installed on a class's per-step method, after every
    ``every``-th call it times one sample of ``calls`` mj_step calls on its own clock, and pairs
    it with the wall time per call of the chunk of calls since the previous sample (which does
    not count the samples themselves, kept apart in ``injected_s``)."""

    def __init__(self, clock: MjStepClock, every: int, calls: int) -> None:
        self.clock, self.every, self.calls = clock, every, calls
        self.chunks: list[tuple[float, float]] = []  # (wall per call of the chunk, unit) [µs]
        self.injected_s = 0.0
        self._count = 0
        self._since: float | None = None

    def install(self, cls: type, name: str) -> None:
        fn = getattr(cls, name)

        def counted(*args, _fn=fn, **kwargs):
            out = _fn(*args, **kwargs)
            self.tick()
            return out

        setattr(cls, name, counted)

    def tick(self) -> None:
        self._count += 1
        if self._count % self.every:
            return
        now = time.perf_counter()
        unit = self.clock.sample(1, per_sample=self.calls)[0]
        after = time.perf_counter()
        self.injected_s += after - now
        if self._since is not None:
            self.chunks.append((1e6 * (now - self._since) / self.every, unit))
        self._since = after

    @property
    def steps(self) -> float | None:
        """Median over the chunks of their wall time per call over their unit [physics steps]."""
        return statistics.median(w / u for w, u in self.chunks) if len(self.chunks) >= REALTIME_MIN_CHUNKS else None


def realtime_child(out_path: str, rrd_path: str, duration: float | None, show_progress: bool) -> None:
    """Runs in a subprocess of its own: the scenario, its wall time, the recorder's share and
    the process's peak RSS."""
    import talon.outputs.recorder as recording
    from scenarios import get_scenario
    from talon.runner import run_scenario

    clock = MethodClock()
    closing = [0.0]  # time in the recorder's close [s]: the last flush, which a run within one batch only has
    recorder_cls = getattr(recording, RECORDER_CLASS, None)
    if recorder_cls is not None:  # the share of the loop: construction and closing come before and after it
        clock.install(recorder_cls, skip=RECORDER_NOT_PER_STEP)
        close = getattr(recorder_cls, "close", None)
        if close is not None:

            def timed_close(*args, **kwargs):
                t = time.perf_counter()
                try:
                    return close(*args, **kwargs)
                finally:
                    closing[0] += time.perf_counter() - t

            recorder_cls.close = timed_close
    import talon.runner

    unit_clock = MjStepClock()  # the unit, timed in this process before, during and after the run
    in_loop = LoopUnit(unit_clock, REALTIME_UNIT_EVERY, REALTIME_UNIT_CALLS)
    in_loop.install(talon.runner._Loop, "step")
    rss_before = _max_rss_mb()
    unit_before = unit_clock.sample(REALTIME_UNIT_SAMPLES)
    t0 = time.perf_counter()
    s = run_scenario(get_scenario(SCENARIO), rrd_path=rrd_path, duration=duration, progress=show_progress)
    call_wall = time.perf_counter() - t0 - in_loop.injected_s
    unit_after = unit_clock.sample(REALTIME_UNIT_SAMPLES)
    loop_wall = s.wall_time - in_loop.injected_s  # without the unit's samples inside the loop
    out = {
        "mj_step_us": statistics.median(unit_before + unit_after),
        "mj_step_samples_us": unit_before + unit_after,
        "in_loop_chunks": in_loop.chunks,
        "in_loop_unit_s": in_loop.injected_s,
        "monitor_step_steps": in_loop.steps,
        "scenario": s.scenario,
        "sim_duration_s": s.sim_duration,
        "steps": s.steps,
        "analysed_steps": s.analysed,
        "loop_wall_s": loop_wall,
        "realtime_factor": s.sim_duration / loop_wall if loop_wall > 0 else None,
        "call_wall_s": call_wall,
        "realtime_factor_incl_setup": s.sim_duration / call_wall,
        "step_cost_us": 1e6 * loop_wall / s.steps if s.steps else None,
        "analysis_cost_us": 1e6 * s.analysis_cost,
        "recorder_wall_s": clock.seconds if recorder_cls is not None else None,
        "recorder_calls": clock.calls,
        "recorder_methods": clock.methods,
        "recorder_step_us": 1e6 * clock.seconds / s.steps if recorder_cls is not None and s.steps else None,
        "recorder_close_s": closing[0] if recorder_cls is not None else None,
        "recorder_close_step_us": 1e6 * closing[0] / s.steps if recorder_cls is not None and s.steps else None,
        "peak_rss_mb": _max_rss_mb(),
        "rss_before_run_mb": rss_before,
        "rrd_bytes": Path(rrd_path).stat().st_size if Path(rrd_path).exists() else None,
        "final": {m: ms.final for m, ms in s.measures.items()},
        "minimum": {m: ms.minimum for m, ms in s.measures.items()},
        "stopped_early": s.stopped_early,
    }
    Path(out_path).write_text(json.dumps(_clean(out)))


def _rss_mb() -> float | None:
    """Current resident set size of this process [MiB] (Linux ``/proc``; ``None`` elsewhere)."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return pages * os.sysconf("SC_PAGE_SIZE") / (1024.0 * 1024.0)


def rss_child(out_path: str, duration: float, sample_every: float) -> None:
    """Runs in a subprocess of its own: ``hold`` with the measures every ``RSS_ANALYSIS_PERIOD``,
    the resident set size sampled every ``sample_every`` of simulated time.

    The samples are taken in :meth:`talon.sim.TalonSim.step` (wrapped for this process only),
    so they follow simulated time whatever the run loop does around the step.
    """
    import talon.sim as sim_module
    from scenarios import get_scenario
    from talon.runner import run_scenario

    samples: list[tuple[float, float]] = []
    step = sim_module.TalonSim.step
    next_t = [0.0]

    def sampling_step(self, n: int = 1) -> None:
        step(self, n)
        t = self.time
        if t >= next_t[0]:
            rss = _rss_mb()
            if rss is not None:
                samples.append((t, rss))
            next_t[0] = t + sample_every

    sim_module.TalonSim.step = sampling_step
    t0 = time.perf_counter()
    s = run_scenario(
        get_scenario(RSS_SCENARIO),
        rrd_path=str(Path(out_path).with_suffix(".rrd")),
        duration=duration,
        analysis_period=RSS_ANALYSIS_PERIOD,
        progress=False,
    )
    out = {
        "scenario": s.scenario,
        "sim_duration_s": s.sim_duration,
        "analysed_steps": s.analysed,
        "loop_wall_s": s.wall_time,
        "call_wall_s": time.perf_counter() - t0,
        "samples": samples,
        "peak_rss_mb": _max_rss_mb(),
    }
    Path(out_path).write_text(json.dumps(_clean(out)))


def rss_growth(samples: list[tuple[float, float]], warmup: float) -> dict[str, Any]:
    """Growth of the RSS after ``warmup`` of simulated time [MiB per simulated minute]: the
    least-squares slope over the samples with ``t >= warmup``, and the end-to-end difference."""
    late = [(t, r) for t, r in samples if t >= warmup]
    if len(late) < 2 or late[-1][0] <= late[0][0]:
        return {"growth_mb_per_sim_min": None, "note": f"fewer than two RSS samples after {warmup:g} s simulated"}
    t = np.array([x[0] for x in late])
    r = np.array([x[1] for x in late])
    slope = float(np.polyfit(t, r, 1)[0])  # [MiB / s]
    return {
        "growth_mb_per_sim_min": 60.0 * slope,
        "end_to_end_mb_per_sim_min": 60.0 * (r[-1] - r[0]) / (t[-1] - t[0]),
        "rss_at_warmup_mb": float(r[0]),
        "rss_at_end_mb": float(r[-1]),
        "samples_used": len(late),
    }


RSS_TIMEOUT_S = 3600.0
"""The memory subprocess is stopped after this long [s]."""


def bench_rss(cfg: Config) -> dict[str, Any] | None:
    """The memory run in a subprocess (``None`` when ``cfg.rss_duration`` is ``None``)."""
    if cfg.rss_duration is None:
        return None
    with tempfile.TemporaryDirectory(prefix="bench_rss_") as tmp:
        out = Path(tmp) / "rss.json"
        cmd = [
            sys.executable,
            str(Path(__file__).resolve()),
            "--rss-child",
            str(out),
            "--rss-duration",
            repr(cfg.rss_duration),
            "--rss-sample-every",
            repr(cfg.rss_sample_every),
        ]
        progress(
            f"rss: {RSS_SCENARIO}, {cfg.rss_duration:g} s simulated, measures every {RSS_ANALYSIS_PERIOD:g} s "
            "(subprocess; several minutes)"
        )
        try:
            proc = subprocess.run(cmd, cwd=REPO, stdout=subprocess.PIPE, timeout=RSS_TIMEOUT_S, check=False)
        except subprocess.TimeoutExpired:
            return {"error": f"timed out after {RSS_TIMEOUT_S:g} s"}
        if proc.returncode != 0 or not out.exists():
            return {"error": f"memory subprocess exited with status {proc.returncode}"}
        res = json.loads(out.read_text())
    res["warmup_s"] = cfg.rss_warmup
    res["analysis_period_s"] = RSS_ANALYSIS_PERIOD
    res.update(rss_growth([tuple(x) for x in res["samples"]], cfg.rss_warmup))
    return res


def _max_rss_mb() -> float:
    """Peak resident set size of this process [MiB] (ru_maxrss is KiB on Linux, bytes on macOS)."""
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / (1024.0 * 1024.0) if sys.platform == "darwin" else rss / 1024.0


REALTIME_TIMEOUT_S = 3600.0
"""The real-time subprocess is stopped after this long (something is badly wrong) [s]."""

REALTIME_UNIT_SAMPLES = 15
"""Samples of the unit the real-time subprocess times just before and just after its run [-]."""

REALTIME_UNIT_EVERY, REALTIME_UNIT_CALLS = 100, 50
"""Inside the scenario's loop, one sample of the unit (this many mj_step calls) after every this
many steps, paired with those steps: about 1 % of the loop's time, taken out of its figures [-]."""

REALTIME_MIN_CHUNKS = 5
"""Fewest paired chunks for ``monitor_step_steps`` from inside the loop; a shorter run divides by
the unit timed before and after it [-]."""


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


def git_info(repo: Path = REPO) -> dict[str, Any]:
    """Commit of the tree, and the files under :data:`BENCHMARKED_PATHS` that differ from it (others
    edit concurrently); changes elsewhere (docs, tests) are not listed."""

    def git(*args: str) -> str | None:
        try:
            p = subprocess.run(["git", *args], cwd=repo, capture_output=True, text=True, timeout=10, check=False)
        except (OSError, subprocess.TimeoutExpired):
            return None
        return p.stdout.rstrip("\n") if p.returncode == 0 else None  # keep the leading status column

    status = git("status", "--porcelain", "--untracked-files=all", "--", *BENCHMARKED_PATHS)
    modified = [line[3:] for line in status.splitlines()] if status else []
    return {
        "commit": git("rev-parse", "HEAD"),
        "subject": git("log", "-1", "--format=%s"),
        "dirty": bool(modified) if status is not None else None,
        "modified": modified,
    }


def _changed_paths(start: dict[str, Any], end: dict[str, Any], repo: Path = REPO) -> list[str]:
    """Benchmarked paths (robustness/, talon/, scenarios/) that differ between two :func:`git_info`."""
    changed = set(start["modified"]) ^ set(end["modified"])
    if start["commit"] and end["commit"] and start["commit"] != end["commit"]:
        try:
            p = subprocess.run(
                ["git", "diff", "--name-only", start["commit"], end["commit"], "--", *BENCHMARKED_PATHS],
                cwd=repo,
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


N12_TIME_KEYS = ("pgr_n12_ms", "pgr_n12_us", "pgr_n12_steps")
"""Figures that are only a lower bound when a 12-contact call overran its cap."""


def evaluate_targets(report: dict[str, Any]) -> dict[str, Any]:
    """Each target figure, its limit and whether it is met (``met`` false when not measured)."""
    out = {}
    for t in TARGETS:
        v = report.get(t.key)
        measured = v is not None
        if t.key in N12_TIME_KEYS and report.get("pgr_n12_is_lower_bound"):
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
    mj_step: dict[str, Any] | None = None,
    rss: dict[str, Any] | None = None,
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
        r["pgr_speedup_vs_naive_us"] = t.median_us / pgr if pgr else None
        pgr_steps = (timings.get("pgr_talon_us") or {}).get("steps")
        paired = t.steps is not None and pgr_steps  # both over the unit timed beside them
        r["pgr_speedup_vs_naive"] = t.steps / pgr_steps if paired else r["pgr_speedup_vs_naive_us"]
        if paired:
            notes.setdefault(
                "pgr_speedup_vs_naive",
                "naive_pgr_talon_steps / pgr_talon_steps, each over the unit timed beside it (the two are timed "
                "minutes apart); pgr_speedup_vs_naive_us is the ratio of their microseconds",
            )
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
    r["pgr_n12_us"] = None if r["pgr_n12_ms"] is None else 1e3 * r["pgr_n12_ms"]
    n12_frac = [row["factored_fraction_max"] for row in (scaling or {}).get("rows", []) if row["n"] == 12]
    n12_frac = [f for f in n12_frac if f is not None]
    r["pgr_n12_factored_fraction"] = max(n12_frac) if n12_frac else None
    if r["pgr_n12_factored_fraction"] is None:
        notes.setdefault(
            "pgr_n12_factored_fraction",
            "not measured: no 12-contact grasp in this run, or PGRResult has no states_factored",
        )
    notes.setdefault(
        "pgr_n12_factored_fraction_definition",
        "largest states_factored / 3^12 over the 12-contact random grasps (states whose G K G^T was factored)",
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
    r["monitor_step_us"] = rt.get("step_cost_us")
    r["recorder_step_us"] = rt.get("recorder_step_us")
    r["recorder_close_step_us"] = rt.get("recorder_close_step_us")
    notes.setdefault(
        "recorder_close_step_us",
        f"time in {RECORDER_CLASS}.close per step of that run: the last flush (a run longer than one batch "
        "flushes inside the loop, where recorder_step_us counts it)",
    )
    notes.setdefault(
        "monitor_step_us",
        f"wall time per step of {SCENARIO} (CR, PCR, PGR every step, recording on), its own subprocess",
    )
    notes.setdefault(
        "recorder_step_us",
        f"time in talon.outputs.recorder.{RECORDER_CLASS}'s methods during the loop "
        f"(not {', '.join(RECORDER_NOT_PER_STEP)}) per step of that run",
    )
    if realtime is not None and "error" not in realtime and r["recorder_step_us"] is None:
        notes["recorder_step_us"] = f"not measured: talon.outputs.recorder has no {RECORDER_CLASS}"
    r["rss"] = rss
    r["rss_growth_mb_per_sim_min"] = None if rss is None else rss.get("growth_mb_per_sim_min")
    if rss is None:
        notes.setdefault("rss_growth_mb_per_sim_min", "not measured (full run only)")
    elif "error" in rss:
        notes["rss_growth_mb_per_sim_min"] = f"memory run failed: {rss['error']}"
    elif r["rss_growth_mb_per_sim_min"] is None:
        notes["rss_growth_mb_per_sim_min"] = f"not measured: {rss.get('note')}"
    else:
        notes.setdefault(
            "rss_growth_mb_per_sim_min",
            f"{RSS_SCENARIO}, {rss['sim_duration_s']:g} s simulated, measures every {RSS_ANALYSIS_PERIOD:g} s: "
            f"least-squares slope of the RSS after {rss['warmup_s']:g} s simulated [MiB per simulated minute]",
        )
    r["mj_step"] = mj_step
    unit = None if mj_step is None else mj_step.get("median_us")
    r["mj_step_us"] = unit
    if unit is None:
        notes.setdefault("mj_step_us", "not measured: no figure in physics steps")
    paired = _paired_steps(timings, rt, scaling, r)
    for key, us in STEP_FIGURES.items():
        r[key] = paired[key] if key in paired else (None if unit is None or r.get(us) is None else r[us] / unit)
    r["steps_paired"] = sorted(paired)
    notes.setdefault(
        "steps_paired",
        "these figures are in steps of mj_step timed beside them (in-process and in the 12-contact grasps' "
        "children: one unit sample before each sample of the figure, the median of the ratios; the scenario's "
        "step: paired inside its loop (LoopUnit); the recorder's shares: over the unit its subprocess timed just "
        "before and after the run); the others are their µs over mj_step_us",
    )
    # The same ratios of the fastest samples: on a loaded machine the medians of the unit and of
    # the measures are inflated by different amounts, the minima much less.
    unit_min = None if mj_step is None else mj_step.get("min_us")
    r["steps_of_minima"] = {
        key: timings[us]["min_us"] / unit_min
        for key, us in STEP_FIGURES.items()
        if unit_min and us in timings and timings[us].get("min_us") is not None
    }
    notes.setdefault(
        "steps_of_minima",
        "fastest sample of a figure over the fastest sample of mj_step (information; the targets use the medians)",
    )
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


def _paired_steps(timings: dict[str, Any], rt: dict[str, Any], scaling: dict[str, Any] | None, r: dict[str, Any]):
    """The figures in physics steps whose unit was timed beside them (see :func:`timeit`):
    the timed calls of this process, the scenario's step over the unit of its own subprocess,
    and the worst 12-contact grasp's calls over the unit timed before each, in their child."""
    timed = {key: (timings.get(us) or {}).get("steps") for key, us in STEP_FIGURES.items()}
    out = {key: steps for key, steps in timed.items() if steps is not None}
    if rt.get("mj_step_us"):  # the unit of the subprocess, and inside its loop where there is one
        for key in ("monitor_step_steps", "recorder_step_steps", "recorder_close_step_steps"):
            us = r.get(STEP_FIGURES[key])
            if us is not None:
                out[key] = us / rt["mj_step_us"]
        if rt.get("monitor_step_steps") is not None:
            out["monitor_step_steps"] = rt["monitor_step_steps"]
    n12 = [row["worst_steps"] for row in (scaling or {}).get("rows", []) if row["n"] == 12 and row["measured"]]
    if n12 and all(x is not None for x in n12):
        out["pgr_n12_steps"] = max(n12)
    return out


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
    """The readable report: the figures in physics steps with their targets and microseconds, the
    other figures, the scaling table, the machine."""
    tg = r["targets"]
    mj = r.get("mj_step") or {}
    lines = [f"scripts/bench.py ({r['mode']} run)", ""]
    lines.append(
        f"unit: mj_step_us = {_num(r.get('mj_step_us'), '.2f')} µs (median of {mj.get('samples', 0)} samples of "
        f"{mj.get('steps_per_sample', MJSTEP_PER_SAMPLE)} mj_step calls, {mj.get('scene', MJSTEP_SCENE.name)}; "
        f"start {_num(mj.get('median_start_us'), '.2f')}, end {_num(mj.get('median_end_us'), '.2f')} µs)"
    )
    if r.get("steps_paired"):
        lines.append("steps: over the unit timed beside each figure (paired samples), not over mj_step_us:")
        lines.append("  " + ", ".join(r["steps_paired"]))
    lines.append("")

    def mark_of(key: str) -> tuple[str, str]:
        if key not in tg:
            return "", ""
        t = tg[key]
        target = f"{'≤' if t['comparison'] == '<=' else '≥'} {t['limit']:g}"
        return target, "✓" if t["met"] else ("✗" if t["measured"] else "–")

    def lower(key: str, shown: str, v: Any) -> str:
        return "> " + shown if key in N12_TIME_KEYS and r.get("pgr_n12_is_lower_bound") and v is not None else shown

    head = f"{'figure':<28}{'steps':>12}{'(of minima)':>12}{'µs':>14}  {'target':>10}  met"
    lines += [head, "-" * len(head)]
    target_keys = [t.key for t in TARGETS]
    of_minima = r.get("steps_of_minima") or {}
    for key, us in STEP_FIGURES.items():
        target, mark = mark_of(key)
        lines.append(
            f"{key:<28}{lower(key, _num(r.get(key), '.2f'), r.get(key)):>12}{_num(of_minima.get(key), '.2f'):>12}"
            f"{lower(us, _num(r.get(us), '.1f'), r.get(us)):>14}  {target:>10}  {mark}"
        )
    for key in target_keys:
        if key in STEP_FIGURES:
            continue
        target, mark = mark_of(key)
        spec = ".4f" if key == "pgr_n12_factored_fraction" else ".2f"
        unit = tg[key]["unit"]
        lines.append(f"{key:<28}{_num(r.get(key), spec):>12}{'':>12}{unit:>14}  {target:>10}  {mark}")
    lines += ["", "information (microseconds and others)"]
    head = f"{'figure':<28}{'value':>14}{'(min)':>12}  {'unit':<5}"
    lines += [head, "-" * len(head)]

    def row(key: str, unit: str, spec: str = ".1f") -> None:
        v = r.get(key)
        t_min = r["timings"].get(key, {}).get("min_us")
        lo = "" if t_min is None else _num(t_min, spec)
        lines.append(f"{key:<28}{lower(key, _num(v, spec), v):>14}{lo:>12}  {unit:<5}")

    for label in ("talon", "paper"):
        for short in ("cr", "pcr", "pgr", "analyze"):
            row(f"{short}_{label}_us", "µs")
    row("naive_pgr_talon_us", "µs", ".0f")
    row("pgr_naive_agree", "")
    row("pgr_naive_rel_diff", "", ".2e")
    row("pgr_n12_ms", "ms")
    row("pgr_exact_small_n_agree", "")
    row("realtime_factor", "x", ".2f")
    row("realtime_sim_duration_s", "s", ".2f")
    row("realtime_wall_s", "s", ".2f")
    row("peak_rss_mb", "MiB")
    rss = r.get("rss") or {}
    if rss.get("rss_at_end_mb") is not None:
        lines.append(
            f"memory run: {rss['scenario']}, {rss['sim_duration_s']:g} s simulated in {rss['loop_wall_s']:.0f} s, "
            f"RSS {rss['rss_at_warmup_mb']:.1f} MiB at {rss['warmup_s']:g} s -> {rss['rss_at_end_mb']:.1f} MiB at "
            f"the end (end to end {rss['end_to_end_mb_per_sim_min']:.3f} MiB/min)"
        )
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
            f"{'factored':>10}{'grasps':>8}{'reps':>6}  exact",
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
                f"{_num(x.get('factored_fraction_max'), '.4f'):>10}"
                f"{x['measured']:>6}/{len(x['grasps'])}{_reps(x):>6}  {exact}"
                + (f"  errors: {len(errors)}" if errors else "")
            )
        for x in sc["rows"]:
            for gr in x["grasps"]:
                if gr.get("error"):
                    lines.append(f"  n={x['n']} q={x['q']} seed {gr['seed']}: {gr['error']}")
        lines.append(
            "reps: timed calls per grasp after one warm-up call; *: one call over the budget, timed cold; "
            "factored: largest fraction of the 3^n states factored"
        )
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
        help=f"< 1 min: fewer repetitions, one seed, scaling up to 10 contacts, {QUICK_DURATION:g} s of the scenario, "
        "no memory run",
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
    p.add_argument("--rss-child", metavar="OUT", help=argparse.SUPPRESS)
    p.add_argument("--rss-duration", type=float, default=RSS_DURATION, help=argparse.SUPPRESS)
    p.add_argument("--rss-sample-every", type=float, default=RSS_SAMPLE_EVERY, help=argparse.SUPPRESS)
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


def _mj_clock() -> tuple[MjStepClock | None, str | None]:
    try:
        return MjStepClock(), None
    except Exception as exn:  # MuJoCo or the scene is missing: no figures in steps, and why
        return None, f"not measured ({type(exn).__name__}: {exn}): no figure in physics steps"


def run(cfg: Config) -> dict[str, Any]:
    """Every measurement of the benchmark, then the report."""
    import robustness as rb

    t_start = time.perf_counter()
    load_start = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    git_start = git_info()
    clock, clock_note = _mj_clock()
    notes = {} if clock_note is None else {"mj_step_us": clock_note}
    progress(f"mj_step of {MJSTEP_SCENE.name}: {cfg.mj_step_samples} x {MJSTEP_PER_SAMPLE} calls")
    mj_start = [] if clock is None else clock.sample(cfg.mj_step_samples)
    snap, source, note = talon_snapshot()
    if note is not None:
        notes["talon_grasp"] = note
    progress(f"talon grasp: {source}, {snap.n_contacts} contacts")
    talon_grasp = _grasp_info(snap, source, note)
    talon = time_measures(snap, cfg, "talon", clock)
    paper_snap = rb.load_snapshot(rb.paper_grasp_path())
    paper_grasp = _grasp_info(paper_snap, "paper reconstruction", None)
    paper = time_measures(paper_snap, cfg, "paper", clock)
    naive = time_naive(snap, cfg, clock)
    scaling = bench_scaling(cfg, clock)
    realtime = bench_realtime(cfg)
    mj_end = [] if clock is None else clock.sample(cfg.mj_step_samples)
    rss = bench_rss(cfg)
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
        mj_step=None if clock is None else clock.summary(mj_start, mj_end),
        rss=rss,
    )


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from robustness.runtime import single_threaded_blas

    single_threaded_blas()  # as the talon command and scenario runs do (see robustness/runtime.py)
    if args.realtime_child is not None:
        realtime_child(args.realtime_child, args.realtime_rrd, args.realtime_duration, args.realtime_progress)
        return 0
    if args.rss_child is not None:
        rss_child(args.rss_child, args.rss_duration, args.rss_sample_every)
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
