"""The linear maps of the grasp: contact frames, grasp matrix, stiffness, right inverse, F_a.

Notation and conventions follow the paper (Prattichizzo, Salisbury & Bicchi), see the README:
``n`` contacts with hard-finger model (3 force components each), ``q`` controllable joints.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .tolerances import RANK_RTOL

STATES = ("stick", "slip", "detach")
"""Contact states of the PGR search, in code order: 0 = stick, 1 = slip, 2 = detach."""
STICK, SLIP, DETACH = 0, 1, 2


def contact_frames(normals: np.ndarray) -> np.ndarray:
    """Right-handed contact frames whose z axis is the inward normal.

    Args:
        normals: Unit inward normals. Shape (n, 3).

    Returns:
        Frames ``R``, shape (n, 3, 3): ``R[i]`` has columns x, y (tangents) and z = normal,
        in world coordinates. The tangents are a fixed function of the normal (from the world
        axes): the elliptic-cone measures and ``σ(G)`` do not depend on that choice; the
        pyramidal model's distances do (its pyramid's edges follow these tangents); ε orients
        its pyramids by the grasp instead (:func:`robustness.classical.pyramid_frames`).
    """
    normals = np.asarray(normals, dtype=float)
    n = normals.shape[0]
    helper = np.zeros((n, 3))
    use_x = np.abs(normals[:, 0]) < 0.9
    helper[use_x, 0] = 1.0
    helper[~use_x, 1] = 1.0
    x = helper - np.sum(helper * normals, axis=1, keepdims=True) * normals
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(normals, x)
    return np.stack([x, y, normals], axis=2)


def skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices ``[v]x``. Shape (n, 3) -> (n, 3, 3)."""
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


def grasp_matrix(positions: np.ndarray, frames: np.ndarray, reference_point: np.ndarray) -> np.ndarray:
    """Grasp matrix ``G``, shape (6, 3n): block i is ``[R_i ; [c_i - o]x R_i]``.

    Balance reads ``w = -G t`` with ``t`` the contact-frame forces of the hand on the object.

    Args:
        positions: Contact points ``c_i`` [m]. Shape (n, 3).
        frames: Contact frames from :func:`contact_frames`. Shape (n, 3, 3).
        reference_point: Moment reference ``o`` [m]. Shape (3,).
    """
    n = frames.shape[0]
    r = np.asarray(positions, dtype=float) - np.asarray(reference_point, dtype=float)
    blocks = np.concatenate([frames, skew(r) @ frames], axis=1)  # (n, 6, 3)
    return blocks.transpose(1, 0, 2).reshape(6, 3 * n)  # (6, 3n)


