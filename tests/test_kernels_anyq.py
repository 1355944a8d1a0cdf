"""The compiled tier for hands of four joints and more (no cap on q): its states, inner problems,
certificates and PGR search against independent computations: the numpy reference of tests/grasps.py
(rank of F_a), the engine's numpy tier (the reference maps with Clarabel or the LP per state),
scipy's HiGHS and the exhaustive PGR; degenerate hands included (dim F_a < q, a rank-deficient
J, rigid joints)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from grasps import STATES, RefGrasp, random_grasp, ref_state_quantities
from numba import njit
from scipy.optimize import linprog

import robustness as rb
from robustness import kernels
from robustness.engine import GraspModel
from robustness.inner import solve_conic, solve_lp
from robustness.kernels import certificates, planes, search
from robustness.kernels.factor import directions, factor, generators
from robustness.kernels.grasp import unpacked
from robustness.tolerances import BASES, INNER_ATOL

SIGMA_RTOL = 1e-9  # [-] compiled sigma_max vs the numpy tier's
FORCE_ATOL = 1e-8  # [N] t0 and the projector on F_a
VALUE_RTOL = 1e-7  # [-] inner maximum vs Clarabel (whose tolerance is 1e-11 N on O(1) N values)
LP_ATOL = 1e-7  # [N] vertex simplex vs HiGHS
CERT_ATOL = 1e-9  # [N] a certified bound vs the exact value
ROUND_RTOL = 1e-12  # [-] rounding of the values of the rows, on top of the certified gap


def _snap(g: RefGrasp, model: str = "elliptic", J: np.ndarray | None = None) -> rb.GraspSnapshot:
    kw = g.kwargs()
    if J is not None:
        kw["hand_jacobian"] = J
    return rb.GraspSnapshot(**kw, friction_model=model)


def _degenerate_jacobian(g: RefGrasp) -> np.ndarray:
    """The grasp's J with a repeated column, a zero column and a sum of two columns (rank q - 3)."""
    J = g.hand_jacobian.copy()
    J[:, 1] = J[:, 0]
    J[:, 2] = 0.0
    J[:, 3] = J[:, 0] - 2.0 * J[:, 4]
    return J


def _ref_rank(g: RefGrasp, J: np.ndarray, code: np.ndarray) -> int | None:
    """dim F_a of a state by the numpy reference (None: not immobilised)."""
    g2 = dataclasses.replace(g, hand_jacobian=J)
    *_, GKR, E = ref_state_quantities(g2, tuple(STATES[c] for c in code))
    return None if GKR is None else E.shape[1]


STATE_CASES = [
    # seed, n, q, rigid, friction model, degenerate J
    (600, 3, 4, True, "elliptic", False),  # dim F_a <= 3n - 6 = 3 < q
    (601, 4, 5, False, "elliptic", False),
    (602, 5, 6, True, "pyramidal", False),
    (603, 6, 7, False, "elliptic", False),
    (604, 8, 8, True, "elliptic", False),
    (605, 7, 8, False, "pyramidal", False),
    (606, 6, 6, True, "elliptic", True),
    (607, 5, 7, False, "elliptic", True),
]


@pytest.mark.parametrize(("seed", "n", "q", "rigid", "model", "degenerate"), STATE_CASES)
def test_states_of_many_joints_match_the_numpy_tier(seed, n, q, rigid, model, degenerate):
    """Per random state, q = 4..8: eq. 12, sigma, t0, span(E) and max_y d_min of the compiled
    state equal the numpy tier's (reference maps and Clarabel or the LP); m equals the rank of
    F_a by the independent numpy reference (below q for few contacts or a rank-deficient J)."""
    g = random_grasp(seed, n, q=q, rigid=rigid, shape="box" if seed % 2 else "sphere")
    J = _degenerate_jacobian(g) if degenerate else g.hand_jacobian
    gm = GraspModel(_snap(g, model, J))
    rng = np.random.default_rng(seed)
    codes = rng.integers(0, 3, size=(30, n)).astype(np.int8)
    codes[0] = 0
    codes[1] = 1
    solved = unsettled = 0
    below_q = False
    for code in codes:
        status, sigma, m, value, y, t0, E = gm.solve_state(code)
        ref = gm.reference_state(code)
        assert (status != kernels.SINGULAR) == (ref is not None), code
        if ref is None:
            continue
        sigma_ref, t0_ref, E_ref = ref
        assert sigma == pytest.approx(sigma_ref, rel=SIGMA_RTOL)
        assert m == E_ref.shape[1] == _ref_rank(g, J, code)
        below_q |= m < q
        np.testing.assert_allclose(t0, t0_ref, atol=FORCE_ATOL)
        np.testing.assert_allclose(E @ E.T, E_ref @ E_ref.T, atol=FORCE_ATOL)
        assert status in (kernels.OK, kernels.UNSETTLED)  # UNSETTLED: a lower bound (PGR asks Clarabel)
        applies = gm.rows.applies(code[None])[0]
        v, _ = (solve_lp if model == "pyramidal" else solve_conic)(gm.rows, applies, t0_ref, E_ref)
        assert value == pytest.approx(v, rel=VALUE_RTOL, abs=VALUE_RTOL)
        if status == kernels.OK:  # certified: never below the interior-point optimum (an attained value)
            assert value >= v - INNER_ATOL - ROUND_RTOL * abs(v)
        unsettled += status == kernels.UNSETTLED
        p = (t0 + E @ y).reshape(n, 3)  # the maximiser reaches the value
        snap = gm.snapshot
        d = rb.constraint_distances(
            p, snap.friction, snap.max_force, code, friction_model=model, pyramid_sides=snap.pyramid_sides
        )
        assert np.nanmin(d) == pytest.approx(value, abs=10 * INNER_ATOL)
        solved += 1
    assert solved >= 5 and unsettled <= solved // 5
    if degenerate or n == 3:
        assert below_q


