"""One control step of a run, as every output reads it.

The runner builds one :class:`StepRecord` per control step, after the simulation step and (on
analysed steps) the measures; the Rerun recorder and the JSON lines writer both read it, so that
the two files cannot disagree about what happened at a step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .grip import GripStep
    from .monitor import MonitorSample

__all__ = ["StepRecord"]


@dataclass(frozen=True, slots=True, eq=False)
class StepRecord:
    """What happened at one control step (SI units, world frame).

    Attributes:
        step: Control step index, 0 at the first recorded step [-].
        t: Simulated time at the end of the step, from the recording's start [s].
        grip_setpoint: Grip synergy set-point commanded for this step (the talon's: its thumb's angle) [rad].
        disturbance: External wrench applied at the block's centre of mass. Shape (6,) [N, N·m].
        block_position: Block's centre of mass. Shape (3,) [m].
        displacement: Block's distance from its held pose [m].
        joint_angles: The hand's joints (``TalonSim.joint_names``; the talon's thumb, finger A,
            finger B). Shape (j,) [rad].
        geom_positions: World position of each drawn geom. Shape (g, 3) [m].
        geom_quats_wxyz: World orientation of each drawn geom (MuJoCo's w, x, y, z). Shape (g, 4).
        contact_pads: Pad index of each sensed contact, increasing. Shape (k,).
        contact_positions: Sensed contact points. Shape (k, 3) [m].
        contact_normals: Contact normals into the block. Shape (k, 3) [-].
        contact_forces: Sensed force of each pad on the block. Shape (k, 3) [N].
        sample: The monitor's :class:`~talon.monitor.MonitorSample` on an analysed step, else ``None``
            (its pads' PGR states as ``talon.monitor.STATE_*`` codes, the form the recording keeps).
        events: Events reported with this step (plain dicts, see :class:`talon.summary.Event`);
            only analysed steps carry them.
        y_now: Internal force the hand applies now, in the coordinates of the controllable
            internal forces, when a grip controller computes it (``None`` otherwise). Shape (m,) [N].
        y_star: The internal force a grip controller tracks (``None`` without one). Shape (m,) [N].
        grip: The grip controller's update at this step (a :class:`talon.grip.GripStep`: its
            status, the set-point it commands from the next step on, the limit that cut it, why
            it holds), or ``None`` when the controller did not run at this step.
    """

    step: int
    t: float
    grip_setpoint: float
    disturbance: np.ndarray
    block_position: np.ndarray
    displacement: float
    joint_angles: np.ndarray
    geom_positions: np.ndarray
    geom_quats_wxyz: np.ndarray
    contact_pads: np.ndarray
    contact_positions: np.ndarray
    contact_normals: np.ndarray
    contact_forces: np.ndarray
    sample: MonitorSample | None = None
    events: tuple[dict[str, Any], ...] = ()
    y_now: np.ndarray | None = None
    y_star: np.ndarray | None = None
    grip: GripStep | None = None

    @property
    def analysed(self) -> bool:
        """True when the measures were evaluated at this step."""
        return self.sample is not None