def contact_jacobian(hand_jacobian: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """Hand Jacobian in contact frames, shape (3n, q): block i is ``R_i^T J_i`` [m/rad]."""
    n = frames.shape[0]
    q = hand_jacobian.shape[1]
    Jw = hand_jacobian.reshape(n, 3, q)
    return (frames.transpose(0, 2, 1) @ Jw).reshape(3 * n, q)


def to_contact_frame(vectors: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """World vectors (n, 3) expressed in their contact frames, (n, 3): ``R_i^T v_i``."""
    return np.einsum("nji,nj->ni", frames, vectors)


def state_codes(states: Sequence[str] | np.ndarray | None, n: int) -> np.ndarray:
    """Contact states as integer codes (n,), from names ("stick"/"slip"/"detach") or codes."""
    if states is None:
        return np.zeros(n, dtype=np.int8)
    arr = np.asarray(states)
    if arr.dtype.kind in "US":
        lookup = {s: i for i, s in enumerate(STATES)}
        try:
            arr = np.array([lookup[s] for s in arr.tolist()], dtype=np.int8)
        except KeyError as exn:
            raise ValueError(f"unknown contact state {exn.args[0]!r}; allowed: {STATES}") from None
    if arr.shape != (n,):
        raise ValueError(f"states: need one per contact ({n}), got shape {arr.shape}")
    if arr.dtype.kind not in "iuf" or not ((arr == 0) | (arr == 1) | (arr == 2)).all():
        raise ValueError(f"states: codes must be 0 (stick), 1 (slip) or 2 (detach), got {arr.tolist()}")
    return arr.astype(np.int8)


def contact_stiffness(stiffness: np.ndarray, states: Sequence[str] | np.ndarray | None = None) -> np.ndarray:
    """Diagonal of ``K_s`` in contact frames, shape (3n,) [N/m].

    Per contact: stick ``diag(k_t, k_t, k_n)``, slip ``diag(0, 0, k_n)``, detach ``0``.

    Args:
        stiffness: ``(k_t, k_n)`` per contact [N/m]. Shape (n, 2).
        states: Contact states (default all stick).
    """
    stiffness = np.asarray(stiffness, dtype=float)
    n = stiffness.shape[0]
    codes = state_codes(states, n)
    k = np.stack([stiffness[:, 0], stiffness[:, 0], stiffness[:, 1]], axis=1)  # (n, 3)
    k[codes == SLIP, :2] = 0.0
    k[codes == DETACH] = 0.0
    return k.reshape(3 * n)


def composite_stiffness(ks: np.ndarray, J: np.ndarray, joint_stiffness: np.ndarray | None) -> np.ndarray:
    """Composite grasp stiffness (eq. 5), shape (3n, 3n) [N/m].

    ``K = K_s - K_s J (J^T K_s J + R_q)^-1 J^T K_s``; with rigid joints (``None``) ``K = K_s``.
    This form also holds for singular ``K_s`` (slipping or detached contacts).

    Args:
        ks: Diagonal of ``K_s`` [N/m]. Shape (3n,).
        J: Contact-frame hand Jacobian [m/rad]. Shape (3n, q).
        joint_stiffness: ``R_q`` [N·m/rad], shape (q, q), or ``None`` for rigid joints.
    """
    K = np.diag(ks)
    if joint_stiffness is None or J.shape[1] == 0:
        return K
    KJ = ks[:, None] * J  # (3n, q)
    N = J.T @ KJ + joint_stiffness  # (q, q)
    return K - KJ @ np.linalg.solve(N, KJ.T)


def is_immobilising(G: np.ndarray, K: np.ndarray) -> bool:
    """Eq. 12 / H1: ``G K G^T`` (6x6) is invertible, judged with :data:`RANK_RTOL`."""
    M = G @ K @ G.T
    s = np.linalg.svd(M, compute_uv=False)
    return bool(s[0] > 0.0 and s[-1] > RANK_RTOL * s[0])


def weighted_right_inverse(G: np.ndarray, K: np.ndarray) -> np.ndarray:
    """K-weighted right inverse (eq. 5) ``G_K^R = K G^T (G K G^T)^-1``, shape (3n, 6).

    Maps an object wrench disturbance to the contact force change, ``dt = -G_K^R dw``.
    Requires :func:`is_immobilising`.
    """
    KGt = K @ G.T  # (3n, 6)
    return np.linalg.solve(G @ KGt, KGt.T).T


def sigma_max(GKR: np.ndarray, wrench_scale: np.ndarray | None = None) -> float:
    """Largest singular value of ``G_K^R diag(s)`` [m^-1 in mixed units; N per scaled wrench]."""
    A = GKR if wrench_scale is None else GKR * np.asarray(wrench_scale)[None, :]
    return float(np.linalg.norm(A, 2))


def internal_force_basis(G: np.ndarray, K: np.ndarray, J: np.ndarray, GKR: np.ndarray) -> np.ndarray:
    """Orthonormal basis ``E`` of the controllable internal forces (eq. 8), shape (3n, m).

    ``F_a = im((I - G_K^R G) K J)``; ``m = dim F_a`` (possibly 0), rank judged with
    :data:`RANK_RTOL` relative to the largest singular value of ``K J``.
    """
    n3 = G.shape[1]
    if J.shape[1] == 0:
        return np.zeros((n3, 0))
    KJ = K @ J
    A = KJ - GKR @ (G @ KJ)  # (3n, q)
    U, s, _ = np.linalg.svd(A, full_matrices=False)
    ref = np.linalg.norm(KJ, 2)
    if ref == 0.0:
        return np.zeros((n3, 0))
    m = int(np.sum(s > RANK_RTOL * ref))
    return U[:, :m]
