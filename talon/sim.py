"""The simulated Instrumented Talon: state, stepping, control, load and contacts.

:class:`TalonSim` owns one ``MjModel``/``MjData`` pair of a talon scene (by default the paper's
under the ``lumped`` contact model, ``models/talon_lumped_scene.xml``; ``contact_model="soft"``
gives MuJoCo's soft contacts, ``models/talon_scene.xml``) and implements the simulator contract,
:class:`talon.simulator.Simulator`:

* contacts: one hard-finger contact per touching pad (:mod:`talon.contacts`), seen through the
  sensor model (:mod:`talon.sensing`);
* the grasp snapshot of any step (:meth:`TalonSim.snapshot`): the bridge of :mod:`talon.bridge`
  (coupled Jacobian, pad springs, servo stiffness, wrench), with the wrench either known
  (gravity plus the applied disturbance, the default) or estimated from the sensed contact
  forces, ``w = -G t`` (as the paper's instrument does);
* the visual geometry (:mod:`talon.geometry`);
* what the studies need: the integration state (:meth:`TalonSim.get_state`,
  :meth:`TalonSim.set_state`), the friction, the block's pose in the palm and the pads'
  sliding speeds.

Frames: the paper's scene is built in the paper's hand frame (finger plane xy, gravity along
+x), so world coordinates are hand coordinates; :meth:`TalonSim.to_hand_frame` maps world
points through the palm's pose for models built otherwise.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

import mujoco
import numpy as np

from robustness.snapshot import GraspSnapshot

from .bridge import DEFAULT_MAX_FORCE, GraspBridge
from .contacts import PadContact, PadContactArrays, PadContactReader
from .errors import ConfigError, GraspLostError, SimulationError
from .geometry import VisualGeometry
from .hand import HandDescription
from .loop import GRASP_CHECK_INTERVAL
from .model import (
    CONTACT_MODELS,
    DEFAULT_CONTACT_MODEL,
    DEFAULT_MODEL,
    HandIds,
    find_ids,
)
from .sensing import Sensor, SensorModel
from .simulator import Pose, SetpointRange
from .synergy import MotorSynergy

__all__ = [
    "CONTACT_MODELS",
    "DEFAULT_CONTACT_MODEL",
    "DEFAULT_MODEL",
    "DEFAULT_MAX_FORCE",
    "GRASP_LOST_DISTANCE",
    "GRASP_CHECK_INTERVAL",
    "TalonSim",
    "PadContact",
    "SensorModel",
]

GRASP_LOST_DISTANCE = 0.01
"""The block counts as dropped when its centre moves this far from the grasp pose [m]."""

WrenchSource = Literal["known", "estimated"]
_WRENCH_SOURCES = ("known", "estimated")
_STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION
"""What :meth:`TalonSim.get_state` holds: everything the integrator reads (time, qpos, qvel,
act, warm start, ctrl, applied forces, mocap, user data, equality activations)."""


class TalonSim:
    """A hand scene in MuJoCo (by default the talon's: one coupled degree of freedom, one block).

    Args:
        model_path: MJCF scene (default: the hand's scene of ``contact_model``).
        contact_model: The contact model, a key of :data:`talon.model.CONTACT_MODELS`
            (``"lumped"``, the default, or ``"soft"``); not together with ``model_path``.
        hand: The hand description (:mod:`talon.hand`): a :class:`~talon.hand.HandDescription`,
            a shipped hand's name or a ``.toml`` file (default: the talon). Its names are looked
            up in the model.
        object: An object description (a shipped object's name or a ``.toml`` file) placed at
            the hand's ``object.pose`` instead of the model's own object (see :mod:`talon.scene`);
            not together with ``model_path``.
        sensor: Sensor model (default: ground truth).
        pad_stiffness: Contact stiffness ``k_t = k_n`` of every pad [N/m]; ``None`` reads the
            pads' slide springs, or measures MuJoCo's normal stiffness each step when the pads
            have none (see :mod:`talon.bridge`).
        seed: Seed of the sensor noise when ``sensor.seed`` is ``None``.
        rigid_joints: Report ``joint_stiffness = None`` (``R_q -> inf``) instead of the servo's.
        max_force: Force limit ``f_max`` of every pad [N].
        wrench_source: ``"known"`` (gravity plus disturbance) or ``"estimated"`` (``-G t`` from
            the sensed forces) for ``GraspSnapshot.wrench``.

    Raises:
        ModelError: missing or invalid model file, a model without the elements the hand's
            description names (contacts, motors, object, palm), or a hand that never holds the
            object (its closing procedure).
        ConfigError: an invalid option.
    """

    def __init__(
        self,
        model_path: str | Path | None = None,
        *,
        contact_model: str | None = None,
        sensor: SensorModel | None = None,
        pad_stiffness: float | None = None,
        seed: int | None = None,
        rigid_joints: bool = False,
        max_force: float = DEFAULT_MAX_FORCE,
        wrench_source: WrenchSource = "known",
        hand: HandDescription | str | Path | None = None,
        object: Any = None,  # noqa: A002 (the option's name)
    ) -> None:
        if pad_stiffness is not None and not (np.isfinite(pad_stiffness) and pad_stiffness > 0):
            raise ConfigError("pad_stiffness", pad_stiffness, "must be a finite number > 0 N/m, or None")
        if not (np.isfinite(max_force) and max_force > 0):
            raise ConfigError("max_force", max_force, "must be a finite number > 0 N")
        if wrench_source not in _WRENCH_SOURCES:
            raise ConfigError("wrench_source", wrench_source, f"must be one of {_WRENCH_SOURCES}")
        if sensor is not None and not isinstance(sensor, SensorModel):
            raise ConfigError("sensor", type(sensor).__name__, "must be a talon.sensing.SensorModel")
        from .scene import open_scene

        scene = open_scene(hand, object, contact_model, model_path)  # one-line errors of bad input
        self.hand: HandDescription = scene.hand
        """The hand's description (:mod:`talon.hand`; ``contacts.bodies`` resolved into geoms)."""
        self.object = scene.object
        """The object description placed in the scene, or ``None`` (the model's own object)."""
        self.model: mujoco.MjModel = scene.model
        self.model_path = scene.path
        self._contact_model: str | None = None if model_path is not None else scene.contact_model
        self.ids: HandIds = find_ids(self.model, self.hand, object_body=scene.object_body)
        self.data: mujoco.MjData = mujoco.MjData(self.model)
        self.sensor_model = sensor if sensor is not None else SensorModel()
        self.wrench_source: WrenchSource = wrench_source
        self._sensor = Sensor(self.sensor_model, seed=seed)
        self._reader = PadContactReader(self.model, self.ids.pads, self.ids.block_geoms, self.ids.pad_names)
        self.bridge = GraspBridge(
            self.model,
            self.data,
            self.ids,
            pad_stiffness=None if pad_stiffness is None else float(pad_stiffness),
            rigid_joints=bool(rigid_joints),
            max_force=float(max_force),
        )
        """The snapshot's bridge (:mod:`talon.bridge`): Jacobian, stiffness, wrench, constants."""
        self.visual_geometry = VisualGeometry(self.model, self.ids)
        """The visible geoms (:mod:`talon.geometry`)."""
        self._joint_qpos = np.array(self.ids.qpos, dtype=np.int64)  # (joints,) qpos address of each joint
        self._pad_bodies = np.asarray(self.ids.pad_bodies, dtype=np.int64)  # (pads,) body id of each pad
        self._friction_geoms = list(self.ids.pads) + list(self.ids.block_geoms)
        self.synergy = MotorSynergy(self.model, self.data, self.ids.actuators, self.hand.synergy)
        """The grip synergy of the hand's motors (:mod:`talon.synergy`)."""
        self._acquired: np.ndarray | None = None  # the state the closing procedure ended in
        self.reset()

    # ------------------------------------------------------------------ options
    @property
    def contact_model(self) -> str | None:
        """Name of the contact model (a key of ``CONTACT_MODELS``), ``None`` for another file."""
        return self._contact_model

    @property
    def pad_names(self) -> tuple[str, ...]:
        """Name of each pad (contact geom), in pad-index order (the hand description's contacts)."""
        return self.ids.pad_names

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Label of each of :meth:`joint_angles`' joints (:attr:`talon.model.HandIds.joint_names`)."""
        return self.ids.joint_names

    @property
    def pad_stiffness(self) -> float | None:
        """``k_t = k_n`` of every pad [N/m], or ``None`` (the pads' springs, or MuJoCo's)."""
        return self.bridge.pad_stiffness

    @property
    def rigid_joints(self) -> bool:
        """Whether the snapshot reports rigid joints (``joint_stiffness = None``)."""
        return self.bridge.rigid_joints

    @property
    def max_force(self) -> float:
        """Force limit ``f_max`` of every pad [N]."""
        return self.bridge.max_force

    @property
    def gravity(self) -> np.ndarray:
        """The model's gravitational acceleration, world frame, a read-only copy. Shape (3,) [m/s^2]."""
        g = np.array(self.model.opt.gravity, dtype=float)
        g.flags.writeable = False
        return g

    @property
    def contact_reader(self) -> PadContactReader:
        """The reader that aggregates MuJoCo's contact points into per-pad contacts."""
        return self._reader

    # ------------------------------------------------------------------ time and state
    @property
    def dt(self) -> float:
        """Model timestep [s]."""
        return float(self.model.opt.timestep)

    @property
    def time(self) -> float:
        """Simulated time since :meth:`reset` [s]."""
        return float(self.data.time)

    @property
    def steps(self) -> int:
        """Simulation steps since :meth:`reset`."""
        return self._steps

    def reset(self) -> None:
        """Put the hand and the object in the grasp pose with no load: the description's
        keyframe (the talon's ``grasp``: the paper's grasp plus the default squeeze), or the
        grasp its closing procedure acquired (:mod:`talon.acquire`; run at the first reset,
        then restored).

        The grip set-point is the grasp's, the disturbance is cleared, the sensor restarts and
        :attr:`time` and :attr:`steps` are 0.
        """
        m, d = self.model, self.data
        if self.ids.keyframe >= 0:
            mujoco.mj_resetDataKeyframe(m, d, self.ids.keyframe)
        elif self._acquired is not None:
            mujoco.mj_setState(m, d, self._acquired, _STATE_SPEC)
        else:
            mujoco.mj_resetData(m, d)
            self.synergy.reset()
        d.xfrc_applied[:] = 0.0
        mujoco.mj_forward(m, d)
        self._restart()
        if self.ids.keyframe < 0 and self._acquired is None:
            from .acquire import acquire_grasp

            acquire_grasp(self)
            d.time = 0.0
            d.xfrc_applied[:] = 0.0
            self._acquired = self.get_state()
            mujoco.mj_forward(m, d)
            self._restart()

    def _restart(self) -> None:
        """Step count, reference pose and sensor from the state now (the end of :meth:`reset`)."""
        d = self.data
        self._steps = 0
        self._reference_position = d.xipos[self.ids.block_body].copy()
        self._sensor.reset()
        self._reading_step = -1
        self._reading: list[PadContact] | None = []
        self._reading_arrays: PadContactArrays | None = None
        if self._sensor.needs_every_step:
            self._sensor.sample(self.pad_contacts())

    def step(self, n: int = 1) -> None:
        """Advance ``n`` simulation steps.

        Raises:
            SimulationError: the state became non-finite (the simulation diverged).
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise ConfigError("n", n, "must be an integer >= 0 (steps)")
        m, d = self.model, self.data
        every = self._sensor.needs_every_step
        for _ in range(int(n)):
            mujoco.mj_step(m, d)
            self._steps += 1
            if every:
                self._sensor.sample(self.pad_contacts())
        if n and not math.isfinite(d.qpos @ d.qpos):  # a NaN or an inf anywhere (or a diverged |qpos|)
            raise SimulationError("qpos", "non-finite", f"must stay finite (diverged at t = {d.time:.3f} s)")

    def warm_up(self) -> None:
        """Load the compiled readouts (contacts, snapshot, geom poses) from numba's cache now, by
        using them once on the current state (which they leave unchanged): the first call in a
        process loads them, which a timed loop should not pay for at its first step."""
        self.snapshot()
        self.geom_poses()

    def settle(self, seconds: float = 1.0) -> None:
        """Hold the grip set-point and the load for ``seconds`` so that the grasp comes to rest
        (on the run loop: :func:`talon.loop.settle`).

        Raises:
            ConfigError: ``seconds`` is not a finite duration >= 0.
            GraspLostError: the block moved more than ``GRASP_LOST_DISTANCE`` from the grasp
                pose (it fell out of the hand).
        """
        from .loop import settle

        settle(self, seconds)

    def check_grasp(self) -> None:
        """Raise :class:`GraspLostError` when the block is no longer held."""
        drift = self.block_drift()
        if drift > GRASP_LOST_DISTANCE:
            raise GraspLostError(
                "block displacement",
                f"{1000 * drift:.1f} mm at t = {self.time:.3f} s",
                f"must stay below {1000 * GRASP_LOST_DISTANCE:.0f} mm from the grasp pose "
                "(the block fell out of the hand: grip set-point too open or load too large?)",
            )

    def block_drift(self) -> float:
        """Distance of the block's centre of mass from its pose at :meth:`reset` [m]."""
        return float(np.linalg.norm(self.data.xipos[self.ids.block_body] - self._reference_position))

    def get_state(self) -> np.ndarray:
        """The integration state now, a copy (MuJoCo's ``mjSTATE_INTEGRATION``: time, qpos,
        qvel, act, warm start, ctrl (the set-point), applied wrenches, ...). Shape (s,)."""
        state = np.empty(mujoco.mj_stateSize(self.model, _STATE_SPEC))
        mujoco.mj_getState(self.model, self.data, state, _STATE_SPEC)
        return state

    def set_state(self, state: np.ndarray) -> None:
        """Restore a state of :meth:`get_state`, then ``mj_forward`` (contacts and forces of the
        restored state), so that stepping from it repeats the same trajectory.

        :attr:`steps` counts on; the next sensor reading is the restored state's (a sensor's
        averaging window keeps its samples).

        Raises:
            ConfigError: ``state`` is not a finite vector of :meth:`get_state`'s size.
        """
        size = mujoco.mj_stateSize(self.model, _STATE_SPEC)
        a = np.asarray(state, dtype=float)
        if a.shape != (size,) or not np.isfinite(a).all():
            raise ConfigError("state", f"shape {a.shape}", f"must be {size} finite numbers from get_state()")
        mujoco.mj_setState(self.model, self.data, a, _STATE_SPEC)
        mujoco.mj_forward(self.model, self.data)
        self._reading_step = -1  # a reading taken at this step count was of another state

    # ------------------------------------------------------------------ control and load
    @property
    def grip_setpoint(self) -> float:
        """The synergy value of the motors' set-points now (the talon's: the thumb's [rad])."""
        return self.synergy.value

    @property
    def setpoint_range(self) -> SetpointRange | None:
        """The synergy values the actuators' control ranges allow ``(low, high)`` (the talon's:
        its servo's range [rad]), or ``None`` when no motor is limited."""
        return self.synergy.range

    def set_grip(self, q: float) -> None:
        """Set the grip synergy to ``q``: every motor's set-point ``open + close q`` (the talon's:
        the thumb joint set-point [rad]; the fingers follow through the coupling)."""
        self.synergy.set(q)

    @property
    def motor_setpoints(self) -> np.ndarray:
        """Every motor's set-point now, in motor order (ctrl units: rad or m). Shape (q,)."""
        return self.synergy.setpoints

    def set_motor_setpoints(self, values: Any) -> None:
        """Set every motor's set-point (ctrl units), each within its actuator's range
        (:meth:`talon.synergy.MotorSynergy.set_setpoints`)."""
        self.synergy.set_setpoints(values)

    def set_friction(self, mu: float) -> None:
        """Set the sliding friction coefficient of every pad and of the block's geoms [-].

        MuJoCo takes a contact's friction from its geoms when it detects the contact: the new
        value applies from the next step (or :meth:`reset`) on.

        Raises:
            ConfigError: ``mu`` is not a finite number > 0.
        """
        if isinstance(mu, bool) or not isinstance(mu, (int, float, np.number)) or not (math.isfinite(mu) and mu > 0):
            raise ConfigError("friction", mu, "must be a finite number > 0")
        self.model.geom_friction[self._friction_geoms, 0] = mu

    def set_disturbance(self, wrench: Any) -> None:
        """Apply a world-frame wrench on the block at its centre of mass until changed.

        Args:
            wrench: Force [N] then moment [N m]. Shape (6,).
        """
        w = np.asarray(wrench, dtype=float)
        if w.shape != (6,) or not np.isfinite(w).all():
            raise ConfigError("disturbance", wrench, "must be 6 finite numbers [fx, fy, fz, mx, my, mz]")
        self.data.xfrc_applied[self.ids.block_body] = w

    @property
    def disturbance(self) -> np.ndarray:
        """The applied disturbance wrench, world frame, at the block's COM. Shape (6,)."""
        return self.data.xfrc_applied[self.ids.block_body].copy()

    # ------------------------------------------------------------------ kinematics
    def joint_angles(self) -> np.ndarray:
        """The hand's joint angles (:attr:`joint_names`; the talon's thumb, finger A, finger B).
        Shape (joints,) [rad or m]."""
        return self.data.qpos[self._joint_qpos]  # indexing with an array copies

    def block_pose(self) -> Pose:
        """Block body position (3,) [m] and orientation quaternion wxyz (4,), world frame."""
        b = self.ids.block_body
        return Pose(self.data.xpos[b].copy(), self.data.xquat[b].copy())

    def block_position(self) -> np.ndarray:
        """Block body position, the first of :meth:`block_pose`. Shape (3,) [m]."""
        return self.data.xpos[self.ids.block_body].copy()

    def block_com(self) -> np.ndarray:
        """Block centre of mass, the snapshot's reference point. Shape (3,) [m]."""
        return self.data.xipos[self.ids.block_body].copy()

    def object_pose_in_palm(self) -> Pose:
        """The block relative to the palm: its centre of mass in the palm's frame (3,) [m] and
        its body's orientation relative to the palm's, quaternion wxyz (4,)."""
        d, body, palm = self.data, self.ids.block_body, self.ids.palm_body
        R = d.xmat[palm].reshape(3, 3)
        p = R.T @ (d.xipos[body] - d.xpos[palm])
        palm_inv = np.empty(4)
        mujoco.mju_negQuat(palm_inv, d.xquat[palm])
        q = np.empty(4)
        mujoco.mju_mulQuat(q, palm_inv, d.xquat[body])
        return Pose(p, q)

    def sliding_speeds(self, contacts: PadContactArrays) -> np.ndarray:
        """Tangential speed of the block against each pad at its contact point [m/s]. Shape (k,).

        For the rows of ``contacts`` (their pads, points and normals), from MuJoCo's ``cvel``
        (each body's angular and linear velocity, world orientation, the linear one at its
        tree's centre of mass ``subtree_com[body_rootid]``), so the speeds belong to the same
        forward pass as the step's contact forces.
        """
        m, d = self.model, self.data
        points, normals = contacts.position, contacts.normal

        def point_velocity(bodies: np.ndarray) -> np.ndarray:
            v = d.cvel[bodies]  # (k, 6): rot, lin
            com = d.subtree_com[m.body_rootid[bodies]]
            return v[:, 3:] + np.cross(v[:, :3], points - com)

        rel = point_velocity(np.full(points.shape[0], self.ids.block_body)) - point_velocity(
            self._pad_bodies[contacts.index]
        )
        rel -= (rel * normals).sum(axis=1)[:, None] * normals
        return np.sqrt((rel * rel).sum(axis=1))

    def to_hand_frame(self, points: np.ndarray) -> np.ndarray:
        """World points (..., 3) in the palm's frame (the paper's hand frame) [m]."""
        p = self.ids.palm_body
        R = self.data.xmat[p].reshape(3, 3)
        return (np.asarray(points, dtype=float) - self.data.xpos[p]) @ R

    def vectors_to_hand_frame(self, vectors: np.ndarray) -> np.ndarray:
        """World directions or forces (..., 3) in the palm's frame."""
        R = self.data.xmat[self.ids.palm_body].reshape(3, 3)
        return np.asarray(vectors, dtype=float) @ R

    # ------------------------------------------------------------------ the bridge's quantities
    @property
    def pads_on_springs(self) -> bool:
        """Whether the pads sit on slide springs (then the snapshot's ``K_s`` is theirs)."""
        return self.bridge.pads_on_springs

    def pad_spring_stiffness(self, pads: Any = None, normals: Any = None) -> np.ndarray:
        """``[k_t, k_n]`` of the pads' slide springs along the contact normals [N/m]. Shape (k, 2).

        Args:
            pads: Pad indices (default: the true active contacts').
            normals: Unit contact normals, shape (k, 3) (default: those of the active contacts).

        Raises:
            ConfigError: the pads have no slide springs (the ``soft`` model).

        See :meth:`talon.bridge.GraspBridge.pad_spring_stiffness`.
        """
        if self.bridge.pads_on_springs and (pads is None or normals is None):
            contacts = self.pad_contacts()
            pads = [c.index for c in contacts] if pads is None else pads
            normals = np.array([c.normal for c in contacts]) if normals is None else normals
        return self.bridge.pad_spring_stiffness(pads, normals)

    def coupling_column(self) -> np.ndarray:
        """``C``'s first column: joint velocities per unit velocity of the first motor's
        coordinate (the talon's thumb). Shape (nv,).

        See :meth:`talon.bridge.GraspBridge.coupling_column`.
        """
        return self.bridge.coupling_column()

    def coupling_matrix(self) -> np.ndarray:
        """``C``: joint velocities per unit velocity of each motor's coordinate. Shape (nv, q).

        See :meth:`talon.bridge.GraspBridge.coupling_matrix`.
        """
        return self.bridge.coupling_matrix()

    def hand_jacobian(self, contacts: list[PadContact] | None = None) -> np.ndarray:
        """World velocity of each pad's material point at its contact per unit coupled velocity.

        Args:
            contacts: Pads and points (default: the true active contacts).

        Returns:
            ``J_q C`` stacked per contact. Shape (3n, q) [m/rad].
        """
        contacts = self.pad_contacts() if contacts is None else contacts
        pads = [c.index for c in contacts]
        positions = np.array([c.position for c in contacts], dtype=float).reshape(len(contacts), 3)
        return self.bridge.hand_jacobian(pads, positions, self.coupling_matrix())[0]

    def servo_stiffness(self) -> float:
        """Stiffness of the first motor's coordinate from its position actuator and the joint
        springs [N m/rad] (the talon's one coupled DOF).

        See :meth:`talon.bridge.GraspBridge.servo_stiffness`.
        """
        return self.bridge.servo_stiffness()

    def servo_stiffness_matrix(self) -> np.ndarray:
        """``R_q`` of the motors' coordinates. Shape (q, q). See
        :meth:`talon.bridge.GraspBridge.servo_stiffness_matrix`."""
        return self.bridge.servo_stiffness_matrix()

    # ------------------------------------------------------------------ contacts and wrench
    def pad_contacts(self) -> list[PadContact]:
        """The true per-pad contacts now (active pads only, in pad order; no sensor model)."""
        return self._reader.read(self.data)

    def sensed_contacts(self) -> list[PadContact]:
        """The per-pad contacts as the sensor model reports them at this step."""
        self._sense()
        if self._reading is None:
            self._reading = self._reader.contacts(self._reading_arrays)
        return self._reading

    def sensed_contact_arrays(self) -> PadContactArrays:
        """:meth:`sensed_contacts` as arrays, one row per contact in the same order."""
        self._sense()
        if self._reading_arrays is None:
            self._reading_arrays = PadContactArrays.stack(self._reading)
        return self._reading_arrays

    def _sense(self) -> None:
        """Take this step's sensor reading unless taken already (kept until the next step).

        Ground truth reads the contacts as arrays and makes the list only when asked for;
        another sensor model works on the list and stacks it only when asked for.
        """
        if self._reading_step == self._steps:
            return
        if self.sensor_model.ground_truth:  # Sensor.reading would return the true contacts
            self._reading, self._reading_arrays = None, self._reader.read_arrays(self.data)
        else:
            self._reading, self._reading_arrays = self._sensor.reading(self.pad_contacts()), None
        self._reading_step = self._steps

    def known_wrench(self) -> np.ndarray:
        """Gravity plus the applied disturbance on the block, about its COM. Shape (6,) [N, N m]."""
        return self.bridge.known_wrench()

    def estimated_wrench(self, contacts: list[PadContact] | None = None) -> np.ndarray:
        """``w = -G t`` from the (sensed) contact forces, about the block's COM. Shape (6,)."""
        return self.bridge.estimated_wrench(self.sensed_contacts() if contacts is None else contacts)

    def contact_wrench(self, contacts: list[PadContact] | None = None) -> np.ndarray:
        """Total wrench of the hand on the block about its COM (``G t``). Shape (6,)."""
        return -self.estimated_wrench(self.pad_contacts() if contacts is None else contacts)

    def snapshot(self) -> GraspSnapshot:
        """The grasp at this step, through the sensor model, as a :class:`GraspSnapshot`.

        The wrench is :meth:`known_wrench` or :meth:`estimated_wrench` (``wrench_source``); the
        rest is the bridge's (:meth:`talon.bridge.GraspBridge.snapshot`: trusted when every
        array is known valid, validated otherwise).
        """
        contacts = self.sensed_contact_arrays()
        if self.wrench_source == "known":
            wrench = self.known_wrench()  # finite: set_disturbance checks the disturbance
            wrench_checked = True
        else:
            wrench = self.estimated_wrench(self.sensed_contacts())
            wrench_checked = bool(np.isfinite(wrench).all())
        return self.bridge.snapshot(contacts, wrench, wrench_checked)

    # ------------------------------------------------------------------ visualisation
    def geometry(self) -> list[dict[str, Any]]:
        """Static description of every visible geom, in :meth:`geom_poses` order.

        See :meth:`talon.geometry.VisualGeometry.describe`.
        """
        return self.visual_geometry.describe()

    def geom_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """World poses of the :meth:`geometry` geoms now: positions (k, 3) [m], quats wxyz (k, 4).

        See :meth:`talon.geometry.VisualGeometry.poses`.
        """
        return self.visual_geometry.poses(self.data)
