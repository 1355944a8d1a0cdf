"""The first run's start: the compile notice speaks at once and keeps speaking; the warm-up
compiles exactly what the analysis then uses; the benchmark's start-up figures."""

from __future__ import annotations

import io
import sys
import time

import numpy as np
import pytest
from numba.core import event

from talon.compile_notice import FIRST_LINE, compile_notice

TICK = 0.2
"""Tick of the notice in these tests [s]."""

SLOW = 1.0
"""Length of a fake compile [s] (five ticks)."""

GAP_MARGIN = 0.5
"""Scheduling slack allowed on top of a tick between two lines on a loaded machine [s]."""


class _FakeDispatcher:
    """What a numba compile event names (its Python function)."""

    def __init__(self, fn) -> None:
        self.py_func = fn


def _kernel():
    """The function the fake compile pretends to compile."""


def _slow_compile(seconds: float, stream: io.StringIO, seen: list) -> None:
    """A numba compile event lasting ``seconds``; records what ``stream`` held at its start and
    the times at which new lines appeared during it."""
    data = {"dispatcher": _FakeDispatcher(_kernel), "args": (), "return_type": None}
    with event.trigger_event("numba:compile", data=data):
        seen.append(stream.getvalue())
        t0, lines = time.perf_counter(), stream.getvalue().count("\n")
        while time.perf_counter() - t0 < seconds:
            now = stream.getvalue().count("\n")
            if now > lines:
                seen.append(time.perf_counter())
                lines = now
            time.sleep(0.01)


def test_notice_speaks_before_compiling_ends_and_every_tick():
    stream, seen = io.StringIO(), []
    t_start = time.perf_counter()
    with compile_notice(stream, bar=True, tick=TICK) as notice:  # not a terminal: lines
        _slow_compile(SLOW, stream, seen)
    assert seen[0].startswith(FIRST_LINE)  # printed when the compile started, not after it
    times = [t_start, *seen[1:], t_start + SLOW]
    assert len(seen) - 1 >= SLOW / TICK - 2  # the time so far, about every tick
    assert max(b - a for a, b in zip(times, times[1:], strict=False)) <= TICK + GAP_MARGIN
    out = stream.getvalue().splitlines()
    assert out[1].endswith("test_startup._kernel")  # what it is compiling
    assert out[-1].startswith("compiled 1 functions in")
    assert notice.compiled == 1


def test_no_compile_no_notice():
    stream = io.StringIO()
    with compile_notice(stream, tick=TICK):
        time.sleep(2 * TICK)
    assert stream.getvalue() == ""


def test_compile_kernels_announces_the_compile_before_it_ends(monkeypatch):
    """The runner's warm-up, with the engine's compile replaced by a slow fake one."""
    import robustness.warm
    from talon import runner

    stream, seen = io.StringIO(), []
    monkeypatch.setattr(sys, "stderr", stream)
    monkeypatch.setattr(robustness.warm, "warm_kernels", lambda: _slow_compile(SLOW, stream, seen))

    class Sim:
        warmed = False

        def warm_up(self):
            self.warmed = True

    sim = Sim()
    runner._compile_kernels(True, sim, engine=True)
    assert seen[0].startswith(FIRST_LINE) and sim.warmed
    assert stream.getvalue().splitlines()[-1].startswith("compiled")


@pytest.mark.parametrize("q", [1, 2])
def test_warm_up_compiles_what_the_search_uses(q):
    """After :func:`robustness.warm.search_kernels`, PGR on the same kind of grasp adds no
    specialisation to any search kernel (the forked child compiles the ones the parent loads)."""
    from grasps import random_grasp

    import robustness as rb
    from robustness import kernels
    from robustness.engine import GraspModel
    from robustness.warm import search_kernels

    snap = rb.GraspSnapshot(**random_grasp(11, 5, q=q).kwargs())
    search_kernels(GraspModel(snap))
    used = (kernels.grasp_bounds, kernels.line_search, kernels.visiting_order, kernels.scan)
    before = [len(k.signatures) for k in used]
    rb.potential_grasp_robustness(snap)
    assert [len(k.signatures) for k in used] == before


def test_warm_kernels_in_two_processes_and_one():
    import robustness as rb
    from robustness.warm import warm_kernels

    snap = rb.load_snapshot(rb.paper_grasp_path())
    for processes in (1, 2):
        warm_kernels(snap, processes=processes)  # the child's failure would show as a compile here
    assert np.isfinite(rb.analyze(snap).pgr.value)


def test_startup_figures_from_a_run():
    """What the benchmark reports of one start-up run, from its output and its resource use."""
    from talon.bench.startup import loop_wall_s, startup_figures

    out = "scenario hold: 0.050 s simulated\nwall time             0.31 s (6000 µs/step, measures 1 µs/analysed step)\n"
    assert loop_wall_s(out) == pytest.approx(0.31)
    assert loop_wall_s("no summary") is None
    fig = startup_figures(process_wall=12.5, loop_wall=0.5, user=20.0, system=1.5, maxrss_kb=400 * 1024)
    assert fig == {"start_s": 12.0, "process_wall_s": 12.5, "loop_wall_s": 0.5, "cpu_s": 21.5, "peak_rss_mb": 400.0}
