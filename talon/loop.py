"""The run loop: step → sense → analyse → control → record, written once.

Every command and study that advances the simulator — ``talon run`` and ``talon compare-grip``
(:mod:`talon.runner`), the validation study's settling, force-distribution check and ramps,
``talon check-contacts`` and :func:`settle` — is a configuration of :class:`Loop`: hooks say what
happens before and after each physics step, a monitor analyses, a controller commands the grip,
sinks record. One iteration, for the physics step ``k`` (0-based):

1. ``before_step(k)`` of every hook: apply the step's load and set-point (a disturbance profile,
   a ramp, a scenario's grip profile);
2. ``sim.step()``;
3. sense: the sensed contacts and the object's displacement into a :class:`Step` (only when the
   loop ``senses``; settling does not);
4. ``after_step(step)`` of every hook: detectors (events, losses) read the step and ask for what
   follows (``step.analyse``, ``step.control``, ``step.stop``);
5. analyse, when asked: the snapshot and the monitor's sample;
6. control, when asked: the controller's update (its set-point applies from the next step on);
7. ``observe(step)`` of every hook: consumers of the sample and the grip update (statistics,
   events; may stop the loop);
8. record, when the loop has sinks: one :class:`~talon.step_record.StepRecord` for every sink,
   then ``recorded(step)`` of every hook (written or not: an error propagates after it).

A hook overrides only the methods it needs; the loop calls only those (as dm_control's composer
skips the hooks a task leaves trivial), so a configuration pays per step for what it uses.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from .step_record import StepRecord

if TYPE_CHECKING:
    from robustness.snapshot import GraspSnapshot

    from .contacts import PadContactArrays
    from .outputs.sinks import Sink
    from .simulator import Simulator

__all__ = ["Controller", "Hook", "Loop", "Step", "Guard", "settle", "GRASP_CHECK_INTERVAL"]

GRASP_CHECK_INTERVAL = 0.01
"""How often :func:`settle` checks that the object is still held [s]."""


@dataclass(slots=True, eq=False)
class Step:
    """What one iteration of the loop knows, phase by phase (SI units, world frame).

    Attributes:
        k: Index of the physics step just taken (0-based); ``-1`` for the observation of the
            state the loop starts from (:meth:`Loop.observe_start`).
        t: Time since the loop's start at the end of the step, ``(k + 1) dt`` [s].
        contacts: The sensed contacts (``None`` when the loop does not sense).
        position: The object's tracked point (its body origin by default). Shape (3,) [m].
        displacement: Its distance from the loop's ``held`` position [m].
        analyse, control, stop: Asked for by the hooks' ``after_step`` (analyse and control this
            step) or ``observe`` (stop after this step).
        snapshot: The grasp snapshot analysed (``None`` when not analysed or nothing touches).
        sample: The monitor's :class:`~talon.monitor.MonitorSample` when analysed.
        grip: The controller's update (a :class:`talon.grip.GripStep`) when it ran.
        events: Events reported with the step (plain dicts), added by hooks.
    """

    k: int
    t: float
    contacts: PadContactArrays | None = None
    position: np.ndarray | None = None
    displacement: float = 0.0
    analyse: bool = False
    control: bool = False
    stop: bool = False
    snapshot: GraspSnapshot | None = None
    sample: Any = None
    grip: Any = None
    events: tuple[dict[str, Any], ...] = ()


class Hook:
    """Per-step behaviour of a loop configuration; override what you need (see the module docstring)."""

    def before_step(self, k: int) -> None:
        """Before physics step ``k``: set the load and the set-point of the step."""

    def after_step(self, step: Step) -> None:
        """After the step is sensed: detect events, ask for analysis, control or a stop."""

    def observe(self, step: Step) -> None:
        """After analysis and control: read the sample and the grip update, add events, stop."""

    def recorded(self, step: Step) -> None:
        """After the sinks were given the step's record (also when writing it failed)."""


def _overrides(hook: Hook, name: str) -> bool:
    return getattr(type(hook), name) is not getattr(Hook, name)


class Controller(Protocol):
    """A grip controller driven by the loop."""

    def update(self, step: Step) -> Any:
        """Decide the set-point from the step (its snapshot and sample when analysed); returns
        the update (a :class:`talon.grip.GripStep`) recorded with the step, or ``None``."""
        ...


class Guard(Protocol):
    """The stop request of :func:`talon.interrupts.deferred`: writing a record is never cut short."""

    protected: bool


