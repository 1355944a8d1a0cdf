"""Invariances of CR, PCR and PGR across the documented input range (README, "Input limits").

Physical laws, not engine internals: a rigid motion of the whole grasp (with its reference point
and wrench) changes nothing; scaling every length by lambda with the moment scale matched
(moments, their wrench scale, the hand Jacobian, R_q by lambda^2) changes nothing; scaling every
stiffness changes nothing; scaling every force scales the measures linearly. A reference point
far from the contacts changes only sigma, which is checked against the shift formula
``G_o,K^R = G_c,K^R T^-1`` evaluated with the tests' own numpy reference (tests/grasps.py).
"""

from __future__ import annotations

import copy
import itertools
import json

import numpy as np
import pytest
from grasps import (
    STATES,
    RefGrasp,
    random_grasp,
    ref_distances,
    ref_dmin,
    ref_frames,
    ref_inner_max_1d,
    ref_sigma,
    ref_state_quantities,
    ref_wrench,
    skew,
    unit_normals,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import robustness as rb

EXACT_RTOL = 1e-9
"""Relative tolerance of a measure under a transformation that keeps the numbers well apart
from rounding (rotation, scaling of lengths, stiffness or forces) [-]."""

FAR_RTOL = 1e-6
"""Relative tolerance when the coordinates are large against the grasp (translations to 1 km,
reference points 1e6 grasp sizes away): positions given with 16 digits at 1 km keep only
16 - log10(|x| / L) digits of the grasp's own geometry [-]."""


def paper() -> rb.GraspSnapshot:
    return rb.load_snapshot(rb.paper_grasp_path())


def compliant_two_joint() -> rb.GraspSnapshot:
    g = random_grasp(700, 5, q=2, rigid=False, shape="box", size=0.05)
    return rb.GraspSnapshot(**g.kwargs())


def compliant_one_joint() -> rb.GraspSnapshot:
    g = random_grasp(701, 5, q=1, rigid=False, size=0.04)
    return rb.GraspSnapshot(**g.kwargs())


GRASPS = {"paper": paper, "compliant-q1": compliant_one_joint, "compliant-q2": compliant_two_joint}


def measures(snap: rb.GraspSnapshot) -> rb.GraspAnalysis:
    a = rb.analyze(snap)
    assert a.cr.immobilised, a.cr.reason
    return a


FORCE_SCALE = 10.0
"""Typical force limit of the test grasps [N]: a measure's absolute tolerance is the relative
one times this force over sigma (values near zero are compared in force units)."""


def assert_same(a: rb.GraspAnalysis, b: rb.GraspAnalysis, rtol: float, factor: float = 1.0) -> None:
    """b's CR, PCR, PGR (and their d_min) are ``factor`` times a's; same PGR state."""
    for x, y in ((a.cr, b.cr), (a.pcr, b.pcr), (a.pgr, b.pgr)):
        tol_d = rtol * abs(factor) * FORCE_SCALE
        assert y.value == pytest.approx(factor * x.value, rel=rtol, abs=tol_d / x.sigma_max), x.name
        assert y.d_min == pytest.approx(factor * x.d_min, rel=rtol, abs=tol_d), x.name
    assert a.pgr.states == b.pgr.states


def moved(snap: rb.GraspSnapshot, R: np.ndarray, shift: np.ndarray) -> rb.GraspSnapshot:
    """The grasp rotated by R about the origin and translated by shift (every field moved)."""
    n = snap.n_contacts
    J = snap.hand_jacobian.reshape(n, 3, -1)
    w = snap.wrench
    return snap.replace(
        positions=snap.positions @ R.T + shift,
        normals=snap.normals @ R.T,
        forces=snap.forces @ R.T,
        reference_point=R @ snap.reference_point + shift,
        hand_jacobian=np.einsum("ij,njq->niq", R, J).reshape(3 * n, -1),
        wrench=None if w is None else np.concatenate([R @ w[:3], R @ w[3:]]),
    )


def lengths_scaled(snap: rb.GraspSnapshot, lam: float) -> rb.GraspSnapshot:
    """Every length times lam with the moment scale matched: positions, reference point, hand
    Jacobian [m/rad], moments and their wrench scale, and R_q [N·m/rad] by lam^2 (the same
    linear stiffness at the contacts)."""
    s = snap.wrench_scale.copy()
    s[3:] *= lam
    w = None if snap.wrench is None else snap.wrench * np.r_[np.ones(3), lam * np.ones(3)]
    Rq = None if snap.joint_stiffness is None else snap.joint_stiffness * lam**2
    return snap.replace(
        positions=snap.positions * lam,
        reference_point=snap.reference_point * lam,
        hand_jacobian=snap.hand_jacobian * lam,
        wrench=w,
        wrench_scale=s,
        joint_stiffness=Rq,
    )


def stiffness_scaled(snap: rb.GraspSnapshot, kappa: float) -> rb.GraspSnapshot:
    Rq = None if snap.joint_stiffness is None else snap.joint_stiffness * kappa
    return snap.replace(stiffness=snap.stiffness * kappa, joint_stiffness=Rq)


def forces_scaled(snap: rb.GraspSnapshot, phi: float) -> rb.GraspSnapshot:
    w = None if snap.wrench is None else snap.wrench * phi
    return snap.replace(forces=snap.forces * phi, max_force=snap.max_force * phi, wrench=w)


# ------------------------------------------------------------------------------ the paper's numbers
def test_paper_reference_values_unchanged():
    """The paper grasp's reconstruction still gives the README's numbers."""
    a = measures(paper())
    assert a.cr.sigma_max == pytest.approx(26.19, abs=0.005)
    assert a.cr.value == pytest.approx(7.64e-5, abs=0.005e-5)
    assert a.pcr.value == pytest.approx(0.0186, abs=0.00005)
    assert a.pgr.value == pytest.approx(0.1504, abs=0.00005)
    assert a.pgr.states == ("detach", "stick") * 3


# -------------------------------------------------------------------------------------- rigid motions
@pytest.mark.parametrize("grasp", list(GRASPS))
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_rotation(grasp, seed):
    """A rotation of the whole grasp about the origin changes no measure."""
    snap = GRASPS[grasp]()
    R = Rotation.random(random_state=seed).as_matrix()
    assert_same(measures(snap), measures(moved(snap, R, np.zeros(3))), EXACT_RTOL)


@pytest.mark.parametrize("grasp", list(GRASPS))
@pytest.mark.parametrize("distance", [1.0, 30.0, 1e3])
def test_translation_with_reference_point(grasp, distance):
    """Translating the grasp together with its reference point up to 1 km changes nothing."""
    snap = GRASPS[grasp]()
    shift = distance * np.array([0.6, -0.48, 0.64])
    R = Rotation.random(random_state=int(distance)).as_matrix()
    assert_same(measures(snap), measures(moved(snap, R, shift)), FAR_RTOL)


def test_micro_gripper_far_from_the_origin():
    """A 70 µm grasp (the talon at 1e-3) 1 km from the origin: the same measures."""
    snap = paper()
    small = lengths_scaled(snap, 1e-3)
    far = moved(small, np.eye(3), np.array([1e3, 0.0, 0.0]))
    assert_same(measures(snap), measures(far), FAR_RTOL)


# ---------------------------------------------------------------------------------------- scalings
@pytest.mark.parametrize("grasp", list(GRASPS))
@pytest.mark.parametrize("lam", [1e-3, 2e-3, 1e-2, 0.3, 10.0, 1e2, 1e3])
def test_length_scaling_with_matched_moment_scale(grasp, lam):
    """Lengths times 1e-3 ... 1e3 with the moment scale matched: CR, PCR, PGR, d_min unchanged
    (a micro-gripper at 0.2 % of the talon's size is as immobilised as the talon)."""
    snap = GRASPS[grasp]()
    assert_same(measures(snap), measures(lengths_scaled(snap, lam)), EXACT_RTOL)


@pytest.mark.parametrize("grasp", list(GRASPS))
@pytest.mark.parametrize("kappa", [1e-3, 1e3, 1e6])
def test_stiffness_scaling(grasp, kappa):
    """Every stiffness (contacts and servos) times kappa: the measures do not change."""
    snap = GRASPS[grasp]()
    base = snap.replace(stiffness=snap.stiffness * (1.0 / snap.stiffness.min()))  # smallest 1 N/m
    assert_same(measures(base), measures(stiffness_scaled(base, kappa)), EXACT_RTOL)


@pytest.mark.parametrize("grasp", list(GRASPS))
@pytest.mark.parametrize("phi", [1e-6, 1e-3, 1e3, 5e4])
def test_force_scaling_is_linear(grasp, phi):
    """Forces, force limits and wrench times phi (wrench scale fixed): every measure times phi."""
    snap = GRASPS[grasp]()
    assert_same(measures(snap), measures(forces_scaled(snap, phi)), EXACT_RTOL, factor=phi)


def test_talon_stiffness_and_one_stiff_contact():
    """The simulated pads' stiffness (1.27e6 N/m) leaves the measures unchanged, and one contact
    1e4 times stiffer than the rest is still immobilised with the same PGR as an exhaustive,
    unpruned search of the same grasp."""
    snap = paper()
    base = measures(snap)
    assert_same(base, measures(snap.replace(stiffness=np.full((6, 2), 1.27e6))), EXACT_RTOL)
    k = np.ones((6, 2))
    k[1] = 1e4
    stiff = snap.replace(stiffness=k)
    a = measures(stiff)
    ex = rb.potential_grasp_robustness(stiff, method="exhaustive")
    assert a.pgr.value == pytest.approx(ex.value, rel=1e-9)
    assert a.pgr.states == ex.states


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31 - 1),
    log_lam=st.floats(-3.0, 3.0),
    log_kappa=st.floats(-3.0, 5.0),
    log_phi=st.floats(-5.0, 4.0),
    log_distance=st.floats(-2.0, 3.0),
)
def test_combined_transformations(seed, log_lam, log_kappa, log_phi, log_distance):
    """Any rotation, translation (to 1 km), length (1e-3..1e3, moments matched), stiffness and
    force scaling at once: the measures scale by the force factor only."""
    snap = paper()
    R = Rotation.random(random_state=seed).as_matrix()
    direction = np.random.default_rng(seed).normal(size=3)
    shift = 10.0**log_distance * direction / np.linalg.norm(direction)
    phi = 10.0**log_phi
    other = forces_scaled(stiffness_scaled(lengths_scaled(snap, 10.0**log_lam), 10.0**log_kappa), phi)
    other = moved(other, R, shift)
    assert_same(measures(snap), measures(other), FAR_RTOL, factor=phi)


