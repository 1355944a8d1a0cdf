"""CR and PCR: hand-derived pinch, the paper's grasp, brute force, invariances, Proposition 1."""

from __future__ import annotations

import json

import numpy as np
import pytest
from grasps import (
    RefGrasp,
    paper_grasp_from_table,
    pinch_closed_form,
    random_grasp,
    ref_cr,
    ref_distances,
    ref_dmin,
    ref_frames,
    ref_gkr,
    ref_grasp_matrix,
    ref_pcr,
    ref_sigma,
    ref_state_quantities,
    ref_wrench,
    rotation,
    two_finger_pinch,
    two_pinches,
    unit_normals,
    world_forces,
)
from hypothesis import given, settings
from hypothesis import strategies as st

import robustness as rb

HAND_RTOL = 1e-9
"""Relative tolerance between the engine and a closed-form value [-]."""

BRUTE_RTOL = 1e-9
"""Relative tolerance between the engine's PCR and the 1-D grid + Brent + golden-section
brute force [-]."""

BRUTE_ATOL = 1e-10
"""Absolute floor for the brute-force comparison [same unit as the measure]."""

SOLVER_RTOL = 1e-8
"""Relative agreement required between two solver paths of the engine [-]."""

FORCE_ATOL = 1e-7
"""Absolute tolerance on optimised contact forces [N]."""

INVARIANCE_RTOL = 1e-7
"""Relative tolerance of a measure under a transformation that must leave it unchanged [-]."""

PAPER_SIGMA_ATOL = 0.01
"""The paper's grasp: sigma_max reproduced to 0.01 (measures.md: 26.19) [1/m-ish, mixed]."""

PAPER_CR_ATOL = 0.005e-5
"""The paper's grasp: CR reproduced to the reconstruction's 3 digits (7.64e-5) [-]."""

PAPER_PCR_ATOL = 0.0005
"""The pivot model's PCR, 0.019 in measures.md (two digits) [-]."""

PAPER_PGR_ATOL = 0.0005
"""The pivot model's PGR, 0.150 in measures.md (three digits) [-]."""

# The paper's printed numbers (section 4) and measures.md's reconstruction: independent references.
PAPER_SIGMA, RECON_SIGMA = 26.2, 26.19
PAPER_CR, RECON_CR = 0.000076, 7.64e-5
PAPER_PCR, RECON_PCR = 0.002, 0.019
PAPER_PGR, RECON_PGR = 0.1594, 0.150


def snap_of(g: RefGrasp, **extra) -> rb.GraspSnapshot:
    return rb.GraspSnapshot(**g.kwargs(), **extra)


def rel_close(a: float, b: float, rtol: float, atol: float = 0.0) -> bool:
    return abs(a - b) <= atol + rtol * max(abs(a), abs(b))


def balance_residual(g: RefGrasp, forces_world: np.ndarray) -> np.ndarray:
    """w + G t for world forces: zero iff they balance the snapshot's wrench (w = -G t)."""
    w = ref_wrench(g)
    f = forces_world.sum(axis=0)
    pairs = zip(g.positions, forces_world, strict=True)
    m = sum(np.cross(c - g.reference_point, fi) for c, fi in pairs)
    return w + np.concatenate([f, m])


# =============================================================================== hand derivation
PINCH = dict(a=0.05, b=0.04, f=5.0, mu=0.8, fmax=20.0, mass=1.0)


def test_pinch_cr_closed_form():
    """Two pinches: CR = (mu f - mg/4)/sqrt(1+mu^2) * sqrt(2) b, binding friction, by hand."""
    h = pinch_closed_form(**PINCH)
    res = rb.contact_robustness(snap_of(two_pinches(**PINCH)))
    assert res.immobilised and res.reason is None
    assert rel_close(res.sigma_max, h["sigma"], HAND_RTOL)
    assert rel_close(res.d_min, h["d_cr"], HAND_RTOL)
    assert rel_close(res.value, h["cr"], HAND_RTOL)
    assert res.binding.constraint == "friction"
    assert res.binding.contact in range(4)
    np.testing.assert_allclose(res.forces[:, 2], PINCH["f"], atol=FORCE_ATOL)
    np.testing.assert_allclose(np.hypot(res.forces[:, 0], res.forces[:, 1]), h["lift"], atol=1e-9)


