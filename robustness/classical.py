"""Classical grasp quality metrics beside the paper's: Ferrari–Canny ε (L1), σ_min(G), isotropy.

* **Ferrari–Canny ε, L1 version.** Each contact's friction cone is replaced by its inscribed
  ``k``-sided pyramid; the pyramid's edges with unit normal force, ``f_ij = n_i + μ_i (cos θ_j
  x_i + sin θ_j y_i)`` (θ_j = 2πj/k, ``x_i, y_i`` the contact frame's tangents), give the
  *primitive wrenches* ``w_ij = [f_ij ; (c_i − o) × f_ij / L]``, moments divided by a
  characteristic length ``L`` [m] so that the six components share the unit newton. ε is the
  radius of the largest ball centred at the origin inside their convex hull: the smallest
  disturbance wrench (in that unit) the grasp cannot resist when the contacts' normal forces
  sum to at most 1 N. ε = 0 when the origin is not strictly inside the hull (the grasp is not
  in force closure), including when the hull is flat (the primitive wrenches do not span R^6).
* **σ_min(G), isotropy σ_min/σ_max of G**, with G's moment rows divided by the same ``L``, so
  that the two are independent of the unit of length (``L``: :func:`classical_metrics`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.spatial

from .maps import contact_frames, grasp_matrix
from .snapshot import GraspSnapshot

DEFAULT_PYRAMID_SIDES_EPSILON = 8
"""Sides of the friction pyramid of ε when the snapshot's friction model is elliptic [-]."""

EPSILON_ATOL = 1e-12
"""An origin closer than this to the hull's boundary counts as on it (ε = 0) [N]."""


@dataclass(frozen=True)
class ClassicalMetrics:
    """The classical metrics of one grasp.

    Attributes:
        epsilon_l1: Ferrari–Canny ε (L1) [N per unit total normal force]; 0 when not in force
            closure.
        force_closure: True when ε > 0 (the origin is strictly inside the hull).
        reason: Why ε is 0, ``None`` when it is not.
        sigma_min_g: Smallest singular value of the scaled ``G`` [-].
        isotropy_g: ``σ_min / σ_max`` of the scaled ``G`` [-].
        characteristic_length: The ``L`` used [m].
        pyramid_sides: Sides ``k`` of the friction pyramids [-].
    """

    epsilon_l1: float
    force_closure: bool
    reason: str | None
    sigma_min_g: float
    isotropy_g: float
    characteristic_length: float
    pyramid_sides: int

    def to_dict(self) -> dict:
        return {
            "epsilon_l1": self.epsilon_l1,
            "force_closure": self.force_closure,
            "epsilon_reason": self.reason,
            "sigma_min_g": self.sigma_min_g,
            "isotropy_g": self.isotropy_g,
            "characteristic_length": self.characteristic_length,
            "epsilon_pyramid_sides": self.pyramid_sides,
        }


def default_characteristic_length(positions: np.ndarray, reference_point: np.ndarray) -> float:
    """The largest distance of a contact from the reference point [m] (0 without contacts)."""
    r = np.asarray(positions, dtype=float) - np.asarray(reference_point, dtype=float)
    return float(np.sqrt((r * r).sum(axis=1)).max()) if r.shape[0] else 0.0


def primitive_wrenches(
    positions: np.ndarray,
    normals: np.ndarray,
    friction: np.ndarray,
    reference_point: np.ndarray,
    length: float,
    sides: int,
) -> np.ndarray:
    """The primitive wrenches (n k, 6) [N] of the contacts' ``sides``-sided friction pyramids (see
    the module), from contact points (n, 3) [m], unit inward normals (n, 3), friction
    coefficients (n,) and the moment reference ``o`` (3,) [m]; ``length`` (``L`` [m], > 0)
    divides the moments, ``sides`` (``k``) is at least 3."""
    if not length > 0:
        raise ValueError(f"length: got {length!r}; must be > 0 m")
    if int(sides) != sides or sides < 3:
        raise ValueError(f"sides: got {sides!r}; must be an integer >= 3")
    frames = contact_frames(np.asarray(normals, dtype=float))  # (n, 3, 3): x, y, normal columns
    mu = np.asarray(friction, dtype=float).reshape(-1)
    theta = 2.0 * np.pi * np.arange(int(sides)) / int(sides)
    tangent = (
        np.cos(theta)[None, :, None] * frames[:, None, :, 0] + np.sin(theta)[None, :, None] * frames[:, None, :, 1]
    )
    f = frames[:, None, :, 2] + mu[:, None, None] * tangent  # (n, k, 3)
    r = np.asarray(positions, dtype=float) - np.asarray(reference_point, dtype=float)
    m = np.cross(r[:, None, :], f) / float(length)
    return np.concatenate([f, m], axis=2).reshape(-1, 6)


