"""Maps (frames, G, J, K, G_K^R, sigma_max, E) and constraint distances, against hand derivations
and an independent numpy reference (tests/grasps.py)."""

from __future__ import annotations

import numpy as np
import pytest
from grasps import (
    paper_grasp_from_table,
    random_grasp,
    ref_composite,
    ref_contact_jacobian,
    ref_frames,
    ref_gkr,
    ref_grasp_matrix,
    ref_internal_basis,
    ref_ks_diag,
    two_finger_pinch,
    two_pinches,
)

import robustness as rb

ORTHO_ATOL = 1e-12
"""Orthonormality / equality tolerance on unit-less matrices [-]."""

MAP_RTOL = 1e-10
"""Relative tolerance between engine maps and the reference formulas [-]."""

FORCE_ATOL = 1e-12
"""Absolute tolerance on distances computed from forces of a few newtons [N]."""

ROUNDING_ATOL = 1e-14
"""A few floating-point operations on O(1) numbers [same unit as the compared values]."""

EXACT_ATOL = 1e-15
"""One product of O(1) numbers, or an exact zero, up to rounding [same unit as the values]."""

SAME_FORMULA_RTOL = 1e-12
"""The same quantity by the same formula in another form (an SVD, a closed form) [-]."""

SOLVE_RTOL = 1e-9
"""Agreement of two routes through a linear solve or inverse (e.g. eq. 5 vs its series form) [-]."""

SOLVE_ATOL = 1e-8
"""Absolute floor for solve-based comparisons, relative to the compared matrix's largest entry [-]."""

SPAN_ATOL = 1e-10
"""Orthonormality and null-space residuals of computed bases [-]."""

COMPOSITE_ATOL = 1e-7
"""Composite stiffness K against the reference formula, absolute [N/m]."""

GKG_ATOL = 1e-12
"""G K G^T of a hand-derived grasp against its closed form [N/m, N·m, N·m/rad by block]."""

DETACHED_ATOL = 1e-9
"""Rows of K of a detached contact (exactly zero up to rounding) [N/m]."""


def random_normals(seed: int, n: int = 12) -> np.ndarray:
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v = np.vstack([v, np.eye(3), -np.eye(3), [[1e-9, 0.0, 1.0]]])
    return v / np.linalg.norm(v, axis=1, keepdims=True)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_contact_frames_orthonormal_z_normal(seed):
    """contact_frames gives orthonormal R_i whose third column is the normal (axis normals too)."""
    nrm = random_normals(seed)
    F = rb.contact_frames(nrm)
    assert F.shape == (len(nrm), 3, 3)
    for R, nz in zip(F, nrm, strict=True):
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=ORTHO_ATOL)
        np.testing.assert_allclose(R[:, 2], nz, atol=ORTHO_ATOL)


def test_grasp_matrix_formula():
    """grasp_matrix equals [R_i ; [c_i - o]x R_i] built here, for any given frames."""
    g = random_grasp(3, 5)
    F = ref_frames(g.normals, angles=np.linspace(0, 3, 5))
    G = rb.grasp_matrix(g.positions, F, g.reference_point)
    assert G.shape == (6, 15)
    np.testing.assert_allclose(G, ref_grasp_matrix(g.positions, F, g.reference_point), atol=ROUNDING_ATOL)


def test_grasp_matrix_is_net_wrench():
    """G t is the net force and moment about o of the world forces (physical law)."""
    g = random_grasp(4, 6)
    F = rb.contact_frames(g.normals)
    t = np.concatenate([F[i].T @ g.forces[i] for i in range(6)])
    net_f = g.forces.sum(axis=0)
    net_m = np.zeros(3)
    for c, f in zip(g.positions, g.forces, strict=True):
        r = c - g.reference_point
        net_m += [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]]
    G = rb.grasp_matrix(g.positions, F, g.reference_point)
    np.testing.assert_allclose(G @ t, np.concatenate([net_f, net_m]), atol=FORCE_ATOL)


def test_contact_jacobian_blocks():
    """contact_jacobian block i is R_i^T J_i."""
    g = random_grasp(5, 4, q=3)
    F = rb.contact_frames(g.normals)
    Jc = rb.contact_jacobian(g.hand_jacobian, F)
    assert Jc.shape == (12, 3)
    np.testing.assert_allclose(Jc, ref_contact_jacobian(g.hand_jacobian, F), atol=EXACT_ATOL)


