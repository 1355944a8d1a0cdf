"""Classical metrics: Ferrari–Canny ε (L1) against a closed form and an independent LP; σ(G)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.optimize
import scipy.spatial

import robustness as rb
from robustness.classical import ball_radius, classical_metrics, primitive_wrenches, scaled_grasp_matrix

EPS_RTOL = 1e-9
"""Relative agreement of ε with the closed form [-]."""
LP_ATOL = 1e-7
"""Agreement of an LP ray length with ε [N] (HiGHS' feasibility tolerance is 1e-7)."""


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
    # The pyramid's edges follow the engine's tangent axes, which do not turn with the grasp;
    # with many sides the pyramid approaches the cone and the two agree closely.
    e1 = classical_metrics(snap, sides=60).epsilon_l1
    e2 = classical_metrics(turned, sides=60).epsilon_l1
    assert e2 == pytest.approx(e1, rel=2e-3)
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
