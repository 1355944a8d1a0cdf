"""Shared test helpers: grasp generators and an independent numpy reference of the measures.

Nothing here calls :mod:`robustness` to compute an expected value. The reference functions
(``ref_*``) are written from the definitions in the paper (Prattichizzo, Salisbury & Bicchi,
eqs. 3-12) as plain numpy, with deliberately naive algorithms (explicit state enumeration, a
dense grid plus bounded scalar refinement for the one-dimensional inner problem) so that they
share no code path with the engine's fast methods.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

STATES = ("stick", "slip", "detach")

RANK_RTOL = 1e-9
"""Relative singular-value tolerance to call G K G^T singular [-]."""

BASIS_RTOL = 1e-9
"""Relative singular-value tolerance for the column space of (I - G_K^R G) K J [-]."""

GRID_POINTS = 4001
"""Grid points of the brute-force 1-D search over y [-]."""

Y_XATOL = 1e-13
"""Absolute tolerance on y of the bounded scalar refinement [N]."""

GOLDEN_ITERATIONS = 120
"""Golden-section iterations after Brent (bracket shrinks by 0.618 each) [-]."""

GRAVITY = 9.81
"""Gravitational acceleration [m/s^2]."""


# ---------------------------------------------------------------------------- geometry
def skew(v: np.ndarray) -> np.ndarray:
    """[v]x, the cross-product matrix: skew(a) @ b == cross(a, b)."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def ref_frames(normals: np.ndarray, angles: np.ndarray | None = None) -> np.ndarray:
    """Contact frames (n, 3, 3), columns x, y, z = unit normal; tangents turned by ``angles``.

    The tangent choice is made here independently of the engine (helper axis = the world axis
    least aligned with the normal); ``angles`` [rad] rotates the tangent pair about the normal.
    """
    normals = np.asarray(normals, dtype=float)
    n = normals.shape[0]
    angles = np.zeros(n) if angles is None else np.asarray(angles, dtype=float)
    frames = np.empty((n, 3, 3))
    for i in range(n):
        z = normals[i] / np.linalg.norm(normals[i])
        helper = np.eye(3)[np.argmin(np.abs(z))]
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        c, s = np.cos(angles[i]), np.sin(angles[i])
        frames[i] = np.column_stack([c * x + s * y, -s * x + c * y, z])
    return frames


def ref_grasp_matrix(positions: np.ndarray, frames: np.ndarray, o: np.ndarray) -> np.ndarray:
    """G (6, 3n): block i = [R_i ; [c_i - o]x R_i]."""
    n = len(positions)
    G = np.zeros((6, 3 * n))
    for i in range(n):
        R = frames[i]
        G[:3, 3 * i : 3 * i + 3] = R
        G[3:, 3 * i : 3 * i + 3] = skew(positions[i] - o) @ R
    return G


