"""Classical metrics: Ferrari–Canny ε (L1) against a closed form, an independent LP, rigid motions and
the circular cone; σ(G)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.optimize
import scipy.spatial
from grasps import random_grasp, rotation
from scipy.spatial.transform import Rotation

import robustness as rb
from robustness.classical import (
    ball_radius,
    classical_metrics,
    primitive_wrenches,
    pyramid_frames,
    scaled_grasp_matrix,
)

EPS_RTOL = 1e-9
"""Relative agreement of ε with the closed form [-]."""
LP_ATOL = 1e-7
"""Agreement of an LP ray length with ε [N] (HiGHS' feasibility tolerance is 1e-7)."""
RIGID_RTOL = 1e-9
"""Relative agreement of ε of a grasp and of the same grasp rotated and translated [-] (rounding
of the moved coordinates, about 1e-16, and of qhull's facets)."""
FRAME_ATOL = 1e-12
"""Agreement of a pyramid frame's axes with the hand-derived ones [-]."""
CONE_RTOL = 2.5e-3
"""Relative agreement of ε with 64 sides and the circular cone's [-]: the 64-sided pyramid lies
between the cones of μ cos(π/64) = (1 − 1.2e-3) μ and μ (qhull's time grows steeply with the
sides: about 5 s for 64 sides of six contacts, ten times that for 128)."""


def _planar_three_finger(mu: float) -> np.ndarray:
    """Planar primitive wrenches (f_x, f_y, τ/r) of three fingers at 120° on a disc of radius r.

    Each contact's friction cone in the plane has two edges ``n ± μ t`` of unit normal force.
    """
    rows = []
    for phi in (0.0, 2 * math.pi / 3, 4 * math.pi / 3):
        rho = np.array([math.cos(phi), math.sin(phi)])
        tau = np.array([-math.sin(phi), math.cos(phi)])
        for s in (1.0, -1.0):
            f = -rho + s * mu * tau
            torque_over_r = rho[0] * f[1] - rho[1] * f[0]  # (c/r) x f
            rows.append([f[0], f[1], torque_over_r])
    return np.array(rows)


def _planar_closed_form(mu: float) -> float:
    """ε of :func:`_planar_three_finger`, derived by hand.

    The six wrenches are two equilateral triangles of circumradius sqrt(1 + μ²) in the planes
    τ/r = ±μ, turned by ∓atan μ: the hull has two caps at distance μ and six side triangles
    (T_i, B_i, T_i+1), whose plane lies at distance (√3 + 3μ) / sqrt(21 − 6√3 μ + 15 μ²).
    """
    side = (math.sqrt(3) + 3 * mu) / math.sqrt(21 - 6 * math.sqrt(3) * mu + 15 * mu**2)
    return min(mu, side)


@pytest.mark.parametrize("mu", [0.3, 0.5, 1.0, 1.5])
def test_planar_three_finger_grasp_matches_closed_form(mu):
    eps, reason = ball_radius(_planar_three_finger(mu))
    assert reason is None
    assert eps == pytest.approx(_planar_closed_form(mu), rel=EPS_RTOL)


def test_closed_form_switches_from_caps_to_sides():
    # The hand derivation has two regimes; the cases above must cover both.
    assert _planar_closed_form(0.3) == 0.3
    assert _planar_closed_form(1.0) < 1.0


def _ray_length(W: np.ndarray, v: np.ndarray) -> float:
    """Independent LP: the largest ρ with ρ v in conv(W) (λ >= 0, Σλ = 1, W^T λ = ρ v)."""
    m, d = W.shape
    c = np.zeros(m + 1)
    c[-1] = -1.0  # maximise ρ
    A_eq = np.zeros((d + 1, m + 1))
    A_eq[:d, :m] = W.T
    A_eq[:d, -1] = -v
    A_eq[d, :m] = 1.0
    b_eq = np.zeros(d + 1)
    b_eq[d] = 1.0
    res = scipy.optimize.linprog(c, A_eq=A_eq, b_eq=b_eq, bounds=[(0, None)] * m + [(None, None)], method="highs")
    assert res.status == 0
    return float(res.x[-1])


def _three_finger_3d(mu: float = 0.8, r: float = 0.05):
    """Three hard fingers at 120° on a cylinder of radius r, in the plane z = 0, at the origin."""
    phis = np.array([0.0, 2 * math.pi / 3, 4 * math.pi / 3])
    positions = r * np.stack([np.cos(phis), np.sin(phis), np.zeros(3)], axis=1)
    normals = -positions / r
    return rb.GraspSnapshot(
        positions=positions,
        normals=normals,
        forces=normals * 2.0,
        friction=np.full(3, mu),
        reference_point=np.zeros(3),
    )


def test_epsilon_matches_an_independent_lp_in_6d():
    snap = _three_finger_3d()
    m = classical_metrics(snap, sides=6)
    assert m.force_closure and m.epsilon_l1 > 0
    W = primitive_wrenches(snap.positions, snap.normals, snap.friction, snap.reference_point, 0.05, 6)
    rng = np.random.default_rng(7)
    lengths = []
    for _ in range(200):
        v = rng.normal(size=6)
        v /= np.linalg.norm(v)
        lengths.append(_ray_length(W, v))
    # Every ray leaves the hull no closer than ε ...
    assert min(lengths) >= m.epsilon_l1 - LP_ATOL
    # ... and along the normal of the nearest facet it leaves at exactly ε.
    hull = scipy.spatial.ConvexHull(W)
    k = int(np.argmin(-hull.equations[:, -1]))
    assert _ray_length(W, hull.equations[k, :6]) == pytest.approx(m.epsilon_l1, abs=LP_ATOL)


def test_epsilon_is_invariant_to_rotation_and_scales_with_length():
    snap = _three_finger_3d()
    base = classical_metrics(snap, sides=6).epsilon_l1
    # Rotate the whole grasp: ε is a property of the grasp, not of the world frame.
    a = 0.7
    R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]]) @ np.array(
        [[1, 0, 0], [0, math.cos(0.3), -math.sin(0.3)], [0, math.sin(0.3), math.cos(0.3)]]
    )
    turned = snap.replace(positions=snap.positions @ R.T, normals=snap.normals @ R.T, forces=snap.forces @ R.T)
    # The pyramids are oriented by the grasp (robustness.classical.pyramid_frames) and turn with it.
    assert classical_metrics(turned, sides=6).epsilon_l1 == pytest.approx(base, rel=RIGID_RTOL)
    e1 = classical_metrics(snap, sides=60).epsilon_l1
    e2 = classical_metrics(turned, sides=60).epsilon_l1
    assert e2 == pytest.approx(e1, rel=RIGID_RTOL)
    # The 60-sided pyramid holds the 6-sided one's edges (same first edge): a larger hull.
    assert base <= e1 + 1e-12
    # Doubling the size of the grasp and the characteristic length leaves ε unchanged.
    big = snap.replace(positions=2 * snap.positions)
    assert classical_metrics(big, sides=6).epsilon_l1 == pytest.approx(base, rel=1e-12)
    assert classical_metrics(big, sides=6).characteristic_length == pytest.approx(0.1)


