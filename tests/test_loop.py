"""The run loop on a minimal simulator: phase order, hook skipping, stops, time and settling."""

from __future__ import annotations

import numpy as np
import pytest

from talon.loop import Hook, Loop, settle


class _Contacts:
    def __init__(self, n: int) -> None:
        self.index = np.arange(n, dtype=np.int64)


class CountingSim:
    """Only what the loop reads when it senses: dt, step, the object's position, the contacts."""

    dt = 0.001

    def __init__(self) -> None:
        self.steps = 0
        self.grasp_checks = 0

    def step(self, n: int = 1) -> None:
        self.steps += n

    def block_position(self) -> np.ndarray:
        return np.array([0.001 * self.steps, 0.0, 0.0])  # moves 1 mm per step along x

    def sensed_contact_arrays(self) -> _Contacts:
        return _Contacts(0)

    def check_grasp(self) -> None:
        self.grasp_checks += 1


class Log(Hook):
    def __init__(self, log: list, stop_at: int | None = None) -> None:
        self.log, self.stop_at = log, stop_at

    def before_step(self, k: int) -> None:
        self.log.append(("before", k))

    def after_step(self, step) -> None:
        self.log.append(("after", step.k))

    def observe(self, step) -> None:
        self.log.append(("observe", step.k))
        step.stop = step.k == self.stop_at


class OnlyBefore(Hook):
    def __init__(self) -> None:
        self.calls = 0

    def before_step(self, k: int) -> None:
        self.calls += 1


def test_phases_run_in_order_and_time_is_the_end_of_each_step():
    """before_step, the physics step, after_step, observe, for k = 0, 1, ...; t = (k + 1) dt; the
    displacement is measured from where the object was when the loop was made."""
    sim, log = CountingSim(), []
    last = Loop(sim, (Log(log),)).run(3)
    assert log == [(p, k) for k in range(3) for p in ("before", "after", "observe")]
    assert sim.steps == 3 and last.k == 2 and last.t == pytest.approx(3 * sim.dt, rel=1e-15)
    assert last.displacement == pytest.approx(0.003, rel=1e-12)


def test_a_hook_stops_the_loop_after_its_step_and_run_continues_the_count():
    """A stop asked for in observe ends the loop after that step; a second run goes on from there."""
    sim, log = CountingSim(), []
    loop = Loop(sim, (Log(log, stop_at=1),))
    assert loop.run(10).k == 1 and sim.steps == 2
    assert loop.run(2).k == 3 and loop.steps_run == 4


def test_only_the_methods_a_hook_overrides_are_called(monkeypatch):
    """The loop skips the phases a hook leaves as the base class's: were they called, these would raise."""

    def never(self, step):
        raise AssertionError("a phase the hook does not override was called")

    for name in ("after_step", "observe", "recorded"):
        monkeypatch.setattr(Hook, name, never)
    hook = OnlyBefore()
    Loop(CountingSim(), (hook,)).run(5)
    assert hook.calls == 5


def test_the_start_is_observed_without_a_physics_step():
    """observe_start runs the phases at k = -1, t = 0 and does not step the simulator."""
    sim, log = CountingSim(), []
    step = Loop(sim, (Log(log),)).observe_start()
    assert sim.steps == 0 and step.k == -1 and step.t == 0.0
    assert log == [("after", -1), ("observe", -1)]


def test_a_loop_that_records_must_sense():
    """Records hold the step's contacts: sinks without sensing is refused up front."""
    with pytest.raises(ValueError, match="must sense"):
        Loop(CountingSim(), sinks=object(), sense=False)


def test_settle_steps_the_whole_time_and_checks_the_grasp_every_interval_and_at_the_end():
    """settle(0.025 s) at 1 ms: 25 steps, checks after steps 10, 20 and 25; a bad duration is refused."""
    sim = CountingSim()
    settle(sim, 0.025)
    assert sim.steps == 25 and sim.grasp_checks == 3
    with pytest.raises(ValueError, match="seconds"):
        settle(sim, -1.0)
