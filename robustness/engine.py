"""The grasp prepared for evaluation, and the maps of many contact states at once.

:class:`GraspModel` computes once per snapshot what every measure shares (contact frames, ``G``,
the contact-frame Jacobian and forces, the wrench, the constraint rows) and evaluates batches of
contact states with numpy: eq. 12, ``sigma_max(G_K^R)``, ``t0 = -G_K^R w`` and ``E``. The
single-state functions of :mod:`robustness.maps` say the same thing one state at a time; the
tests check that both agree.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from . import kernels, kernels_nd
from .distances import constraint_rows
from .maps import DETACH, SLIP
from .snapshot import GraspSnapshot
from .tolerances import INNER_ATOL, RANK_RTOL

__all__ = ["GraspModel", "StateBatch"]


@dataclass(frozen=True, eq=False)
class StateBatch:
    """Maps of S contact states (rows of ``codes``) that pass eq. 12.

    Attributes:
        codes: Contact states. Shape (S, n).
        sigma: ``sigma_max(G_K^R diag(s))`` per state. Shape (S,).
        t0: ``-G_K^R w`` in contact frames. Shape (S, 3n) [N].
        E: Orthonormal bases of ``F_a`` padded to q columns. Shape (S, 3n, q).
        m: ``dim F_a`` per state (columns of ``E`` beyond ``m`` are zero). Shape (S,).
    """

    codes: np.ndarray
    sigma: np.ndarray
    t0: np.ndarray
    E: np.ndarray
    m: np.ndarray


class GraspModel:
    """A snapshot turned into the arrays every measure needs.

    Attributes:
        snapshot: The grasp.
        n, q: Numbers of contacts and controllable joints.
        frames: Contact frames. Shape (n, 3, 3).
        G: Grasp matrix. Shape (6, 3n).
        J: Contact-frame hand Jacobian. Shape (3n, q) [m/rad].
        t: Measured contact-frame forces. Shape (3n,) [N].
        w: External wrench (given, or ``-G t``). Shape (6,) [N, N·m].
        ks: Stick stiffness per direction ``(k_t, k_t, k_n)``. Shape (n, 3) [N/m].
        rows: Every constraint in common form (:func:`robustness.distances.constraint_rows`).
    """

    def __init__(self, snapshot: GraspSnapshot) -> None:
        self.snapshot = snapshot
        self.n = snapshot.n_contacts
        self.q = snapshot.n_joints
        # contact_frames, grasp_matrix, contact_jacobian and to_contact_frame in one compiled call
        self.frames, self.G, self.J, self.t, ks, self.w, uniform = kernels.prepare(
            _f64(snapshot.normals),
            _f64(snapshot.positions),
            _f64(snapshot.reference_point),
            _f64(snapshot.hand_jacobian),
            _f64(snapshot.forces),
            _f64(snapshot.stiffness),
            _NO_WRENCH if snapshot.wrench is None else _f64(snapshot.wrench),
        )
        self.scale = _f64(snapshot.wrench_scale)  # (6,)
        self.ks = ks.reshape(self.n, 3)
        self.rows = (
            constraint_rows(snapshot.friction, snapshot.max_force, snapshot.friction_model, snapshot.pyramid_sides)
            if snapshot.max_force is not None
            else None
        )
        self.uniform_stiffness = uniform if uniform > 0.0 else None
        Rq = snapshot.joint_stiffness
        self.compiled = self.q <= kernels_nd.QMAX
        """Whether PCR and PGR run in compiled kernels: :mod:`robustness.kernels` for ``q <= 1``
        (every inner problem one-dimensional), :mod:`robustness.kernels_nd` for 2 or 3 joints."""
        self._rq = float(Rq[0, 0]) if Rq is not None and self.q == 1 else 0.0
        self._uniform_k = uniform if Rq is None else 0.0

    @functools.cached_property
    def unit_scale(self) -> bool:
        """Whether the wrench scale is 1 in every component."""
        return bool(np.all(self.scale == 1.0))

    @functools.cached_property
    def Gs(self) -> np.ndarray:
        """``diag(s)^-1 G``, the grasp matrix of the scaled wrench space. Shape (6, 3n)."""
        return self.G / self.scale[:, None]

    @functools.cached_property
    def kernel_args(self) -> tuple:
        """The grasp as the compiled kernels take it (see :func:`robustness.kernels.pgr_chunk`)."""
        snap = self.snapshot
        rows = self.rows
        if rows is None:  # no force limits: the rows without them, for eq. 12 and sigma
            rows = constraint_rows(snap.friction, None, snap.friction_model, snap.pyramid_sides)
        ks = self.ks.reshape(-1)
        T = kernels.contact_tables(self.G, ks, self.J)
        if self.q >= 2:  # kernels_nd: the joints' tables, R_q (q, q) and whether the joints are rigid
            Rq = snap.joint_stiffness
            rigid = Rq is None
            maps = (T, kernels_nd.joint_tables(self.G, ks, self.J), self.G, ks, self.J)
            maps += (np.zeros((self.q, self.q)) if rigid else _f64(Rq), rigid, self.w, self.scale, self._uniform_k)
        else:
            maps = (T, self.G, ks, self.J, self._rq, self.w, self.scale, self._uniform_k)
        return maps + (
            rows.contact,
            rows.kind,
            rows.a,
            rows.b,
            rows.c,
            rows.norm,
        )

    def solve_state(self, codes: np.ndarray) -> tuple:
        """One state (n,) in compiled code (``compiled`` grasps only): ``(status, sigma, m, value,
        y, t0, E)`` with y (m,) and E (3n, m), from :func:`robustness.kernels.pcr_state` or
        :func:`robustness.kernels_nd.state_nd` (``status`` one of their codes)."""
        code = np.ascontiguousarray(codes, dtype=np.int8)
        if self.q >= 2:
            status, sigma, m, value, y, t0, E = kernels_nd.state_nd(code, *self.kernel_args, INNER_ATOL)
            return status, sigma, m, value, y[:m].copy(), t0, np.ascontiguousarray(E[:, :m])
        status, sigma, m, value, y1, t0, e = kernels.pcr_state(code, *self.kernel_args, INNER_ATOL)
        return status, sigma, m, value, np.full(m, y1), t0, e.reshape(-1, 1)[:, :m]

    @functools.cached_property
    def stick_solution(self) -> tuple:
        """:meth:`solve_state` of the all-stick state (compiled grasps), shared by CR and PCR."""
        return self.solve_state(np.zeros(self.n, dtype=np.int8))

    @functools.cached_property
    def outer(self) -> np.ndarray:
        """Column outer products of ``G``, for ``G K G^T = sum_a k_a g_a g_a^T``. Shape (3n, 36)."""
        return np.einsum("ia,ja->aij", self.G, self.G).reshape(3 * self.n, 36)

    @functools.cached_property
    def all_stick(self) -> tuple[np.ndarray, StateBatch]:
        """:meth:`evaluate` of the all-stick state, shared by CR and PCR."""
        codes = np.zeros((1, self.n), dtype=np.int8)
        if not (self.compiled and self.n):
            return self.evaluate(codes)
        status, sigma, m, _, _, t0, e = self.stick_solution
        if status == kernels.SINGULAR:
            empty = np.zeros(0)
            return np.zeros(1, dtype=bool), StateBatch(
                codes[:0], empty, empty.reshape(0, 3 * self.n), empty.reshape(0, 3 * self.n, self.q), empty.astype(int)
            )
        E = np.zeros((1, 3 * self.n, self.q))
        E[0, :, :m] = e
        return np.ones(1, dtype=bool), StateBatch(codes, np.array([sigma]), t0[None], E, np.array([m]))

    # -------------------------------------------------------------------- states
    def stiffness_weights(self, codes: np.ndarray) -> np.ndarray:
        """Diagonal of ``K_s(C)`` for states (S, n) -> (S, 3n) [N/m]."""
        w = np.broadcast_to(self.ks, codes.shape + (3,)).copy()  # (S, n, 3)
        w[codes == SLIP, :2] = 0.0
        w[codes == DETACH] = 0.0
        return w.reshape(codes.shape[0], 3 * self.n)

    def stiffness_maps(self, codes: np.ndarray, with_kgt: bool = True) -> tuple:
        """``G K G^T`` (S, 6, 6), ``K G^T`` (S, 3n, 6) and ``K J`` (S, 3n, q) of S states.

        With ``with_kgt=False``, ``K G^T`` is not formed: with rigid joints it is ``None`` and the
        fourth result is the diagonal of ``K`` (S, 3n); with one compliant coupled joint it is a
        factored operator. :meth:`lines` and :meth:`sigmas` accept both.
        """
        S = codes.shape[0]
        wts = self.stiffness_weights(codes)  # (S, 3n)
        M = (wts @ self.outer).reshape(S, 6, 6)  # G K_s G^T (symmetric by construction)
        Rq = self.snapshot.joint_stiffness
        if not with_kgt and (Rq is None or not self.q):
            return M, None, wts[:, :, None] * self.J[None], wts
        KJ = wts[:, :, None] * self.J[None]  # (S, 3n, q): K_s J
        if not with_kgt and self.q == 1:
            # K G^T = K_s G^T - (K_s J) N^-1 (G K_s J)^T kept factored: forming (S, 3n, 6) costs
            # more than every product with it.
            JKJ = self.J.T @ KJ  # (S, 1, 1)
            N = JKJ + Rq
            GKJ = self.G @ KJ  # (S, 6, 1)
            NinvB = GKJ.transpose(0, 2, 1) / N  # (S, 1, 6)
            M = M - GKJ * NinvB
            M = 0.5 * (M + M.transpose(0, 2, 1))
            return M, _FactoredKGt(self.G, wts, KJ, NinvB), KJ - KJ * (JKJ / N), None
        KGt = wts[:, :, None] * self.G.T[None]  # (S, 3n, 6): K_s G^T
        if Rq is not None and self.q:
            # K = K_s - K_s J N^-1 J^T K_s, N = J^T K_s J + R_q
            JKJ = self.J.T @ KJ  # (S, q, q)
            N = JKJ + Rq
            GKJ = self.G @ KJ  # (S, 6, q)
            if self.q == 1:  # one coupled joint: N is a number per state, the updates outer products
                NinvB = GKJ.transpose(0, 2, 1) / N  # (S, 1, 6)
                M = M - GKJ * NinvB
                KGt = KGt - KJ * NinvB
                KJ = KJ - KJ * (JKJ / N)
            else:
                NinvB = np.linalg.solve(N, GKJ.transpose(0, 2, 1))  # (S, q, 6)
                M = M - GKJ @ NinvB
                KGt = KGt - KJ @ NinvB
                KJ = KJ - KJ @ np.linalg.solve(N, JKJ)
            M = 0.5 * (M + M.transpose(0, 2, 1))
        return M, KGt, KJ, None

    def lines(
        self, M: np.ndarray, KGt: np.ndarray | None, KJ: np.ndarray, wts: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``t0 = -G_K^R w`` (S, 3n), ``E`` (S, 3n, q) and ``m`` (S,) from :meth:`stiffness_maps`.

        One batched solve with ``G K G^T``; for states that fail eq. 12 the result is meaningless
        (they are recognised by :meth:`sigmas`). With rigid joints ``K = K_s`` is diagonal and
        ``KGt`` may be ``None`` if the stiffness weights ``wts`` (S, 3n) are given.
        """
        S = M.shape[0]
        rhs = np.concatenate([np.broadcast_to(self.w[None, :, None], (S, 6, 1)), self.G @ KJ], axis=2)  # (S, 6, 1 + q)
        try:
            X = np.linalg.solve(M, rhs)
        except np.linalg.LinAlgError:  # exactly singular states in the batch: leave them NaN
            X = np.full(rhs.shape, np.nan)
            ok = np.flatnonzero(np.linalg.det(M) != 0.0)
            X[ok] = np.linalg.solve(M[ok], rhs[ok])
        if KGt is None:
            KGtX = wts[:, :, None] * (self.G.T @ X)  # (S, 3n, 1 + q)
        else:
            KGtX = KGt @ X  # (S, 3n, 1 + q)
        E, m = _orthonormal_columns(KJ - KGtX[:, :, 1:], KJ)
        return -KGtX[:, :, 0], E, m

    def sigmas(
        self, M: np.ndarray, KGt: np.ndarray | None, wts: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 12 (S,) and ``sigma_max(G_K^R diag(s))`` (S,; NaN where eq. 12 fails).

        ``KGt`` may be ``None`` with rigid joints if the stiffness weights ``wts`` are given.
        """
        lam = np.linalg.eigvalsh(M)  # (S, 6) ascending
        feasible = (lam[:, -1] > 0.0) & (lam[:, 0] > RANK_RTOL * lam[:, -1])
        sig = np.full(M.shape[0], np.nan)
        idx = np.flatnonzero(feasible)
        if not idx.size:
            return feasible, sig
        if self.uniform_stiffness is not None and self.snapshot.joint_stiffness is None:
            # K = k I on the active directions: G_K^R = G_C^+ and sigma = 1 / sigma_min(S^-1 G_C).
            if self.unit_scale:
                lam_min = lam[idx, 0]
            else:
                inv_s = 1.0 / self.scale
                lam_min = np.linalg.eigvalsh(inv_s[None, :, None] * M[idx] * inv_s[None, None, :])[:, 0]
            sig[idx] = np.sqrt(self.uniform_stiffness / lam_min)
        else:
            KGt_f = wts[idx][:, :, None] * self.G.T[None] if KGt is None else KGt[idx]
            GKRs = (KGt_f @ np.linalg.inv(M[idx])) * self.scale[None, None, :]  # (F, 3n, 6)
            sig[idx] = np.sqrt(np.linalg.eigvalsh(GKRs.transpose(0, 2, 1) @ GKRs)[:, -1])
        return feasible, sig

    def evaluate(self, codes: np.ndarray) -> tuple[np.ndarray, StateBatch]:
        """Eq. 12 and the maps of S states.

        Args:
            codes: Contact states. Shape (S, n).

        Returns:
            ``(feasible, batch)``: which states pass eq. 12 (S,), and their maps.
        """
        codes = np.asarray(codes, dtype=np.int8)
        codes = codes.reshape(1, -1) if codes.ndim == 1 else codes
        S = codes.shape[0]
        if self.n == 0:  # nothing holds the object
            empty = np.zeros(0)
            return np.zeros(S, dtype=bool), StateBatch(
                codes[:0], empty, empty.reshape(0, 0), empty.reshape(0, 0, self.q), empty.astype(int)
            )
        M, KGt, KJ, _ = self.stiffness_maps(codes)
        feasible, sig = self.sigmas(M, KGt)
        idx = np.flatnonzero(feasible)
        t0, E, m = self.lines(M[idx], KGt[idx], KJ[idx])
        return feasible, StateBatch(codes[idx], sig[idx], t0, E, m)


def _f64(a: np.ndarray) -> np.ndarray:
    """A C-contiguous float64 array (what the kernels are compiled for), copied only if needed."""
    return np.ascontiguousarray(a, dtype=np.float64)


_NO_WRENCH = np.zeros(0)
"""What :func:`robustness.kernels.prepare` takes for "no wrench given: ``w = -G t``"."""


class _FactoredKGt:
    """``K G^T = W G^T - U V`` of S states (one coupled joint), without forming it.

    ``W`` (S, 3n) the stiffness diagonals, ``U`` (S, 3n, 1) = K_s J, ``V`` (S, 1, 6) =
    N^-1 (G K_s J)^T. Supports what :meth:`GraspModel.lines` and :meth:`GraspModel.sigmas` need:
    row selection ``[idx]`` and ``@`` with a (S, 6, k) stack.
    """

    def __init__(self, G: np.ndarray, W: np.ndarray, U: np.ndarray, V: np.ndarray) -> None:
        self.G, self.W, self.U, self.V = G, W, U, V

    def __getitem__(self, idx) -> _FactoredKGt:
        return _FactoredKGt(self.G, self.W[idx], self.U[idx], self.V[idx])

    def __matmul__(self, X: np.ndarray) -> np.ndarray:
        return self.W[:, :, None] * (self.G.T @ X) - self.U * (self.V @ X)  # U has one column


def _orthonormal_columns(A: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal bases of im(A) for a stack (F, 3n, q), rank relative to ||ref||_2."""
    F, n3, q = A.shape
    bad = ~np.all(np.isfinite(A), axis=(1, 2))  # singular states (eq. 12 fails): no basis
    if bad.any():
        A = np.where(bad[:, None, None], 0.0, A)
    if q == 0 or F == 0:
        return np.zeros((F, n3, q)), np.zeros(F, dtype=int)
    if q == 1:
        a = A[:, :, 0]
        norm = np.sqrt(np.einsum("fa,fa->f", a, a))
        refn = np.sqrt(np.einsum("fa,fa->f", ref[:, :, 0], ref[:, :, 0]))
        m = (norm > RANK_RTOL * refn).astype(int)
        E = np.where(m[:, None] > 0, a / np.where(norm > 0, norm, 1.0)[:, None], 0.0)
        return E[:, :, None], m
    U, s, _ = np.linalg.svd(A, full_matrices=False)  # U (F, 3n, q), s (F, q)
    refn = np.linalg.norm(ref, ord=2, axis=(1, 2))
    keep = s > RANK_RTOL * refn[:, None]
    return U * keep[:, None, :], keep.sum(axis=1)
