"""The simulator contract: what the run loop and the studies need of a simulator.

:class:`Simulator` is a static contract (a :class:`typing.Protocol`, never probed at run time):
the run loop, the scenarios' runs and the validation study are written against these members
only, and :class:`talon.sim.TalonSim` implements every one of them (``tests/test_simulator.py``
checks it member by member). A simulator of another hand or object provides the same members.

Conventions: SI units; world frame (the paper's scene is built in the hand frame, so the two
coincide there); quaternions ``wxyz``; a wrench is force then moment, ``[fx, fy, fz, mx, my,
mz]`` [N, N m]. "Now" means the state after the last :meth:`~Simulator.reset`,
:meth:`~Simulator.step` or :meth:`~Simulator.set_state`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import numpy as np

if TYPE_CHECKING:
    from robustness.snapshot import GraspSnapshot

    from .contacts import PadContact, PadContactArrays, PadContactReader

__all__ = ["Pose", "SetpointRange", "Simulator"]


class SetpointRange(NamedTuple):
    """The range a grip set-point must stay within, inclusive [rad]."""

    low: float
    """Smallest set-point [rad]."""
    high: float
    """Largest set-point [rad]."""


class Pose(NamedTuple):
    """A rigid body's pose: where it is and how it is turned."""

    position: np.ndarray
    """Position. Shape (3,) [m]."""
    quaternion: np.ndarray
    """Orientation, unit quaternion wxyz. Shape (4,) [-]."""


