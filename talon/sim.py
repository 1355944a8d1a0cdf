"""The simulated Instrumented Talon: stepping, control, disturbances and grasp snapshots.

:class:`TalonSim` owns one ``MjModel``/``MjData`` pair of a talon scene (by default the paper's
under the ``lumped`` contact model, ``models/talon_lumped_scene.xml``; ``contact_model="soft"``
gives MuJoCo's soft contacts, ``models/talon_scene.xml``) and turns any simulation step into a
:class:`robustness.GraspSnapshot`:

* contacts: one hard-finger contact per touching pad (:mod:`talon.contacts`), seen through the
  sensor model (:mod:`talon.sensing`);
* ``hand_jacobian`` (3n, 1): the world velocity of each pad's material point at the contact per
  unit velocity of the one coupled degree of freedom, ``J_q C`` with ``C`` the coupling column
  of the joint equality constraints (thumb 1, fingers -1 in the paper's scene);
* ``stiffness``: ``[k_t, k_n]`` per pad. When the pads sit on spring-loaded slide joints (the
  ``lumped`` model), they are the model's own springs: ``k_n = n^T S n`` and
  ``k_t = (trace S - k_n) / 2`` with ``S = sum_j k_j a_j a_j^T`` over the pad's slides (stiffness
  ``k_j``, world axis ``a_j``) and ``n`` the contact normal (2e4 N/m each in the paper's lumped
  scene). Otherwise (the ``soft`` model) ``k_n`` is the normal stiffness MuJoCo's soft contact
  actually has at this step (``K I / R`` summed over the pad's points, about 1.27e6 N/m per pad)
  and ``k_t = k_n``: MuJoCo's friction has no tangential spring (a stuck contact creeps
  instead), so the bridge takes the paper's homogeneous ``K = k I``. ``pad_stiffness`` sets both
  to one value instead;
* ``joint_stiffness`` (1, 1): the servo stiffness of the coupled DOF, from the position
  actuator's gain (``kp``, 50 N m/rad in the paper's scene) plus any joint springs, or ``None``
  when configured rigid (the paper's "very high" position-controller stiffness);
* ``wrench``: the external wrench on the block about its centre of mass, either known (gravity
  plus the applied disturbance, the default) or estimated from the sensed contact forces,
  ``w = -G t`` (as the paper's instrument does).

Frames: the paper's scene is built in the paper's hand frame (finger plane xy, gravity along
+x), so world coordinates are hand coordinates; :meth:`TalonSim.to_hand_frame` maps world
points through the palm's pose for models built otherwise.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

import mujoco
import numba
import numpy as np

from robustness.snapshot import GraspSnapshot

from .contacts import PadContact, PadContactArrays, PadContactReader
from .errors import ConfigError, GraspLostError, ModelError, SimulationError
from .model import (
    CONTACT_MODELS,
    DEFAULT_CONTACT_MODEL,
    DEFAULT_MODEL,
    PAD_NAMES,
    TalonIds,
    contact_model_path,
    find_ids,
    load_model,
)
from .sensing import Sensor, SensorModel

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

DEFAULT_MAX_FORCE = 20.0
"""Force limit of every pad, as in the paper's experiment [N]."""

GRASP_LOST_DISTANCE = 0.01
"""The block counts as dropped when its centre moves this far from the grasp pose [m]."""

GRASP_CHECK_INTERVAL = 0.01
"""How often :meth:`TalonSim.settle` checks that the block is still held [s]."""

WrenchSource = Literal["known", "estimated"]
_WRENCH_SOURCES = ("known", "estimated")
_GEOM_TYPES = {
    int(mujoco.mjtGeom.mjGEOM_PLANE): "plane",
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_MESH): "mesh",
}