def test_pinch_pcr_closed_form():
    """Two pinches: PCR from the d_f = d_max crossing (closed form), squeeze u* at every contact."""
    h = pinch_closed_form(**PINCH)
    g = two_pinches(**PINCH)
    res = rb.potential_contact_robustness(snap_of(g))
    assert res.immobilised
    assert res.internal_dim == 1
    assert rel_close(res.sigma_max, h["sigma"], HAND_RTOL)
    assert rel_close(res.value, h["pcr"], HAND_RTOL)
    assert rel_close(res.d_min, h["d_pcr"], HAND_RTOL)
    expected_world = h["u"] * unit_normals(g) + h["lift"] * np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(res.forces_star_world, expected_world, atol=1e-6)
    assert abs(abs(float(res.y_star[0])) - 2.0 * h["u"]) < 1e-6  # E = (1/2)[e_z; ...]
    assert res.binding.constraint in ("friction", "max_force")


def test_pinch_pcr_without_squeeze_dof():
    """Two pinches with q = 0: m = 0, PCR = d_min(-G^+ w)/sigma = d_f(u = 0) < 0 (forces purely
    tangential cannot be held): by hand (0 - L)/sqrt(1+mu^2) vs d_c = 0 -> d_min = -L/s."""
    g = two_pinches(**PINCH, with_jacobian=False)
    h = pinch_closed_form(**PINCH)
    res = rb.potential_contact_robustness(snap_of(g))
    assert res.internal_dim == 0
    expected = -h["lift"] / np.sqrt(1 + PINCH["mu"] ** 2) / h["sigma"]
    assert rel_close(res.value, expected, HAND_RTOL)


def test_pinch_zero_jacobian_has_no_internal_forces():
    """A joint that moves no contact point (J = 0) controls no internal force: m = 0 and PCR
    is the q = 0 closed form -L / sqrt(1 + mu^2) / sigma_max."""
    g = two_pinches(**PINCH)
    g.hand_jacobian = np.zeros((12, 1))
    h = pinch_closed_form(**PINCH)
    res = rb.potential_contact_robustness(snap_of(g))
    assert res.internal_dim == 0
    expected = -h["lift"] / np.sqrt(1 + PINCH["mu"] ** 2) / h["sigma"]
    assert rel_close(res.value, expected, HAND_RTOL)


def test_zero_forces_cr_is_zero():
    """No measured force at all: d_c = d_f = 0 at every contact, so CR = 0 exactly."""
    g = two_pinches(**PINCH)
    g.forces = np.zeros((4, 3))
    assert rb.contact_robustness(snap_of(g)).value == 0.0


def test_pcr_bigger_fmax_helps_pinch():
    """A higher force limit lets the squeeze grow: PCR(f_max) increases (closed form both)."""
    lo = rb.potential_contact_robustness(snap_of(two_pinches(**{**PINCH, "fmax": 10.0})))
    hi = rb.potential_contact_robustness(snap_of(two_pinches(**{**PINCH, "fmax": 40.0})))
    assert rel_close(lo.value, pinch_closed_form(**{**PINCH, "fmax": 10.0})["pcr"], HAND_RTOL)
    assert rel_close(hi.value, pinch_closed_form(**{**PINCH, "fmax": 40.0})["pcr"], HAND_RTOL)
    assert hi.value > lo.value


def test_two_finger_pinch_not_immobilised():
    """Two contacts only: every measure is None with a reason naming immobilisation/rank."""
    snap = snap_of(two_finger_pinch())
    for res in (
        rb.contact_robustness(snap),
        rb.potential_contact_robustness(snap),
        rb.potential_grasp_robustness(snap),
    ):
        assert res.value is None
        assert res.immobilised is False
        assert res.reason and any(w in res.reason.lower() for w in ("immobilis", "rank"))
        json.dumps(res.to_dict())
    a = rb.analyze(snap)
    assert a.cr.value is None and a.pcr.value is None and a.pgr.value is None
    json.dumps(a.to_dict())