def test_contact_stiffness_states():
    """contact_stiffness: stick (kt,kt,kn), slip (0,0,kn), detach 0; default all stick."""
    k = np.array([[10.0, 20.0], [30.0, 40.0], [50.0, 60.0]])
    np.testing.assert_array_equal(rb.contact_stiffness(k), [10, 10, 20, 30, 30, 40, 50, 50, 60])
    np.testing.assert_array_equal(rb.contact_stiffness(k, ("slip", "detach", "stick")), [0, 0, 20, 0, 0, 0, 50, 50, 60])


def test_composite_stiffness_rigid_is_ks():
    """composite_stiffness with joint_stiffness None (rigid joints) is K_s."""
    ks = np.array([1.0, 1.0, 2.0, 3.0, 3.0, 4.0])
    J = np.arange(12.0).reshape(6, 2)
    np.testing.assert_allclose(rb.composite_stiffness(ks, J, None), np.diag(ks), atol=0)


def test_composite_stiffness_series_springs():
    """Finite R_q: K equals (K_s^-1 + J R_q^-1 J^T)^-1, springs in series (eq. 5, second form)."""
    g = random_grasp(6, 4, q=2, rigid=False)
    F = rb.contact_frames(g.normals)
    Jc = ref_contact_jacobian(g.hand_jacobian, F)
    ks = ref_ks_diag(g.stiffness)
    K = rb.composite_stiffness(ks, Jc, g.joint_stiffness)
    series = np.linalg.inv(np.diag(1 / ks) + Jc @ np.linalg.solve(g.joint_stiffness, Jc.T))
    np.testing.assert_allclose(K, series, rtol=SOLVE_RTOL, atol=SOLVE_RTOL * np.abs(series).max())
    np.testing.assert_allclose(K, K.T, atol=SOLVE_RTOL * np.abs(K).max())


def test_composite_stiffness_singular_ks():
    """With slipping/detached contacts (singular K_s) K follows the first form of eq. 5."""
    g = random_grasp(7, 4, q=2, rigid=False)
    F = rb.contact_frames(g.normals)
    Jc = ref_contact_jacobian(g.hand_jacobian, F)
    ks = ref_ks_diag(g.stiffness, ("slip", "stick", "detach", "stick"))
    K = rb.composite_stiffness(ks, Jc, g.joint_stiffness)
    np.testing.assert_allclose(K, ref_composite(ks, Jc, g.joint_stiffness), rtol=SOLVE_RTOL, atol=COMPOSITE_ATOL)
    # a detached contact carries no stiffness at all
    np.testing.assert_allclose(K[6:9, :], 0.0, atol=DETACHED_ATOL)


def test_composite_stiffness_stiff_servo_limit():
    """As R_q grows, K tends to K_s (rigid joints are the limit R_q -> inf)."""
    g = random_grasp(8, 4, q=1, rigid=False)
    Jc = ref_contact_jacobian(g.hand_jacobian, rb.contact_frames(g.normals))
    ks = ref_ks_diag(g.stiffness)
    gaps = [np.abs(rb.composite_stiffness(ks, Jc, np.array([[r]])) - np.diag(ks)).max() for r in (1e0, 1e3, 1e6)]
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 1e-3 * ks.max()


def test_two_finger_pinch_not_immobilising():
    """Two opposing hard fingers: rank G = 5 (free spin about their line), not immobilising."""
    g = two_finger_pinch()
    F = rb.contact_frames(g.normals)
    G = rb.grasp_matrix(g.positions, F, g.reference_point)
    assert np.linalg.matrix_rank(G) == 5
    # the spin about x, u = (0, 0, 0, 1, 0, 0), is not resisted: G^T u = 0
    np.testing.assert_allclose(G.T @ np.array([0, 0, 0, 1.0, 0, 0]), 0.0, atol=EXACT_ATOL)
    assert rb.is_immobilising(G, np.eye(6)) is False


def test_collinear_three_contacts_not_immobilising():
    """Three collinear contacts leave the spin about their line free."""
    pos = np.array([[0.0, 0, 0], [0.05, 0, 0], [-0.05, 0, 0]])
    nrm = np.array([[0, 1.0, 0], [0, -1.0, 0], [0, 0, 1.0]])
    F = rb.contact_frames(nrm)
    G = rb.grasp_matrix(pos, F, np.zeros(3))
    assert not rb.is_immobilising(G, np.eye(9))


