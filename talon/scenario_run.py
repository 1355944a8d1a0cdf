"""The hooks of a scenario run: its profiles, its statistics and its progress bar on the run loop.

:func:`talon.runner.run_scenario` configures the :class:`~talon.loop.Loop` with one
:class:`ScenarioHooks` (the scenario's grip and disturbance profiles before each step; the
running statistics, the analysis schedule, the events and the stop conditions after it) and,
for every grip policy, a :class:`ScenarioGrip` (the grip controller as the loop's controller).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .loop import Hook, Step
from .summary import RunStats

if TYPE_CHECKING:
    from .grip import GripController, GripStep
    from .runner import RunPlan
    from .simulator import Simulator

__all__ = ["PROGRESS_EVERY", "ScenarioGrip", "ScenarioHooks"]

PROGRESS_EVERY = 50
"""Steps between two progress-bar updates [-]."""


class ScenarioGrip:
    """The grip controller of a run as the loop's controller.

    With an active policy it decides the set-point; with ``fixed`` it only observes ``y_now``
    and ``y*`` (on the steps the scenario hooks ask it to).
    """

    def __init__(self, controller: GripController) -> None:
        self.controller = controller
        self.active = controller.active

    @property
    def setpoint(self) -> float:
        """The set-point it commands now [rad]."""
        return self.controller.setpoint

    def update(self, step: Step) -> GripStep | None:
        s = step.sample
        c = self.controller
        c.update(step.snapshot, s.pcr_result, s.pgr_result, step.t, model=s.model, observe=not self.active)
        return c.last


class ScenarioHooks(Hook):
    """A scenario's profiles, statistics, analysis schedule, events and stop conditions.

    Args:
        plan: The scenario's profiles, tabulated.
        sim: The simulator.
        monitor: The run's monitor (its ``due(k)`` is the analysis schedule).
        stats: The running statistics.
        grip: The grip controller, or ``None``.
        observe_grip: Update a ``fixed`` controller on every analysed step (for the JSON lines).
        stop: The stop request (a requested stop makes the step in progress the last).
        progress: Show a tqdm progress bar.
    """

    def __init__(
        self,
        plan: RunPlan,
        sim: Simulator,
        monitor: Any,
        stats: RunStats,
        grip: ScenarioGrip | None,
        observe_grip: bool,
        stop: Any,
        progress: bool,
    ) -> None:
        self.plan, self.sim, self.monitor, self.stats = plan, sim, monitor, stats
        self.grip, self.observe_grip, self.stop_request = grip, observe_grip, stop
        self.active = grip is not None and grip.active
        self.last = plan.n_steps - 1
        self.stop_displacement = plan.scenario.stop_displacement
        self.stopped_early = False
        self._final = self._lost = False
        self._max_force_seen: Any = None
        # The profiles as Python floats (the same values, cheaper per step than numpy scalars).
        self.setpoints, self.force, self.moment = (a.tolist() for a in (plan.grip, plan.force, plan.moment))
        self.bar = None
        if progress:
            from tqdm import tqdm

            self.bar = tqdm(
                total=plan.n_steps, desc=plan.scenario.name, unit="step", unit_scale=True, leave=True,
                dynamic_ncols=True,
            )  # fmt: skip

    def before_step(self, k: int) -> None:
        # The grip set-point of this step: the scenario's, or the one the grip controller
        # commanded at the last analysed step.
        setpoint = self.grip.setpoint if self.active else self.setpoints[k]
        if self.stats.grip is not None:
            self.stats.grip.applied(setpoint)
        self.sim.set_grip(setpoint)
        self.sim.set_disturbance(self.plan.wrench[k])

    def after_step(self, step: Step) -> None:
        k, stats = step.k, self.stats
        stats.step(k, step.t, self.force[k], self.moment[k], step.displacement)
        stats.pad_forces(step.contacts.force)
        self._final = k == self.last or self.stop_request.requested
        self._lost = self.stop_displacement is not None and step.displacement > self.stop_displacement
        # The last step run is always analysed, so that the final values describe the final
        # state and pending events reach the JSON lines.
        step.analyse = self.monitor.due(k) or self._final or self._lost
        step.control = (
            step.analyse and self.grip is not None and (self.active or self.observe_grip or self._final or self._lost)
        )

    def observe(self, step: Step) -> None:
        k, stats = step.k, self.stats
        force, moment, disp = self.force[k], self.moment[k], step.displacement
        if step.sample is not None:
            events = stats.sample(step.sample, force, moment, disp)
            snap = step.snapshot
            if snap is not None and snap.max_force is not None and snap.max_force is not self._max_force_seen:
                stats.max_force = float(snap.max_force.max())
                self._max_force_seen = snap.max_force  # the simulator's constant array: once per run
            if step.grip is not None:
                if stats.grip is not None:
                    stats.grip.update(step.grip)
                more = [stats.grip_event(ev, k, force, moment, disp) for ev in self.grip.controller.pop_events()]
                if more:
                    events = (*events, *more)
            step.events = events
        if self._lost:
            self.stopped_early = k < self.last
            stats.lost_force = force
        step.stop = self._lost or self._final

    def recorded(self, step: Step) -> None:
        k = step.k
        self.stats.written(k, step.sample is not None)
        if self.bar is not None and (k + 1) % PROGRESS_EVERY == 0:
            pgr = self.stats.final["pgr"]
            self.bar.set_postfix_str(f"PGR {'—' if pgr is None else format(pgr, '.4f')}", refresh=False)
            self.bar.update(PROGRESS_EVERY)

    def close_progress(self) -> None:
        """Bring the progress bar to the steps run and close it."""
        if self.bar is not None:
            self.bar.update(self.stats.steps - self.bar.n)
            self.bar.close()
            self.bar = None


def grasp_scale(sim: Any) -> Any:
    """The :class:`scenarios.adapt.GraspScale` of the grasp ``sim`` holds now (after its reset):
    its grasp frame (x along gravity, y from the palm towards the object), the object's weight
    and size, the held set-point and the hand's squeeze. The talon's own scene and block (or a
    simulator that is not a :class:`~talon.sim.TalonSim`) is the reference grasp.
    """
    import numpy as np

    from scenarios.adapt import GraspScale

    from .hand import load_hand

    hand = getattr(sim, "hand", None)
    if hand is None or (hand == load_hand(None) and getattr(sim, "object", None) is None):
        return GraspScale(rotation=tuple(map(tuple, np.eye(3))), weight=0.0, size=0.0, hold_grip=0.0,
                          squeeze=0.0, is_reference=True)  # fmt: skip
    m, d, ids = sim.model, sim.data, sim.ids
    com = d.xipos[ids.block_body]
    palm_axes = d.xmat[ids.palm_body].reshape(3, 3)
    g = np.array(m.opt.gravity, dtype=float)
    x = g / np.linalg.norm(g) if np.linalg.norm(g) > 0 else palm_axes[:, 0]
    y = com - d.xpos[ids.palm_body]
    y = y - (y @ x) * x
    if np.linalg.norm(y) < 1e-9 * max(1.0, float(np.linalg.norm(com))):  # palm and object on the gravity line
        y = palm_axes[:, 1] - (palm_axes[:, 1] @ x) * x
        if np.linalg.norm(y) < 1e-9:
            y = palm_axes[:, 2] - (palm_axes[:, 2] @ x) * x
    y = y / np.linalg.norm(y)
    R = np.stack([x, y, np.cross(x, y)], axis=1)
    geoms = list(ids.block_geoms)
    size = max(float(np.linalg.norm(d.geom_xpos[g_] - com) + m.geom_rbound[g_]) for g_ in geoms)
    return GraspScale(
        rotation=tuple(map(tuple, R)),
        weight=float(m.body_subtreemass[ids.block_body] * np.linalg.norm(g)),
        size=size,
        hold_grip=float(sim.grip_setpoint),
        squeeze=float(hand.grasp.squeeze),
    )