# ------------------------------------------------------------------------ a distant reference point
def shift_inverse(arm: np.ndarray) -> np.ndarray:
    """T^-1 with T the change of moment point: w_o = T w_c, moment about o = moment about c +
    (c - o) x force, ``arm = c - o``."""
    Tinv = np.eye(6)
    Tinv[3:, :3] = -skew(arm)
    return Tinv


def reference_far(snap: rb.GraspSnapshot, distance: float) -> rb.GraspSnapshot:
    o = snap.positions.mean(axis=0) + distance * np.array([0.0, 0.6, 0.8])
    return snap.replace(reference_point=o)


def as_ref(snap: rb.GraspSnapshot) -> RefGrasp:
    return RefGrasp(
        positions=snap.positions,
        normals=snap.normals,
        forces=snap.forces,
        friction=snap.friction,
        max_force=snap.max_force,
        stiffness=snap.stiffness,
        reference_point=snap.reference_point,
        hand_jacobian=snap.hand_jacobian,
        joint_stiffness=snap.joint_stiffness,
        wrench=snap.wrench,
        wrench_scale=snap.wrench_scale,
    )


def ref_sigma_about(g_centroid: RefGrasp, states, o: np.ndarray, scale: np.ndarray) -> float | None:
    """sigma_max(G_o,K^R diag(s)) = sigma_max(G_c,K^R T^-1 diag(s)) of one state, from the
    reference maps about the centroid (well conditioned); None if eq. 12 fails."""
    _, _, _, GKR, _ = ref_state_quantities(g_centroid, states)
    if GKR is None:
        return None
    return ref_sigma(GKR @ shift_inverse(g_centroid.reference_point - o), scale)


