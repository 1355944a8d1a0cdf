"""What the quasi-static protocol watches at every physics step: the load, the events, the rest.

One *run* of the protocol (:mod:`.protocol`) moves the load from one level ``s_from`` to the next
``s_to`` and holds it until the object is at rest; three hooks of the run loop
(:class:`talon.loop.Loop`) do it, each re-armed for every run:

* :class:`LevelLoad` sets the disturbance ``s · wrench_per_s`` before each step, ``s`` moving
  from ``s_from`` to ``s_to`` along a half cosine (no jump in load, none in its rate at the ends);
* :class:`EventWatch` notes the events seen during the run, on the contacts present at ``s = 0``
  (the *original* pads) unless the event is about the others:

  - ``slip``: an original pad's force at its friction cone, ``‖f_t‖ >= (1 − CONE_RTOL) μ f_n``;
  - ``slide``: the object sliding against an original pad faster than ``SLIDE_SPEED``;
  - ``detach``: an original pad no longer touching;
  - ``new_contact``: a pad touching that did not at ``s = 0`` (never a slip, whatever its force);
  - ``moved``: the object moved ``LOSS_DISTANCE`` or turned ``LOSS_ANGLE`` relative to the palm
    since ``s = 0`` (the old ``s_loss``, kept as a secondary event, never called a loss);

* :class:`RestWatch` decides when the run ends: at rest (:class:`RestTolerances` met over a window
  after the load stopped moving), or the object left the hand (the simulator's ``check_grasp``
  raises), or neither within the run's length (no static equilibrium).

Rates are finite differences over the rest window of what the simulator contract gives
(:meth:`~talon.simulator.Simulator.object_pose_in_palm`, the pads' geoms from
:meth:`~talon.simulator.Simulator.geom_poses`, the sensed pad forces).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ...errors import GraspLostError
from ...loop import GRASP_CHECK_INTERVAL, Hook, Step
from .design import CONE_RTOL, LOSS_ANGLE, LOSS_DISTANCE, SLIDE_SPEED

if TYPE_CHECKING:
    from ...simulator import Simulator

__all__ = ["EVENTS", "EventWatch", "LevelLoad", "RestTolerances", "RestWatch", "palm_pose_change"]

EVENTS = ("slip", "slide", "detach", "new_contact", "moved")
"""The events :class:`EventWatch` sees during a run (the loss is the run's outcome)."""


@dataclass(frozen=True)
class RestTolerances:
    """The object is at rest when its four rates, each the change over the last ``window`` seconds
    divided by that time, are below their tolerances.

    Attributes:
        object_speed: Speed of the object's centre relative to the palm [m/s].
        object_angular_speed: Its angular speed relative to the palm [rad/s].
        pad_speed: Speed of every pad's geom in the world [m/s].
        force_rate: ``‖df/dt‖`` of every touching pad's force [N/s].
        window: The time the rates are measured over [s].
    """

    object_speed: float
    object_angular_speed: float
    pad_speed: float
    force_rate: float
    window: float

    def scaled(self, factor: float) -> RestTolerances:
        """The same window, every rate tolerance times ``factor``."""
        return replace(
            self,
            object_speed=self.object_speed * factor,
            object_angular_speed=self.object_angular_speed * factor,
            pad_speed=self.pad_speed * factor,
            force_rate=self.force_rate * factor,
        )


def palm_pose_change(p0: np.ndarray, q0: np.ndarray, p: np.ndarray, q: np.ndarray) -> tuple[float, float]:
    """Distance [m] and rotation angle [rad] between two poses in the palm (quaternions wxyz)."""
    w = q0[0] * q[0] + q0[1:] @ q[1:]
    v = q0[0] * q[1:] - q[0] * q0[1:] - np.cross(q0[1:], q[1:])  # vector part of conj(q0) q
    return float(np.linalg.norm(p - p0)), 2.0 * math.atan2(float(np.linalg.norm(v)), abs(float(w)))


class LevelLoad(Hook):
    """Before each step: the disturbance ``s · wrench_per_s``, ``s`` from ``s_from`` to ``s_to``
    along a half cosine over ``n_rise`` steps, then held (see :meth:`arm`).

    Attributes:
        s: The load of the last step set [scaled units].
    """

    def __init__(self, sim: Simulator, wrench_per_s: np.ndarray) -> None:
        self.sim, self.wrench_per_s = sim, np.asarray(wrench_per_s, dtype=float)
        self.s = self.s_from = self.s_to = 0.0
        self.k0, self.n_rise = 0, 1

    def arm(self, s_from: float, s_to: float, k0: int, n_rise: int) -> None:
        """The next run: from ``s_from`` to ``s_to`` over ``n_rise >= 1`` steps from loop step ``k0``."""
        self.s_from, self.s_to, self.k0, self.n_rise = s_from, s_to, k0, max(1, n_rise)
        self.s = s_from

    def before_step(self, k: int) -> None:
        a = min(1.0, (k - self.k0 + 1) / self.n_rise)
        self.s = self.s_from + (self.s_to - self.s_from) * (0.5 - 0.5 * math.cos(math.pi * a))
        self.sim.set_disturbance(self.s * self.wrench_per_s)


class EventWatch(Hook):
    """The events of :data:`EVENTS` seen during a run (see the module docstring), in ``seen``.

    Args:
        sim: The simulator.
        original: The pads touching at ``s = 0``.
        pose0: The object's pose in the palm at ``s = 0``: ``(position (3,) [m], quaternion wxyz (4,))``.
    """

    def __init__(self, sim: Simulator, original: frozenset[int], pose0: tuple[np.ndarray, np.ndarray]) -> None:
        self.sim, self.original, self.pose0 = sim, original, pose0
        self.watch: frozenset[str] = frozenset()
        self.seen: dict[str, int | str] = {}

    def arm(self, watch: frozenset[str]) -> None:
        """The next run watches these events (the others are not looked for) from nothing seen."""
        self.watch, self.seen = frozenset(watch), {}

    def after_step(self, step: Step) -> None:
        self.look(step.contacts)

    def look(self, c) -> None:
        """Note the watched events of the contacts ``c`` (a ``PadContactArrays``) and the pose now."""
        todo, seen = self.watch, self.seen
        if len(seen) == len(todo):
            return
        idx = c.index.tolist()
        original = [r for r, p in enumerate(idx) if p in self.original]
        if "detach" in todo and "detach" not in seen:
            gone = self.original.difference(idx)
            if gone:
                seen["detach"] = int(min(gone))
        if "new_contact" in todo and "new_contact" not in seen:
            new = [p for p in idx if p not in self.original]
            if new:
                seen["new_contact"] = int(new[0])
        if original and "slip" in todo and "slip" not in seen:
            f, n = c.force[original], c.normal[original]
            fn = (f * n).sum(axis=1)
            ft = np.linalg.norm(f - fn[:, None] * n, axis=1)
            at_cone = np.flatnonzero(ft >= (1.0 - CONE_RTOL) * c.friction[original] * fn)
            if at_cone.size:
                seen["slip"] = int(idx[original[at_cone[0]]])
        if original and "slide" in todo and "slide" not in seen:
            fast = np.flatnonzero(self.sim.sliding_speeds(c)[original] > SLIDE_SPEED)
            if fast.size:
                seen["slide"] = int(idx[original[fast[0]]])
        if "moved" in todo and "moved" not in seen:
            dist, angle = palm_pose_change(*self.pose0, *self.sim.object_pose_in_palm())
            if dist >= LOSS_DISTANCE or angle >= LOSS_ANGLE:
                seen["moved"] = "moved" if dist >= LOSS_DISTANCE else "turned"


class RestWatch(Hook):
    """Ends a run: at rest, or the object left the hand (see the module docstring); ``outcome`` is
    ``"rest"``, ``"left"`` or ``None`` (still moving when the run's steps ran out).

    Each rate is the change over the last ``window`` seconds divided by that time (a drift, not
    the jitter of one step: a grazing contact's force flickers from step to step about a value
    that does not change); the object is at rest at the first step, ``window`` after the load
    stopped moving, at which every rate is below its tolerance. A pad that came or went within
    the window makes its force rate infinite.

    Args:
        sim: The simulator.
        tolerances: When the object is at rest.
        analyse: Ask the loop for the measures at the step found at rest.
    """

    def __init__(self, sim: Simulator, tolerances: RestTolerances, *, analyse: bool = False) -> None:
        self.sim, self.tol, self.analyse = sim, tolerances, analyse
        self.window = max(1, int(round(tolerances.window / sim.dt)))
        self.span = self.window * sim.dt
        self.check_every = max(1, int(round(GRASP_CHECK_INTERVAL / sim.dt)))
        self.pads = [i for i, g in enumerate(sim.geometry()) if g.get("pad") is not None]
        self.outcome: str | None = None
        self.k0 = self.n_moving = 0
        self.history: deque = deque(maxlen=self.window + 1)

    def arm(self, k0: int, n_moving: int) -> None:
        """The next run starts at loop step ``k0``; the load moves during its first ``n_moving`` steps."""
        self.k0, self.n_moving, self.outcome = k0, n_moving, None
        self.history.clear()

    def _now(self, c) -> tuple:
        p, q = self.sim.object_pose_in_palm()
        return p, q, self.sim.geom_poses()[0][self.pads], {int(i): c.force[r] for r, i in enumerate(c.index.tolist())}

    def at_rest(self, then: tuple, now: tuple) -> bool:
        """Whether the rates between two readings ``window`` apart are all below their tolerances."""
        tol, span = self.tol, self.span
        dist, angle = palm_pose_change(then[0], then[1], now[0], now[1])
        if dist / span >= tol.object_speed or angle / span >= tol.object_angular_speed:
            return False
        if len(self.pads) and float(np.linalg.norm(now[2] - then[2], axis=1).max()) / span >= tol.pad_speed:
            return False
        f0, f1 = then[3], now[3]
        if f0.keys() != f1.keys():
            return False
        return all(float(np.linalg.norm(f1[p] - f0[p])) / span < tol.force_rate for p in f1)

    def after_step(self, step: Step) -> None:
        if step.k < 0:  # the loop's observation of its start (no step taken): measures only
            step.analyse = step.analyse or self.analyse
            return
        n = step.k - self.k0 + 1  # steps of this run so far
        if n % self.check_every == 0:
            try:
                self.sim.check_grasp()
            except GraspLostError:
                self.outcome, step.stop = "left", True
                return
        if n + self.window <= self.n_moving:
            return  # too early for a window that starts after the load stopped moving
        self.history.append(self._now(step.contacts))
        if n >= self.n_moving + self.window and self.at_rest(self.history[0], self.history[-1]):
            self.outcome, step.stop = "rest", True
            step.analyse = step.analyse or self.analyse