def ball_radius(points: np.ndarray) -> tuple[float, str | None]:
    """Radius of the largest origin-centred ball inside the convex hull of ``points`` (m, d), by
    qhull, in any dimension ``d >= 2`` (the L1 ε is the 6-D case; the tests also use 3-D planar
    wrenches): ``(radius, reason)``, the radius, or 0 with the reason the origin is not strictly
    inside (a flat hull, or the origin outside or on the boundary)."""
    P = np.asarray(points, dtype=float)
    d = P.shape[1]
    if P.shape[0] <= d:
        return 0.0, f"not force closure: {P.shape[0]} primitive wrenches cannot span R^{d}"
    scale = np.abs(P).max()
    if scale == 0.0 or np.linalg.matrix_rank(P, tol=1e-9 * scale) < d:
        return 0.0, f"not force closure: the primitive wrenches do not span R^{d} (the hull is flat)"
    try:
        hull = scipy.spatial.ConvexHull(P)
    except scipy.spatial.QhullError as exn:  # degenerate input qhull cannot handle
        return 0.0, f"not force closure: qhull could not build the hull ({str(exn).strip().splitlines()[0]})"
    # Facets: normal . x + offset <= 0 inside, unit normals; the origin's distance is -offset.
    dist = -hull.equations[:, -1]
    eps = float(dist.min())
    if eps <= EPSILON_ATOL:
        return 0.0, "not force closure: the origin is not strictly inside the hull of the primitive wrenches"
    return eps, None


def scaled_grasp_matrix(
    positions: np.ndarray, normals: np.ndarray, reference_point: np.ndarray, length: float
) -> np.ndarray:
    """The grasp matrix with its moment rows divided by ``length``. Shape (6, 3n) [-]."""
    frames = contact_frames(np.asarray(normals, dtype=float))
    G = grasp_matrix(np.asarray(positions, dtype=float), frames, np.asarray(reference_point, dtype=float))
    return np.vstack([G[:3], G[3:] / float(length)])


def classical_metrics(snapshot: GraspSnapshot, *, sides: int | None = None) -> ClassicalMetrics:
    """ε (L1), σ_min(G) and the isotropy of G of a grasp snapshot.

    Args:
        snapshot: The grasp; its ``characteristic_length`` (default: the largest contact
            distance from the reference point) divides the moments.
        sides: Sides of the friction pyramids (default: the snapshot's ``pyramid_sides`` for the
            pyramidal model, :data:`DEFAULT_PYRAMID_SIDES_EPSILON` for the elliptic one).
    """
    if sides is None:
        sides = snapshot.pyramid_sides if snapshot.friction_model == "pyramidal" else DEFAULT_PYRAMID_SIDES_EPSILON
    length = getattr(snapshot, "characteristic_length", None)
    if length is None:
        length = default_characteristic_length(snapshot.positions, snapshot.reference_point)
    if snapshot.n_contacts == 0 or not length > 0:
        return ClassicalMetrics(0.0, False, "not force closure: no contact", 0.0, 0.0, float(length), int(sides))
    W = primitive_wrenches(
        snapshot.positions, snapshot.normals, snapshot.friction, snapshot.reference_point, length, sides
    )
    eps, reason = ball_radius(W)
    G = scaled_grasp_matrix(snapshot.positions, snapshot.normals, snapshot.reference_point, length)
    s = np.linalg.svd(G, compute_uv=False)
    smin = float(s[-1]) if s.shape[0] == 6 else 0.0
    iso = smin / float(s[0]) if s[0] > 0 else 0.0
    return ClassicalMetrics(eps, reason is None, reason, smin, iso, float(length), int(sides))