def test_two_pinches_hand_derivation():
    """Four contacts (+-a,0,0), (0,+-b,0), K = kI: G K G^T = k diag(4,4,4, 2b^2, 2a^2, 2a^2+2b^2).

    By hand: G_i G_i^T = [[I, C_i^T], [C_i, C_i C_i^T]] with C_i = [c_i]x (R_i R_i^T = I);
    sum C_i = 0 (o = centroid); C C^T = |c|^2 I - c c^T. Hence G_K^R = G^+ and
    sigma_max = 1 / sqrt(min(4, 2a^2, 2b^2)) = 1 / (sqrt(2) b) for b < a < sqrt(2).
    """
    a, b, k = 0.05, 0.04, 250.0
    g = two_pinches(a=a, b=b)
    F = rb.contact_frames(g.normals)
    G = rb.grasp_matrix(g.positions, F, g.reference_point)
    K = k * np.eye(12)
    expected = k * np.diag([4, 4, 4, 2 * b**2, 2 * a**2, 2 * a**2 + 2 * b**2])
    np.testing.assert_allclose(G @ K @ G.T, expected, atol=GKG_ATOL)
    assert rb.is_immobilising(G, K)
    GKR = rb.weighted_right_inverse(G, K)
    np.testing.assert_allclose(GKR, np.linalg.pinv(G), atol=SPAN_ATOL)
    assert np.isclose(rb.sigma_max(GKR), 1.0 / (np.sqrt(2.0) * b), rtol=MAP_RTOL)
    # scaled: s = (1,1,1, s_m,s_m,s_m) multiplies the moment columns by s_m
    s_m = 0.01
    scale = np.array([1, 1, 1, s_m, s_m, s_m])
    expected = max(1 / 2.0, s_m / (np.sqrt(2.0) * b))  # singular values 1/2 (forces), s_m/sqrt(.)
    assert np.isclose(rb.sigma_max(GKR, scale), expected, rtol=MAP_RTOL)


@pytest.mark.parametrize("seed", [10, 11, 12])
def test_weighted_right_inverse(seed):
    """G_K^R matches K G^T (G K G^T)^-1 and is a right inverse: G G_K^R = I."""
    g = random_grasp(seed, 5, q=2, rigid=False)
    F = rb.contact_frames(g.normals)
    G = ref_grasp_matrix(g.positions, F, g.reference_point)
    Jc = ref_contact_jacobian(g.hand_jacobian, F)
    K = ref_composite(ref_ks_diag(g.stiffness), Jc, g.joint_stiffness)
    GKR = rb.weighted_right_inverse(G, K)
    assert GKR.shape == (15, 6)
    ref = ref_gkr(G, K)
    np.testing.assert_allclose(GKR, ref, rtol=SOLVE_ATOL, atol=SOLVE_ATOL * np.abs(ref).max())
    np.testing.assert_allclose(G @ GKR, np.eye(6), atol=SOLVE_ATOL)


def test_sigma_max_scaled():
    """sigma_max(GKR, s) is the largest singular value of GKR diag(s)."""
    rng = np.random.default_rng(0)
    A = rng.normal(size=(12, 6))
    s = rng.uniform(0.1, 3.0, size=6)
    assert np.isclose(rb.sigma_max(A, s), np.linalg.svd(A @ np.diag(s))[1][0], rtol=SAME_FORMULA_RTOL)
    assert np.isclose(rb.sigma_max(A), np.linalg.norm(A, 2), rtol=SAME_FORMULA_RTOL)


@pytest.mark.parametrize(("seed", "q"), [(20, 1), (21, 2), (22, 3)])
def test_internal_force_basis(seed, q):
    """E is orthonormal, internal (G E = 0) and spans im((I - G_K^R G) K J) (same projector)."""
    g = random_grasp(seed, 5, q=q, rigid=False)
    F = rb.contact_frames(g.normals)
    G = ref_grasp_matrix(g.positions, F, g.reference_point)
    Jc = ref_contact_jacobian(g.hand_jacobian, F)
    K = ref_composite(ref_ks_diag(g.stiffness), Jc, g.joint_stiffness)
    GKR = ref_gkr(G, K)
    E = rb.internal_force_basis(G, K, Jc, GKR)
    Eref = ref_internal_basis(G, K, Jc, GKR)
    assert E.shape == Eref.shape == (15, q)
    np.testing.assert_allclose(E.T @ E, np.eye(q), atol=SPAN_ATOL)
    np.testing.assert_allclose(G @ E, 0.0, atol=SPAN_ATOL)
    np.testing.assert_allclose(E @ E.T, Eref @ Eref.T, atol=SOLVE_ATOL)