@numba.njit(cache=True, nogil=True)
def _coupled_jacobian(
    pads: np.ndarray,
    positions: np.ndarray,
    C: np.ndarray,
    chain: np.ndarray,
    dof_joint: np.ndarray,
    dof_hinge: np.ndarray,
    xaxis: np.ndarray,
    xanchor: np.ndarray,
) -> tuple[np.ndarray, bool]:
    """``J_q C`` of each contact, from the joints' world axes and anchors (what ``mj_jac`` computes).

    ``chain[p]`` lists the dofs that move pad ``p``'s body and may have ``C != 0`` (padded with
    -1), each a hinge (``dof_hinge``: velocity ``axis x (point - anchor)``) or a slide (``axis``).

    Returns:
        ``(J, finite)``: shape (3k, 1) [m/rad], and whether every entry is finite.
    """
    k = pads.shape[0]
    out = np.zeros((3 * k, 1))
    finite = True
    for i in range(k):
        p = pads[i]
        for c in range(chain.shape[1]):
            d = chain[p, c]
            if d < 0:
                break
            cd = C[d]
            if cd == 0.0:
                continue
            j = dof_joint[d]
            ax, ay, az = xaxis[j, 0], xaxis[j, 1], xaxis[j, 2]
            if dof_hinge[d]:
                rx = positions[i, 0] - xanchor[j, 0]
                ry = positions[i, 1] - xanchor[j, 1]
                rz = positions[i, 2] - xanchor[j, 2]
                out[3 * i, 0] += cd * (ay * rz - az * ry)
                out[3 * i + 1, 0] += cd * (az * rx - ax * rz)
                out[3 * i + 2, 0] += cd * (ax * ry - ay * rx)
            else:
                out[3 * i, 0] += cd * ax
                out[3 * i + 1, 0] += cd * ay
                out[3 * i + 2, 0] += cd * az
        for r in range(3):
            finite = finite and np.isfinite(out[3 * i + r, 0])
    return out, finite


