"""Grasp acquisition by the closing procedure of a hand description, on the run loop.

A hand without a keyframe for its object (any object from ``--object``) acquires its grasp as
the description's ``[grasp]`` table says (:class:`talon.hand.GraspAcquisition`):

1. from the open hand (synergy 0, every motor at ``synergy.open``), close the synergy at
   ``close_speed`` while the object is held in place (its free joint pinned at its pose: the
   weld of the design), until the object is held: every described contact touches it, or some
   do and every motor has stalled on it (:data:`STALL_FRACTION`, :data:`STALL_LEAD`: a hand
   whose contacts cannot all reach this object); beyond ``max_close`` (or the motors' range) the hand never touched
   it (after :data:`CLOSE_HOLD` there for the servos to catch up): an error;
2. squeeze: the set-point goes to ``squeeze`` synergy units beyond where the hand is when it
   first holds (the lead motor's actual position: the servos lag their closing set-point), the
   object still pinned, for :data:`SQUEEZE_HOLD` (the servos reach it);
3. free the object (gravity on, unless ``gravity_on_after_close`` is false: then off while it
   settles) and settle on :func:`talon.loop.settle` for at most ``settle_time``, stopping once
   the object is at rest (:data:`REST_SPEED`, :data:`REST_ANGULAR_SPEED`).

Each phase is a :class:`~talon.loop.Hook` on :class:`~talon.loop.Loop`: no stepping loop here.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .errors import ModelError
from .loop import Hook, Loop, Step, settle

if TYPE_CHECKING:
    from .sim import TalonSim

__all__ = [
    "REST_SPEED",
    "REST_ANGULAR_SPEED",
    "SQUEEZE_HOLD",
    "CLOSE_HOLD",
    "STALL_FRACTION",
    "STALL_LEAD",
    "MIN_SETTLE",
    "acquire_grasp",
]

REST_SPEED = 1e-4
"""The object is at rest below this speed of its centre of mass [m/s]."""
REST_ANGULAR_SPEED = 1e-3
"""... and below this angular speed [rad/s]."""
SQUEEZE_HOLD = 0.1
"""Time the squeezed set-point is held, object pinned, before the object is freed [s]."""
CLOSE_HOLD = 0.5
"""Time the closing set-point is held at ``max_close`` for the servos to reach it [s]."""
STALL_FRACTION = 0.05
"""A motor has stalled on the object when its speed is below this fraction of the closing speed [-]."""
STALL_LEAD = 0.2
"""... while its set-point leads its position by more than this much closing time [s] (times the
motor's closing speed): a motor is stalled when it is held back, not when it has not started yet
(at the first steps every servo is slow; a free servo lags by about ``kv / kp``, 25-55 ms for the
shipped hands). Without it a contact touching from the start (the four-finger hand's palm pad on
its can) ended the closing at once."""
MIN_SETTLE = 0.05
"""Shortest settling before the object may count as at rest (it starts at rest, pinned) [s]."""


class _Pin(Hook):
    """Holds the object's free joint at its pose, at rest, before every step (a weld)."""

    def __init__(self, sim: TalonSim) -> None:
        m, d = sim.model, sim.data
        joint = int(m.body_jntadr[sim.ids.block_body])
        self.data = d
        self.qpos = slice(int(m.jnt_qposadr[joint]), int(m.jnt_qposadr[joint]) + 7)
        self.qvel = slice(int(m.jnt_dofadr[joint]), int(m.jnt_dofadr[joint]) + 6)
        self.pose = d.qpos[self.qpos].copy()

    def before_step(self, k: int) -> None:
        self.data.qpos[self.qpos] = self.pose
        self.data.qvel[self.qvel] = 0.0


class _Close(Hook):
    """Closes the synergy from ``start`` at ``speed`` [1/s] up to ``limit``; with ``until_held``
    it stops at the first step every contact touches, else ``hold`` steps after the limit."""

    def __init__(self, sim: TalonSim, start: float, speed: float, limit: float, until_held: bool, hold: int) -> None:
        self.sim, self.start, self.speed, self.limit = sim, start, speed, limit
        self.until_held, self.hold = until_held, hold
        self.n_pads = len(sim.ids.pads)
        self.setpoint = start
        self.held = False
        self.steps_at_limit = 0

    def _stalled(self) -> bool:
        """Whether every motor the synergy moves has (nearly) stopped: the object blocks the hand."""
        data, synergy = self.sim.data, self.sim.hand.synergy
        return all(
            abs(data.actuator_velocity[a]) < STALL_FRACTION * abs(c) * self.speed
            and (o + c * self.setpoint - data.actuator_length[a]) * math.copysign(1.0, c)
            > STALL_LEAD * abs(c) * self.speed
            for a, c, o in zip(self.sim.ids.actuators, synergy.close, synergy.open, strict=True)
            if c != 0.0
        )

    def before_step(self, k: int) -> None:
        self.setpoint = min(self.start + self.speed * (k + 1) * self.sim.dt, self.limit)
        self.sim.set_grip(self.setpoint)

    def after_step(self, step: Step) -> None:
        if self.until_held:
            touching = len(self.sim.pad_contacts())
            if touching == self.n_pads or (touching and self._stalled()):
                self.held = step.stop = True
                return
        if self.setpoint >= self.limit:
            self.steps_at_limit += 1
            step.stop = self.steps_at_limit > self.hold


class _AtRest(Hook):
    """Stops the settling once the object is at rest (after :data:`MIN_SETTLE`)."""

    def __init__(self, sim: TalonSim) -> None:
        self.sim, self.min_steps = sim, int(round(MIN_SETTLE / sim.dt))
        m = sim.model
        self.dof = int(m.jnt_dofadr[m.body_jntadr[sim.ids.block_body]])

    def after_step(self, step: Step) -> None:
        v = self.sim.data.qvel[self.dof : self.dof + 6]  # free joint: linear (world), angular (local)
        if step.k + 1 >= self.min_steps and v[:3] @ v[:3] < REST_SPEED**2 and v[3:] @ v[3:] < REST_ANGULAR_SPEED**2:
            step.stop = True


def acquire_grasp(sim: TalonSim) -> float:
    """Run the closing procedure of ``sim.hand`` from the open hand now (see the module
    docstring); the sim ends holding the object, settled. Returns the final synergy set-point.

    Raises:
        ModelError: the hand closes to ``max_close`` (or the motors' range) without holding
            the object (names the contacts that touched).
        GraspLostError: the object fell out while settling.
    """
    hand, grasp = sim.hand, sim.hand.grasp
    dt = sim.dt
    limits = sim.setpoint_range
    top = grasp.max_close if limits is None else min(grasp.max_close, limits.high)
    start = sim.grip_setpoint
    pin = _Pin(sim)
    lag = int(round(CLOSE_HOLD / dt))  # at the limit, the servos still catch up with their set-point
    close = _Close(sim, start, grasp.close_speed, top, until_held=True, hold=lag)
    Loop(sim, (pin, close), sense=False).run(int(math.ceil((top - start) / (grasp.close_speed * dt))) + lag + 2)
    if not close.held:
        touching = [sim.pad_names[c.index] for c in sim.pad_contacts()]
        raise ModelError(
            f"{hand.source or hand.name}: grasp.max_close",
            top,
            f"the hand never holds the object (closed to {top:g}; touching: "
            f"{touching or 'none'} of {list(sim.pad_names)})",
        )
    # Squeeze from where the hand is when it holds (the servos lag their closing set-point):
    # the synergy value of the lead motor's actual position (the talon: its thumb angle).
    lead = next(i for i, c in enumerate(hand.synergy.close) if c != 0.0)
    length = float(sim.data.actuator_length[sim.ids.actuators[lead]])
    held_at = (length - hand.synergy.open[lead]) / hand.synergy.close[lead]
    target = min(held_at + grasp.squeeze, top)
    hold = int(round(SQUEEZE_HOLD / dt))
    squeeze = _Close(sim, target, grasp.close_speed, target, until_held=False, hold=hold)
    steps = hold + 2
    Loop(sim, (pin, squeeze), sense=False).run(steps)
    gravity = np.array(sim.model.opt.gravity)
    if not grasp.gravity_on_after_close:
        sim.model.opt.gravity[:] = 0.0
    try:
        settle(sim, grasp.settle_time, hooks=(_AtRest(sim),))
    finally:
        sim.model.opt.gravity[:] = gravity
    return sim.grip_setpoint