def test_pcr_requires_max_force():
    """PCR without max_force raises MissingDataError; CR does not need it."""
    g = two_pinches()
    g.max_force = None
    snap = snap_of(g)
    assert rb.contact_robustness(snap).value is not None
    with pytest.raises(rb.MissingDataError):
        rb.potential_contact_robustness(snap)
    with pytest.raises(rb.MissingDataError):
        rb.potential_grasp_robustness(snap)


# =============================================================================== the paper
@pytest.fixture(scope="module")
def paper(paper_snapshot):
    snap = paper_snapshot
    return snap, rb.contact_robustness(snap), rb.potential_contact_robustness(snap)


def test_paper_sigma_and_cr(paper):
    """The paper's grasp: sigma_max = 26.19 (paper 26.2), CR = 7.64e-5 (paper 0.000076),
    binding = friction at contact 1 (the thumb's inner pad, d_f = 0.002)."""
    _, cr, _ = paper
    print(f"\nsigma_max: engine {cr.sigma_max:.4f}  reconstruction {RECON_SIGMA}  paper {PAPER_SIGMA}")
    print(f"CR:        engine {cr.value:.4e}  reconstruction {RECON_CR}  paper {PAPER_CR}")
    assert abs(cr.sigma_max - RECON_SIGMA) <= PAPER_SIGMA_ATOL
    assert abs(cr.sigma_max - PAPER_SIGMA) <= 0.05  # the paper printed 3 digits
    assert abs(cr.value - RECON_CR) <= PAPER_CR_ATOL
    assert abs(cr.d_min - 0.002) <= 1e-9  # d_1f of the paper's d(t)
    assert cr.binding.contact == 0 and cr.binding.constraint == "friction"
    # the paper's d(t), 6 (d_c, d_f) pairs
    np.testing.assert_allclose(
        cr.distances[:, :2],
        [[0.1, 0.002], [0.47, 0.2], [2, 0.1], [2.8, 1.5], [2, 0.12], [2.8, 1.5]],
        atol=1e-9,
    )


def test_paper_internal_forces_one_closing_dof(paper):
    """The paper's grasp: dim F_a = 1 (paper), spanned by the talon's closing motion: the
    internal force squeezes every pad (all normal components of one sign)."""
    snap, _, pcr = paper
    assert pcr.internal_dim == 1
    g = paper_grasp_from_table()
    F = rb.contact_frames(snap.normals)
    G = rb.grasp_matrix(snap.positions, F, snap.reference_point)
    Jc = rb.contact_jacobian(snap.hand_jacobian, F)
    K = np.eye(18)
    E = rb.internal_force_basis(G, K, Jc, rb.weighted_right_inverse(G, K))
    assert E.shape == (18, 1)
    # my own: (I - G^+ G) J in contact frames, to world
    Fr = ref_frames(g.normals)
    Gr = ref_grasp_matrix(g.positions, Fr, g.reference_point)
    Jr = np.concatenate([Fr[i].T @ g.hand_jacobian[3 * i : 3 * i + 3, 0] for i in range(6)])
    er = (np.eye(18) - np.linalg.pinv(Gr) @ Gr) @ Jr
    er_world = world_forces(Fr, er / np.linalg.norm(er)).reshape(-1)
    e_world = world_forces(F, E[:, 0]).reshape(-1)
    assert np.isclose(abs(e_world @ er_world), 1.0, atol=1e-10)
    normal_parts = E[:, 0].reshape(6, 3)[:, 2]
    assert np.all(normal_parts > 0) or np.all(normal_parts < 0)
    # PCR's optimum moves along it: t* - t0 is parallel to the closing internal force
    w = ref_wrench(g)
    t0_world = world_forces(Fr, -np.linalg.pinv(Gr) @ w).reshape(-1)
    delta = pcr.forces_star_world.reshape(-1) - t0_world
    assert np.linalg.norm(delta - (delta @ er_world) * er_world) <= 1e-7 * np.linalg.norm(delta)