def test_internal_force_basis_empty_without_joints():
    """No controllable joints (q = 0): m = 0."""
    g = two_pinches(with_jacobian=False)
    F = rb.contact_frames(g.normals)
    G = ref_grasp_matrix(g.positions, F, g.reference_point)
    K = np.eye(12)
    E = rb.internal_force_basis(G, K, np.zeros((12, 0)), ref_gkr(G, K))
    assert E.shape == (12, 0)


def test_internal_force_basis_two_pinches_squeeze():
    """Two pinches closing along the normals: F_a is the uniform squeeze, E = +-(1/2)[e_z; ...]."""
    g = two_pinches()
    F = rb.contact_frames(g.normals)
    G = ref_grasp_matrix(g.positions, F, g.reference_point)
    Jc = rb.contact_jacobian(g.hand_jacobian, F)
    K = np.eye(12)
    E = rb.internal_force_basis(G, K, Jc, ref_gkr(G, K))
    squeeze = np.tile([0.0, 0.0, 0.5], 4)
    assert E.shape == (12, 1)
    assert np.isclose(abs(E[:, 0] @ squeeze), 1.0, atol=ORTHO_ATOL)


def test_internal_force_basis_tiny_stiffness_scale():
    """The rank decision of E is scale-free: all stiffnesses 1e-6 N/m still give m = 1."""
    g = two_pinches()
    F = rb.contact_frames(g.normals)
    G = ref_grasp_matrix(g.positions, F, g.reference_point)
    Jc = rb.contact_jacobian(g.hand_jacobian, F) * 1e-3
    K = 1e-6 * np.eye(12)
    E = rb.internal_force_basis(G, K, Jc, ref_gkr(G, K))
    assert E.shape == (12, 1)


def test_paper_grasp_kernel_dimension():
    """The paper's grasp: rank G = 6 and dim ker G = 18 - 6 = 12 (paper, section 4)."""
    g = paper_grasp_from_table()
    G = rb.grasp_matrix(g.positions, rb.contact_frames(g.normals), g.reference_point)
    assert G.shape == (6, 18)
    sv = np.linalg.svd(G, compute_uv=False)
    assert sv[-1] > 1e-3 * sv[0]
    assert G.shape[1] - np.linalg.matrix_rank(G) == 12


# ----------------------------------------------------------------------------- tangent axes
@pytest.mark.parametrize("seed", [30, 31])
def test_maps_invariant_to_tangent_axes(seed):
    """Turning each contact's tangents about its normal leaves sigma_max, the world-frame
    force distribution G_K^R and the internal-force subspace unchanged (measures.md)."""
    g = random_grasp(seed, 5, q=2, rigid=False)
    rng = np.random.default_rng(seed)
    out = []
    for angles in (np.zeros(5), rng.uniform(0, 2 * np.pi, 5)):
        F = ref_frames(g.normals, angles)
        G = rb.grasp_matrix(g.positions, F, g.reference_point)
        Jc = rb.contact_jacobian(g.hand_jacobian, F)
        ks = rb.contact_stiffness(g.stiffness)
        K = rb.composite_stiffness(ks, Jc, g.joint_stiffness)
        GKR = rb.weighted_right_inverse(G, K)
        E = rb.internal_force_basis(G, K, Jc, GKR)
        Rblk = np.zeros((15, 15))
        for i in range(5):
            Rblk[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] = F[i]
        out.append((rb.sigma_max(GKR), Rblk @ GKR, Rblk @ E @ E.T @ Rblk.T))
    (s0, W0, P0), (s1, W1, P1) = out
    assert np.isclose(s0, s1, rtol=MAP_RTOL)
    np.testing.assert_allclose(W0, W1, atol=SOLVE_ATOL * np.abs(W0).max())
    np.testing.assert_allclose(P0, P1, atol=SOLVE_ATOL)


def test_elliptic_distances_invariant_to_tangent_axes():
    """Elliptic d_c, d_f, d_max of the same world force do not depend on the tangent axes."""
    g = random_grasp(32, 6)
    d = []
    for angles in (np.zeros(6), np.linspace(0.3, 5.0, 6)):
        F = ref_frames(g.normals, angles)
        p = np.array([F[i].T @ g.forces[i] for i in range(6)])
        d.append(rb.constraint_distances(p, g.friction, g.max_force))
    np.testing.assert_allclose(d[0], d[1], atol=FORCE_ATOL)


