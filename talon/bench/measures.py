"""The engine's measures timed on one grasp: CR, PCR, PGR and analyze, the exhaustive PGR baseline, and
a profile of one measure."""

from __future__ import annotations

import cProfile
import pstats
from typing import TYPE_CHECKING, Any

from .config import Config, progress
from .grasps import talon_snapshot
from .timing import Timing, timeit

if TYPE_CHECKING:
    from .clock import MjStepClock

MEASURE_FUNCS = {
    "cr": "contact_robustness",
    "pcr": "potential_contact_robustness",
    "pgr": "potential_grasp_robustness",
    "analyze": "analyze",
}
"""Short name -> function of :mod:`robustness` timed on a snapshot."""


def grasp_info(snap: Any, source: str, note: str | None) -> dict[str, Any]:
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
