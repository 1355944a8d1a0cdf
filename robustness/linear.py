"""The linear model's first violation along a disturbance direction, and its worst directions.

The measures rest on the stiffness model (Prattichizzo, Salisbury & Bicchi, eq. 5): a disturbance
``δw = s · diag(wrench_scale) · u`` (``u`` a unit direction of the scaled wrench space, ``s >= 0``)
changes the contact-frame forces linearly, ``t(s) = t0 + s · δt(u)`` with
``δt(u) = −G_K^R diag(wrench_scale) u`` (all contacts sticking). Along that line the model's
first violation ``s_lin(u)`` is the least ``s`` at which a contact leaves its friction cone or
its normal force reaches zero (:func:`first_violation`): what Proposition 1 bounds from below,
``s_lin(u) >= CR`` for every ``u`` (a contact force moves by at most ``s σ_max`` and starts
``d_min`` from its cone).

Two kinds of adversarial directions (:func:`worst_direction`, :func:`singular_directions`): the
minimiser of ``s_lin`` over the unit sphere, found by optimisation from several starts
(``scipy.optimize``), and ``±`` the leading right singular vectors of ``G_K^R diag(wrench_scale)``
(the directions that change the contact forces most). Pure numerics on a snapshot's own maps
(:mod:`robustness.maps`), SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import maps
from .distances import pyramid_faces
from .snapshot import GraspSnapshot

__all__ = [
    "LinearGrasp",
    "LinearViolation",
    "OPTIMISER_GTOL",
    "RANDOM_STARTS",
    "UNILATERAL",
    "FRICTION",
    "first_violation",
    "linear_grasp",
    "singular_directions",
    "worst_direction",
]

UNILATERAL, FRICTION = 0, 1
"""Kinds of violation (the codes of :attr:`LinearViolation.kind`): the normal force reaches zero,
or the force leaves its friction cone."""

OPTIMISER_GTOL = 1e-9
"""Gradient tolerance of each local optimisation of :func:`worst_direction` [1 / scaled unit]."""

RANDOM_STARTS = 4
"""Seeded random starts of :func:`worst_direction` per contact, beside its singular directions [-]."""


@dataclass(frozen=True)
class LinearGrasp:
    """A grasp's linear model: the forces at ``s = 0`` and their rate along each direction.

    Attributes:
        t0: Contact-frame forces at ``s = 0`` (z along the inward normal). Shape (n, 3) [N].
        rates: ``δt`` per unit ``s`` and unit direction: ``δt_i(u) = rates[i] @ u``. Shape (n, 3, 6) [N].
        friction: Friction coefficients. Shape (n,) [-].
        friction_model: ``"elliptic"`` or ``"pyramidal"`` (the snapshot's).
        pyramid_sides: Sides of the friction pyramid (pyramidal model).
    """

    t0: np.ndarray
    rates: np.ndarray
    friction: np.ndarray
    friction_model: str
    pyramid_sides: int

    @property
    def n(self) -> int:
        """Number of contacts."""
        return int(self.t0.shape[0])

    @property
    def matrix(self) -> np.ndarray:
        """``−G_K^R diag(wrench_scale)``, stacked by contact. Shape (3n, 6) [N per scaled unit]."""
        return self.rates.reshape(3 * self.n, 6)


@dataclass(frozen=True)
class LinearViolation:
    """The linear model's first violation along each of ``m`` directions.

    Attributes:
        s: ``s_lin(u)``: least ``s >= 0`` of a violation; ``inf`` when the line never leaves
            the constraints. Shape (m,) [scaled units].
        contact: The contact violated first (``-1`` with ``s = inf``). Shape (m,) int.
        kind: :data:`FRICTION` or :data:`UNILATERAL` (``-1`` with ``s = inf``). Shape (m,) int.
    """

    s: np.ndarray
    contact: np.ndarray
    kind: np.ndarray


def linear_grasp(snapshot: GraspSnapshot) -> LinearGrasp:
    """The linear model of a snapshot (its own G, J, K_s, R_q and wrench_scale; all sticking).

    Raises:
        ValueError: the grasp is not immobilised (``G K G^T`` singular, eq. 12), so ``G_K^R``
            does not exist.
    """
    frames = maps.contact_frames(snapshot.normals)
    G = maps.grasp_matrix(snapshot.positions, frames, snapshot.reference_point)
    J = maps.contact_jacobian(snapshot.hand_jacobian, frames)
    K = maps.composite_stiffness(maps.contact_stiffness(snapshot.stiffness), J, snapshot.joint_stiffness)
    if not maps.is_immobilising(G, K):
        raise ValueError("linear_grasp: the grasp is not immobilised (G K G^T is singular), G_K^R does not exist")
    A = -maps.weighted_right_inverse(G, K) * np.asarray(snapshot.wrench_scale, dtype=float)[None, :]
    n = snapshot.n_contacts
    return LinearGrasp(
        t0=maps.to_contact_frame(snapshot.forces, frames),
        rates=A.reshape(n, 3, 6),
        friction=np.asarray(snapshot.friction, dtype=float),
        friction_model=snapshot.friction_model,
        pyramid_sides=int(snapshot.pyramid_sides),
    )


def _cone_exit(grasp: LinearGrasp, v: np.ndarray) -> np.ndarray:
    """Least ``λ >= 0`` at which ``t0 + λ v`` leaves each contact's cone. ``v``: (m, n, 3); (m, n)."""
    p0, mu = grasp.t0, grasp.friction
    if grasp.friction_model == "pyramidal":
        tangents, scale = pyramid_faces(grasp.pyramid_sides)  # (k, 2)
        mu_eff = mu * scale
        g0 = mu_eff[:, None] * p0[:, 2:3] - p0[:, :2] @ tangents.T  # (n, k), >= 0 inside
        slope = mu_eff[None, :, None] * v[..., 2:3] - v[..., :2] @ tangents.T  # (m, n, k)
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.where(slope < 0.0, g0[None] / -slope, np.inf)
        lam = lam.min(axis=2)
        return np.where((g0 <= 0.0).any(axis=1)[None, :], 0.0, lam)
    # Elliptic: f(λ) = |p_t + λ v_t|^2 − μ^2 (p_z + λ v_z)^2 = a λ^2 + 2 b λ + c, c < 0 inside;
    # the first root of f from inside the upper nappe is where the line leaves the cone.
    mu2 = (mu * mu)[None, :]
    a = (v[..., :2] ** 2).sum(axis=2) - mu2 * v[..., 2] ** 2
    b = (v[..., :2] * p0[None, :, :2]).sum(axis=2) - mu2 * p0[None, :, 2] * v[..., 2]
    c = np.broadcast_to(((p0[:, :2] ** 2).sum(axis=1) - mu * mu * p0[:, 2] ** 2)[None, :], a.shape)
    disc = b * b - a * c
    root = np.sqrt(np.maximum(disc, 0.0))
    q = -(b + np.where(b >= 0.0, root, -root))  # the numerically stable pair q / a, c / q
    with np.errstate(divide="ignore", invalid="ignore"):
        r1, r2 = q / a, c / q
        r1 = np.where(a != 0.0, r1, np.inf)
        r2 = np.where(q != 0.0, r2, np.inf)
        pos1 = np.where(r1 > 0.0, r1, np.inf)
        pos2 = np.where(r2 > 0.0, r2, np.inf)
        lam = np.minimum(pos1, pos2)
    # a < 0 (a direction inside the double cone): an exit only towards the lower nappe (b > 0).
    lam = np.where((a < 0.0) & ((b <= 0.0) | (disc < 0.0)), np.inf, lam)
    outside = (c >= 0.0) | (p0[None, :, 2] <= 0.0)
    return np.where(outside, 0.0, lam)


def first_violation(grasp: LinearGrasp, directions: np.ndarray) -> LinearViolation:
    """``s_lin(u)`` of each direction: the least ``s`` at which ``t0 + s δt(u)`` violates a contact.

    A contact already outside its cone (or with no normal force) at ``s = 0`` gives ``s = 0``.

    Args:
        grasp: :func:`linear_grasp` of a snapshot.
        directions: Directions ``u`` of the scaled wrench space (normalised here). Shape (m, 6) or (6,).
    """
    U = np.atleast_2d(np.asarray(directions, dtype=float))
    U = U / np.linalg.norm(U, axis=1, keepdims=True)
    v = np.einsum("nij,mj->mni", grasp.rates, U)  # (m, n, 3)
    cone = _cone_exit(grasp, v)
    pz0 = grasp.t0[:, 2][None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        unilateral = np.where(v[..., 2] < 0.0, pz0 / -v[..., 2], np.inf)
    unilateral = np.where(pz0 <= 0.0, 0.0, unilateral)
    lam = np.minimum(cone, unilateral)  # (m, n)
    contact = lam.argmin(axis=1)
    rows = np.arange(lam.shape[0])
    s = lam[rows, contact]
    kind = np.where(unilateral[rows, contact] < cone[rows, contact], UNILATERAL, FRICTION)
    finite = np.isfinite(s)
    return LinearViolation(s, np.where(finite, contact, -1), np.where(finite, kind, -1))


def singular_directions(grasp: LinearGrasp, count: int = 1) -> np.ndarray:
    """``±`` the ``count`` leading right singular vectors of ``G_K^R diag(wrench_scale)``, in that
    order (``+v1, −v1, +v2, ...``); the sign of each vector makes its largest component positive.
    Shape (2 count, 6) [-]."""
    _, _, Vt = np.linalg.svd(grasp.matrix, full_matrices=False)
    out = []
    for v in Vt[:count]:
        v = v * np.sign(v[np.argmax(np.abs(v))])
        out += [v, -v]
    return np.array(out).reshape(-1, 6)


def worst_direction(grasp: LinearGrasp, starts: np.ndarray | None = None, seed: int = 0) -> tuple[np.ndarray, float]:
    """The unit direction that minimises ``s_lin`` over the sphere, and that minimum.

    ``min_u s_lin(u) = min_i min_u λ_i(u)`` with ``λ_i`` the contact's own exit along the line, a
    smooth function of ``u`` where finite (the reciprocal of the gauge of its cone about ``t0_i``,
    at ``δt_i(u)``). So each contact is optimised on its own (BFGS on ``−1/λ_i(x / |x|)``, which
    is 0 where the line never leaves the cone) from ``±`` the leading right singular vector of its
    rows and :data:`RANDOM_STARTS` seeded random directions; the best result over the contacts,
    and over ``starts`` (candidates only, not optimised from), is the minimiser.

    Args:
        grasp: :func:`linear_grasp` of a snapshot.
        starts: More candidate directions, e.g. the study's random ones. Shape (k, 6).
        seed: Seed of the random starts.

    Returns:
        ``(u, s)``: the unit direction, shape (6,) [-], and ``s_lin(u)`` [scaled units]
        (``inf`` when no direction violates the model).
    """
    from scipy.optimize import minimize

    rng = np.random.default_rng(seed)
    extra = np.zeros((0, 6)) if starts is None else np.atleast_2d(np.asarray(starts, dtype=float))
    candidates = [extra] if len(extra) else []
    for i in range(grasp.n):
        one = LinearGrasp(
            grasp.t0[i : i + 1], grasp.rates[i : i + 1], grasp.friction[i : i + 1],
            grasp.friction_model, grasp.pyramid_sides,
        )  # fmt: skip

        def gauge(x: np.ndarray, one: LinearGrasp = one) -> float:
            s = first_violation(one, x[None, :]).s[0]
            return 0.0 if not np.isfinite(s) else -1.0 / max(s, 1e-300)

        _, _, Vt = np.linalg.svd(grasp.rates[i], full_matrices=False)
        x0s = np.concatenate([Vt[:1], -Vt[:1], rng.normal(size=(RANDOM_STARTS, 6))])
        for x0 in x0s:
            res = minimize(gauge, x0 / np.linalg.norm(x0), method="BFGS", options={"gtol": OPTIMISER_GTOL})
            candidates.append(res.x[None, :] / np.linalg.norm(res.x))
    U = np.concatenate(candidates)
    s = first_violation(grasp, U).s
    best = int(np.argmin(s))
    return U[best] / np.linalg.norm(U[best]), float(s[best])