@pytest.mark.parametrize("distance", [30.0, 1e3])
def test_cr_pcr_with_a_distant_reference_point(distance):
    """The moment point 30 m or 1 km from the talon grasp: still immobilised (eq. 12 does not
    depend on the moment point); d_min unchanged and sigma as the shift formula gives it."""
    snap = paper()
    far = reference_far(snap, distance)
    a = measures(far)
    g = as_ref(snap.replace(reference_point=snap.positions.mean(axis=0)))
    sig = ref_sigma_about(g, None, far.reference_point, far.wrench_scale)
    frames = ref_frames(unit_normals(g))
    t = np.concatenate([frames[i].T @ g.forces[i] for i in range(g.n)])
    d_cr = ref_dmin(t, g.friction, None, use_max=False)
    assert a.cr.sigma_max == pytest.approx(sig, rel=FAR_RTOL)
    assert a.cr.d_min == pytest.approx(d_cr, rel=FAR_RTOL)
    assert a.cr.value == pytest.approx(d_cr / sig, rel=FAR_RTOL)
    near = measures(snap)
    assert a.pcr.d_min == pytest.approx(near.pcr.d_min, rel=FAR_RTOL)  # t0 and F_a do not move
    assert a.pcr.sigma_max == pytest.approx(sig, rel=FAR_RTOL)