# ----------------------------------------------------------------------------- distances
def test_constraint_distances_hand_values():
    """d_c = p_z, d_f = (mu p_z - |p_t|)/sqrt(1+mu^2), d_max = f_max - |p| on 3-4-12 forces."""
    p = np.array([[3.0, 4.0, 12.0], [0.0, 0.0, 2.0], [3.0, 0.0, -1.0]])
    mu = np.array([0.75, 0.5, 1.0])
    fmax = np.array([20.0, 1.0, 5.0])
    d = rb.constraint_distances(p, mu, fmax)
    expected = np.array(
        [
            [12.0, (9.0 - 5.0) / 1.25, 20.0 - 13.0],  # sqrt(1 + 0.75^2) = 1.25, |p| = 13
            [2.0, 1.0 / np.sqrt(1.25), 1.0 - 2.0],  # outside the force limit: negative
            [-1.0, (-1.0 - 3.0) / np.sqrt(2.0), 5.0 - np.sqrt(10.0)],  # pulling: negative d_c
        ]
    )
    np.testing.assert_allclose(d, expected, atol=FORCE_ATOL)


def test_constraint_distances_not_applicable_is_nan():
    """slip: no d_f; detach: nothing; max_force None: no d_max (NaN)."""
    p = np.array([[0.1, 0.2, 3.0], [0.0, 0.0, 2.0], [0.3, 0.0, 1.0]])
    mu = np.full(3, 0.5)
    d = rb.constraint_distances(p, mu, np.full(3, 10.0), states=("stick", "slip", "detach"))
    assert np.all(np.isfinite(d[0]))
    assert np.isfinite(d[1, 0]) and np.isnan(d[1, 1]) and np.isclose(d[1, 2], 8.0)
    assert np.all(np.isnan(d[2]))
    d2 = rb.constraint_distances(p, mu, None)
    assert np.all(np.isnan(d2[:, 2]))
    s = np.sqrt(1.25)  # sqrt(1 + mu^2)
    expected = [[3.0, (1.5 - np.hypot(0.1, 0.2)) / s], [2.0, 1.0 / s], [1.0, (0.5 - 0.3) / s]]
    np.testing.assert_allclose(d2[:, :2], expected, atol=FORCE_ATOL)


@pytest.mark.parametrize("sides", [3, 4, 6, 16])
def test_pyramidal_distance_on_axis(sides):
    """A force along the normal is mu cos(pi/k) p_z / sqrt(1 + mu^2 cos^2(pi/k)) from the
    inscribed k-sided pyramid (apothem mu cos(pi/k)), whatever the pyramid's orientation."""
    mu, pz = 0.6, 2.5
    d = rb.constraint_distances(
        np.array([[0.0, 0.0, pz]]),
        np.array([mu]),
        None,
        friction_model="pyramidal",
        pyramid_sides=sides,
    )
    c = mu * np.cos(np.pi / sides)
    assert np.isclose(d[0, 1], c * pz / np.sqrt(1 + c**2), rtol=SAME_FORMULA_RTOL)
    assert np.isclose(d[0, 0], pz)


def cone_samples(seed: int, n: int, fill: float = 1.0):
    """Forces strictly inside the elliptic cone: (p (n,3), mu (n,), pz (n,), r = |p_t| (n,))."""
    rng = np.random.default_rng(seed)
    mu = rng.uniform(0.2, 1.2, n)
    pz = rng.uniform(0.5, 3.0, n)
    r = rng.uniform(0, fill, n) * mu * pz
    th = rng.uniform(0, 2 * np.pi, n)
    return np.column_stack([r * np.cos(th), r * np.sin(th), pz]), mu, pz, r


def inner_cone_distance(mu, pz, r, sides):
    """Distance to the cone inscribed in the k-pyramid (coefficient mu cos(pi/k)): a lower bound."""
    c = mu * np.cos(np.pi / sides)
    return (c * pz - r) / np.sqrt(1 + c**2)


@pytest.mark.parametrize("sides", [3, 4, 8, 64])
def test_pyramid_between_inner_and_outer_cone(sides):
    """Inscribed pyramid: d_f(pyramidal) <= d_f(elliptic), and >= the distance to the cone
    inscribed in the pyramid (coefficient mu cos(pi/k)) wherever that is positive."""
    p, mu, pz, r = cone_samples(sides, 300)
    de = rb.constraint_distances(p, mu, None)[:, 1]
    dp = rb.constraint_distances(p, mu, None, friction_model="pyramidal", pyramid_sides=sides)[:, 1]
    assert np.all(dp <= de + FORCE_ATOL)
    inner = inner_cone_distance(mu, pz, r, sides)
    ok = inner > 0
    assert np.all(dp[ok] >= inner[ok] - FORCE_ATOL)


