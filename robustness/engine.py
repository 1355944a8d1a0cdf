"""The grasp prepared for evaluation: :class:`GraspModel` computes once per snapshot what every
measure shares, and evaluates one contact state in the compiled kernels or by the reference maps.
"""

from __future__ import annotations

import functools

import numpy as np

from . import kernels
from .distances import constraint_rows
from .inner import QUIET
from .maps import (
    composite_stiffness,
    contact_stiffness,
    internal_force_basis,
    is_immobilising,
    sigma_max,
    weighted_right_inverse,
)
from .scaling import nondimensionalise
from .snapshot import GraspSnapshot
from .tolerances import INNER_ATOL


class GraspModel:
    """A snapshot turned into the arrays every measure needs.

    Attributes:
        scaling: Its non-dimensional version and the units (:mod:`robustness.scaling`).
        snapshot: The non-dimensional grasp every array below is computed from.
        n, q: Numbers of contacts and controllable joints.
        frames: Contact frames. Shape (n, 3, 3).
        G: Grasp matrix, in the engine's wrench coordinates. Shape (6, 3n) [-].
        J: Contact-frame hand Jacobian. Shape (3n, q) [J0].
        t: Measured contact-frame forces. Shape (3n,) [F].
        w: External wrench (given, or ``-G t``). Shape (6,) [-].
        ks: Stick stiffness per direction ``(k_t, k_t, k_n)``. Shape (n, 3) [k0].
        scale: The engine's wrench scale. Shape (6,) [-].
        rows: Every constraint in common form (:func:`robustness.distances.constraint_rows`).
    """

    def __init__(self, snapshot: GraspSnapshot) -> None:
        # The engine works on the non-dimensional grasp; results go back to SI through scaling.to_si.
        self.scaling = nondimensionalise(snapshot)
        snapshot = self.scaling.snapshot
        self.snapshot = snapshot
        self.n = snapshot.n_contacts
        self.q = snapshot.n_joints
        # contact_frames, grasp_matrix, contact_jacobian and to_contact_frame in one compiled call
        self.frames, self.G, self.J, self.t, ks, self.w, uniform = kernels.prepare(
            as_f64(snapshot.normals),
            as_f64(snapshot.positions),
            as_f64(snapshot.reference_point),
            as_f64(snapshot.hand_jacobian),
            as_f64(snapshot.forces),
            as_f64(snapshot.stiffness),
            _NO_WRENCH if snapshot.wrench is None else as_f64(snapshot.wrench),
        )
        self.G, self.w = self.scaling.engine_wrench_space(self.G, self.w)
        self.scale = self.scaling.wrench_scale  # (6,)
        self.ks = ks.reshape(self.n, 3)
        self.rows = (
            constraint_rows(snapshot.friction, snapshot.max_force, snapshot.friction_model, snapshot.pyramid_sides)
            if snapshot.max_force is not None
            else None
        )
        self.compiled = True
        """Whether PCR and PGR run in the compiled tier (:mod:`robustness.kernels`): every grasp,
        any number of joints (kept for the callers that choose a tier by it)."""
        self._uniform_k = uniform if snapshot.joint_stiffness is None else 0.0
        self._measured_data = None  # grasp_data(measured=True), made on first use

    @functools.cached_property
    def kernel_data(self) -> tuple:
        """The grasp as the compiled kernels are called with it (:func:`robustness.kernels.grasp.packed`),
        anchored at the model (the paper's ``t0 = -G_K^R w``; :meth:`grasp_data` for either anchor)."""
        snap = self.snapshot
        rows = self.rows
        if rows is None:  # no force limits: the rows without them, for eq. 12 and sigma
            rows = constraint_rows(snap.friction, None, snap.friction_model, snap.pyramid_sides)
        ks = self.ks.reshape(-1)
        Rq = snap.joint_stiffness
        return kernels.packed(
            T=kernels.contact_tables(self.G, ks, self.J),
            Gt=np.ascontiguousarray(self.G.T),
            ks=ks,
            J=self.J,
            Rq=np.zeros((self.q, self.q)) if Rq is None else as_f64(Rq),
            rigid=Rq is None,
            w=self.w,
            scale=self.scale,
            uniform_k=self._uniform_k,
            rows=rows.kernel,
        )

    @functools.cached_property
    def prestrain(self) -> np.ndarray | None:
        """``e0`` (3n,) [F / k0]: the pre-strain of the contact springs (all sticking) whose forces
        are the internal part ``p = (I - G_K^R G) t`` of the measured forces, ``K e0 = p``, in the
        engine's units and contact frames (the anchor "measured", :mod:`robustness.anchored`);
        read-only. ``None`` when the all-stick state fails eq. 12 (then every state does)."""
        if self.n == 0 or self.stick_solution[0] == kernels.SINGULAR:
            return None
        # K v = K_s v - K_s J N^-1 J^T K_s v (eq. 5, N = J^T K_s J + R_q) on vectors and 6 columns,
        # never the (3n, 3n) K: G_K^R G t = K G^T M^-1 G t with M = G K G^T (6, 6).
        G, J, t, ks = self.G, self.J, self.t, self.ks.reshape(-1)
        Rq = self.snapshot.joint_stiffness
        M = G @ (ks[:, None] * G.T)
        if Rq is not None:
            KsJ = ks[:, None] * J
            N = J.T @ KsJ + Rq
            GKsJ = G @ KsJ
            M -= GKsJ @ np.linalg.solve(N, GKsJ.T)
        u = G.T @ np.linalg.solve(M, G @ t)
        Ku = ks * u if Rq is None else ks * u - KsJ @ np.linalg.solve(N, KsJ.T @ u)
        p = t - Ku  # (I - G_K^R G) t
        # K^-1 = K_s^-1 + J R_q^-1 J^T (Woodbury; K_s > 0 all sticking, R_q positive definite)
        e0 = p / ks if Rq is None else p / ks + J @ np.linalg.solve(Rq, J.T @ p)
        e0 = as_f64(e0)
        e0.flags.writeable = False  # as kernels.NO_PRESTRAIN: one compiled type for both anchors
        return e0

    def grasp_data(self, *, measured: bool = False) -> tuple:
        """:attr:`kernel_data` (``measured`` False) or the same grasp with the pre-strain
        :attr:`prestrain` (``measured`` True; the grasp must pass eq. 12 all sticking)."""
        if not measured:
            return self.kernel_data
        if self._measured_data is None:
            self._measured_data = kernels.with_prestrain(self.kernel_data, self.prestrain)
        return self._measured_data

    def solve_state(self, codes: np.ndarray, *, measured: bool = False) -> tuple:
        """One state (n,) in compiled code (``compiled`` grasps only): ``(status, sigma, m, value,
        y, t0, E)`` with y (m,) and E (3n, m), from :func:`robustness.kernels.search.solve_state`
        (``status`` one of its codes); ``measured``: anchored at the measured forces (:meth:`grasp_data`)."""
        code = np.ascontiguousarray(codes, dtype=np.int8)
        data = self.grasp_data(measured=measured)
        status, sigma, m, value, y, t0, E = kernels.state_solver(self.q)(code, data, INNER_ATOL)
        return status, sigma, m, value, y[:m].copy(), t0, np.ascontiguousarray(E[:, :m])

    @functools.cached_property
    def stick_solution(self) -> tuple:
        """:meth:`solve_state` of the all-stick state (compiled grasps), shared by CR and PCR."""
        return self.solve_state(np.zeros(self.n, dtype=np.int8))

    @functools.cached_property
    def measured_stick_solution(self) -> tuple:
        """:meth:`solve_state` of the all-stick state anchored at the measured forces (anchored PCR)."""
        return self.solve_state(np.zeros(self.n, dtype=np.int8), measured=True)

    @QUIET
    def reference_state(
        self, codes: np.ndarray, *, measured: bool = False
    ) -> tuple[float, np.ndarray, np.ndarray] | None:
        """One state (n,) by the reference maps of :mod:`robustness.maps`: ``(sigma, t0, E)``
        with ``t0 = -G_K^R w`` (3n,) (``measured``: ``-G_K^R (w + G K e0) + K e0``, ``e0`` the
        :attr:`prestrain`) and E (3n, m) an orthonormal basis of ``F_a``; ``None``
        when eq. 12 fails. Every grasp, any number of joints: the exhaustive baseline, the
        solvers "socp" and "lp", and the states the cutting planes leave unsettled use it."""
        snap = self.snapshot
        K = composite_stiffness(contact_stiffness(snap.stiffness, codes), self.J, snap.joint_stiffness)
        if not is_immobilising(self.G, K):
            return None
        GKR = weighted_right_inverse(self.G, K)
        if measured:
            Ke = K @ self.prestrain
            t0 = -GKR @ (self.w + self.G @ Ke) + Ke
        else:
            t0 = -GKR @ self.w
        return sigma_max(GKR, self.scale), t0, internal_force_basis(self.G, K, self.J, GKR)


def as_f64(a: np.ndarray) -> np.ndarray:
    """A C-contiguous float64 array (what the kernels are compiled for), copied only if needed."""
    return np.ascontiguousarray(a, dtype=np.float64)


_NO_WRENCH = np.zeros(0)
_NO_WRENCH.flags.writeable = False  # read-only, as every snapshot array the kernels take
"""What :func:`robustness.kernels.prepare.prepare` takes for "no wrench given: ``w = -G t``"."""