def test_paper_pcr(paper):
    """Pivot model: PCR = 0.019 (reconstruction; the paper's averaged, noisy value is 0.002)."""
    _, _, pcr = paper
    ref = ref_pcr(paper_grasp_from_table())
    print(f"\nPCR: engine {pcr.value:.5f}  brute force {ref.value:.5f}  reconstruction {RECON_PCR}  paper {PAPER_PCR}")
    assert abs(pcr.value - RECON_PCR) <= PAPER_PCR_ATOL
    assert rel_close(pcr.value, ref.value, BRUTE_RTOL, BRUTE_ATOL)
    assert pcr.value > 100 * RECON_CR  # squeezing helps (paper: "beneficial effect")
    assert np.all(np.linalg.norm(pcr.forces_star_world, axis=1) <= 20.0 + 1e-9)


# =============================================================================== brute force
BRUTE_CASES = [
    (seed, n, shape, rigid)
    for seed, n, shape, rigid in [
        (100, 3, "sphere", True),
        (101, 4, "sphere", True),
        (102, 5, "box", True),
        (103, 6, "sphere", False),
        (104, 4, "box", False),
        (105, 6, "box", True),
        (106, 3, "box", False),
        (107, 5, "sphere", False),
    ]
]


@pytest.mark.parametrize(("seed", "n", "shape", "rigid"), BRUTE_CASES)
def test_cr_matches_reference(seed, n, shape, rigid):
    """CR = d_min(d_c, d_f at the measured forces)/sigma_max(G_K^R diag s), own numpy."""
    g = random_grasp(seed, n, shape=shape, rigid=rigid, wrench_scale=True)
    ref = ref_cr(g)
    res = rb.contact_robustness(snap_of(g))
    assert rel_close(res.sigma_max, ref.sigma, 1e-9)
    assert rel_close(res.d_min, ref.d_min, 1e-9, 1e-12)
    assert rel_close(res.value, ref.value, 1e-9, 1e-14)
    mine = ref_distances(ref.t, g.friction, None)
    np.testing.assert_allclose(res.distances[:, :2], mine[:, :2], atol=1e-9)


@pytest.mark.parametrize(("seed", "n", "shape", "rigid"), BRUTE_CASES)
def test_pcr_one_dof_matches_brute_force(seed, n, shape, rigid):
    """q = 1 (m = 1): PCR equals a 4001-point grid over y refined by bounded Brent, and the
    engine's t* balances the wrench and attains the value (own d formulas)."""
    g = random_grasp(seed, n, q=1, shape=shape, rigid=rigid, wrench_scale=(seed % 2 == 0))
    ref = ref_pcr(g)
    res = rb.potential_contact_robustness(snap_of(g))
    assert res.internal_dim == ref.m == 1
    assert rel_close(res.value, ref.value, BRUTE_RTOL, BRUTE_ATOL), (res.value, ref.value)
    np.testing.assert_allclose(balance_residual(g, res.forces_star_world), 0.0, atol=1e-8)
    Fr = ref_frames(g.normals)
    t_star = np.concatenate([Fr[i].T @ res.forces_star_world[i] for i in range(n)])
    attained = ref_dmin(t_star, g.friction, g.max_force) / ref.sigma
    assert rel_close(attained, res.value, BRUTE_RTOL, BRUTE_ATOL)
    # the binding constraint is where the minimum is attained
    col = {"unilateral": 0, "friction": 1, "max_force": 2}[res.binding.constraint]
    mine = ref_distances(t_star, g.friction, g.max_force)
    assert abs(mine[res.binding.contact, col] - res.d_min) <= 1e-7 * max(1.0, abs(res.d_min))


def test_pcr_explicit_wrench_matches_brute_force():
    """A given wrench (not -G t): PCR is computed for t(y) = -G_K^R w + E y (brute force)."""
    g = random_grasp(120, 5, q=1)
    g.wrench = ref_wrench(g) + np.array([0.5, -0.3, 0.8, 0.01, -0.02, 0.005])
    ref = ref_pcr(g)
    res = rb.potential_contact_robustness(snap_of(g))
    assert rel_close(res.value, ref.value, BRUTE_RTOL, BRUTE_ATOL)
    np.testing.assert_allclose(balance_residual(g, res.forces_star_world), 0.0, atol=1e-8)