def test_pyramidal_converges_to_elliptic():
    """d_f(pyramidal, k sides) -> d_f(elliptic) as k grows (4, 16, 64, 256 sides)."""
    p, mu, pz, r = cone_samples(7, 100, fill=0.9)
    de = rb.constraint_distances(p, mu, None)[:, 1]
    gaps = []
    for k in (4, 16, 64, 256):
        dp = rb.constraint_distances(p, mu, None, friction_model="pyramidal", pyramid_sides=k)[:, 1]
        gap = np.max(de - dp)
        assert gap <= np.max(de - inner_cone_distance(mu, pz, r, k)) + FORCE_ATOL
        gaps.append(gap)
    assert gaps == sorted(gaps, reverse=True)
    assert gaps[-1] < 1e-3


@pytest.mark.parametrize(("seed", "rigid"), [(40, False), (41, True)])
def test_force_distribution_is_spring_equilibrium(seed, rigid):
    """Physical law behind eq. 5: solving the spring network directly -- contact springs
    dt = K_s (J dq - G^T du), object balance G dt = -dw, joint servo J^T dt + R_q dq = 0
    (rigid joints: dq = 0) -- gives dt = -G_K^R dw with the engine's G_K^R."""
    g = random_grasp(seed, 5, q=2, rigid=rigid)
    F = rb.contact_frames(g.normals)
    G = rb.grasp_matrix(g.positions, F, g.reference_point)
    Jc = rb.contact_jacobian(g.hand_jacobian, F)
    ks = rb.contact_stiffness(g.stiffness)
    GKR = rb.weighted_right_inverse(G, rb.composite_stiffness(ks, Jc, g.joint_stiffness))
    dw = np.random.default_rng(seed).normal(size=6)
    n3, q = 15, 2
    Ks = np.diag(ks)
    # unknowns x = (dt, dq, du): 3n + q + 6 equations
    A = np.zeros((n3 + q + 6, n3 + q + 6))
    rhs = np.zeros(n3 + q + 6)
    A[:n3, :n3] = np.eye(n3)
    A[:n3, n3 : n3 + q] = -Ks @ Jc
    A[:n3, n3 + q :] = Ks @ G.T
    if rigid:
        A[n3 : n3 + q, n3 : n3 + q] = np.eye(q)  # dq = 0
    else:
        A[n3 : n3 + q, :n3] = Jc.T
        A[n3 : n3 + q, n3 : n3 + q] = g.joint_stiffness
    A[n3 + q :, :n3] = G
    rhs[n3 + q :] = -dw
    dt = np.linalg.solve(A, rhs)[:n3]
    np.testing.assert_allclose(dt, -GKR @ dw, rtol=1e-7, atol=1e-9 * np.abs(dt).max())


@pytest.mark.parametrize(("seed", "q", "rigid"), [(50, 1, True), (51, 2, False), (52, 3, True)])
def test_internal_forces_eq7_equals_eq8(seed, q, rigid):
    """E spans F_a as eq. 7 defines it, ker G  intersected with  im(K J) + im(K G^T), computed
    here by a null space of [N, -S] (a route independent of eq. 8's projector)."""
    from scipy.linalg import null_space, orth

    g = random_grasp(seed, 5, q=q, rigid=rigid)
    F = rb.contact_frames(g.normals)
    G = rb.grasp_matrix(g.positions, F, g.reference_point)
    Jc = rb.contact_jacobian(g.hand_jacobian, F)
    K = rb.composite_stiffness(rb.contact_stiffness(g.stiffness), Jc, g.joint_stiffness)
    E = rb.internal_force_basis(G, K, Jc, rb.weighted_right_inverse(G, K))
    N = null_space(G)  # (15, 9)
    S = orth(np.hstack([K @ Jc, K @ G.T]))
    ab = null_space(np.hstack([N, -S]))
    Fa = orth(N @ ab[: N.shape[1]])
    assert Fa.shape[1] == E.shape[1] == q
    np.testing.assert_allclose(E @ E.T, Fa @ Fa.T, atol=1e-8)
