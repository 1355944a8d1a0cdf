"""Scenarios for any hand and object: the reference grasp's numbers mapped onto another grasp.

Every scenario is written for the reference grasp, the talon holding its 1 kg block (the
paper's), in its *grasp frame*: origin at the object's centre of mass, x along gravity (the
talon's world +x), y away from the palm (from the palm towards the object), z = x × y (out of
the finger plane). :func:`adapt` maps it onto another grasp described by a :class:`GraspScale`:

* the disturbance directions are turned from the grasp frame into the world (``R d``);
* forces scale with the object's weight, moments with its weight times its size (so that a
  disturbance asks as much of every grasp, relative to what holding the object asks);
* the grip profile is taken relative to the hold: ``hold + grip (g(t) - HOLD_GRIP)``, with
  ``grip`` the hand's squeeze per the talon's (synergy units are the hand's own);
* a stop displacement scales with the size.

For the reference grasp itself the scenario is returned unchanged (the same object: its numbers
are exactly the talon's).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .base import Disturbance, Profile, Scenario
from .common import HOLD_GRIP

__all__ = ["GraspScale", "Relative", "adapt", "REFERENCE_WEIGHT", "REFERENCE_SIZE", "REFERENCE_SQUEEZE"]

REFERENCE_WEIGHT = 9.81
"""The reference object's weight: the talon's 1 kg block under 9.81 m/s^2 [N]."""
REFERENCE_SIZE = float(np.sqrt(0.052**2 + 0.0085**2 + 0.06**2))
"""The reference object's size: the talon's block's bounding radius (half-sizes 52, 8.5, 60 mm) [m]."""
REFERENCE_SQUEEZE = 0.0436
"""The reference hand's squeeze beyond contact: the talon's 2.5 degrees [rad]."""


@dataclass(frozen=True)
class Relative:
    """A grip profile taken relative to the hold: ``hold + gain (base(t) - reference)``."""

    base: Profile
    hold: float
    gain: float
    reference: float = HOLD_GRIP

    def __call__(self, t: np.ndarray) -> np.ndarray:
        return self.hold + self.gain * (np.asarray(self.base(t), dtype=float) - self.reference)


@dataclass(frozen=True)
class GraspScale:
    """How the reference grasp's numbers map onto one grasp (see the module docstring).

    Attributes:
        rotation: The grasp frame's axes in the world (columns x, y, z). Shape (3, 3) as tuples.
        weight: The object's weight [N].
        size: The object's size (its geoms' bounding radius about its centre of mass) [m].
        hold_grip: The grasp's held synergy set-point.
        squeeze: The hand's squeeze beyond contact (its description's ``grasp.squeeze``).
        is_reference: The grasp is the reference one (the talon's own scene and block): no change.
    """

    rotation: tuple[tuple[float, float, float], ...]
    weight: float
    size: float
    hold_grip: float
    squeeze: float
    is_reference: bool = False

    @property
    def force_scale(self) -> float:
        """Weight per the reference's [-]."""
        return self.weight / REFERENCE_WEIGHT

    @property
    def moment_scale(self) -> float:
        """Weight times size per the reference's [-]."""
        return self.force_scale * self.size / REFERENCE_SIZE

    @property
    def length_scale(self) -> float:
        """Size per the reference's [-]."""
        return self.size / REFERENCE_SIZE


def adapt(scenario: Scenario, scale: GraspScale) -> Scenario:
    """``scenario`` mapped onto the grasp of ``scale`` (unchanged for the reference grasp)."""
    if scale.is_reference:
        return scenario
    R = np.asarray(scale.rotation, dtype=float)
    disturbances = []
    for d in scenario.disturbances:
        v = np.asarray(d.direction, dtype=float)
        w = np.concatenate([scale.force_scale * (R @ v[:3]), scale.moment_scale * (R @ v[3:])])
        disturbances.append(Disturbance(d.label, tuple(float(x) for x in w), d.profile))
    gain = scale.squeeze / REFERENCE_SQUEEZE
    stop = scenario.stop_displacement
    return replace(
        scenario,
        grip=Relative(scenario.grip, scale.hold_grip, gain),
        disturbances=tuple(disturbances),
        stop_displacement=None if stop is None else stop * scale.length_scale,
    )
