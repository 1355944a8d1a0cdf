"""The compiled tier's states and inner problems for two- and three-joint hands (the cutting
planes of robustness.kernels.planes) against independent computations: the reference maps with
Clarabel per state, scipy's LP solver, and the exhaustive PGR."""

from __future__ import annotations

import numpy as np
import pytest
from grasps import RefGrasp, random_grasp
from scipy.optimize import linprog

import robustness as rb
from robustness import kernels
from robustness.engine import GraspModel
from robustness.inner import solve_conic, solve_lp
from robustness.kernels import planes
from robustness.tolerances import INNER_ATOL

SIGMA_RTOL = 1e-9  # [-] compiled sigma_max vs the numpy engine's
FORCE_ATOL = 1e-8  # [N] t0 and the projector on F_a
VALUE_RTOL = 1e-7  # [-] inner maximum vs Clarabel (whose tolerance is 1e-11 N on O(1) N values)
LP_ATOL = 1e-7  # [N] vertex simplex vs HiGHS


def snap_of(g: RefGrasp, **extra) -> rb.GraspSnapshot:
    return rb.GraspSnapshot(**g.kwargs(), **extra)


CASES = [
    # seed, n, q, rigid, friction model, wrench scale
    (300, 5, 2, True, "elliptic", False),
    (301, 5, 2, False, "elliptic", True),
    (302, 6, 3, True, "elliptic", False),
    (303, 6, 3, False, "elliptic", False),
    (304, 5, 3, False, "pyramidal", False),
    (305, 5, 2, True, "pyramidal", True),
]


def _distances(snap: rb.GraspSnapshot, p: np.ndarray, states) -> np.ndarray:
    return rb.constraint_distances(
        p, snap.friction, snap.max_force, states, friction_model=snap.friction_model, pyramid_sides=snap.pyramid_sides
    )


def _model(seed, n, q, rigid, model, scale):
    g = random_grasp(seed, n, q=q, rigid=rigid, shape="box" if seed % 2 else "sphere", wrench_scale=scale)
    return GraspModel(snap_of(g, friction_model=model))


@pytest.mark.parametrize(("seed", "n", "q", "rigid", "model", "scale"), CASES)
def test_state_maps_and_value_match_numpy_engine_and_clarabel(seed, n, q, rigid, model, scale):
    """Per random state: eq. 12, sigma, t0, span(E), m and max_y d_min equal the reference maps
    (robustness.maps) with an independent conic (or LP) solve."""
    gm = _model(seed, n, q, rigid, model, scale)
    rng = np.random.default_rng(seed)
    codes = rng.integers(0, 3, size=(40, n)).astype(np.int8)
    codes[0] = 0
    solved = 0
    for code in codes:
        status, sigma, m, value, y, t0, E = gm.solve_state(code)
        ref = gm.reference_state(code)
        assert (status != kernels.SINGULAR) == (ref is not None), code
        if ref is None:
            continue
        sigma_ref, t0_ref, E_ref = ref
        assert sigma == pytest.approx(sigma_ref, rel=SIGMA_RTOL)
        assert m == E_ref.shape[1]
        np.testing.assert_allclose(t0, t0_ref, atol=FORCE_ATOL)
        np.testing.assert_allclose(E @ E.T, E_ref @ E_ref.T, atol=FORCE_ATOL)
        applies = gm.rows.applies(code[None])[0]
        solve = solve_lp if model == "pyramidal" else solve_conic
        v, _ = solve(gm.rows, applies, t0_ref, E_ref)
        assert status == kernels.OK
        assert value == pytest.approx(v, rel=VALUE_RTOL, abs=VALUE_RTOL)
        # the maximiser reaches the value: d_min at t0 + E y
        d = _distances(gm.snapshot, (t0 + E @ y).reshape(n, 3), code)
        assert np.nanmin(d) == pytest.approx(value, abs=10 * INNER_ATOL)
        solved += 1
    assert solved >= 10


@pytest.mark.parametrize("m", [1, 2, 3])
def test_vertex_simplex_matches_highs(m):
    """max s s.t. s <= a_j . y + b_j on random bounded programs: same optimum as scipy's HiGHS."""
    rng = np.random.default_rng(10 + m)
    work = planes.plane_work(1, 0)
    for _ in range(30):
        r = int(rng.integers(m + 2, 25))
        A = np.zeros((r + 2 * m, 3))
        b = np.zeros(r + 2 * m)
        A[:r, :m] = rng.normal(size=(r, m))
        b[:r] = rng.normal(size=r)
        for j in range(m):  # a box keeps every program bounded: s <= 5 - |y_j|
            A[r + 2 * j, j], A[r + 2 * j + 1, j] = 1.0, -1.0
            b[r + 2 * j] = b[r + 2 * j + 1] = 5.0
        x = work.vx.x
        x[:m] = rng.normal(size=m)  # any start
        status = planes.lp_max(A, b, A.shape[0], m, work.vx, np.inf, work.lp)
        assert status == planes.LP_OPT
        # HiGHS: min -s s.t. -A y + s <= b
        res = linprog(
            np.r_[np.zeros(m), -1.0],
            A_ub=np.c_[-A[:, :m], np.ones(A.shape[0])],
            b_ub=b,
            bounds=[(None, None)] * (m + 1),
        )
        assert res.status == 0
        assert x[m] == pytest.approx(-res.fun, abs=LP_ATOL)
        assert np.min(A[:, :m] @ x[:m] + b) == pytest.approx(x[m], abs=LP_ATOL)  # feasible, tight


@pytest.mark.parametrize(
    ("seed", "n", "q", "rigid", "model"),
    [(310, 5, 3, True, "elliptic"), (311, 6, 3, False, "elliptic"), (312, 5, 3, True, "pyramidal")],
)
def test_three_joint_pruned_equals_exhaustive(seed, n, q, rigid, model):
    """Three joints (inner problems of up to three dimensions): the compiled branch-and-bound
    returns the exhaustive value (every state solved with Clarabel)."""
    g = random_grasp(seed, n, q=q, rigid=rigid, shape="box" if seed % 2 else "sphere")
    snap = snap_of(g, friction_model=model)
    pruned = rb.potential_grasp_robustness(snap)
    exhaustive = rb.potential_grasp_robustness(snap, method="exhaustive")
    assert pruned.value == pytest.approx(exhaustive.value, rel=VALUE_RTOL, abs=VALUE_RTOL)
    assert pruned.states_solved < exhaustive.states_solved
    d = _distances(snap, pruned.forces, pruned.states)
    assert np.nanmin(d) / pruned.sigma_max == pytest.approx(pruned.value, rel=VALUE_RTOL)


def test_threaded_search_equals_exhaustive(monkeypatch):
    """The search split over threads (forced on a small grasp, small ranges) still returns the
    exhaustive value: the shared incumbent only prunes states that cannot win."""
    from robustness import measures

    monkeypatch.setattr(measures, "PARALLEL_STATES", 0)
    monkeypatch.setattr(measures, "SCAN_BLOCK", 16)
    monkeypatch.setattr(measures, "_cores", lambda: 2)
    for seed, q, rigid in [(320, 2, True), (321, 3, False)]:
        snap = snap_of(random_grasp(seed, 6, q=q, rigid=rigid))
        threaded = rb.potential_grasp_robustness(snap)
        exhaustive = rb.potential_grasp_robustness(snap, method="exhaustive")
        assert threaded.value == pytest.approx(exhaustive.value, rel=VALUE_RTOL, abs=VALUE_RTOL)
