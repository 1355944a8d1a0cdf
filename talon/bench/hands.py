"""A row per shipped hand: CR, PCR, PGR and the monitored step, each in ``mj_step`` of that hand's scene.

Each hand's own scene (its default object, the lumped contact model) is settled from its grasp,
and a plain copy of its ``MjData`` is the unit: every timing sample of a measure is paired with a
sample of that scene's own ``mj_step`` timed just before it (:func:`talon.bench.timing.timeit`),
so a figure reads "this measure costs as much as k physics steps of this scene". The monitored
step is a short ``hold`` run of the hand (CR, PCR, PGR at every step, recorded), its wall time per
step over the scene's ``mj_step`` timed before and after it. Where the ``3^n`` states are few
enough, the exhaustive PGR (every state by the conic solver) is timed once beside the pruned one.
"""

from __future__ import annotations

import copy
import statistics
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .clock import step_samples
from .config import Config, progress
from .timing import timeit

__all__ = [
    "HAND_SETTLE_S",
    "HAND_HOLD_S",
    "HOLD_BUDGET_S",
    "HOLD_MIN_STEPS",
    "EXHAUSTIVE_MAX_CONTACTS",
    "SceneClock",
    "bench_hands",
    "format_hands",
]

HAND_SETTLE_S = 1.0
"""Simulated time each hand's scene settles from its grasp before it is timed [s]."""

HAND_HOLD_S = 0.2
"""Longest simulated time of the monitored ``hold`` run of each hand [s] (``--quick``: half)."""

HOLD_BUDGET_S = 20.0
"""Wall time the monitored run of a hand should take at most [s]: a hand whose PGR costs seconds
(the four-finger hand's 13 contacts) runs fewer steps (at least :data:`HOLD_MIN_STEPS`)."""

HOLD_MIN_STEPS = 3
"""Fewest steps of a monitored run [-]."""

EXHAUSTIVE_MAX_CONTACTS = 6
"""Most contacts for which the exhaustive PGR (3^n conic programs) is timed [-]."""

UNIT_STEPS = 100
"""``mj_step`` calls per sample of a hand's unit [-]."""


class SceneClock:
    """``mj_step`` of one settled scene, on a private copy of its data (the unit of one hand's row)."""

    def __init__(self, model: Any, data: Any) -> None:
        self.model, self.data = model, copy.copy(data)

    def sample(self, count: int, per_sample: int = UNIT_STEPS) -> list[float]:
        """``count`` samples of ``per_sample`` calls; per-call wall times [µs]."""
        return step_samples(self.model, self.data, count, per_sample)