@numba.njit(cache=True, nogil=True)
def _geom_quats(xquat: np.ndarray, bodies: np.ndarray, local: np.ndarray) -> np.ndarray:
    """World orientation ``xquat[bodies[i]] * local[i]`` of each geom (Hamilton product, wxyz). Shape (k, 4)."""
    out = np.empty((bodies.shape[0], 4))
    for i in range(bodies.shape[0]):
        a = xquat[bodies[i]]
        b = local[i]
        out[i, 0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
        out[i, 1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
        out[i, 2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
        out[i, 3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]
    return out


class TalonSim:
    """The talon scene in MuJoCo, one coupled degree of freedom, one block.

    Args:
        model_path: MJCF scene (default: the paper's scene of ``contact_model``).
        contact_model: Name of the paper's scene to load, a key of
            :data:`talon.model.CONTACT_MODELS` (``"lumped"``, the default, or ``"soft"``); not
            together with ``model_path``.
        sensor: Sensor model (default: ground truth).
        pad_stiffness: Contact stiffness ``k_t = k_n`` of every pad [N/m]; ``None`` reads the
            pads' slide springs, or measures MuJoCo's normal stiffness each step when the pads
            have none (see the module docstring).
        seed: Seed of the sensor noise when ``sensor.seed`` is ``None``.
        rigid_joints: Report ``joint_stiffness = None`` (``R_q -> inf``) instead of the servo's.
        max_force: Force limit ``f_max`` of every pad [N].
        wrench_source: ``"known"`` (gravity plus disturbance) or ``"estimated"`` (``-G t`` from
            the sensed forces) for ``GraspSnapshot.wrench``.

    Raises:
        ModelError: missing or invalid model file, or a model without the talon's named
            elements (pads, joints, block, actuator, palm).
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
    ) -> None:
        if pad_stiffness is not None and not (np.isfinite(pad_stiffness) and pad_stiffness > 0):
            raise ConfigError("pad_stiffness", pad_stiffness, "must be a finite number > 0 N/m, or None")
        if not (np.isfinite(max_force) and max_force > 0):
            raise ConfigError("max_force", max_force, "must be a finite number > 0 N")
        if wrench_source not in _WRENCH_SOURCES:
            raise ConfigError("wrench_source", wrench_source, f"must be one of {_WRENCH_SOURCES}")
        if sensor is not None and not isinstance(sensor, SensorModel):
            raise ConfigError("sensor", type(sensor).__name__, "must be a talon.sensing.SensorModel")
        if model_path is not None and contact_model is not None:
            raise ConfigError("contact_model", contact_model, "must not be given together with model_path (pick one)")
        if model_path is None:
            contact_model = DEFAULT_CONTACT_MODEL if contact_model is None else contact_model
            model_path = contact_model_path(contact_model)
        self.contact_model: str | None = contact_model
        """Name of the contact model (a key of ``CONTACT_MODELS``), ``None`` for another file."""
        self.model_path = Path(model_path)
        self.model: mujoco.MjModel = load_model(self.model_path)
        self.ids: TalonIds = find_ids(self.model)
        self.data: mujoco.MjData = mujoco.MjData(self.model)
        self.pad_names: tuple[str, ...] = PAD_NAMES
        self.sensor_model = sensor if sensor is not None else SensorModel()
        self.pad_stiffness = None if pad_stiffness is None else float(pad_stiffness)
        self.rigid_joints = bool(rigid_joints)
        self.max_force = float(max_force)
        self.wrench_source: WrenchSource = wrench_source
        self._sensor = Sensor(self.sensor_model, seed=seed)
        self._reader = PadContactReader(self.model, self.ids.pads, self.ids.block_geoms, PAD_NAMES)
        self._vis_geoms = np.flatnonzero(self.model.geom_rgba[:, 3] > 0.0)
        self._cache_model_constants()
        self._vis_bodies = np.asarray(self.model.geom_bodyid[self._vis_geoms], dtype=np.int64)
        self._vis_quats = np.array(self.model.geom_quat[self._vis_geoms], dtype=float)  # in the body, wxyz
        lo, hi = self.model.actuator_ctrlrange[self.ids.actuator]
        self._ctrl_range = (float(lo), float(hi)) if self.model.actuator_ctrllimited[self.ids.actuator] else None
        self.reset()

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
        """Put the hand and the block in the grasp pose (keyframe ``grasp``) with no load.

        The grip set-point is the keyframe's (the paper's grasp plus the default squeeze), the
        disturbance is cleared and the sensor restarts.
        """
        m, d = self.model, self.data
        if self.ids.keyframe >= 0:
            mujoco.mj_resetDataKeyframe(m, d, self.ids.keyframe)
        else:
            mujoco.mj_resetData(m, d)
        d.xfrc_applied[:] = 0.0
        mujoco.mj_forward(m, d)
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
        process takes 0.1-0.5 s, which a timed loop should not pay at its first step."""
        self.snapshot()
        self.geom_poses()

    def settle(self, seconds: float = 1.0) -> None:
        """Hold the grip set-point for ``seconds`` so that the grasp comes to rest.

        Raises:
            GraspLostError: the block moved more than ``GRASP_LOST_DISTANCE`` from the grasp
                pose (it fell out of the hand).
        """
        if not (np.isfinite(seconds) and seconds >= 0):
            raise ConfigError("seconds", seconds, "must be a finite duration >= 0 s")
        total = int(round(seconds / self.dt))
        chunk = max(1, int(round(GRASP_CHECK_INTERVAL / self.dt)))
        done = 0
        while done < total:
            k = min(chunk, total - done)
            self.step(k)
            done += k
            self.check_grasp()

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

    # ------------------------------------------------------------------ control and load
    @property
    def grip_setpoint(self) -> float:
        """Thumb joint set-point of the position actuator [rad]."""
        return float(self.data.ctrl[self.ids.actuator])

    def set_grip(self, q: float) -> None:
        """Set the thumb joint set-point [rad]; the fingers follow through the coupling."""
        if not math.isfinite(q):
            raise ConfigError("grip", q, "must be a finite angle [rad]")
        if self._ctrl_range is not None and not (self._ctrl_range[0] <= q <= self._ctrl_range[1]):
            lo, hi = self._ctrl_range
            raise ConfigError("grip", q, f"must be within the actuator's range [{lo}, {hi}] rad")
        self.data.ctrl[self.ids.actuator] = q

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
        """Thumb, finger A, finger B joint angles. Shape (3,) [rad]."""
        return self.data.qpos[self._joint_qpos]  # indexing with an array copies

    def block_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Block body position (3,) [m] and orientation quaternion wxyz (4,)."""
        b = self.ids.block_body
        return self.data.xpos[b].copy(), self.data.xquat[b].copy()

    def block_position(self) -> np.ndarray:
        """Block body position, the first of :meth:`block_pose`. Shape (3,) [m]."""
        return self.data.xpos[self.ids.block_body].copy()

    def block_com(self) -> np.ndarray:
        """Block centre of mass, the snapshot's reference point. Shape (3,) [m]."""
        return self.data.xipos[self.ids.block_body].copy()

    def _cache_model_constants(self) -> None:
        """Look up once what :meth:`snapshot` needs of the model (its constants, not the state)."""
        m, ids = self.model, self.ids
        thumb = ids.joints[0]
        # Joint equalities that tie a finger (joint1) to the thumb (joint2), in MuJoCo's order:
        # (equality id, the finger's dof, polynomial coefficients c0..c4). Which are active is
        # state (``data.eq_active``), read at each call.
        self._thumb_couplings = [
            (e, int(m.jnt_dofadr[m.eq_obj1id[e]]), m.eq_data[e, :5].copy())
            for e in range(m.neq)
            if m.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT and m.eq_obj2id[e] == thumb
        ]
        a = ids.actuator
        self._actuator_stiffness = -float(m.actuator_biasprm[a, 1]) * float(m.actuator_gear[a, 0]) ** 2
        self._joint_springs = [(float(m.jnt_stiffness[j]), dof) for j, dof in zip(ids.joints, ids.dofs, strict=True)]
        self._block_weight = float(m.body_subtreemass[ids.block_body]) * m.opt.gravity  # (3,) [N]
        self._friction_model = "elliptic" if m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC else "pyramidal"
        self._pad_springs = self._find_pad_springs()
        self._isotropic_springs = None  # (pads, 2) [k, k] when every pad's S is k I, else None
        if self._pad_springs is not None:
            k = np.trace(self._pad_springs, axis1=1, axis2=2) / 3.0
            if np.allclose(self._pad_springs, k[:, None, None] * np.eye(3), rtol=0.0, atol=1e-12 * k.max()):
                self._isotropic_springs = np.stack([k, k], axis=1)
        self._jacp = np.zeros((len(ids.pads), 3, m.nv))  # mj_jac's output, one (3, nv) block per pad
        self._jacobian_chain = self._find_jacobian_chain()
        self._linear_couplings = all(not np.any(c[2:]) for _, _, c in self._thumb_couplings)
        self._coupling_cache: tuple[bytes, np.ndarray, float] | None = None
        self._isotropic_springs_readonly = None if self._isotropic_springs is None else self._isotropic_springs.copy()
        if self._isotropic_springs_readonly is not None:
            self._isotropic_springs_readonly.flags.writeable = False
        self._readonly: dict[Any, np.ndarray] = {}  # constant read-only arrays of the snapshot, by key
        self._joint_qpos = np.array(ids.qpos, dtype=np.int64)  # (3,) qpos address of each joint

    def _find_jacobian_chain(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """What :func:`_coupled_jacobian` needs: per pad, the dofs that move its body and may be
        coupled (the thumb's and those of the joints tied to it), and of each dof its joint and
        whether it is a hinge; ``None`` when one of them is neither a hinge nor a slide (then
        ``mj_jac`` computes the Jacobian)."""
        m = self.model
        coupled = {int(self.ids.dofs[0])} | {dof for _, dof, _ in self._thumb_couplings}
        hinge, slide = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)
        chains = []
        for body in self.ids.pad_bodies:
            b, dofs = int(body), []
            while b > 0 and m.body_dofnum[b] == 0:
                b = int(m.body_parentid[b])
            d = int(m.body_dofadr[b] + m.body_dofnum[b] - 1) if b > 0 else -1
            while d >= 0:  # the dofs of the body and of its ancestors, as mj_jac walks them
                if d in coupled:
                    dofs.append(d)
                d = int(m.dof_parentid[d])
            chains.append(dofs)
        if any(int(m.jnt_type[m.dof_jntid[d]]) not in (hinge, slide) for dofs in chains for d in dofs):
            return None
        table = np.full((len(chains), max(1, max(len(c) for c in chains))), -1, dtype=np.int64)
        for p, dofs in enumerate(chains):
            table[p, : len(dofs)] = dofs
        dof_joint = np.asarray(m.dof_jntid, dtype=np.int64)
        return table, dof_joint, np.asarray(m.jnt_type[dof_joint] == hinge)

    def _find_pad_springs(self) -> np.ndarray | None:
        """Each pad's spring matrix in its body frame, from the slide joints of the pad's body.

        ``S = sum_j k_j a_j a_j^T`` (``k_j`` the joint stiffness [N/m], ``a_j`` its unit axis in the
        body frame). Shape (pads, 3, 3), or ``None`` when no pad body has a slide joint (the pads
        are rigid parts of the claws: MuJoCo's contact is the only compliance).

        Raises:
            ModelError: some pads have slides and others not, or a pad's springs do not span
                three directions with positive stiffness.
        """
        m = self.model
        slide = mujoco.mjtJoint.mjJNT_SLIDE
        springs = []
        for name, body in zip(PAD_NAMES, self.ids.pad_bodies, strict=True):
            first, count = int(m.body_jntadr[body]), int(m.body_jntnum[body])
            joints = [j for j in range(first, first + count) if m.jnt_type[j] == slide] if count > 0 else []
            S = np.zeros((3, 3))
            for j in joints:
                a = m.jnt_axis[j] / np.linalg.norm(m.jnt_axis[j])
                S += float(m.jnt_stiffness[j]) * np.outer(a, a)
            springs.append((name, len(joints), S))
        with_slides = [name for name, count, _ in springs if count]
        if not with_slides:
            return None
        if len(with_slides) != len(springs):
            raise ModelError(
                "pad springs", f"slide joints on {with_slides} only", "every pad or none must sit on slide joints"
            )
        for name, _, S in springs:
            smallest = float(np.linalg.eigvalsh(S)[0])
            if not smallest > 0:
                raise ModelError(
                    f"pad springs of '{name}'",
                    f"smallest stiffness {smallest:.3g} N/m",
                    "the pad's slide springs must resist motion in all three directions (stiffness > 0)",
                )
        return np.array([S for _, _, S in springs])

    @property
    def pads_on_springs(self) -> bool:
        """Whether the pads sit on slide springs (then the snapshot's ``K_s`` is theirs)."""
        return self._pad_springs is not None

    def pad_spring_stiffness(self, pads: Any = None, normals: Any = None) -> np.ndarray:
        """``[k_t, k_n]`` of the pads' slide springs along the contact normals [N/m].

        ``k_n = n^T S n`` and ``k_t = (trace S - k_n) / 2`` with ``S`` the pad's spring matrix in
        world coordinates (see :meth:`_find_pad_springs`); for springs of equal stiffness ``k``
        along any three orthogonal axes both are ``k``, whatever the normal.

        Args:
            pads: Pad indices (default: the true active contacts').
            normals: Unit contact normals, shape (k, 3) (default: those of the active contacts).

        Returns:
            Shape (k, 2).

        Raises:
            ConfigError: the pads have no slide springs (the ``soft`` model).
        """
        if self._pad_springs is None:
            raise ConfigError("pad springs", "none", "this model's pads have no slide springs (see pads_on_springs)")
        if pads is None or normals is None:
            contacts = self.pad_contacts()
            pads = [c.index for c in contacts] if pads is None else pads
            normals = np.array([c.normal for c in contacts]) if normals is None else normals
        pads = np.asarray(pads, dtype=np.int64).reshape(-1)
        if self._isotropic_springs is not None:  # S = k I: k_t = k_n = k along any normal
            return self._isotropic_springs[pads]
        normals = np.asarray(normals, dtype=float).reshape(pads.size, 3)
        bodies = np.asarray(self.ids.pad_bodies)[pads]
        R = self.data.xmat[bodies].reshape(-1, 3, 3)  # body -> world
        S = R @ self._pad_springs[pads] @ R.transpose(0, 2, 1)  # (k, 3, 3) world
        k_n = np.einsum("ki,kij,kj->k", normals, S, normals)
        k_t = 0.5 * (np.trace(S, axis1=1, axis2=2) - k_n)
        return np.stack([k_t, k_n], axis=1)

    def _coupling(self) -> tuple[np.ndarray, float]:
        """:meth:`coupling_column` (read-only) and :meth:`servo_stiffness`; kept while the couplings
        are linear (``C`` does not depend on the angle) and the same equalities are active."""
        if not self._linear_couplings:
            C = self.coupling_column()
            return C, self._servo_stiffness(C)
        key = self.data.eq_active.tobytes()
        if self._coupling_cache is None or self._coupling_cache[0] != key:
            C = self.coupling_column()
            C.flags.writeable = False
            self._coupling_cache = (key, C, self._servo_stiffness(C))
        return self._coupling_cache[1], self._coupling_cache[2]

    def coupling_column(self) -> np.ndarray:
        """``C``: joint velocities per unit velocity of the coupled DOF (the thumb). Shape (nv,).

        Read from the active joint equality constraints ``q1 = c0 + c1 q2 + ...`` that tie a
        finger (``joint1``) to the thumb (``joint2``): ``dq1/dq2 = c1 + 2 c2 q2 + ...``.
        """
        m, d = self.model, self.data
        C = np.zeros(m.nv)
        C[self.ids.dofs[0]] = 1.0
        # MuJoCo's joint equality: q1 - q1_0 = poly(q2 - q2_0), offsets from the reference qpos0.
        q2 = d.qpos[self.ids.qpos[0]] - m.qpos0[self.ids.qpos[0]]
        for e, dof, c in self._thumb_couplings:
            if d.eq_active[e]:
                C[dof] = c[1] + 2 * c[2] * q2 + 3 * c[3] * q2**2 + 4 * c[4] * q2**3
        return C

    def hand_jacobian(self, contacts: list[PadContact] | None = None) -> np.ndarray:
        """World velocity of each pad's material point at its contact per unit coupled velocity.

        Args:
            contacts: Pads and points (default: the true active contacts).

        Returns:
            ``J_q C`` stacked per contact. Shape (3n, 1) [m/rad].
        """
        contacts = self.pad_contacts() if contacts is None else contacts
        pads = [c.index for c in contacts]
        positions = np.array([c.position for c in contacts], dtype=float).reshape(len(contacts), 3)
        return self._hand_jacobian(pads, positions, self.coupling_column())[0]

    def _hand_jacobian(self, pads: Any, positions: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, bool]:
        """:meth:`hand_jacobian` of pads ``pads`` at points ``positions`` (k, 3) [m], coupling ``C``,
        and whether it is finite."""
        chain = self._jacobian_chain
        if chain is None:
            J = self._hand_jacobian_mj_jac(pads, positions, C)
            return J, bool(np.isfinite(J).all())
        d = self.data
        return _coupled_jacobian(
            np.asarray(pads, dtype=np.int64), np.asarray(positions, dtype=float), C, *chain, d.xaxis, d.xanchor
        )

    def _hand_jacobian_mj_jac(self, pads: Any, positions: np.ndarray, C: np.ndarray) -> np.ndarray:
        """:meth:`_hand_jacobian` through ``mj_jac``, one call per contact (any joint type)."""
        k = len(pads)
        if k > self._jacp.shape[0]:  # more contacts than pads: only through hand_jacobian(contacts)
            self._jacp = np.zeros((k, 3, self.model.nv))
        jacp = self._jacp[:k]
        bodies = self.ids.pad_bodies
        for i, (pad, point) in enumerate(zip(pads, positions, strict=True)):
            mujoco.mj_jac(self.model, self.data, jacp[i], None, point, bodies[pad])
        return (jacp @ C).reshape(3 * k, 1)

    def servo_stiffness(self) -> float:
        """Stiffness of the coupled DOF from the position actuator and joint springs [N m/rad].

        A position actuator's force is ``kp (ctrl - length)`` with ``length = gear q``, so it
        adds ``kp gear^2`` about the thumb; a joint spring ``k_j`` adds ``k_j C_j^2``.
        """
        return self._servo_stiffness(self.coupling_column())

    def _servo_stiffness(self, C: np.ndarray) -> float:
        """:meth:`servo_stiffness` with the coupling column ``C`` given."""
        k = self._actuator_stiffness
        for k_joint, dof in self._joint_springs:
            k += k_joint * C[dof] ** 2
        return k

    def to_hand_frame(self, points: np.ndarray) -> np.ndarray:
        """World points (..., 3) in the palm's frame (the paper's hand frame) [m]."""
        p = self.ids.palm_body
        R = self.data.xmat[p].reshape(3, 3)
        return (np.asarray(points, dtype=float) - self.data.xpos[p]) @ R

    def vectors_to_hand_frame(self, vectors: np.ndarray) -> np.ndarray:
        """World directions or forces (..., 3) in the palm's frame."""
        R = self.data.xmat[self.ids.palm_body].reshape(3, 3)
        return np.asarray(vectors, dtype=float) @ R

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
        w = self.data.xfrc_applied[self.ids.block_body].copy()
        w[:3] += self._block_weight
        return w

    def estimated_wrench(self, contacts: list[PadContact] | None = None) -> np.ndarray:
        """``w = -G t`` from the (sensed) contact forces, about the block's COM. Shape (6,)."""
        contacts = self.sensed_contacts() if contacts is None else contacts
        o = self.block_com()
        w = np.zeros(6)
        for c in contacts:
            w[:3] -= c.force
            w[3:] -= np.cross(c.position - o, c.force)
        return w

    def contact_wrench(self, contacts: list[PadContact] | None = None) -> np.ndarray:
        """Total wrench of the hand on the block about its COM (``G t``). Shape (6,)."""
        return -self.estimated_wrench(self.pad_contacts() if contacts is None else contacts)

    def snapshot(self) -> GraspSnapshot:
        """The grasp at this step, through the sensor model, as a :class:`GraspSnapshot`.

        When the contact reader checked its arrays (ground-truth sensing: finite, friction and
        stiffness > 0) and the Jacobian is finite, the snapshot is made of them as they are,
        read-only, without the engine validating them again: every other field comes from the
        model's constants or the validated disturbance. Otherwise the engine validates it (and
        names a bad value).
        """
        contacts = self.sensed_contact_arrays()
        n = len(contacts)
        if self.pad_stiffness is None and self._isotropic_springs is not None and n == len(self.ids.pads):
            k = self._isotropic_springs_readonly  # every pad touches (increasing, unique: in pad order)
        elif self.pad_stiffness is None and self._pad_springs is not None:
            k = self.pad_spring_stiffness(contacts.index, contacts.normal)  # (n, 2): the pads' springs
        elif self.pad_stiffness is None:
            k = np.repeat(contacts.stiffness[:, None], 2, axis=1)  # (n, 2): k_t = k_n
        else:
            k = np.full((n, 2), self.pad_stiffness)
        if self.wrench_source == "known":
            wrench = self.known_wrench()  # finite: set_disturbance checks the disturbance
            wrench_finite = True
        else:
            wrench = self.estimated_wrench(self.sensed_contacts())
            wrench_finite = bool(np.isfinite(wrench).all())
        C, servo = self._coupling()
        jac, jac_finite = self._hand_jacobian(contacts.index, contacts.position, C)
        fields = {
            "positions": contacts.position,
            "normals": contacts.normal,
            "forces": contacts.force,
            "friction": contacts.friction,
            "max_force": self._constant(("max_force", n), lambda: np.full(n, self.max_force)),
            "stiffness": k,
            "reference_point": self.data.xipos[self.ids.block_body].copy(),
            "hand_jacobian": jac,
            "joint_stiffness": None if self.rigid_joints else self._joint_stiffness(servo),
            "wrench": wrench,
            "friction_model": self._friction_model,
            # MuJoCo's pyramid for condim 3 has 4 sides.
            "pyramid_sides": 4,
        }
        Rq = fields["joint_stiffness"]
        if not (contacts.checked and jac_finite and wrench_finite) or (Rq is not None and not Rq[0, 0] > 0.0):
            return GraspSnapshot(**fields)
        for name in ("stiffness", "reference_point", "hand_jacobian", "wrench"):
            fields[name].flags.writeable = False
        return GraspSnapshot.build(  # the arrays above are checked: no second validation
            **fields,
            wrench_scale=self._constant("wrench_scale", lambda: np.ones(6)),
            characteristic_length=None,
            skip_checks=True,
        )

    def _joint_stiffness(self, value: float) -> np.ndarray:
        """``[[value]]``, read-only (the servo stiffness of one coupled DOF) [N m/rad]."""
        return self._constant(("joint_stiffness", value), lambda: np.array([[value]]))

    def _constant(self, key: Any, make: Any) -> np.ndarray:
        """A read-only array made once per key (the snapshot's constants: they cannot be changed)."""
        a = self._readonly.get(key)
        if a is None:
            if len(self._readonly) > 64:  # e.g. a servo stiffness that changes with the joint angle
                self._readonly.clear()
            a = self._readonly[key] = make()
            a.flags.writeable = False
        return a

    # ------------------------------------------------------------------ visualisation
    def geometry(self) -> list[dict[str, Any]]:
        """Static description of every visible geom, in :meth:`geom_poses` order.

        Each dict: ``body`` and ``name`` (MuJoCo names), ``type`` (``"box"``, ``"capsule"``,
        ``"cylinder"``, ...), ``size`` (MuJoCo's size: box half-extents; capsule/cylinder
        radius and half-length along the geom's z axis) [m], ``rgba``, ``geom_id`` and ``pad``
        (the pad index 0..5 or ``None``).
        """
        m = self.model
        pads = {g: i for i, g in enumerate(self.ids.pads)}
        out = []
        for g in self._vis_geoms:
            g = int(g)
            out.append(
                {
                    "body": mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])),
                    "name": mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}",
                    "type": _GEOM_TYPES.get(int(m.geom_type[g]), str(int(m.geom_type[g]))),
                    "size": m.geom_size[g].copy(),
                    "rgba": m.geom_rgba[g].copy(),
                    "geom_id": g,
                    "pad": pads.get(g),
                }
            )
        return out

    def geom_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """World poses of the :meth:`geometry` geoms now: positions (k, 3) [m], quats wxyz (k, 4).

        A geom's orientation is its body's (``xquat``) times its constant one in the body
        (``geom_quat``), the product MuJoCo turns into ``geom_xmat``; one compiled call.
        """
        d = self.data
        return d.geom_xpos[self._vis_geoms], _geom_quats(d.xquat, self._vis_bodies, self._vis_quats)