class Loop:
    """One configuration of the run loop.

    Args:
        sim: The simulator (the :class:`~talon.simulator.Simulator` contract).
        hooks: The configuration's hooks, called in this order in every phase.
        monitor: Evaluates CR, PCR and PGR on the steps a hook asks to analyse.
        controller: Updates the grip on the steps a hook asks to control.
        sinks: Record every step (a :class:`talon.outputs.Sink`'s ``write``; the caller closes
            it); ``None`` records nothing. Needs ``sense``.
        sense: Read the sensed contacts and the object's position every step (settling does not).
        held: The position displacements are measured from (default: where the object is
            when the loop is made; unused when the loop does not sense). Shape (3,) [m].
        position: ``f() -> (3,)`` the object's tracked point (default ``sim.block_position``).
        snapshot: ``f() -> GraspSnapshot`` of the step (default ``sim.snapshot``), e.g. with a
            study's own ``wrench_scale``.
        guard: While a record is written, ``guard.protected`` is true (a stop signal waits).
    """

    def __init__(
        self,
        sim: Simulator,
        hooks: Sequence[Hook] = (),
        *,
        monitor: Any = None,
        controller: Controller | None = None,
        sinks: Sink | None = None,
        sense: bool = True,
        held: np.ndarray | None = None,
        position: Callable[[], np.ndarray] | None = None,
        snapshot: Callable[[], GraspSnapshot] | None = None,
        guard: Guard | None = None,
    ) -> None:
        self.sim = sim
        self.hooks = tuple(hooks)
        self.monitor, self.controller, self.sinks = monitor, controller, sinks
        if sinks is not None and not sense:
            raise ValueError("Loop: a loop with sinks must sense (each record holds the step's contacts)")
        self.sense = sense
        self.position = position if position is not None else sim.block_position
        self.held = None if not sense else np.array(self.position() if held is None else held, dtype=float)
        self.snapshot = snapshot
        self.guard = guard
        self.dt = sim.dt
        self.steps_run = 0
        """Physics steps taken by :meth:`run` so far."""
        self._before = [h.before_step for h in self.hooks if _overrides(h, "before_step")]
        self._after = [h.after_step for h in self.hooks if _overrides(h, "after_step")]
        self._observe = [h.observe for h in self.hooks if _overrides(h, "observe")]
        self._recorded = [h.recorded for h in self.hooks if _overrides(h, "recorded")]

    def observe_start(self) -> Step:
        """Sense, detect, analyse, control, observe and record the state the loop starts from,
        without a physics step (``k = -1``, ``t = 0``): e.g. a ramp's events at zero load."""
        step = self._sensed(-1, 0.0)
        self._phases(step)
        if self.sinks is not None:
            self._record(step)
        return step

    def run(self, n_steps: int) -> Step | None:
        """Up to ``n_steps`` iterations (fewer when a hook stops the loop); the last :class:`Step`."""
        sim, dt = self.sim, self.dt
        before, record = self._before, self.sinks is not None
        step = None
        for k in range(self.steps_run, self.steps_run + n_steps):
            for f in before:
                f(k)
            sim.step()
            self.steps_run += 1
            step = self._sensed(k, (k + 1) * dt)
            self._phases(step)
            if record:
                self._record(step)
            if step.stop:
                break
        return step

    def _sensed(self, k: int, t: float) -> Step:
        if not self.sense:
            return Step(k, t)
        position = self.position()
        d = position - self.held
        return Step(k, t, self.sim.sensed_contact_arrays(), position, math.sqrt(d @ d))

    def _phases(self, step: Step) -> None:
        for f in self._after:
            f(step)
        if step.analyse and self.monitor is not None:
            c = step.contacts if step.contacts is not None else self.sim.sensed_contact_arrays()
            step.snapshot = (self.snapshot or self.sim.snapshot)() if len(c.index) else None
            step.sample = self.monitor.analyse(step.snapshot, c.index, step=step.k, t=step.t)
        if step.control and self.controller is not None:
            step.grip = self.controller.update(step)
        for f in self._observe:
            f(step)

    def _record(self, step: Step) -> None:
        sim, c, grip = self.sim, step.contacts, step.grip
        gpos, gquat = sim.geom_poses()
        record = StepRecord(
            step=step.k,
            t=step.t,
            grip_setpoint=sim.grip_setpoint,
            disturbance=sim.disturbance,
            block_position=step.position,
            displacement=step.displacement,
            joint_angles=np.asarray(sim.joint_angles(), dtype=float),
            geom_positions=gpos,
            geom_quats_wxyz=gquat,
            contact_pads=c.index,
            contact_positions=c.position,
            contact_normals=c.normal,
            contact_forces=c.force,
            sample=step.sample,
            events=step.events,
            y_now=None if grip is None or not grip.y_now.size else grip.y_now,
            y_star=None if grip is None or not grip.y_star.size else grip.y_star,
            grip=grip,
        )
        guard = self.guard
        if guard is not None:
            guard.protected = True  # the outputs are written in full, or not at all
        try:
            self.sinks.write(record)
        finally:
            for f in self._recorded:
                f(step)
            if guard is not None:
                guard.protected = False


class _CheckGrasp(Hook):
    """Raises the simulator's :class:`~talon.errors.GraspLostError` when the object is no longer held,
    checked every ``every`` steps and after the last."""

    def __init__(self, sim: Simulator, every: int, last: int) -> None:
        self.sim, self.every, self.last = sim, every, last

    def after_step(self, step: Step) -> None:
        k = step.k
        if (k + 1) % self.every == 0 or k == self.last:
            self.sim.check_grasp()


def settle(sim: Simulator, seconds: float, hooks: Sequence[Hook] = ()) -> None:
    """Hold the present set-point and load for ``seconds`` so that the grasp comes to rest.

    Args:
        sim: The simulator.
        seconds: How long [s] (rounded to whole steps).
        hooks: More hooks for the same steps (e.g. a controller's).

    Raises:
        talon.errors.ConfigError: ``seconds`` is not a finite duration >= 0.
        talon.errors.GraspLostError: the object moved too far from the grasp pose (it fell out).
    """
    from .errors import ConfigError

    if not (np.isfinite(seconds) and seconds >= 0):
        raise ConfigError("seconds", seconds, "must be a finite duration >= 0 s")
    total = int(round(seconds / sim.dt))
    if total == 0:
        return
    every = max(1, int(round(GRASP_CHECK_INTERVAL / sim.dt)))
    Loop(sim, (*hooks, _CheckGrasp(sim, every, total - 1)), sense=False).run(total)
