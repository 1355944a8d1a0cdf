"""The bridge from a hand scene's MuJoCo state to a :class:`robustness.GraspSnapshot`.

:class:`GraspBridge` tabulates once what the snapshot needs of the model (the joint couplings,
the pads' springs, the servo's gain, the block's weight, the Jacobian's joint chains) and turns
the state of one ``MjData`` and the step's contacts into the snapshot's fields:

* ``hand_jacobian`` (3n, q): the world velocity of each pad's material point at the contact per
  unit velocity of each motor's coordinate, ``J_q C`` with ``C`` (nv, q) one column per motor:
  1 on the motor's joint and the joint equality constraints' derivatives on the joints tied to
  it (the talon's one motor: thumb 1, fingers -1);
* ``stiffness``: ``[k_t, k_n]`` per pad. When the pads sit on spring-loaded slide joints (the
  ``lumped`` model), they are the model's own springs: ``k_n = n^T S n`` and
  ``k_t = (trace S - k_n) / 2`` with ``S = sum_j k_j a_j a_j^T`` over the pad's slides (stiffness
  ``k_j``, world axis ``a_j``) and ``n`` the contact normal (2e4 N/m each in the paper's lumped
  scene). Otherwise (the ``soft`` model) ``k_n`` is the normal stiffness MuJoCo's soft contact
  actually has at this step (``K I / R`` summed over the pad's points, about 1.27e6 N/m per pad)
  and ``k_t = k_n``: MuJoCo's friction has no tangential spring (a stuck contact creeps
  instead), so the bridge takes the paper's homogeneous ``K = k I``. ``pad_stiffness`` sets both
  to one value instead;
* ``joint_stiffness`` (q, q): ``R_q = C^T diag(k_j) C + diag(kp_i gear_i^2)``, the servo
  stiffness of the motors' coordinates from the position actuators' gains (``kp``, 50 N m/rad
  for the talon's one motor) and the hand's joint springs, or ``None`` when configured rigid
  (the paper's "very high" position-controller stiffness);
* ``wrench``: the external wrench on the block about its centre of mass, either known (gravity
  plus the applied disturbance) or estimated from contact forces, ``w = -G t``.

The snapshot's constant arrays (force limits, servo stiffness, wrench scale) are made once and
shared read-only between snapshots.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence
from typing import Any

import mujoco
import numba
import numpy as np

from robustness.snapshot import GraspSnapshot

from .contacts import PadContact, PadContactArrays
from .errors import ConfigError, ModelError
from .model import HandIds, joint_couplings

__all__ = ["DEFAULT_MAX_FORCE", "GraspBridge", "coupled_jacobian"]

DEFAULT_MAX_FORCE = 20.0
"""Force limit of every pad, as in the paper's experiment [N]."""

_MAX_CONSTANTS = 64
"""Read-only constant arrays kept before the cache is cleared (e.g. a servo stiffness that
changes with the joint angle makes a new one at every step) [-]."""