def test_pcr_wrench_none_is_minus_g_t():
    """wrench omitted means w = -G t: giving that wrench explicitly changes nothing."""
    g = random_grasp(121, 5, q=1)
    a = rb.potential_contact_robustness(snap_of(g))
    g.wrench = ref_wrench(g)
    b = rb.potential_contact_robustness(snap_of(g))
    assert rel_close(a.value, b.value, 1e-10)


@pytest.mark.parametrize(("seed", "q"), [(130, 0), (131, 1), (132, 0), (133, 1)])
def test_pcr_socp_matches_fast_path(seed, q):
    """m = 0 and m = 1: solver="socp" (Clarabel) agrees with the fast path to 1e-8 relative."""
    snap = snap_of(random_grasp(seed, 5, q=q, rigid=(seed % 2 == 0)))
    fast = rb.potential_contact_robustness(snap)
    socp = rb.potential_contact_robustness(snap, solver="socp")
    assert fast.internal_dim == socp.internal_dim == q
    assert rel_close(fast.value, socp.value, SOLVER_RTOL), (fast.value, socp.value)
    np.testing.assert_allclose(fast.forces_star_world, socp.forces_star_world, atol=1e-5)
    # result fields agree with each other: forces = R^T forces_star_world = t0 + E y*
    F = rb.contact_frames(snap.normals)
    G = rb.grasp_matrix(snap.positions, F, snap.reference_point)
    Jc = rb.contact_jacobian(snap.hand_jacobian, F)
    K = rb.composite_stiffness(rb.contact_stiffness(snap.stiffness), Jc, snap.joint_stiffness)
    GKR = rb.weighted_right_inverse(G, K)
    E = rb.internal_force_basis(G, K, Jc, GKR)
    t0 = GKR @ (G @ np.concatenate([F[i].T @ snap.forces[i] for i in range(snap.n_contacts)]))
    for res in (fast, socp):
        local = np.array([F[i].T @ res.forces_star_world[i] for i in range(snap.n_contacts)])
        np.testing.assert_allclose(res.forces, local, atol=1e-9)
        np.testing.assert_allclose(res.forces.reshape(-1), t0 + E @ res.y_star, atol=1e-7)


@pytest.mark.parametrize(("seed", "n", "rigid"), [(71, 6, True), (206, 5, False), (272, 3, False)])
def test_pcr_socp_matches_fast_path_hard_cases(seed, n, rigid):
    """Grasps where a survey of 300 random grasps found the conic path farthest from the fast
    path (which matches my brute force to 1e-10): they must still agree to 1e-8 relative."""
    g = random_grasp(seed, n, q=1, rigid=rigid)
    snap = snap_of(g)
    fast = rb.potential_contact_robustness(snap)
    socp = rb.potential_contact_robustness(snap, solver="socp")
    ref = ref_pcr(g)
    assert rel_close(fast.value, ref.value, BRUTE_RTOL, BRUTE_ATOL), (fast.value, ref.value)
    assert rel_close(fast.value, socp.value, SOLVER_RTOL), (fast.value, socp.value)


@pytest.mark.parametrize(("seed", "q"), [(140, 2), (141, 3)])
def test_pcr_multi_dof_is_attained_and_locally_optimal(seed, q):
    """m >= 2 (conic path): the engine's t* balances w, attains the value, and no nearby
    internal force (grid over my own E basis plus random directions) is better."""
    g = random_grasp(seed, 5, q=q)
    res = rb.potential_contact_robustness(snap_of(g))
    assert res.internal_dim == q
    Fr = ref_frames(g.normals)
    _, _, _, GKR, E = ref_state_quantities(g, None, Fr)
    sigma = ref_sigma(GKR, g.wrench_scale)
    t_star = np.concatenate([Fr[i].T @ res.forces_star_world[i] for i in range(g.n)])
    best = ref_dmin(t_star, g.friction, g.max_force)
    assert rel_close(best / sigma, res.value, 1e-7, 1e-10)
    np.testing.assert_allclose(balance_residual(g, res.forces_star_world), 0.0, atol=1e-7)
    rng = np.random.default_rng(seed)
    for radius in (1e-3, 1e-2, 1e-1, 1.0):
        for _ in range(200):
            z = rng.normal(size=q)
            z *= radius / np.linalg.norm(z)
            assert ref_dmin(t_star + E @ z, g.friction, g.max_force) <= best + 1e-7 * abs(best)