def ref_contact_jacobian(hand_jacobian: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """Contact-frame hand Jacobian (3n, q): block i = R_i^T J_i."""
    Jc = np.array(hand_jacobian, dtype=float, copy=True)
    for i in range(len(frames)):
        Jc[3 * i : 3 * i + 3] = frames[i].T @ Jc[3 * i : 3 * i + 3]
    return Jc


def ref_ks_diag(stiffness: np.ndarray, states: tuple[str, ...] | None = None) -> np.ndarray:
    """Diagonal (3n,) of K_s: stick (kt, kt, kn), slip (0, 0, kn), detach 0."""
    n = len(stiffness)
    states = ("stick",) * n if states is None else states
    out = np.zeros(3 * n)
    for i, (kt, kn) in enumerate(stiffness):
        if states[i] == "stick":
            out[3 * i : 3 * i + 3] = (kt, kt, kn)
        elif states[i] == "slip":
            out[3 * i + 2] = kn
    return out


def ref_composite(ks_diag: np.ndarray, Jc: np.ndarray, Rq: np.ndarray | None) -> np.ndarray:
    """Eq. 5: K = Ks - Ks J (J^T Ks J + Rq)^-1 J^T Ks; rigid joints (Rq None) give Ks."""
    Ks = np.diag(ks_diag)
    if Rq is None or Jc.shape[1] == 0:
        return Ks
    M = Jc.T @ Ks @ Jc + Rq
    return Ks - Ks @ Jc @ np.linalg.solve(M, Jc.T @ Ks)


def ref_immobilised(G: np.ndarray, K: np.ndarray) -> bool:
    """Eq. 12: G K G^T invertible (relative singular-value test)."""
    sv = np.linalg.svd(G @ K @ G.T, compute_uv=False)
    return bool(sv[0] > 0 and sv[-1] > RANK_RTOL * sv[0])


def ref_gkr(G: np.ndarray, K: np.ndarray) -> np.ndarray:
    """G_K^R = K G^T (G K G^T)^-1, shape (3n, 6)."""
    return K @ G.T @ np.linalg.inv(G @ K @ G.T)


def ref_sigma(GKR: np.ndarray, scale: np.ndarray | None = None) -> float:
    """Largest singular value of G_K^R diag(s)."""
    s = np.ones(6) if scale is None else np.asarray(scale, dtype=float)
    return float(np.linalg.svd(GKR * s[None, :], compute_uv=False)[0])


def ref_internal_basis(G: np.ndarray, K: np.ndarray, Jc: np.ndarray, GKR: np.ndarray) -> np.ndarray:
    """Orthonormal basis (3n, m) of F_a = im((I - G_K^R G) K J) (eq. 8), by SVD."""
    if Jc.shape[1] == 0:
        return np.zeros((G.shape[1], 0))
    A = (np.eye(G.shape[1]) - GKR @ G) @ K @ Jc
    U, sv, _ = np.linalg.svd(A, full_matrices=False)
    if sv.size == 0 or sv[0] == 0.0:
        return np.zeros((G.shape[1], 0))
    scale = max(sv[0], np.linalg.norm(K, 2) * np.linalg.norm(Jc, 2))
    return U[:, sv > BASIS_RTOL * scale]


def ref_distances(
    p: np.ndarray, mu: np.ndarray, fmax: np.ndarray | None, states: tuple[str, ...] | None = None
) -> np.ndarray:
    """(n, 3) of (d_c, d_f, d_max), elliptic cone (eqs. 3, 4, 9), NaN where not applicable."""
    p = np.asarray(p, dtype=float).reshape(-1, 3)
    n = len(p)
    states = ("stick",) * n if states is None else states
    out = np.full((n, 3), np.nan)
    for i in range(n):
        if states[i] == "detach":
            continue
        px, py, pz = p[i]
        out[i, 0] = pz
        if states[i] == "stick":
            out[i, 1] = (mu[i] * pz - np.hypot(px, py)) / np.sqrt(1.0 + mu[i] ** 2)
        if fmax is not None:
            out[i, 2] = fmax[i] - np.linalg.norm(p[i])
    return out


def ref_dmin(t: np.ndarray, mu, fmax, states=None, use_max: bool = True) -> float:
    """Minimum applicable component of d(t)."""
    d = ref_distances(t, mu, fmax if use_max else None, states)
    return float(np.nanmin(d))


def ref_dmin_along(t0, e, ys, mu, fmax, states=None) -> np.ndarray:
    """Vectorised d_min(t0 + e y) for an array of y (elliptic, with d_max)."""
    n = len(mu)
    states = ("stick",) * n if states is None else states
    T = t0[None, :] + ys[:, None] * e[None, :]  # (k, 3n)
    best = np.full(len(ys), np.inf)
    for i in range(n):
        if states[i] == "detach":
            continue
        P = T[:, 3 * i : 3 * i + 3]
        best = np.minimum(best, P[:, 2])
        if states[i] == "stick":
            df = (mu[i] * P[:, 2] - np.hypot(P[:, 0], P[:, 1])) / np.sqrt(1 + mu[i] ** 2)
            best = np.minimum(best, df)
        if fmax is not None:
            best = np.minimum(best, fmax[i] - np.linalg.norm(P, axis=1))
    return best


def ref_inner_max_1d(t0, e, mu, fmax, states=None) -> tuple[float, float]:
    """Brute force max_y d_min(t0 + e y) for one internal-force direction e (unit)."""
    d0 = float(ref_dmin_along(t0, e, np.array([0.0]), mu, fmax, states)[0])
    n_active = sum(1 for s in (states or ("stick",) * len(mu)) if s != "detach")
    bound = np.linalg.norm(t0) + np.sqrt(max(n_active, 1)) * (np.max(fmax) - min(d0, 0.0)) + 1.0
    ys = np.linspace(-bound, bound, GRID_POINTS)
    vals = ref_dmin_along(t0, e, ys, mu, fmax, states)
    k = int(np.argmax(vals))
    lo, hi = ys[max(k - 1, 0)], ys[min(k + 1, len(ys) - 1)]

    def f(y):
        return -ref_dmin_along(t0, e, np.array([y]), mu, fmax, states)[0]

    res = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": Y_XATOL})
    # Brent stalls near kinks of the (concave, piecewise smooth) objective: polish with a
    # golden-section search, which converges on any unimodal function.
    a, b = lo, hi
    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = b - ratio * (b - a), a + ratio * (b - a)
    f1, f2 = f(x1), f(x2)
    for _ in range(GOLDEN_ITERATIONS):
        if f1 <= f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - ratio * (b - a)
            f1 = f(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + ratio * (b - a)
            f2 = f(x2)
    candidates = [float(ys[k]), float(res.x), x1, x2]
    y = min(candidates, key=f)
    return float(-f(y)), y


@dataclass
class RefResult:
    """Reference value of a measure (None when not immobilised)."""

    value: float | None
    sigma: float | None = None
    d_min: float | None = None
    t: np.ndarray | None = None  # (3n,) contact-frame forces at the optimum
    m: int | None = None
    states: tuple[str, ...] | None = None


@dataclass
class RefGrasp:
    """Plain-array description of a grasp (the reference's own input, mirrors the snapshot)."""

    positions: np.ndarray
    normals: np.ndarray
    forces: np.ndarray
    friction: np.ndarray
    max_force: np.ndarray | None
    stiffness: np.ndarray
    reference_point: np.ndarray
    hand_jacobian: np.ndarray
    joint_stiffness: np.ndarray | None = None
    wrench: np.ndarray | None = None
    wrench_scale: np.ndarray | None = None

    @property
    def n(self) -> int:
        return len(self.positions)

    def kwargs(self) -> dict:
        """Keyword arguments for ``rb.GraspSnapshot``."""
        return dict(
            positions=self.positions,
            normals=self.normals,
            forces=self.forces,
            friction=self.friction,
            max_force=self.max_force,
            stiffness=self.stiffness,
            reference_point=self.reference_point,
            hand_jacobian=self.hand_jacobian,
            joint_stiffness=self.joint_stiffness,
            wrench=self.wrench,
            wrench_scale=self.wrench_scale,
        )

    def to_dict(self) -> dict:
        """The JSON snapshot file format, written out by hand from the arrays."""
        contacts = []
        for i in range(self.n):
            c = {
                "position": self.positions[i].tolist(),
                "normal": self.normals[i].tolist(),
                "force": self.forces[i].tolist(),
                "friction": float(self.friction[i]),
                "stiffness": self.stiffness[i].tolist(),
            }
            if self.max_force is not None:
                c["max_force"] = float(self.max_force[i])
            contacts.append(c)
        d = {"contacts": contacts, "reference_point": self.reference_point.tolist()}
        if self.hand_jacobian.shape[1]:
            d["hand_jacobian"] = self.hand_jacobian.tolist()
        if self.joint_stiffness is not None:
            d["joint_stiffness"] = self.joint_stiffness.tolist()
        if self.wrench is not None:
            d["wrench"] = self.wrench.tolist()
        if self.wrench_scale is not None:
            d["wrench_scale"] = self.wrench_scale.tolist()
        return d


def unit_normals(g: RefGrasp) -> np.ndarray:
    return g.normals / np.linalg.norm(g.normals, axis=1, keepdims=True)


def ref_wrench(g: RefGrasp) -> np.ndarray:
    """The snapshot's wrench, or -G t from the world forces: -[sum f ; sum (c - o) x f]."""
    if g.wrench is not None:
        return np.asarray(g.wrench, dtype=float)
    f = g.forces.sum(axis=0)
    pairs = zip(g.positions, g.forces, strict=True)
    m = sum(np.cross(c - g.reference_point, fi) for c, fi in pairs)
    return -np.concatenate([f, m])


def ref_state_quantities(g: RefGrasp, states, frames=None):
    """(G, K, Jc, GKR or None, E or None) for one contact state."""
    frames = ref_frames(unit_normals(g)) if frames is None else frames
    G = ref_grasp_matrix(g.positions, frames, g.reference_point)
    Jc = ref_contact_jacobian(g.hand_jacobian, frames)
    K = ref_composite(ref_ks_diag(g.stiffness, states), Jc, g.joint_stiffness)
    if not ref_immobilised(G, K):
        return G, K, Jc, None, None
    GKR = ref_gkr(G, K)
    return G, K, Jc, GKR, ref_internal_basis(G, K, Jc, GKR)


def ref_cr(g: RefGrasp) -> RefResult:
    """CR (eq. 6): d_min over (d_c, d_f) at the measured forces / sigma_max, all-stick K."""
    frames = ref_frames(unit_normals(g))
    G, K, Jc, GKR, E = ref_state_quantities(g, None, frames)
    if GKR is None:
        return RefResult(None)
    t = np.concatenate([frames[i].T @ g.forces[i] for i in range(g.n)])
    sigma = ref_sigma(GKR, g.wrench_scale)
    dmin = ref_dmin(t, g.friction, None, use_max=False)
    return RefResult(dmin / sigma, sigma, dmin, t, E.shape[1])


def ref_state_value(g: RefGrasp, states) -> RefResult:
    """max_y d_min(t(y)) / sigma_max in one contact state (m <= 1 only), None if eq. 12 fails."""
    frames = ref_frames(unit_normals(g))
    G, K, Jc, GKR, E = ref_state_quantities(g, states, frames)
    if GKR is None:
        return RefResult(None, states=tuple(states))
    w = ref_wrench(g)
    t0 = -GKR @ w
    sigma = ref_sigma(GKR, g.wrench_scale)
    m = E.shape[1]
    if m == 0:
        dmin, t = float(np.nanmin(ref_distances(t0, g.friction, g.max_force, states))), t0
    elif m == 1:
        dmin, y = ref_inner_max_1d(t0, E[:, 0], g.friction, g.max_force, states)
        t = t0 + E[:, 0] * y
    else:
        raise NotImplementedError("the brute-force reference handles m <= 1 only")
    return RefResult(dmin / sigma, sigma, dmin, t, m, tuple(states))


def ref_pcr(g: RefGrasp) -> RefResult:
    """PCR (eq. 10) by brute force (m <= 1)."""
    return ref_state_value(g, ("stick",) * g.n)


def ref_pgr(g: RefGrasp) -> tuple[RefResult, list[RefResult]]:
    """PGR (eqs. 11-12) by enumerating all 3^n states; also returns every state's result."""
    results = [ref_state_value(g, s) for s in itertools.product(STATES, repeat=g.n)]
    feasible = [r for r in results if r.value is not None]
    best = max(feasible, key=lambda r: r.value)
    return best, results


def world_forces(frames: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(n, 3) world forces from contact-frame forces t (3n,)."""
    return np.array([frames[i] @ t[3 * i : 3 * i + 3] for i in range(len(frames))])


# ---------------------------------------------------------------------------- generators
def random_grasp(
    seed: int,
    n: int,
    *,
    q: int = 1,
    shape: str = "sphere",
    size: float = 0.05,
    rigid: bool = True,
    random_stiffness: bool = True,
    wrench_scale: bool = False,
) -> RefGrasp:
    """A random immobilising grasp of n >= 3 contacts on a sphere (radius ``size`` m) or box.

    Normals point inward; forces are strictly inside the friction cone and below max_force; the
    wrench is left to the snapshot default (-G t, the wrench the forces balance). The hand
    Jacobian (3n, q) mixes a closing motion (along the normals) with random terms [m/rad].
    """
    rng = np.random.default_rng(seed)
    while True:
        if shape == "sphere":
            u = rng.normal(size=(n, 3))
            u /= np.linalg.norm(u, axis=1, keepdims=True)
            positions = size * u
            normals = -u
        elif shape == "box":
            half = size * np.array([1.0, 0.8, 0.6])
            positions = np.empty((n, 3))
            normals = np.empty((n, 3))
            for i in range(n):
                axis, sign = rng.integers(3), rng.choice([-1.0, 1.0])
                p = rng.uniform(-0.8, 0.8, size=3) * half
                p[axis] = sign * half[axis]
                positions[i] = p
                normals[i] = 0.0
                normals[i, axis] = -sign
        else:
            raise ValueError(shape)
        offset = rng.normal(scale=size, size=3)
        positions = positions + offset
        frames = ref_frames(normals)
        mu = rng.uniform(0.4, 1.0, size=n)
        fn = rng.uniform(1.0, 5.0, size=n)
        ft = rng.uniform(0.0, 0.8, size=n) * mu * fn
        ang = rng.uniform(0, 2 * np.pi, size=n)
        p = np.column_stack([ft * np.cos(ang), ft * np.sin(ang), fn])
        forces = np.array([frames[i] @ p[i] for i in range(n)])
        fmax = np.linalg.norm(forces, axis=1) + rng.uniform(2.0, 10.0, size=n)
        stiffness = rng.uniform(0.5, 2.0, size=(n, 2)) * 1000.0 if random_stiffness else np.ones((n, 2))
        J = np.zeros((3 * n, q))
        for j in range(q):
            closing = rng.uniform(0.5, 1.5, size=n)[:, None] * normals
            J[:, j] = (closing + 0.5 * rng.normal(size=(n, 3))).reshape(-1) * size
        Rq = None
        if not rigid and q:
            A = rng.normal(size=(q, q))
            Rq = (A @ A.T + q * np.eye(q)) * 2.0
        scale = rng.uniform(0.5, 2.0, size=6) if wrench_scale else None
        g = RefGrasp(
            positions=positions,
            normals=normals,
            forces=forces,
            friction=mu,
            max_force=fmax,
            stiffness=stiffness,
            reference_point=positions.mean(axis=0) + rng.normal(scale=0.2 * size, size=3),
            hand_jacobian=J,
            joint_stiffness=Rq,
            wrench_scale=scale,
        )
        G, K, *_ = ref_state_quantities(g, None)
        sv = np.linalg.svd(G @ K @ G.T, compute_uv=False)
        if sv[-1] > 1e-6 * sv[0]:
            return g


def two_pinches(a=0.05, b=0.04, f=5.0, mu=0.8, fmax=20.0, mass=1.0, with_jacobian=True) -> RefGrasp:
    """Four contacts in the xy plane, (+-a, 0, 0) and (0, +-b, 0), squeezing inward with f [N].

    The object weighs ``mass`` kg along -z; each contact holds a quarter of the weight with an
    upward (+z) tangential force. Joint: one closing DOF that moves every finger point inward
    along its normal at 1 m/rad (J_i = n_i).
    """
    positions = np.array([[a, 0, 0], [-a, 0, 0], [0, b, 0], [0, -b, 0]], dtype=float)
    normals = -positions / np.linalg.norm(positions, axis=1, keepdims=True)
    lift = mass * GRAVITY / 4.0
    forces = f * normals + lift * np.array([0.0, 0.0, 1.0])
    J = normals.reshape(-1, 1) if with_jacobian else np.zeros((12, 0))
    return RefGrasp(
        positions=positions,
        normals=normals,
        forces=forces,
        friction=np.full(4, mu),
        max_force=np.full(4, fmax),
        stiffness=np.ones((4, 2)),
        reference_point=np.zeros(3),
        hand_jacobian=J,
    )


def two_finger_pinch(a=0.05, f=5.0, mu=0.8, fmax=20.0) -> RefGrasp:
    """Two opposing contacts at (+-a, 0, 0) squeezing along x: rank G = 5, not immobilised."""
    positions = np.array([[a, 0, 0], [-a, 0, 0]], dtype=float)
    normals = np.array([[-1.0, 0, 0], [1.0, 0, 0]])
    return RefGrasp(
        positions=positions,
        normals=normals,
        forces=f * normals,
        friction=np.full(2, mu),
        max_force=np.full(2, fmax),
        stiffness=np.ones((2, 2)),
        reference_point=np.zeros(3),
        hand_jacobian=normals.reshape(-1, 1),
    )


def rotation(axis, angle) -> np.ndarray:
    """Rodrigues rotation matrix."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    Kx = skew(axis)
    return np.eye(3) + np.sin(angle) * Kx + (1 - np.cos(angle)) * Kx @ Kx


# ---------------------------------------------------------------------------- hand derivation
def pinch_closed_form(a, b, f, mu, fmax, mass):
    """The two-pinch grasp (tests/grasps.py::two_pinches) by hand.

    Geometry: contacts (+-a,0,0), (0,+-b,0), normals toward the origin (= o), hand forces
    f n_i + L e_z with L = m g / 4 (each contact lifts a quarter of the weight). K = I.
    * sigma_max(G^+) = 1/sqrt(min(4, 2a^2, 2b^2)) = 1/(sqrt(2) b) (see test_maps).
    * Every contact: p = (|p_t| = L, p_z = f), so d_c = f, d_f = (mu f - L)/sqrt(1+mu^2) < d_c,
      CR = d_f / sigma_max.
    * J_i = n_i (closing along the normals) => K J = [e_z; e_z; e_z; e_z] in contact frames,
      already internal (sum n_i = 0, c_i x n_i = 0): E = (1/2)[e_z;...], m = 1.
      -G^+ w with w = (0,0,-mg,0,0,0) gives L e_z at each contact (no normal part), so
      t(y) has normal force u = y/2 and tangential L everywhere:
      d_c = u, d_f = (mu u - L)/s, d_max = fmax - sqrt(u^2 + L^2), s = sqrt(1+mu^2).
      max_u min(...) is where the increasing d_f meets the decreasing d_max (d_c > d_f):
      (alpha^2 - 1) u^2 - 2 gamma alpha u + gamma^2 - L^2 = 0, alpha = mu/s, gamma = fmax + L/s.
    """
    L = mass * GRAVITY / 4.0
    s = np.sqrt(1.0 + mu**2)
    sigma = 1.0 / np.sqrt(min(4.0, 2 * a**2, 2 * b**2))
    d_f = (mu * f - L) / s
    cr = min(f, d_f) / sigma
    alpha, gamma = mu / s, fmax + L / s
    A, B, C = alpha**2 - 1.0, -2.0 * gamma * alpha, gamma**2 - L**2
    roots = [(-B + sgn * np.sqrt(B * B - 4 * A * C)) / (2 * A) for sgn in (1.0, -1.0)]
    u = [r for r in roots if r > 0 and fmax - np.hypot(r, L) >= 0][0]
    d_star = (mu * u - L) / s
    assert np.isclose(d_star, fmax - np.hypot(u, L), rtol=1e-12)  # on the crossing
    return dict(sigma=sigma, cr=cr, d_cr=d_f, pcr=d_star / sigma, d_pcr=d_star, u=u, lift=L)


# ---------------------------------------------------------------------------- the paper
PAPER_POSITIONS_CM = np.array(
    [
        [-5.2, 7.2, 0.0],
        [-5.2, 8.9, 0.0],
        [5.2, 7.2, 1.6],
        [5.2, 8.9, 1.6],
        [5.2, 7.2, -1.6],
        [5.2, 8.9, -1.6],
    ]
)
PAPER_NORMALS = np.array(
    [
        [0.82, 0.57, 0.0],
        [0.99, -0.08, 0.0],
        [-0.82, 0.57, 0.0],
        [-0.99, -0.09, 0.0],
        [-0.82, 0.57, 0.0],
        [-0.99, -0.09, 0.0],
    ]
)
PAPER_D = np.array([[0.1, 0.002], [0.47, 0.2], [2, 0.1], [2.8, 1.5], [2, 0.12], [2.8, 1.5]])
PAPER_MU = 0.78
PAPER_FMAX = 20.0


def paper_grasp_from_table() -> RefGrasp:
    """The paper's grasp rebuilt from measures.md's table (section 4), independently of the JSON.

    Forces: in-plane, normal component d_c, tangential magnitude mu d_c - sqrt(1 + mu^2) d_f, sign
    along z x n of (+, -, +, -, +, -). Pivot model: thumb pivot (-5, 0) cm turning about -z, the
    fingers' pivots (+5, 0, z_i) cm turning about +z (one motor).
    """
    c = PAPER_POSITIONS_CM / 100.0
    nrm = PAPER_NORMALS / np.linalg.norm(PAPER_NORMALS, axis=1, keepdims=True)
    z = np.array([0.0, 0.0, 1.0])
    forces = np.empty((6, 3))
    for i in range(6):
        dc, df = PAPER_D[i]
        tang = PAPER_MU * dc - np.sqrt(1 + PAPER_MU**2) * df
        sign = 1.0 if i % 2 == 0 else -1.0
        forces[i] = dc * nrm[i] + sign * tang * np.cross(z, nrm[i])
    J = np.zeros((18, 1))
    for i in range(6):
        if i < 2:
            pivot, omega = np.array([-0.05, 0.0, 0.0]), -z
        else:
            pivot, omega = np.array([0.05, 0.0, c[i, 2]]), z
        J[3 * i : 3 * i + 3, 0] = np.cross(omega, c[i] - pivot)
    return RefGrasp(
        positions=c,
        normals=nrm,
        forces=forces,
        friction=np.full(6, PAPER_MU),
        max_force=np.full(6, PAPER_FMAX),
        stiffness=np.ones((6, 2)),
        reference_point=c.mean(axis=0),
        hand_jacobian=J,
    )