@pytest.mark.parametrize("distance", [30.0, 1e3])
def test_pgr_with_a_distant_reference_point(distance):
    """PGR with the moment point 30 m or 1 km away equals the brute-force maximum over all 729
    states of d*(C) / sigma_o(C), each from the reference maps about the centroid and the shift
    formula."""
    snap = paper()
    far = reference_far(snap, distance)
    a = measures(far)
    g = as_ref(snap.replace(reference_point=snap.positions.mean(axis=0)))
    # the same wrench about the centroid as the snapshot's -G t about o
    w = ref_wrench(as_ref(far))
    w_c = shift_inverse(g.reference_point - far.reference_point) @ w
    g.wrench = w_c
    best, best_states = -np.inf, None
    for states in itertools.product(STATES, repeat=g.n):
        _, _, _, GKR, E = ref_state_quantities(g, states)
        if GKR is None:
            continue
        sig = ref_sigma(GKR @ shift_inverse(g.reference_point - far.reference_point), far.wrench_scale)
        t0 = -GKR @ w_c
        if E.shape[1] == 0:
            d = float(np.nanmin(ref_distances(t0, g.friction, g.max_force, states)))
        else:
            d, _ = ref_inner_max_1d(t0, E[:, 0], g.friction, g.max_force, states)
        if d / sig > best:
            best, best_states = d / sig, states
    assert a.pgr.value == pytest.approx(best, rel=1e-6)
    assert a.pgr.states == tuple(best_states)


def test_reference_point_beyond_the_range_is_rejected():
    """A moment point more than 1e6 grasp sizes away is refused, naming reference_point."""
    snap = lengths_scaled(paper(), 1e-3)  # a 70 µm grasp
    with pytest.raises(rb.SnapshotError) as info:
        rb.analyze(reference_far(snap, 100.0))
    assert info.value.field == "reference_point"


def test_out_of_range_inputs_are_rejected_by_the_engine_too():
    """Snapshots built from arrays (the simulator's path) meet the same limits in the engine."""
    snap = paper()
    stiff = np.ones((6, 2))
    stiff[0] = 1e5  # 1e5 times the others: beyond the supported ratio
    cases = [
        (snap.replace(friction=np.full(6, 1e155)), "contacts[0].friction"),
        (snap.replace(max_force=np.full(6, 1e200)), "contacts[0].max_force"),
        (snap.replace(stiffness=stiff), "contacts[0].stiffness"),
    ]
    for bad, field in cases:
        with pytest.raises(rb.SnapshotError) as info:
            rb.analyze(bad)
        assert info.value.field == field


def test_huge_hand_jacobian_is_the_same_grasp():
    """A hand Jacobian 1e160 times larger (rigid joints: only its column space matters) gives the
    same measures (its own unit J0 is divided out, nothing overflows)."""
    snap = paper()
    assert_same(measures(snap), measures(snap.replace(hand_jacobian=snap.hand_jacobian * 1e160)), EXACT_RTOL)


def test_json_round_trip_of_a_scaled_grasp(tmp_path):
    """A micro-gripper written to and read from a file analyses the same (what talon analyze sees)."""
    small = lengths_scaled(paper(), 2e-3)
    path = tmp_path / "micro.json"
    small.to_json(path)
    d = json.loads(path.read_text())
    again = rb.GraspSnapshot.from_dict(copy.deepcopy(d))
    assert_same(measures(small), measures(again), EXACT_RTOL)


