"""Classical grasp quality metrics beside the paper's: Ferrari–Canny ε (L1), σ_min(G), isotropy.

* **Ferrari–Canny ε, L1 version.** Each contact's friction cone is replaced by its inscribed
  ``k``-sided pyramid; the pyramid's edges with unit normal force, ``f_ij = n_i + μ_i (cos θ_j
  x_i + sin θ_j y_i)`` (θ_j = 2πj/k), give the *primitive wrenches* ``w_ij = [f_ij ; (c_i − o) ×
  f_ij / L]``, moments divided by a characteristic length ``L`` [m] so that the six components
  share the unit newton. ε is the radius of the largest ball centred at the origin inside their
  convex hull: the smallest disturbance wrench (in that unit) the grasp cannot resist when the
  contacts' normal forces sum to at most 1 N. ε = 0 when the origin is not strictly inside the
  hull (the grasp is not in force closure), including when the hull is flat (the primitive
  wrenches do not span R^6).
* **The pyramid's orientation comes from the grasp** (:func:`pyramid_frames`), not from the world
  axes: each contact's first edge direction ``x_i`` is the projection onto its tangent plane of a
  direction of the grasp itself (towards ``o``, else towards another contact, else along another
  contact's normal). A rigid motion of the whole grasp (contact points, normals, ``o``) therefore
  moves the pyramids with it and leaves ε unchanged. The orientation still matters for ε itself
  (pyramids turned about their normals give another ε); whatever it is, a ``k``-sided pyramid
  lies between the circular cones of ``μ cos(π/k)`` and ``μ``, so ε lies between those cones' ε
  and tends to the circular cone's as ``k`` grows. The paper's measures CR, PCR and PGR use
  :func:`~robustness.maps.contact_frames`; with the elliptic cone they do not depend on its
  tangent axes (with the pyramidal model they do: its faces follow those axes).
* **σ_min(G), isotropy σ_min/σ_max of G**, with G's moment rows divided by the same ``L``, so
  that the two are independent of the unit of length (``L``: :func:`classical_metrics`); the
  singular values of G do not depend on the contacts' tangent axes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.spatial

from .maps import contact_frames, grasp_matrix
from .snapshot import GraspSnapshot

DEFAULT_PYRAMID_SIDES_EPSILON = 8
"""Sides of the friction pyramid of ε when the snapshot's friction model is elliptic [-]."""

ALONG_NORMAL_SIN = 1e-6
"""A direction whose component in a contact's tangent plane is at most this fraction of its
length counts as along the contact's normal, too close to it to orient the pyramid [-] (the sine
of the angle between them; the tangent of a direction just above it is still known to about
1e-16 / 1e-6 = 1e-10 rad)."""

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


def pyramid_frames(positions: np.ndarray, normals: np.ndarray, reference_point: np.ndarray) -> np.ndarray:
    """Right-handed frames of the friction pyramids of ε, oriented by the grasp itself.

    Contact ``i``'s first tangent ``x_i`` is the projection onto its tangent plane (the plane
    normal to ``n_i``) of the first of these directions that is not along ``n_i`` (see
    :data:`ALONG_NORMAL_SIN`), normalised:

    1. from the contact towards the moment reference, ``o − c_i``;
    2. towards another contact, ``c_j − c_i``, for ``j = i+1, …, n−1, 0, …, i−1``;
    3. another contact's normal ``n_j``, in the same order;
    4. as a last resort, the fixed rule of :func:`~robustness.maps.contact_frames` (from the
       world x axis, or y). It is reached only when every contact point and ``o`` lie on one
       line along which every normal points; then no contact force has a moment about that line
       and ε = 0 whatever the orientation.

    ``y_i = n_i × x_i``. The first three are built from the grasp alone, so that rotating and
    translating the whole grasp rotates the frames with it (``R x_i``): ε does not depend on the
    world's axes. The frames depend on the contacts' order only through steps 2 and 3.

    Args:
        positions: Contact points ``c_i`` [m]. Shape (n, 3).
        normals: Unit inward normals ``n_i``. Shape (n, 3).
        reference_point: Moment reference ``o`` [m]. Shape (3,).

    Returns:
        Frames, shape (n, 3, 3): columns ``x_i``, ``y_i``, ``n_i`` in world coordinates.
    """
    c = np.asarray(positions, dtype=float)
    nrm = np.asarray(normals, dtype=float)
    o = np.asarray(reference_point, dtype=float)
    n = c.shape[0]
    x = contact_frames(nrm)[:, :, 0].copy()  # the last resort
    for i in range(n):
        others = [(i + k) % n for k in range(1, n)]
        candidates = [o - c[i], *(c[j] - c[i] for j in others), *(nrm[j] for j in others)]
        for d in candidates:
            t = d - float(d @ nrm[i]) * nrm[i]
            length, along = float(np.linalg.norm(d)), float(np.linalg.norm(t))
            if length > 0.0 and along > ALONG_NORMAL_SIN * length:
                x[i] = t / along
                break
    y = np.cross(nrm, x)
    return np.stack([x, y, nrm], axis=2)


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
    divides the moments, ``sides`` (``k``) is at least 3. The pyramids are oriented by
    :func:`pyramid_frames`: rows ``k i + j`` hold contact ``i``'s edge at θ_j = 2πj/k from its
    first tangent."""
    if not length > 0:
        raise ValueError(f"length: got {length!r}; must be > 0 m")
    if int(sides) != sides or sides < 3:
        raise ValueError(f"sides: got {sides!r}; must be an integer >= 3")
    frames = pyramid_frames(positions, normals, reference_point)  # (n, 3, 3): x, y, normal columns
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
    """The grasp matrix with its moment rows divided by ``length``. Shape (6, 3n) [-]. Its
    singular values (σ_min(G), the isotropy) do not depend on the contacts' tangent axes."""
    frames = contact_frames(np.asarray(normals, dtype=float))
    G = grasp_matrix(np.asarray(positions, dtype=float), frames, np.asarray(reference_point, dtype=float))
    return np.vstack([G[:3], G[3:] / float(length)])


def classical_metrics(snapshot: GraspSnapshot, *, sides: int | None = None) -> ClassicalMetrics:
    """ε (L1), σ_min(G) and the isotropy of G of a grasp snapshot.

    Args:
        snapshot: The grasp; its ``characteristic_length`` (default: the largest contact
            distance from the reference point) divides the moments.
        sides: Sides ``k >= 3`` of ε's friction pyramids, whatever the snapshot's friction model
            (the one CR, PCR and PGR use): ε of an elliptic grasp with ``sides=k`` equals ε of
            the same grasp made pyramidal with ``k`` sides. Default: the snapshot's
            ``pyramid_sides`` for the pyramidal model, :data:`DEFAULT_PYRAMID_SIDES_EPSILON` for
            the elliptic one. More sides bring ε closer to the circular cone's (see the module).

    Raises:
        ValueError: ``sides`` is not an integer >= 3.
    """
    if sides is None:
        sides = snapshot.pyramid_sides if snapshot.friction_model == "pyramidal" else DEFAULT_PYRAMID_SIDES_EPSILON
    if isinstance(sides, bool) or not isinstance(sides, (int, np.integer)) or sides < 3:
        raise ValueError(f"sides: got {sides!r}; must be an integer >= 3")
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