def test_not_force_closure_is_reported_as_zero():
    # Two antipodal hard fingers cannot resist a twist about the line joining them: flat hull.
    two = rb.GraspSnapshot(
        positions=[[0.05, 0, 0], [-0.05, 0, 0]],
        normals=[[-1, 0, 0], [1, 0, 0]],
        forces=[[-1, 0, 0], [1, 0, 0]],
        friction=[0.8, 0.8],
        reference_point=[0, 0, 0],
    )
    m = classical_metrics(two)
    assert m.epsilon_l1 == 0.0 and not m.force_closure and "not force closure" in m.reason
    # Three fingers all pushing from one side: a full-dimensional hull without the origin.
    one_side = rb.GraspSnapshot(
        positions=[[0.05, 0, 0], [0.05, 0.02, 0.01], [0.05, -0.02, 0.01]],
        normals=[[-1, 0, 0]] * 3,
        forces=[[-1, 0, 0]] * 3,
        friction=[0.5] * 3,
        reference_point=[0, 0, 0],
    )
    m = classical_metrics(one_side)
    assert m.epsilon_l1 == 0.0 and not m.force_closure
    # Frictionless planar three-finger grasp: no torque at all.
    eps, reason = ball_radius(_planar_three_finger(0.0))
    assert eps == 0.0 and reason is not None