class Simulator(Protocol):
    """A simulated hand holding one object, with one coupled (grip) degree of freedom.

    The members, in groups: time and set-up (:attr:`dt`, :attr:`time`, :attr:`steps`,
    :attr:`pad_names`, :attr:`contact_model`, :attr:`gravity`, :meth:`reset`, :meth:`step`,
    :meth:`warm_up`); control and load (:meth:`set_grip`, :attr:`grip_setpoint`,
    :attr:`setpoint_range`, :meth:`set_disturbance`, :attr:`disturbance`); the object
    (:meth:`block_position`, :meth:`block_pose`, :meth:`block_com`, :meth:`block_drift`,
    :meth:`check_grasp`); the hand and its contacts (:meth:`joint_angles`, :meth:`pad_contacts`,
    :meth:`sensed_contact_arrays`, :attr:`contact_reader`); outputs (:meth:`snapshot`,
    :meth:`geometry`, :meth:`geom_poses`); and for the studies (:meth:`get_state`,
    :meth:`set_state`, :meth:`set_friction`, :meth:`object_pose_in_palm`, :meth:`sliding_speeds`).
    """

    # ------------------------------------------------------------------ time and set-up
    @property
    def dt(self) -> float:
        """Length of one simulation step [s]."""
        ...

    @property
    def time(self) -> float:
        """Simulated time since :meth:`reset` [s] (restored by :meth:`set_state`)."""
        ...

    @property
    def steps(self) -> int:
        """Simulation steps taken since :meth:`reset` (counts on through :meth:`set_state`)."""
        ...

    @property
    def pad_names(self) -> tuple[str, ...]:
        """Name of each pad, in pad-index order (the index of ``PadContact.index``)."""
        ...

    @property
    def contact_model(self) -> str | None:
        """Name of the contact model simulated (e.g. ``"lumped"``, ``"soft"``), ``None`` when unnamed."""
        ...

    @property
    def gravity(self) -> np.ndarray:
        """The model's gravitational acceleration, world frame, a read-only copy. Shape (3,) [m/s^2]."""
        ...

    def reset(self) -> None:
        """Put the hand and the object in the grasp pose with no load: the grip set-point is the
        model's initial one, the disturbance zero, the sensor restarted, :attr:`steps` 0."""
        ...

    def step(self, n: int = 1) -> None:
        """Advance ``n >= 0`` simulation steps (``n * dt`` seconds).

        Raises:
            SimulationError: the state became non-finite (the simulation diverged).
        """
        ...

    def warm_up(self) -> None:
        """Make the per-step readouts ready (e.g. load compiled code) without changing the state,
        so that a timed loop does not pay for it at its first step."""
        ...

    # ------------------------------------------------------------------ control and load
    def set_grip(self, q: float) -> None:
        """Set the grip set-point [rad] from the next step on.

        Raises:
            ConfigError: ``q`` is not finite or is outside :attr:`setpoint_range`.
        """
        ...

    @property
    def grip_setpoint(self) -> float:
        """The grip set-point now [rad]."""
        ...

    @property
    def setpoint_range(self) -> SetpointRange | None:
        """The range :meth:`set_grip` accepts, ``(low, high)`` [rad], or ``None`` when unlimited."""
        ...

    def set_disturbance(self, wrench: Any) -> None:
        """Apply a world-frame wrench on the object at its centre of mass until changed.

        Args:
            wrench: ``[fx, fy, fz, mx, my, mz]``. Shape (6,) [N, N m].

        Raises:
            ConfigError: not 6 finite numbers.
        """
        ...

    @property
    def disturbance(self) -> np.ndarray:
        """The applied disturbance wrench (a copy), world frame, at the object's COM. Shape (6,) [N, N m]."""
        ...

    # ------------------------------------------------------------------ the object
    def block_position(self) -> np.ndarray:
        """The object's body position now (its frame's origin; the paper's block has its centre of
        mass there, see :meth:`block_com`), world frame. Shape (3,) [m]."""
        ...

    def block_pose(self) -> Pose:
        """The object's body frame now: position (3,) [m] and quaternion wxyz (4,), world frame."""
        ...

    def block_com(self) -> np.ndarray:
        """The object's centre of mass now, the snapshot's reference point. Shape (3,) [m]."""
        ...

    def block_drift(self) -> float:
        """Distance of the object's centre of mass from its pose at :meth:`reset` [m]."""
        ...

    def check_grasp(self) -> None:
        """Raise ``GraspLostError`` when the object is no longer held (it drifted too far)."""
        ...

    # ------------------------------------------------------------------ the hand and the contacts
    def joint_angles(self) -> np.ndarray:
        """The hand's joint angles now (a copy), one per joint in the model's order. Shape (j,) [rad]."""
        ...

    def pad_contacts(self) -> list[PadContact]:
        """The true contacts now, one per touching pad in pad order (no sensor model)."""
        ...

    def sensed_contact_arrays(self) -> PadContactArrays:
        """The contacts as the sensor reports them at this step, one row per touching pad in pad
        order (read-only arrays; the same object until the next step)."""
        ...

    @property
    def contact_reader(self) -> PadContactReader:
        """The reader that aggregates the model's contact points into per-pad contacts."""
        ...

    # ------------------------------------------------------------------ outputs
    def snapshot(self) -> GraspSnapshot:
        """The grasp now, through the sensor model, as a validated (or trusted) ``GraspSnapshot``."""
        ...

    def geometry(self) -> list[dict[str, Any]]:
        """Static description of every visible geom, in :meth:`geom_poses` order (``body``,
        ``name``, ``type``, ``size`` [m], ``rgba``, ``geom_id``, ``pad``: the pad index or ``None``)."""
        ...

    def geom_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """World poses of the :meth:`geometry` geoms now: positions (k, 3) [m], quaternions wxyz (k, 4)."""
        ...

    # ------------------------------------------------------------------ for the studies
    def get_state(self) -> np.ndarray:
        """The integration state now (time, positions, velocities, actuation, set-point, applied
        wrenches: MuJoCo's ``mjSTATE_INTEGRATION``), a copy. Shape (s,) [mixed units]."""
        ...

    def set_state(self, state: np.ndarray) -> None:
        """Restore a state from :meth:`get_state` of the same simulator and recompute what depends
        on it (contacts, forces), so that stepping from it repeats the same trajectory.

        Raises:
            ConfigError: ``state`` is not a finite vector of :meth:`get_state`'s size.
        """
        ...

    def set_friction(self, mu: float) -> None:
        """Set the sliding friction coefficient of every pad and of the object [-] (from the next
        step or :meth:`reset` on).

        Raises:
            ConfigError: ``mu`` is not a finite number > 0.
        """
        ...

    def object_pose_in_palm(self) -> Pose:
        """The object relative to the palm now: its centre of mass in the palm's frame (3,) [m]
        and its orientation relative to the palm's, quaternion wxyz (4,)."""
        ...

    def sliding_speeds(self, contacts: PadContactArrays) -> np.ndarray:
        """Tangential speed of the object against each pad at its contact point now, for the rows
        of ``contacts`` (their pads, points and normals). Shape (k,) [m/s]."""
        ...