# =============================================================================== pyramidal
@pytest.mark.parametrize(("seed", "sides"), [(150, 4), (151, 6), (152, 8)])
def test_pcr_lp_matches_socp_pyramidal(seed, sides):
    """Pyramidal friction: solver="lp" and solver="socp" agree to 1e-8 relative."""
    snap = snap_of(random_grasp(seed, 5, q=1), friction_model="pyramidal", pyramid_sides=sides)
    lp = rb.potential_contact_robustness(snap, solver="lp")
    socp = rb.potential_contact_robustness(snap, solver="socp")
    assert rel_close(lp.value, socp.value, SOLVER_RTOL), (lp.value, socp.value)
    auto = rb.potential_contact_robustness(snap)  # the default (fast 1-D) path, m = 1
    assert rel_close(auto.value, socp.value, SOLVER_RTOL), (auto.value, socp.value)


def test_lp_refused_for_elliptic():
    """solver="lp" is for the pyramidal model only: elliptic + lp is an error, not a switch."""
    snap = snap_of(random_grasp(153, 4, q=1))
    with pytest.raises((rb.RobustnessError, ValueError)):
        rb.potential_contact_robustness(snap, solver="lp")


def first_positive_pcr_grasp(start: int) -> RefGrasp:
    """The first random 4-contact q = 1 grasp from seed ``start`` whose brute-force PCR > 0."""
    for seed in range(start, start + 100):
        g = random_grasp(seed, 4, q=1)
        if ref_pcr(g).value > 0:
            return g
    raise AssertionError("no grasp with positive PCR")


@pytest.mark.parametrize(
    "make", [lambda: first_positive_pcr_grasp(160), lambda: first_positive_pcr_grasp(170), two_pinches]
)
def test_pyramidal_pcr_tends_to_elliptic(make):
    """PCR > 0 (optimum inside the cones): the k-sided inscribed pyramid gives PCR <= elliptic
    PCR, approaching it as k grows (general conic path, independent of the fast path).

    (With PCR < 0 the optimum is outside the cone, where the signed face-plane distance of a
    pyramid is not below the cone's, so the ordering is only claimed for PCR > 0.)"""
    g = make()
    ell = rb.potential_contact_robustness(snap_of(g), solver="socp").value
    vals = {
        k: rb.potential_contact_robustness(snap_of(g, friction_model="pyramidal", pyramid_sides=k), solver="socp").value
        for k in (4, 8, 16, 64, 256)
    }
    print("\nPCR pyramidal", vals, "elliptic", ell)
    gaps = {k: ell - v for k, v in vals.items()}
    assert all(gap >= -1e-8 * abs(ell) for gap in gaps.values()), gaps
    assert gaps[256] <= gaps[64] + 1e-9 and gaps[64] <= gaps[16] + 1e-9 and gaps[16] <= gaps[4]
    assert gaps[256] <= 1e-3 * abs(ell)


# =============================================================================== invariances
def rigid_motion(g: RefGrasp, Rot: np.ndarray, shift: np.ndarray) -> RefGrasp:
    """The same grasp seen after rotating by Rot and translating by shift (all fields moved)."""
    J = g.hand_jacobian.copy()
    for i in range(g.n):
        J[3 * i : 3 * i + 3] = Rot @ J[3 * i : 3 * i + 3]
    w = None if g.wrench is None else np.concatenate([Rot @ g.wrench[:3], Rot @ g.wrench[3:]])
    return RefGrasp(
        positions=g.positions @ Rot.T + shift,
        normals=g.normals @ Rot.T,
        forces=g.forces @ Rot.T,
        friction=g.friction,
        max_force=g.max_force,
        stiffness=g.stiffness,
        reference_point=Rot @ g.reference_point + shift,
        hand_jacobian=J,
        joint_stiffness=g.joint_stiffness,
        wrench=w,
        wrench_scale=g.wrench_scale,
    )