def test_sigma_of_g_against_a_hand_computed_grasp():
    # Four contacts on the faces x = ±a, y = ±a of a square, normals along the axes, L = a:
    # G G^T (scaled) is diagonal; computed by hand below.
    a = 0.04
    positions = np.array([[a, 0, 0], [-a, 0, 0], [0, a, 0], [0, -a, 0]])
    normals = -positions / a
    G = scaled_grasp_matrix(positions, normals, np.zeros(3), a)
    # Each contact contributes R R^T = I to the force block: 4 I. Moment block: Σ [r]x [r]x^T / a^2,
    # with r = a e: ([e]x [e]x^T) = I - e e^T; summed: diag(4 - 2, 4 - 2, 4 - 0) = diag(2, 2, 4).
    # Cross terms Σ [r]x / a = 0 by symmetry.
    expected = np.sqrt(np.array([4, 4, 4, 2, 2, 4.0]))
    s = np.linalg.svd(G, compute_uv=False)
    np.testing.assert_allclose(np.sort(s), np.sort(expected), rtol=1e-12)
    snap = rb.GraspSnapshot(
        positions=positions, normals=normals, forces=normals, friction=np.ones(4), reference_point=np.zeros(3)
    )
    m = classical_metrics(snap)
    assert m.sigma_min_g == pytest.approx(math.sqrt(2), rel=1e-12)
    assert m.isotropy_g == pytest.approx(math.sqrt(2) / 2, rel=1e-12)


def test_characteristic_length_from_the_grasp_file(tmp_path):
    snap = _three_finger_3d()
    d = snap.to_dict()
    assert "characteristic_length" not in d  # optional, absent by default
    d["characteristic_length"] = 0.1
    path = tmp_path / "g.json"
    path.write_text(json.dumps(d))
    loaded = rb.load_snapshot(path)
    assert loaded.characteristic_length == 0.1
    assert loaded.to_dict()["characteristic_length"] == 0.1
    m = classical_metrics(loaded, sides=6)
    assert m.characteristic_length == 0.1
    # A longer L shrinks the moment part: the result differs from the default's.
    assert m.epsilon_l1 != pytest.approx(classical_metrics(snap, sides=6).epsilon_l1)
    for bad in (0, -1.0, "x", float("nan"), True):
        d["characteristic_length"] = bad
        with pytest.raises(rb.SnapshotError, match="characteristic_length"):
            rb.GraspSnapshot.from_dict(d)


def test_paper_grasp_metrics_are_finite():
    m = classical_metrics(rb.load_snapshot(rb.paper_grasp_path()))
    assert m.force_closure and m.epsilon_l1 > 0
    assert 0 < m.isotropy_g <= 1 and m.sigma_min_g > 0


def test_talon_analyze_reports_the_classical_metrics(capsys):
    from talon.cli import main

    path = str(rb.paper_grasp_path())
    assert main(["analyze", "--json", path]) == 0
    out = json.loads(capsys.readouterr().out)
    m = classical_metrics(rb.load_snapshot(path))
    assert out["epsilon_l1"] == pytest.approx(m.epsilon_l1)
    assert out["sigma_min_g"] == pytest.approx(m.sigma_min_g)
    assert out["isotropy_g"] == pytest.approx(m.isotropy_g)
    assert main(["analyze", path]) == 0
    assert "epsilon_l1" in capsys.readouterr().out


# ---------------------------------------------------------------------- the pyramid's orientation
def _moved(snap: rb.GraspSnapshot, R: np.ndarray, p: np.ndarray) -> rb.GraspSnapshot:
    """The whole grasp turned by ``R`` (3, 3) and moved by ``p`` (3,) [m]: points, normals,
    forces, the reference point, the hand Jacobian's rows and the wrench."""
    n, q = snap.n_contacts, snap.hand_jacobian.shape[1]
    J = (R @ snap.hand_jacobian.reshape(n, 3, q)).reshape(3 * n, q)
    w = None if snap.wrench is None else np.concatenate([R @ snap.wrench[:3], R @ snap.wrench[3:]])
    return snap.replace(
        positions=snap.positions @ R.T + p,
        normals=snap.normals @ R.T,
        forces=snap.forces @ R.T,
        reference_point=R @ snap.reference_point + p,
        hand_jacobian=J,
        wrench=w,
    )


def _grasps() -> dict[str, rb.GraspSnapshot]:
    """The paper's grasp, the three fingers and random grasps in force closure with 3 to 8 sides."""
    out = {"paper": rb.load_snapshot(rb.paper_grasp_path()), "three_finger": _three_finger_3d()}
    for seed, n, shape in (
        (1, 5, "sphere"),
        (2, 5, "sphere"),
        (5, 4, "sphere"),
        (2, 5, "box"),
        (4, 6, "box"),
        (7, 4, "box"),
    ):
        out[f"{shape}{n}_seed{seed}"] = rb.GraspSnapshot(**random_grasp(seed, n, q=2, shape=shape).kwargs())
    return out