@numba.njit(cache=True, nogil=True)
def coupled_jacobian(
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

    Args:
        pads: Pad index of each contact. Shape (k,) int64.
        positions: Contact points. Shape (k, 3) [m].
        C: Coupling matrix, one column per motor. Shape (nv, q) [-].
        chain, dof_joint, dof_hinge: See above (:attr:`GraspBridge.jacobian_chain`).
        xaxis, xanchor: MuJoCo's ``data.xaxis`` and ``data.xanchor``. Shape (njnt, 3).

    Returns:
        ``(J, finite)``: shape (3k, q) [m/rad or m/m], and whether every entry is finite.
    """
    k = pads.shape[0]
    q = C.shape[1]
    out = np.zeros((3 * k, q))
    finite = True
    for i in range(k):
        p = pads[i]
        for c in range(chain.shape[1]):
            d = chain[p, c]
            if d < 0:
                break
            j = dof_joint[d]
            ax, ay, az = xaxis[j, 0], xaxis[j, 1], xaxis[j, 2]
            if dof_hinge[d]:
                rx = positions[i, 0] - xanchor[j, 0]
                ry = positions[i, 1] - xanchor[j, 1]
                rz = positions[i, 2] - xanchor[j, 2]
                vx, vy, vz = ay * rz - az * ry, az * rx - ax * rz, ax * ry - ay * rx
            else:
                vx, vy, vz = ax, ay, az
            for m in range(q):
                cd = C[d, m]
                if cd == 0.0:
                    continue
                out[3 * i, m] += cd * vx
                out[3 * i + 1, m] += cd * vy
                out[3 * i + 2, m] += cd * vz
        for r in range(3):
            for m in range(q):
                finite = finite and np.isfinite(out[3 * i + r, m])
    return out, finite


class GraspBridge:
    """The snapshot of one hand scene's state (see the module docstring).

    Args:
        model, data: The MuJoCo scene; ``data`` is read at each call (never replaced).
        ids: The talon's named elements in ``model``.
        pad_stiffness: ``k_t = k_n`` of every pad [N/m], or ``None`` (the pads' springs, or
            MuJoCo's measured normal stiffness).
        rigid_joints: Report ``joint_stiffness = None`` instead of the servo's.
        max_force: Force limit of every pad [N].

    Raises:
        ModelError: the pads' slide springs are inconsistent (see :meth:`_find_pad_springs`).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        ids: HandIds,
        *,
        pad_stiffness: float | None = None,
        rigid_joints: bool = False,
        max_force: float = DEFAULT_MAX_FORCE,
    ) -> None:
        self.model, self.data, self.ids = model, data, ids
        self.pad_stiffness = pad_stiffness
        self.rigid_joints = rigid_joints
        self.max_force = max_force
        m = model
        self.n_motors = len(ids.actuators)
        """``q``: the hand's independent coordinates, one per motor (the columns of ``J``)."""
        self._motor_dofs = [int(m.jnt_dofadr[j]) for j in ids.motor_joints]
        self._couplings = self._find_couplings()
        # kp gear^2 of each motor's position servo [N m/rad or N/m]
        self._actuator_stiffness = np.array(
            [-float(m.actuator_biasprm[a, 1]) * float(m.actuator_gear[a, 0]) ** 2 for a in ids.actuators]
        )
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
        self.jacobian_chain = self._find_jacobian_chain()
        """What :func:`coupled_jacobian` needs of the model, ``(chain, dof_joint, dof_hinge)``, or
        ``None`` when a coupled dof is neither a hinge nor a slide (then ``mj_jac`` computes it)."""
        self._linear_couplings = all(not np.any(c[2:]) for _, _, _, _, c in self._couplings)
        self._coupling_cache: tuple[bytes, np.ndarray, np.ndarray] | None = None
        self._isotropic_springs_readonly = None if self._isotropic_springs is None else self._isotropic_springs.copy()
        if self._isotropic_springs_readonly is not None:
            self._isotropic_springs_readonly.flags.writeable = False
        self._readonly: dict[Hashable, np.ndarray] = {}  # constant read-only arrays of the snapshot, by key

    # ------------------------------------------------------------------ the snapshot
    def snapshot(self, contacts: PadContactArrays, wrench: np.ndarray, wrench_checked: bool) -> GraspSnapshot:
        """The grasp now of ``contacts`` (the sensed contacts of this step) under ``wrench``.

        When the contact reader checked its arrays (finite, friction and stiffness > 0), the
        wrench is known finite (``wrench_checked``) and the Jacobian is finite, the snapshot is
        made of them as they are, read-only, through ``GraspSnapshot.build(skip_checks=True)``:
        every other field comes from the model's constants. Otherwise the engine validates it
        (and names a bad value).

        Args:
            contacts: The contacts, one row per pad in pad order.
            wrench: External wrench on the block about its COM. Shape (6,) [N, N m].
            wrench_checked: Whether ``wrench`` is known to be finite.
        """
        n = len(contacts)
        if self.pad_stiffness is None and self._isotropic_springs is not None and n == len(self.ids.pads):
            k = self._isotropic_springs_readonly  # every pad touches (increasing, unique: in pad order)
        elif self.pad_stiffness is None and self._pad_springs is not None:
            k = self.pad_spring_stiffness(contacts.index, contacts.normal)  # (n, 2): the pads' springs
        elif self.pad_stiffness is None:
            k = np.repeat(contacts.stiffness[:, None], 2, axis=1)  # (n, 2): k_t = k_n
        else:
            k = np.full((n, 2), self.pad_stiffness)
        C, servo = self.coupling()
        jac, jac_finite = self.hand_jacobian(contacts.index, contacts.position, C)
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
        if not (contacts.checked and jac_finite and wrench_checked) or (
            Rq is not None and not (Rq.diagonal() > 0.0).all()
        ):
            return GraspSnapshot(**fields)
        for name in ("stiffness", "reference_point", "hand_jacobian", "wrench"):
            fields[name].flags.writeable = False
        return GraspSnapshot.build(  # the arrays above are checked: no second validation
            **fields,
            wrench_scale=self._constant("wrench_scale", lambda: np.ones(6)),
            characteristic_length=None,
            skip_checks=True,
        )

    def _joint_stiffness(self, value: np.ndarray) -> np.ndarray:
        """``R_q`` (q, q), a read-only copy kept per value (the servo stiffness of the coordinates)."""
        if value.shape == (1, 1):
            v = float(value[0, 0])
            return self._constant(("joint_stiffness", v), lambda: np.array([[v]]))
        return self._constant(("joint_stiffness", value.tobytes()), lambda: np.array(value, dtype=float))

    def _constant(self, key: Hashable, make: Callable[[], np.ndarray]) -> np.ndarray:
        """A read-only array made once per key (the snapshot's constants: they cannot be changed)."""
        a = self._readonly.get(key)
        if a is None:
            if len(self._readonly) > _MAX_CONSTANTS:
                self._readonly.clear()
            a = self._readonly[key] = make()
            a.flags.writeable = False
        return a

    # ------------------------------------------------------------------ wrench
    def known_wrench(self) -> np.ndarray:
        """Gravity plus the applied disturbance on the block, about its COM. Shape (6,) [N, N m]."""
        w = self.data.xfrc_applied[self.ids.block_body].copy()
        w[:3] += self._block_weight
        return w

    def estimated_wrench(self, contacts: Sequence[PadContact]) -> np.ndarray:
        """``w = -G t`` from the contact forces, about the block's COM. Shape (6,) [N, N m]."""
        o = self.data.xipos[self.ids.block_body].copy()
        w = np.zeros(6)
        for c in contacts:
            w[:3] -= c.force
            w[3:] -= np.cross(c.position - o, c.force)
        return w

    # ------------------------------------------------------------------ coupling and Jacobian
    def _find_couplings(self) -> list[tuple[int, int, int, int, np.ndarray]]:
        """The joint equalities ``q1 = poly(q2)`` among the hand's joints, in the order that ties
        each follower to a joint already reached from a motor (as :func:`talon.model.hand_joints`):
        ``(equality id, joint1's dof, joint2's dof, joint2's qpos address, c0..c4)``. Which are
        active is state (``data.eq_active``), read at each call."""
        m = self.model
        return [
            (e, int(m.jnt_dofadr[j1]), int(m.jnt_dofadr[j2]), int(m.jnt_qposadr[j2]), m.eq_data[e, :5].copy())
            for e, j1, j2 in joint_couplings(m, self.ids.motor_joints)
        ]

    def coupling(self) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`coupling_matrix` (read-only) and :meth:`servo_stiffness_matrix`; kept while the
        couplings are linear (``C`` does not depend on the angles) and the same equalities are active."""
        if not self._linear_couplings:
            C = self.coupling_matrix()
            return C, self.servo_stiffness_matrix(C)
        key = self.data.eq_active.tobytes()
        if self._coupling_cache is None or self._coupling_cache[0] != key:
            C = self.coupling_matrix()
            C.flags.writeable = False
            self._coupling_cache = (key, C, self.servo_stiffness_matrix(C))
        return self._coupling_cache[1], self._coupling_cache[2]

    def coupling_matrix(self) -> np.ndarray:
        """``C``: joint velocities per unit velocity of each motor's coordinate. Shape (nv, q).

        Column ``i`` is 1 at motor ``i``'s joint and, for each active joint equality
        ``q1 = c0 + c1 q2 + ...`` that ties a joint (``joint1``) to one already in the column
        (``joint2``), ``dq1/dq2 = c1 + 2 c2 q2 + ...`` times ``joint2``'s entry.
        """
        m, d = self.model, self.data
        C = np.zeros((m.nv, self.n_motors))
        for i, dof in enumerate(self._motor_dofs):
            C[dof, i] = 1.0
        for e, dof1, dof2, qpos2, c in self._couplings:
            if d.eq_active[e]:
                # MuJoCo's joint equality: q1 - q1_0 = poly(q2 - q2_0), offsets from the reference qpos0.
                q2 = d.qpos[qpos2] - m.qpos0[qpos2]
                C[dof1] = (c[1] + 2 * c[2] * q2 + 3 * c[3] * q2**2 + 4 * c[4] * q2**3) * C[dof2]
        return C

    def coupling_column(self) -> np.ndarray:
        """The first motor's column of :meth:`coupling_matrix` (the only one of a one-motor hand,
        the talon's thumb: 1 on the thumb, -1 on the fingers). Shape (nv,)."""
        return self.coupling_matrix()[:, 0]

    def servo_stiffness_matrix(self, C: np.ndarray | None = None) -> np.ndarray:
        """``R_q = C^T diag(k_j) C + diag(kp_i gear_i^2)``: the stiffness of the motors' coordinates
        from the position actuators and the hand's joint springs. Shape (q, q) [N m/rad, N/m].

        A position actuator's force is ``kp (ctrl - length)`` with ``length = gear q``, so it adds
        ``kp gear^2`` on its coordinate; a joint spring ``k_j`` adds ``k_j C_j^T C_j``.

        Args:
            C: The coupling matrix (default: :meth:`coupling_matrix` now). Shape (nv, q).
        """
        C = self.coupling_matrix() if C is None else np.asarray(C).reshape(self.model.nv, -1)
        R = np.diag(self._actuator_stiffness)
        for k_joint, dof in self._joint_springs:
            if k_joint:
                R += k_joint * np.outer(C[dof], C[dof])
        return R

    def servo_stiffness(self, C: np.ndarray | None = None) -> float:
        """The first motor's diagonal entry of :meth:`servo_stiffness_matrix` [N m/rad] (the
        talon's one coupled DOF: kp = 50 N m/rad plus any joint springs ``k_j C_j^2``)."""
        return float(self.servo_stiffness_matrix(C)[0, 0])

    def hand_jacobian(self, pads: Any, positions: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, bool]:
        """``J_q C`` of pads ``pads`` (k,) at points ``positions`` (k, 3) [m] with coupling ``C``
        (nv, q), or one column (nv,): shape (3k, q), and whether it is finite (compiled, or ``mj_jac``)."""
        C = C.reshape(self.model.nv, -1)
        chain = self.jacobian_chain
        if chain is None:
            J = self.hand_jacobian_mj_jac(pads, positions, C)
            return J, bool(np.isfinite(J).all())
        d = self.data
        return coupled_jacobian(
            np.asarray(pads, dtype=np.int64), np.asarray(positions, dtype=float), C, *chain, d.xaxis, d.xanchor
        )

    def hand_jacobian_mj_jac(self, pads: Any, positions: np.ndarray, C: np.ndarray) -> np.ndarray:
        """:meth:`hand_jacobian` through ``mj_jac``, one call per contact (any joint type). Shape (3k, q)."""
        C = C.reshape(self.model.nv, -1)
        k = len(pads)
        if k > self._jacp.shape[0]:  # more contacts than pads: only through TalonSim.hand_jacobian(contacts)
            self._jacp = np.zeros((k, 3, self.model.nv))
        jacp = self._jacp[:k]
        bodies = self.ids.pad_bodies
        for i, (pad, point) in enumerate(zip(pads, positions, strict=True)):
            mujoco.mj_jac(self.model, self.data, jacp[i], None, point, bodies[pad])
        return (jacp @ C).reshape(3 * k, C.shape[1])

    def _find_jacobian_chain(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """What :func:`coupled_jacobian` needs: per pad, the dofs that move its body and may be
        coupled (the motors' and those of the joints tied to them), and of each dof its joint and
        whether it is a hinge; ``None`` when one of them is neither a hinge nor a slide (then
        ``mj_jac`` computes the Jacobian)."""
        m = self.model
        coupled = set(self._motor_dofs) | {dof for _, dof, _, _, _ in self._couplings}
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

    # ------------------------------------------------------------------ pad springs
    @property
    def pads_on_springs(self) -> bool:
        """Whether the pads sit on slide springs (then the snapshot's ``K_s`` is theirs)."""
        return self._pad_springs is not None

    def pad_spring_stiffness(self, pads: Any, normals: Any) -> np.ndarray:
        """``[k_t, k_n]`` of the pads' slide springs along the contact normals [N/m]. Shape (k, 2).

        ``k_n = n^T S n`` and ``k_t = (trace S - k_n) / 2`` with ``S`` the pad's spring matrix in
        world coordinates (see :meth:`_find_pad_springs`); for springs of equal stiffness ``k``
        along any three orthogonal axes both are ``k``, whatever the normal.

        Args:
            pads: Pad indices. Shape (k,).
            normals: Unit contact normals. Shape (k, 3).

        Raises:
            ConfigError: the pads have no slide springs (the ``soft`` model; see :attr:`pads_on_springs`).
        """
        if self._pad_springs is None:
            raise ConfigError("pad springs", "none", "this model's pads have no slide springs (see pads_on_springs)")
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

    def _find_pad_springs(self) -> np.ndarray | None:
        """Each pad's spring matrix in its body frame, from the slide joints of the pad's body
        (those that are not the hand's own joints: a parallel jaw's fingers slide).

        ``S = sum_j k_j a_j a_j^T`` (``k_j`` the joint stiffness [N/m], ``a_j`` its unit axis in the
        body frame). Shape (pads, 3, 3), or ``None`` when no pad body has a slide joint (the pads
        are rigid parts of the claws: MuJoCo's contact is the only compliance).

        Raises:
            ModelError: some pads have slides and others not, or a pad's springs do not span
                three directions with positive stiffness.
        """
        m = self.model
        slide = mujoco.mjtJoint.mjJNT_SLIDE
        hand = set(self.ids.joints)  # the hand's coordinates (a slide finger) are no pad springs
        springs = []
        for name, body in zip(self.ids.pad_names, self.ids.pad_bodies, strict=True):
            first, count = int(m.body_jntadr[body]), int(m.body_jntnum[body])
            joints = [j for j in range(first, first + count) if m.jnt_type[j] == slide and j not in hand]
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