@pytest.mark.parametrize(("seed", "with_wrench"), [(170, False), (171, True), (172, False)])
def test_rigid_motion_invariance(seed, with_wrench):
    """Rotating and translating the whole grasp (positions, normals, forces, o, J, w) leaves
    CR, PCR, PGR unchanged; the optimal world forces rotate with it."""
    g = random_grasp(seed, 4, q=1, rigid=(seed % 2 == 0))
    if with_wrench:
        g.wrench = ref_wrench(g) + np.array([0.3, 0.1, -0.2, 0.01, 0.0, 0.02])
    Rot = rotation([0.3, -1.0, 0.7], 2.1)
    h = rigid_motion(g, Rot, np.array([0.4, -1.2, 3.0]))
    a, b = rb.analyze(snap_of(g)), rb.analyze(snap_of(h))
    for x, y in ((a.cr, b.cr), (a.pcr, b.pcr), (a.pgr, b.pgr)):
        assert rel_close(x.value, y.value, INVARIANCE_RTOL, 1e-12), (x.value, y.value)
        assert rel_close(x.sigma_max, y.sigma_max, 1e-9)
    np.testing.assert_allclose(b.pcr.forces_star_world, a.pcr.forces_star_world @ Rot.T, atol=1e-5)
    assert a.pgr.states == b.pgr.states


@pytest.mark.parametrize("with_wrench", [False, True])
def test_reference_point_moves_only_sigma(with_wrench):
    """Moving o (and, when given, carrying the wrench's moment to the new point) changes G by
    an invertible wrench transform T, so G_K^R G, t(y) and E are unchanged: PCR's d_min and
    optimal forces do not move, only sigma_max may."""
    g = random_grasp(175, 5, q=1)
    if with_wrench:
        g.wrench = ref_wrench(g) + np.array([0.2, -0.4, 0.3, 0.01, 0.02, -0.01])
    a = rb.potential_contact_robustness(snap_of(g))
    shift = np.array([0.03, -0.02, 0.05])
    if with_wrench:  # moment about o + shift: m' = m - shift x f
        f, m = g.wrench[:3], g.wrench[3:]
        g.wrench = np.concatenate([f, m - np.cross(shift, f)])
    g.reference_point = g.reference_point + shift
    b = rb.potential_contact_robustness(snap_of(g))
    assert rel_close(a.d_min, b.d_min, 1e-7, 1e-12)
    np.testing.assert_allclose(a.forces_star_world, b.forces_star_world, atol=1e-6)


def test_uniform_stiffness_scaling_rigid():
    """Rigid joints: multiplying every contact stiffness by c changes no measure (G_K^R, E
    are invariant to K -> c K)."""
    g = random_grasp(180, 5, q=1, random_stiffness=True)
    a = rb.analyze(snap_of(g))
    g.stiffness = g.stiffness * 37.5
    b = rb.analyze(snap_of(g))
    for x, y in ((a.cr, b.cr), (a.pcr, b.pcr), (a.pgr, b.pgr)):
        assert rel_close(x.value, y.value, INVARIANCE_RTOL)
    assert a.pgr.states == b.pgr.states


def test_uniform_stiffness_scaling_with_servo():
    """Finite R_q: scaling contact and joint stiffness together by c changes no measure."""
    g = random_grasp(181, 5, q=2, rigid=False)
    a = rb.analyze(snap_of(g))
    g.stiffness = g.stiffness * 1e-3
    g.joint_stiffness = g.joint_stiffness * 1e-3
    b = rb.analyze(snap_of(g))
    for x, y in ((a.cr, b.cr), (a.pcr, b.pcr), (a.pgr, b.pgr)):
        assert rel_close(x.value, y.value, 1e-6)