GRASPS = _grasps()


def _rotations(seed: int) -> list[np.ndarray]:
    """Random rotations, rotations about z (the world axis the old rule read) and about x."""
    rng = np.random.default_rng(seed)
    Rs = [Rotation.random(random_state=rng).as_matrix() for _ in range(4)]
    Rs += [rotation([0, 0, 1], a) for a in (0.3, 1.1, 2.5, -2.0)]
    Rs.append(rotation([1, 0, 0], 0.9))
    return Rs


@pytest.mark.parametrize("name", sorted(GRASPS))
@pytest.mark.parametrize("sides", [3, 4, 8])
def test_epsilon_is_invariant_to_rigid_motions(name, sides):
    snap = GRASPS[name]
    base = classical_metrics(snap, sides=sides)
    assert base.force_closure, base.reason  # every grasp here has a positive ε to compare
    rng = np.random.default_rng(sides)
    for R in _rotations(sides):
        p = rng.normal(scale=0.1, size=3)
        moved = classical_metrics(_moved(snap, R, p), sides=sides)
        assert moved.epsilon_l1 == pytest.approx(base.epsilon_l1, rel=RIGID_RTOL), (name, R.tolist())
        assert moved.sigma_min_g == pytest.approx(base.sigma_min_g, rel=RIGID_RTOL)
        assert moved.isotropy_g == pytest.approx(base.isotropy_g, rel=RIGID_RTOL)


@pytest.mark.parametrize("name", ["paper", "sphere5_seed1", "sphere5_seed2", "sphere4_seed5"])
def test_epsilon_does_not_jump_where_a_normal_crosses_the_old_axis_switch(name):
    # The old pyramids took their first edge from the world x axis, or y once |n_x| >= 0.9: a
    # turn about z that brought a normal across |n_x| = 0.9 made ε jump (sphere5_seed1, k = 4:
    # 0.07039 -> 0.06074). Turn each grasp to just before and just after every such crossing: a
    # normal (ρ cos α, ρ sin α, n_z) turned by θ about z has n_x = ρ cos(α + θ).
    snap = GRASPS[name]
    base = classical_metrics(snap, sides=4).epsilon_l1
    crossings = []
    for n in snap.normals:
        rho, alpha = math.hypot(n[0], n[1]), math.atan2(n[1], n[0])
        if rho >= 0.9:
            c = math.acos(0.9 / rho)
            crossings += [phi - alpha for phi in (c, -c, math.pi - c, math.pi + c)]
    assert crossings
    for theta in crossings:
        for side in (-1e-7, 1e-7):
            turned = _moved(snap, rotation([0, 0, 1], theta + side), np.array([0.3, -0.2, 0.1]))
            assert np.isclose(np.abs(turned.normals[:, 0]), 0.9, atol=1e-6).any()  # a normal at the switch
            assert classical_metrics(turned, sides=4).epsilon_l1 == pytest.approx(base, rel=RIGID_RTOL)


def test_pyramid_frames_by_hand():
    # Three fingers at 120° on a cylinder: each normal points at o, so the first tangent is taken
    # towards the next contact, whose component in the tangent plane is the counter-clockwise
    # tangent (-sin φ_i, cos φ_i, 0) (that of c_{i+1} - c_i along it is r sin 120° > 0).
    snap = _three_finger_3d()
    F = pyramid_frames(snap.positions, snap.normals, snap.reference_point)
    for i, phi in enumerate((0.0, 2 * math.pi / 3, 4 * math.pi / 3)):
        x = np.array([-math.sin(phi), math.cos(phi), 0.0])
        np.testing.assert_allclose(F[i, :, 0], x, atol=FRAME_ATOL)
        np.testing.assert_allclose(F[i, :, 1], np.cross(snap.normals[i], x), atol=FRAME_ATOL)
        np.testing.assert_allclose(F[i, :, 2], snap.normals[i], atol=FRAME_ATOL)
        np.testing.assert_allclose(F[i].T @ F[i], np.eye(3), atol=FRAME_ATOL)
        assert np.linalg.det(F[i]) == pytest.approx(1.0, abs=FRAME_ATOL)
    # A reference point off the normal's line: the tangent points towards it.
    F = pyramid_frames([[0.05, 0, 0]], [[-1.0, 0, 0]], [0.0, 0.0, -0.01])
    np.testing.assert_allclose(F[0, :, 0], [0, 0, -1], atol=FRAME_ATOL)
    # Every point, o and normal on one line: the fixed last resort (ε is 0 whatever it is).
    pts, nrm = [[0.05, 0, 0], [-0.05, 0, 0]], [[-1.0, 0, 0], [1.0, 0, 0]]
    F = pyramid_frames(pts, nrm, [0.0, 0, 0])
    np.testing.assert_allclose(F, rb.contact_frames(np.array(nrm)), atol=FRAME_ATOL)
    # ... unless another contact's normal is not along the line: then it orients the pyramid.
    F = pyramid_frames([[0.05, 0, 0], [-0.05, 0, 0]], [[-1.0, 0, 0], [0.6, 0.8, 0]], [0.0, 0, 0])
    np.testing.assert_allclose(F[0, :, 0], [0, 1, 0], atol=FRAME_ATOL)


