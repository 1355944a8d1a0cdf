"""Distances of contact forces to constraint violation (eq. 3, 4, 9) and their affine form.

For a contact force ``p = (p_x, p_y, p_z)`` in its contact frame, friction ``mu`` and force limit
``f_max``:

* ``d_c = p_z`` — unilateral constraint (distance from the tangent plane);
* ``d_f = (mu p_z - |p_t|) / sqrt(1 + mu^2)`` — Euclidean distance to the friction cone surface,
  negative outside;
* ``d_max = f_max - |p|`` — force limit (eq. 9).

With the ``"pyramidal"`` friction model the cone is replaced by its inscribed k-sided pyramid
(vertices along the tangent axes for k = 4, as MuJoCo's ``cone="pyramidal"``) and the force-limit
ball by an inscribed polytope (facet normals on a latitude-longitude grid of the same resolution,
scaled so that its vertices lie on the sphere). Both are inner approximations, so the pyramidal
measures never exceed the elliptic ones and converge to them as the number of sides grows; every
distance becomes linear in ``p`` and every inner problem an LP.

Every distance is of the form ``a·p + b - c |P p|`` with ``P`` a coordinate projection; the
solvers use that common form (:func:`constraint_rows`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from .maps import DETACH, SLIP, STICK, state_codes

__all__ = ["constraint_distances", "constraint_rows", "ConstraintRows", "CONSTRAINT_NAMES"]

CONSTRAINT_NAMES = ("unilateral", "friction", "max_force")
"""Names of the distance components (columns of :func:`constraint_distances`)."""

# Projections P: which components of p enter the norm term.
NORM_NONE, NORM_TANGENT, NORM_FULL = 0, 1, 2


def constraint_distances(
    p: np.ndarray,
    friction: np.ndarray,
    max_force: np.ndarray | None,
    states: Sequence[str] | np.ndarray | None = None,
    friction_model: str = "elliptic",
    pyramid_sides: int = 4,
) -> np.ndarray:
    """Distance of each contact force to each of its constraints, shape (n, 3) [N].

    Columns ``(d_c, d_f, d_max)``; NaN where a constraint does not apply: no ``d_f`` for a
    slipping contact, nothing for a detached one, no ``d_max`` without ``max_force``.

    Args:
        p: Contact-frame forces [N]. Shape (n, 3).
        friction: Friction coefficients. Shape (n,).
        max_force: Force limits [N], shape (n,), or ``None``.
        states: Contact states (default all stick).
        friction_model: ``"elliptic"`` or ``"pyramidal"``.
        pyramid_sides: Sides of the pyramid (pyramidal model).
    """
    p = np.asarray(p, dtype=float).reshape(-1, 3)
    n = p.shape[0]
    codes = state_codes(states, n)
    mu = np.asarray(friction, dtype=float)
    d = np.full((n, 3), np.nan)
    d[:, 0] = p[:, 2]
    pt = p[:, :2]
    if friction_model == "elliptic":
        d[:, 1] = (mu * p[:, 2] - np.linalg.norm(pt, axis=1)) / np.sqrt(1.0 + mu**2)
        if max_force is not None:
            d[:, 2] = max_force - np.linalg.norm(p, axis=1)
    else:
        tangents, mu_scale = pyramid_faces(pyramid_sides)
        mu_eff = mu * mu_scale
        d[:, 1] = (mu_eff * p[:, 2] - (pt @ tangents.T).max(axis=1)) / np.sqrt(1.0 + mu_eff**2)
        if max_force is not None:
            directions, inscribed = ball_facets(pyramid_sides)
            d[:, 2] = max_force * inscribed - (p @ directions.T).max(axis=1)
    d[codes == SLIP, 1] = np.nan
    d[codes == DETACH] = np.nan
    return d


class ConstraintRows:
    """All constraints of a grasp in the common form ``a·p_i + b - c |P p_i|`` (arrays of rows).

    Attributes (one entry per row, shape (r,)): ``contact`` index, ``kind`` (0 unilateral,
    1 friction, 2 max_force), ``a`` (r, 3), ``b``, ``c`` and ``norm`` (which projection: none,
    tangent or full); :meth:`applies` says which rows apply in a contact state.
    """

    def __init__(self, contact, kind, a, b, c, norm):
        self.contact = np.asarray(contact, dtype=np.intp)
        self.kind = np.asarray(kind, dtype=np.int8)
        self.a = np.asarray(a, dtype=float).reshape(-1, 3)
        self.b = np.asarray(b, dtype=float)
        self.c = np.asarray(c, dtype=float)
        self.norm = np.asarray(norm, dtype=np.int8)
        self.kernel = (self.contact, self.kind, self.a, self.b, self.c, self.norm)
        """The rows as the compiled kernels take them (in the order of :class:`robustness.kernels.Rows`)."""
        for arr in self.kernel:
            arr.setflags(write=False)  # instances are shared through the cache

    def applies(self, codes: np.ndarray) -> np.ndarray:
        """Which rows apply for contact states ``codes`` (..., n) -> (..., r) booleans."""
        st = codes[..., self.contact]  # (..., r)
        friction_row = self.kind == 1
        return (st == STICK) | ((st == SLIP) & ~friction_row)


def constraint_rows(
    friction: np.ndarray,
    max_force: np.ndarray | None,
    friction_model: str = "elliptic",
    pyramid_sides: int = 4,
) -> ConstraintRows:
    """Every distance of every contact as a row ``a·p + b - c |P p|``, cached on the values (a
    simulation's friction and force limits rarely change between steps)."""
    mu = np.ascontiguousarray(friction, dtype=float)
    fmax = None if max_force is None else np.ascontiguousarray(max_force, dtype=float)
    return _constraint_rows(mu.tobytes(), None if fmax is None else fmax.tobytes(), friction_model, pyramid_sides)


@functools.lru_cache(maxsize=64)
def _constraint_rows(mu_bytes: bytes, fmax_bytes: bytes | None, friction_model: str, pyramid_sides: int):
    mu = np.frombuffer(mu_bytes, dtype=float)
    max_force = None if fmax_bytes is None else np.frombuffer(fmax_bytes, dtype=float)
    rows = []  # (contact, kind, a, b, c, norm)
    if friction_model == "pyramidal":
        tangents, mu_scale = pyramid_faces(pyramid_sides)
        if max_force is not None:
            directions, inscribed = ball_facets(pyramid_sides)
    for i in range(mu.shape[0]):
        rows.append((i, 0, (0.0, 0.0, 1.0), 0.0, 0.0, NORM_NONE))
        if friction_model == "elliptic":
            s = 1.0 / math.sqrt(1.0 + mu[i] ** 2)
            rows.append((i, 1, (0.0, 0.0, mu[i] * s), 0.0, s, NORM_TANGENT))
            if max_force is not None:
                rows.append((i, 2, (0.0, 0.0, 0.0), float(max_force[i]), 1.0, NORM_FULL))
        else:
            m_eff = mu[i] * mu_scale
            s = 1.0 / math.sqrt(1.0 + m_eff**2)
            rows += [(i, 1, (-u[0] * s, -u[1] * s, m_eff * s), 0.0, 0.0, NORM_NONE) for u in tangents]
            if max_force is not None:
                rows += [(i, 2, -u, float(max_force[i]) * inscribed, 0.0, NORM_NONE) for u in directions]
    return ConstraintRows(*(zip(*rows, strict=True) if rows else [()] * 6))


@functools.lru_cache(maxsize=32)
def pyramid_faces(sides: int) -> tuple[np.ndarray, float]:
    """In-plane outward face normals (k, 2) of the inscribed pyramid, at azimuths ``(2j + 1) pi / k``
    (its vertices on the cone at ``2 pi j / k``: along ±t1, ±t2 for k = 4, as MuJoCo), and
    ``cos(pi/k)``: face j reaches ``mu cos(pi/k)``."""
    theta = (2.0 * np.arange(sides) + 1.0) * np.pi / sides
    return np.stack([np.cos(theta), np.sin(theta)], axis=1), math.cos(math.pi / sides)


@functools.lru_cache(maxsize=32)
def ball_facets(sides: int) -> tuple[np.ndarray, float]:
    """Facet normals (F, 3) of the polytope inscribed in the unit ball, and its facet offset ``h``.

    Normals: both poles and ``ceil(k/4)`` - 1 latitude rings of ``k`` azimuths (for k = 4 the six
    axis directions: a cube). ``{p: u·p <= h}``, ``h`` the smallest facet offset of the convex hull
    of the normals, has its farthest vertex on the unit sphere."""
    from scipy.spatial import ConvexHull

    rings = max(2, math.ceil(sides / 4))
    dirs = [(0.0, 0.0, 1.0), (0.0, 0.0, -1.0)]
    for r in range(1, rings):
        phi = math.pi * r / rings
        for j in range(sides):
            theta = 2.0 * math.pi * j / sides
            dirs.append((math.sin(phi) * math.cos(theta), math.sin(phi) * math.sin(theta), math.cos(phi)))
    U = np.array(dirs)
    hull = ConvexHull(U)
    offset = float(np.min(-hull.equations[:, 3]))  # equations: n·x + d = 0 with outward n
    return U, offset