def test_wrench_scale_uniform():
    """wrench_scale = c (1,...,1) multiplies sigma_max by c, divides CR and PCR by c."""
    g = random_grasp(182, 5, q=1)
    a = (rb.contact_robustness(snap_of(g)), rb.potential_contact_robustness(snap_of(g)))
    g.wrench_scale = np.full(6, 4.0)
    b = (rb.contact_robustness(snap_of(g)), rb.potential_contact_robustness(snap_of(g)))
    for x, y in zip(a, b, strict=True):
        assert rel_close(y.sigma_max, 4.0 * x.sigma_max, 1e-10)
        assert rel_close(y.value, x.value / 4.0, 1e-8)


def test_cr_ignores_wrench_field():
    """CR depends only on the measured forces: the wrench field does not change it."""
    g = random_grasp(183, 5)
    a = rb.contact_robustness(snap_of(g)).value
    g.wrench = np.array([5.0, 0, 0, 0, 0.1, 0])
    assert rel_close(rb.contact_robustness(snap_of(g)).value, a, 1e-12)


def test_cr_ignores_force_limit():
    """CR uses (d_c, d_f) only: a measured force above f_max does not change CR."""
    g = random_grasp(184, 4)
    a = rb.contact_robustness(snap_of(g)).value
    g.max_force = 0.5 * np.linalg.norm(g.forces, axis=1)  # every |p| exceeds its limit
    res = rb.contact_robustness(snap_of(g))
    assert rel_close(res.value, a, 1e-12)
    assert res.binding.constraint in ("unilateral", "friction")


def test_analysis_bundles_the_three_measures():
    """analyze() gives the same values as the three measure functions; to_dict has them."""
    snap = snap_of(random_grasp(185, 4, q=1))
    a = rb.analyze(snap)
    assert rel_close(a.cr.value, rb.contact_robustness(snap).value, 1e-12)
    assert rel_close(a.pcr.value, rb.potential_contact_robustness(snap).value, 1e-10)
    assert rel_close(a.pgr.value, rb.potential_grasp_robustness(snap).value, 1e-10)
    d = json.loads(json.dumps(a.to_dict()))
    assert {"cr", "pcr", "pgr"} <= set(d)


def test_results_frozen_and_serialisable():
    """Results are frozen dataclasses and to_dict() is plain JSON."""
    snap = snap_of(two_pinches())
    a = rb.analyze(snap)
    with pytest.raises(AttributeError):
        a.cr.value = 1.0  # type: ignore[misc]
    json.loads(json.dumps(a.to_dict()))
    assert rb.STATES == ("stick", "slip", "detach")


# =============================================================================== Proposition 1
PROP1_SAFETY = 1.0 - 1e-9
"""Disturbances are drawn with scaled norm up to CR times this factor [-]."""


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 40),
    n=st.integers(3, 6),
    direction=st.lists(st.floats(-1, 1, allow_nan=False), min_size=6, max_size=6),
    frac=st.floats(0.0, 1.0),
    rigid=st.booleans(),
)
def test_proposition_1(seed, n, direction, frac, rigid):
    """Proposition 1: any dw with |diag(s)^-1 dw| <= CR keeps d_c >= 0 and d_f >= 0 at
    every contact for t + dt, dt = -G_K^R dw (G_K^R from my own numpy)."""
    g = random_grasp(seed, n, q=1, rigid=rigid, wrench_scale=(seed % 3 == 0))
    res = rb.contact_robustness(snap_of(g))
    assert res.value is not None and res.value > 0
    u = np.asarray(direction)
    if np.linalg.norm(u) < 1e-6:
        u = np.eye(6)[seed % 6]
    s = np.ones(6) if g.wrench_scale is None else g.wrench_scale
    dw = s * (u / np.linalg.norm(u)) * frac * res.value * PROP1_SAFETY  # scaled norm <= CR
    Fr = ref_frames(g.normals)
    G, K, _, GKR, _ = ref_state_quantities(g, None, Fr)
    assert np.allclose(GKR, ref_gkr(G, K))
    t = np.concatenate([Fr[i].T @ g.forces[i] for i in range(n)])
    d = ref_distances(t - GKR @ dw, g.friction, None)
    assert np.all(d[:, :2] >= -1e-12), d