def test_ordinary_grasp_runs_on_its_own_numbers():
    """A grasp of centimetres and newtons needs no change of units: the engine sees the given
    snapshot itself (so its numbers are those of the engine before the scaling existed)."""
    from robustness.scaling import nondimensionalise

    snap = paper()
    s = nondimensionalise(snap)
    assert s.snapshot is snap and s.basis is None
    assert (s.length, s.force, s.stiffness, s.jacobian) == (1.0, 1.0, 1.0, 1.0)
    far = nondimensionalise(reference_far(snap, 30.0))
    assert far.basis is not None  # 30 m away: moments about the centroid, exact change of coordinates
    small = nondimensionalise(lengths_scaled(snap, 1e-3))
    assert small.length == 2.0**-14  # the power of two nearest to the 70 µm grasp size


GC_RANK_RTOL = 1e-9
"""Relative singular-value tolerance of the stiffness-free eq. 12 test on the touching columns of
G (about the centroid, lengths in grasp sizes) [-]."""


def ref_pgr_stiffness_free(snap: rb.GraspSnapshot) -> tuple[float, tuple]:
    """Brute-force PGR (q <= 1) in which eq. 12 is the rank of the touching contacts' columns of
    G (G K G^T with positive stiffness is invertible exactly when they have rank 6), so that the
    test does not see the stiffness ratio; values from the tests' own reference maps."""
    g = as_ref(snap)
    frames = ref_frames(unit_normals(g))
    c = g.positions.mean(axis=0)
    size = np.linalg.norm(g.positions - c, axis=1).max()
    Gc = np.zeros((6, 3 * g.n))
    for i in range(g.n):
        Gc[:3, 3 * i : 3 * i + 3] = frames[i]
        Gc[3:, 3 * i : 3 * i + 3] = skew((g.positions[i] - c) / size) @ frames[i]
    w = ref_wrench(g)
    best, arg = -np.inf, None
    for states in itertools.product(STATES, repeat=g.n):
        cols = [3 * i + k for i, s in enumerate(states) for k in range(3) if s == "stick" or (s == "slip" and k == 2)]
        sv = np.linalg.svd(Gc[:, cols], compute_uv=False) if cols else np.zeros(1)
        if sv.size < 6 or sv[-1] <= GC_RANK_RTOL * sv[0]:
            continue
        G, K, Jc, _, _ = ref_state_quantities(g, states)
        KGt = K @ G.T
        GKR = np.linalg.solve(G @ KGt, KGt.T).T
        t0 = -GKR @ w
        sig = ref_sigma(GKR, g.wrench_scale)
        A = (np.eye(3 * g.n) - GKR @ G) @ K @ Jc
        U, s, _ = np.linalg.svd(A, full_matrices=False)
        e = U[:, 0] if s.size and s[0] > 1e-9 * np.linalg.norm(K @ Jc, 2) else None
        if e is None:
            d = float(np.nanmin(ref_distances(t0, g.friction, g.max_force, states)))
        else:
            d, _ = ref_inner_max_1d(t0, e, g.friction, g.max_force, states)
        if d / sig > best:
            best, arg = d / sig, states
    return best, arg


@pytest.mark.parametrize("ratio", [1e2, 1e4])
@pytest.mark.parametrize("seed", [710, 711, 712, 713])
def test_one_stiff_contact_within_the_supported_ratio(seed, ratio):
    """One contact up to 1e4 (the documented limit) times stiffer than the others: PGR equals a
    brute force whose eq. 12 does not see the stiffness (rank of G's touching columns). (Seed 711
    at 1e6 is where the engine's eq. 12, on the eigenvalues of G K G^T, calls the arg-max state
    singular: the reason for the limit.)"""
    g = random_grasp(seed, 5, q=1, rigid=True, random_stiffness=False, size=0.04)
    k = np.ones((5, 2))
    k[seed % 5] = ratio
    snap = rb.GraspSnapshot(**g.kwargs()).replace(stiffness=k)
    value, states = ref_pgr_stiffness_free(snap)
    a = measures(snap)
    assert a.pgr.value == pytest.approx(value, rel=1e-6, abs=1e-9)
    assert a.pgr.states == states