def _disc_support(snap: rb.GraspSnapshot, length: float, u: np.ndarray) -> float:
    """Support function of the circular cones' primitive wrenches in the unit direction u (6,),
    derived independently of the pyramids: contact i's wrenches of unit normal force are
    [f; r_i × f / L] over the disc f = n_i + μ_i t (t ⊥ n_i, |t| <= 1); u · w = a_i · f with
    a_i = u_f + (u_m × r_i) / L, largest at a_i · n_i + μ_i |a_i − (a_i · n_i) n_i|."""
    r = snap.positions - snap.reference_point
    a = u[None, :3] + np.cross(u[None, 3:], r) / length
    an = (a * snap.normals).sum(axis=1)
    tangential = np.linalg.norm(a - an[:, None] * snap.normals, axis=1)
    return float((an + snap.friction * tangential).max())


@pytest.mark.parametrize("name", ["three_finger", "sphere5_seed2", "paper"])
def test_more_sides_bring_epsilon_to_the_circular_cones(name):
    snap = GRASPS[name]
    length = classical_metrics(snap).characteristic_length
    sides = [4, 8, 16, 32, 64]
    eps = [classical_metrics(snap, sides=k).epsilon_l1 for k in sides]
    # Doubling the sides keeps the edges (same first tangent) and adds more: ε never decreases.
    assert all(a <= b * (1 + 1e-12) for a, b in zip(eps, eps[1:], strict=False)), eps
    # ε of the cone is the least of its support function over unit directions: every direction
    # bounds every pyramid's ε from above ...
    W = primitive_wrenches(snap.positions, snap.normals, snap.friction, snap.reference_point, length, 32)
    hull = scipy.spatial.ConvexHull(W)
    start = hull.equations[int(np.argmin(-hull.equations[:, -1])), :6]
    rng = np.random.default_rng(0)
    for u in [start, *rng.normal(size=(200, 6))]:
        assert eps[-1] <= _disc_support(snap, length, u / np.linalg.norm(u)) * (1 + 1e-12)
    # ... and the least one, found by a local search from the 32-sided hull's nearest facet, is
    # ε with 64 sides within CONE_RTOL.
    res = scipy.optimize.minimize(
        lambda v: _disc_support(snap, length, v / np.linalg.norm(v)),
        start,
        method="Nelder-Mead",
        options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 20000, "maxfev": 20000},
    )
    cone = float(res.fun)
    assert eps[-1] <= cone * (1 + 1e-12)
    assert eps[-1] == pytest.approx(cone, rel=CONE_RTOL)
    # The gap to the cone shrinks as the sides grow (1 - cos(π/k): about 4x per doubling).
    gaps = [cone - e for e in eps]
    assert gaps[0] > gaps[2] > gaps[4] >= 0.0, gaps


def test_sides_are_settable_whatever_the_friction_model():
    elliptic = GRASPS["sphere5_seed2"]
    pyramidal = elliptic.replace(friction_model="pyramidal", pyramid_sides=4)
    assert classical_metrics(elliptic).pyramid_sides == 8  # DEFAULT_PYRAMID_SIDES_EPSILON
    assert classical_metrics(pyramidal).pyramid_sides == 4  # the snapshot's
    for k in (3, 5, 12):
        a, b = classical_metrics(elliptic, sides=k), classical_metrics(pyramidal, sides=k)
        assert a.pyramid_sides == b.pyramid_sides == k
        assert a.epsilon_l1 == b.epsilon_l1
    for bad in (2, 0, 4.5, True, "8"):
        with pytest.raises(ValueError, match="sides"):
            classical_metrics(elliptic, sides=bad)