@pytest.mark.parametrize("m", [4, 6, 8])
def test_vertex_simplex_of_many_unknowns_matches_highs(m):
    """max s s.t. s <= a_j . y + b_j in R^m, m = 4..8, on random bounded programs: the optimum of HiGHS."""
    rng = np.random.default_rng(20 + m)
    work = planes.plane_work(1, 0, m)
    for _ in range(20):
        r = int(rng.integers(m + 2, 40))
        A = np.zeros((r + 2 * m, m))
        b = np.zeros(r + 2 * m)
        A[:r] = rng.normal(size=(r, m))
        b[:r] = rng.normal(size=r)
        for j in range(m):  # a box keeps every program bounded: s <= 5 - |y_j|
            A[r + 2 * j, j], A[r + 2 * j + 1, j] = 1.0, -1.0
            b[r + 2 * j] = b[r + 2 * j + 1] = 5.0
        x = work.vx.x
        x[:m] = rng.normal(size=m)
        assert planes.lp_max(A, b, A.shape[0], m, work.vx, np.inf, work.lp) == planes.LP_OPT
        res = linprog(
            np.r_[np.zeros(m), -1.0], A_ub=np.c_[-A, np.ones(A.shape[0])], b_ub=b, bounds=[(None, None)] * (m + 1)
        )
        assert res.status == 0
        assert x[m] == pytest.approx(-res.fun, abs=LP_ATOL)
        assert np.min(A @ x[:m] + b) == pytest.approx(x[m], abs=LP_ATOL)


@pytest.mark.parametrize(("seed", "n", "q", "rigid"), [(610, 6, 5, True), (611, 6, 6, False)])
def test_normal_certificate_of_many_joints_is_sound(seed, n, q, rigid):
    """q = 5, 6: whenever the normal-component certificate says no force of a state's affine set
    reaches tau, the state's exact max_y d_min is at most tau; it discards some states, keeps others."""
    g = random_grasp(seed, n, q=q, rigid=rigid, shape="box" if seed % 2 else "sphere")
    gm = GraspModel(_snap(g))
    data, kg = gm.kernel_data, kernels.named(gm.kernel_data)
    R = kg.rows.contact.shape[0]
    cert = certificates.normal_cert(data[-1], n)
    prog = certificates.program_scratch(R, q)
    work = search.state_work(n, q, R)
    bases = np.full((BASES, q + 1), -1, dtype=np.int64)
    rng = np.random.default_rng(seed)
    pruned = kept = 0
    for _ in range(60):
        code = rng.integers(0, 3, size=n).astype(np.int8)
        status, _, _, value, *_ = gm.solve_state(code)
        if status != kernels.OK:
            continue
        t0, F = np.zeros(3 * n), np.zeros((3 * n, q))
        assert _factor_and_generators(code, data, work.f, t0, F)
        nn = certificates.normal_program(code, t0, F, cert, prog)
        for tau in (value - 0.5, value - 1e-3, value + 1e-3, value + 0.5):
            if certificates.program_below(prog, nn, q, bases, cert, tau, work.planes.vx, work.planes.lp):
                assert value <= tau + CERT_ATOL
                pruned += 1
            else:
                kept += 1
    assert pruned > 0 and kept > 0


@njit
def _factor_and_generators(code, data, f, t0, F):
    """The compiled factorisation of a state, then ``t0`` and the generators of F_a at its normals."""
    g = unpacked(data)
    if not factor(code, 0, g, f):
        return False
    generators(code, directions(g, f), t0, F, True)
    return True


@pytest.mark.parametrize(
    ("seed", "n", "q", "rigid", "model", "degenerate"),
    [
        (620, 4, 4, True, "elliptic", False),
        (621, 5, 5, False, "elliptic", False),
        (622, 4, 6, False, "pyramidal", False),
        (623, 5, 8, True, "elliptic", False),
        (624, 5, 6, False, "elliptic", True),
    ],
)
def test_pgr_and_pcr_of_many_joints_equal_the_numpy_tier(seed, n, q, rigid, model, degenerate):
    """q = 4..8: the compiled PGR equals the exhaustive baseline (every state by Clarabel) and the
    pruned numpy tier (solver "socp"), solving fewer states; the compiled PCR equals Clarabel's."""
    g = random_grasp(seed, n, q=q, rigid=rigid, shape="box" if seed % 2 else "sphere")
    snap = _snap(g, model, _degenerate_jacobian(g) if degenerate else None)
    pruned = rb.potential_grasp_robustness(snap)
    exhaustive = rb.potential_grasp_robustness(snap, method="exhaustive")
    numpy_tier = rb.potential_grasp_robustness(snap, solver="socp")
    assert pruned.value == pytest.approx(exhaustive.value, rel=VALUE_RTOL, abs=VALUE_RTOL)
    assert pruned.value == pytest.approx(numpy_tier.value, rel=VALUE_RTOL, abs=VALUE_RTOL)
    assert pruned.states_solved < exhaustive.states_solved
    assert pruned.internal_dim <= q
    pcr = rb.potential_contact_robustness(snap)
    conic = rb.potential_contact_robustness(snap, solver="socp")
    assert pcr.value == pytest.approx(conic.value, rel=VALUE_RTOL, abs=VALUE_RTOL)
    assert pcr.internal_dim == conic.internal_dim