def _hand_row(name: str, cfg: Config, exhaustive: bool) -> dict[str, Any]:
    import robustness as rb
    from scenarios import get_scenario

    from .. import loop
    from ..runner import run_scenario
    from ..sim import TalonSim

    sim = TalonSim(hand=name)
    sim.reset()
    loop.settle(sim, HAND_SETTLE_S)
    snap = sim.snapshot()
    clock = SceneClock(sim.model, sim.data)
    analysis = rb.analyze(snap)
    row: dict[str, Any] = {
        "hand": name,
        "contact_model": sim.contact_model,
        "n_contacts": snap.n_contacts,
        "n_joints": snap.n_joints,
        "motors": len(sim.hand.motors),
        "internal_dim": None if analysis.pcr is None else analysis.pcr.internal_dim,
        "cr": analysis.cr.value,
        "pcr": None if analysis.pcr is None else analysis.pcr.value,
        "pgr": None if analysis.pgr is None else analysis.pgr.value,
    }
    unit_before = clock.sample(cfg.mj_step_samples)
    repeat = max(3, cfg.repeat // 4)
    for short, fn in (
        ("cr", lambda: rb.contact_robustness(snap)),
        ("pcr", lambda: rb.potential_contact_robustness(snap)),
        ("pgr", lambda: rb.potential_grasp_robustness(snap)),
    ):
        few = short == "pgr" and snap.n_contacts > EXHAUSTIVE_MAX_CONTACTS  # seconds per call: 3 samples
        t = timeit(fn, repeat=3 if few else repeat, warmup=1, clock=clock)
        row[f"{short}_us"], row[f"{short}_steps"] = t.median_us, t.steps
    row["pgr_exhaustive_speedup"] = None
    if exhaustive and snap.n_contacts <= EXHAUSTIVE_MAX_CONTACTS:
        t0 = time.perf_counter()
        rb.potential_grasp_robustness(snap, method="exhaustive")
        row["pgr_exhaustive_speedup"] = (time.perf_counter() - t0) * 1e6 / row["pgr_us"]
    dt = float(sim.model.opt.timestep)
    steps = min(HAND_HOLD_S / (2 if cfg.quick else 1) / dt, HOLD_BUDGET_S / max(row["pgr_us"] * 1e-6, dt))
    hold = max(HOLD_MIN_STEPS, int(steps)) * dt
    row["monitor_steps_run"] = int(round(hold / dt))
    with tempfile.TemporaryDirectory() as tmp:
        summary = run_scenario(
            get_scenario("hold"),
            sim_factory=lambda **kw: TalonSim(hand=name, **kw),
            duration=hold,
            rrd_path=Path(tmp) / "hold.rrd",
            progress=False,
        )
    unit = statistics.median(unit_before + clock.sample(cfg.mj_step_samples))
    row["mj_step_us"] = unit
    row["monitor_step_us"] = summary.step_cost * 1e6
    row["monitor_step_steps"] = summary.step_cost * 1e6 / unit
    return row


def format_hands(result: dict[str, Any]) -> str:
    """The per-hand rows as a table (figures in physics steps of each hand's own scene)."""
    head = (
        f"{'hand':<14}{'n':>4}{'q':>4}{'m':>4}{'mj_step µs':>12}{'CR':>9}{'PCR':>9}{'PGR':>10}{'step':>9}{'exh. x':>9}"
    )
    lines = ["per hand, in mj_step of the hand's own scene:", head]

    def f(v: Any, spec: str) -> str:
        return "—" if v is None else format(v, spec)

    for r in result["rows"]:
        if "error" in r:
            lines.append(f"{r['hand']:<14}  {r['error']}")
            continue
        lines.append(
            f"{r['hand']:<14}{r['n_contacts']:>4}{r['n_joints']:>4}{f(r['internal_dim'], 'd'):>4}"
            f"{r['mj_step_us']:>12.1f}{f(r['cr_steps'], '.3g'):>9}{f(r['pcr_steps'], '.3g'):>9}"
            f"{f(r['pgr_steps'], '.4g'):>10}{f(r['monitor_step_steps'], '.3g'):>9}"
            f"{f(r['pgr_exhaustive_speedup'], '.0f'):>9}"
        )
    return "\n".join(lines)


def bench_hands(cfg: Config, names: Sequence[str] | None = None) -> dict[str, Any]:
    """One row per hand of ``names`` (default: every shipped hand, :func:`talon.hand.shipped_hands`);
    a hand that cannot be built or settled gets its error instead of figures. Returns
    ``{"rows", "method"}``."""
    from ..hand import shipped_hands

    rows = []
    for name in shipped_hands() if names is None else names:
        progress(f"hand {name}: settle, CR/PCR/PGR, a {HAND_HOLD_S:g} s hold")
        try:
            rows.append(_hand_row(name, cfg, exhaustive=not cfg.quick))
        except Exception as exn:  # a hand that fails is reported, the others still run
            rows.append({"hand": name, "error": f"{type(exn).__name__}: {exn}"})
    return {
        "rows": rows,
        "method": "each measure's samples paired with samples of its own scene's mj_step (wall time, "
        "one process); the monitored step is a short hold run (CR, PCR, PGR every step, recorded) over "
        "that scene's mj_step timed before and after it",
    }
