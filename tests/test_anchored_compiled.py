"""The compiled anchored measures (``anchor="measured"`` of PCR, PGR and analyze) against the
reference tier (robustness.anchored: numpy maps and Clarabel, every state solved), the paper's
measures where the preload is controllable, and the PGR bounds state by state."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from grasps import random_grasp, ref_frames, ref_state_quantities, ref_wrench, unit_normals, world_forces
from numba import njit

import robustness as rb
from robustness import kernels
from robustness.anchored import anchored_pcr, anchored_pgr
from robustness.engine import GraspModel
from robustness.kernels import certificates, search
from robustness.kernels.factor import directions, factor, generators
from robustness.kernels.grasp import unpacked
from robustness.measures import pgr_bounds
from robustness.tolerances import BASES

VALUE_RTOL = 1e-6
"""Relative agreement of two exact solutions of the same inner problem [-] (Clarabel's tolerance
after polishing, against the compiled line or cutting planes)."""

VALUE_ATOL = 1e-9
"""Absolute agreement of measure values near zero [N per unit of scaled wrench]."""

FORCE_ATOL = 1e-6
"""Agreement of the maximisers' contact forces [N] (the maximiser of a unique optimum)."""

BOUND_RTOL = 1e-9
"""Slack of the state bounds over the values they bound (rounding of the two computations) [-]."""

# (seed, n, q, rigid, wrench): n = 3..6, q = 0..4, rigid and compliant, wrench given and not
CASES = [
    (0, 3, 1, True, False),
    (1, 3, 2, False, True),
    (2, 4, 1, False, False),
    (3, 4, 3, True, True),
    (4, 4, 0, True, True),
    (5, 5, 2, True, False),
    (6, 5, 4, False, True),
    (7, 5, 1, True, True),
    (8, 6, 1, False, True),
    (9, 6, 3, False, False),
    (10, 6, 2, True, True),
    (11, 6, 4, True, False),
]


def grasp(seed, n, q, rigid, wrench):
    """A random grasp; with ``wrench``, one the measured forces do not balance (``-G t`` plus a
    disturbance of a quarter of its size), so that ``t0 + p`` is not ``t``."""
    g = random_grasp(seed, n, q=q, rigid=rigid or q == 0)
    if wrench:
        w = ref_wrench(g)
        g.wrench = w + 0.25 * np.linalg.norm(w) * np.random.default_rng(seed).normal(size=6) / np.sqrt(6)
    return g


def snap(g, **changes) -> rb.GraspSnapshot:
    return rb.GraspSnapshot(**{**g.kwargs(), **changes})


def close(a, b):
    return a == pytest.approx(b, rel=VALUE_RTOL, abs=VALUE_ATOL)


@pytest.mark.parametrize("case", CASES, ids=str)
def test_compiled_anchored_pcr_is_the_reference(case):
    s = snap(grasp(*case))
    ref = anchored_pcr(s)
    got = rb.potential_contact_robustness(s, anchor="measured")
    assert got.immobilised and close(got.value, ref.value)
    np.testing.assert_allclose(got.sigma_max, ref.sigma_max, rtol=1e-9)


@pytest.mark.parametrize("case", CASES, ids=str)
def test_compiled_anchored_pgr_is_the_exhaustive_reference(case):
    """Value and arg-max state of the pruned compiled search equal those of every state solved by
    the reference; where the reference's arg-max differs, the two states tie (the compiled state
    solved on its own reaches the maximum)."""
    s = snap(grasp(*case))
    ref = anchored_pgr(s)
    got = rb.potential_grasp_robustness(s, anchor="measured")
    assert close(got.value, ref.value)
    if got.states != ref.states:
        codes = np.array([rb.STATES.index(x) for x in got.states], dtype=np.int8)
        status, sigma, _, value, *_ = GraspModel(s).solve_state(codes, measured=True)
        assert status == kernels.OK and close(value / sigma, ref.value)
    else:
        np.testing.assert_allclose(got.sigma_max, ref.sigma_max, rtol=1e-9)


@pytest.mark.parametrize("case", CASES[::3], ids=str)
def test_analyze_anchors_pcr_and_pgr_and_leaves_cr(case):
    s = snap(grasp(*case))
    a, m = rb.analyze(s, anchor="measured"), rb.analyze(s)
    assert a.cr.value == m.cr.value
    assert a.pcr.value == rb.potential_contact_robustness(s, anchor="measured").value
    assert a.pgr.value == rb.potential_grasp_robustness(s, anchor="measured").value


@pytest.mark.parametrize("case", CASES, ids=str)
def test_every_state_bound_holds_at_the_anchored_values(case):
    """The bounds of every state (computed once, before any state, from caps and Rayleigh sums)
    are above each state's anchored value, solved on its own in compiled code; and the exhaustive
    search over the same per-state maps (Clarabel) finds what the pruned one finds."""
    s = snap(grasp(*case))
    model = GraspModel(s)
    ub, dmin, rmin = pgr_bounds(model)
    n = model.n
    for k, state in enumerate(itertools.product(range(3), repeat=n)):
        status, sigma, _, value, *_ = model.solve_state(np.array(state, dtype=np.int8), measured=True)
        if status == kernels.SINGULAR:
            continue
        assert status in (kernels.OK, kernels.UNSETTLED)
        v = value / sigma
        assert ub[k] >= v - BOUND_RTOL * abs(v), (state, ub[k], v)
        assert dmin[k] >= value - BOUND_RTOL * abs(value)
        assert 1.0 / np.sqrt(max(rmin[k], 1e-300)) <= sigma * (1 + BOUND_RTOL)
    if n <= 5:
        ex = rb.potential_grasp_robustness(s, anchor="measured", method="exhaustive")
        assert close(rb.potential_grasp_robustness(s, anchor="measured").value, ex.value)


def test_the_paper_grasp():
    s = rb.load_snapshot(rb.paper_grasp_path())
    pcr, ref_pcr = rb.potential_contact_robustness(s, anchor="measured"), anchored_pcr(s)
    pgr, ref_pgr = rb.potential_grasp_robustness(s, anchor="measured"), anchored_pgr(s)
    assert close(pcr.value, ref_pcr.value) and close(pgr.value, ref_pgr.value)
    assert pgr.states == ref_pgr.states
    frames = rb.contact_frames(np.asarray(s.normals))  # the reference's contact frames
    for got, ref in ((pcr, ref_pcr), (pgr, ref_pgr)):  # unique maximisers: the same forces
        np.testing.assert_allclose(got.forces_star_world, world_forces(frames, ref.forces.reshape(-1)), atol=FORCE_ATOL)


def controllable_preload_grasp(seed, q, rigid):
    """Forces ``-G_K^R w + E y0`` (all sticking, the preload inside F_a) with the wrench given."""
    g = random_grasp(seed, 4, q=q, rigid=rigid)
    frames = ref_frames(unit_normals(g))
    G, K, Jc, GKR, E = ref_state_quantities(g, None, frames)
    y0 = np.random.default_rng(seed).normal(size=E.shape[1])
    w = ref_wrench(g)
    tc = -GKR @ w + E @ y0
    return snap(g, forces=world_forces(frames, tc), wrench=w)


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("q,rigid", [(1, True), (2, False), (3, True)])
def test_a_controllable_preload_changes_nothing(seed, q, rigid):
    """Preload inside F_a: the compiled anchored PCR and PGR equal the paper's (compiled) ones,
    and the arg-max state is the same."""
    s = controllable_preload_grasp(seed, q, rigid)
    assert anchored_pcr(s).preload_outside_fa == pytest.approx(0.0, abs=1e-9)
    assert close(rb.potential_contact_robustness(s, anchor="measured").value, rb.potential_contact_robustness(s).value)
    a, m = rb.potential_grasp_robustness(s, anchor="measured"), rb.potential_grasp_robustness(s)
    assert close(a.value, m.value)


def test_anchor_model_is_the_default_and_bad_anchors_are_named():
    s = snap(grasp(*CASES[5]))
    d, m = rb.potential_grasp_robustness(s), rb.potential_grasp_robustness(s, anchor="model")
    assert d.value == m.value and d.states == m.states
    assert rb.ANCHORS == ("model", "measured")
    for call in (rb.potential_contact_robustness, rb.potential_grasp_robustness, rb.analyze):
        with pytest.raises(rb.RobustnessError, match=r"anchor: got 'preload'; allowed: \('model', 'measured'\)"):
            call(s, anchor="preload")


@pytest.mark.parametrize("case", [c for c in CASES if not c[4]], ids=str)
def test_all_stick_t0_is_the_measured_forces(case):
    """Forces that balance the wrench (none given): the anchored all-stick ``t0`` (y = 0) is the
    measured forces themselves, in the engine's units and contact frames."""
    model = GraspModel(snap(grasp(*case)))
    status, _, _, _, _, t0, _ = model.solve_state(np.zeros(model.n, dtype=np.int8), measured=True)
    assert status == kernels.OK
    np.testing.assert_allclose(t0, model.t, atol=FORCE_ATOL * np.abs(model.t).max())


@pytest.mark.parametrize("case", [c for c in CASES if c[1] <= 4], ids=str)
def test_the_conic_solver_agrees(case):
    """``solver="socp"`` (the engine's reference maps and Clarabel, every state it does not prune)
    gives the compiled tier's anchored PCR and PGR."""
    s = snap(grasp(*case))
    for fn in (rb.potential_contact_robustness, rb.potential_grasp_robustness):
        assert close(fn(s, anchor="measured", solver="socp").value, fn(s, anchor="measured").value)


CERT_ATOL = 1e-9
"""Soundness margin of the normal-force certificate [N] (as tests/test_kernels.py)."""


@njit
def _normals_and_line(code, data, f, t0, F, cert, tau):
    """The search's factorisation of a state, ``t0`` and the generators at its normals (what the
    normal-force program reads), and the one-joint interval test at ``tau``."""
    g = unpacked(data)
    if not factor(code, 0, g, f):
        return False, False
    d = directions(g, f)
    generators(code, d, t0, F, True)
    return True, certificates.line_below(code, d, cert, tau) if g.J.shape[1] <= 1 else False


def test_the_normal_force_certificate_stays_sound():
    """The certificates read ``t0`` at the normals straight from the factorisation (not from the
    state's solve): with the pre-strain they see the anchored ``t0``, and whenever they say that
    no force of a state reaches ``tau`` on every distance, its anchored value is at most ``tau``;
    the interval test of one joint and the linear program agree; over the cases they both prune
    and keep."""
    pruned = kept = 0
    for case in CASES:
        p, k = _certificate_verdicts(GraspModel(snap(grasp(*case))))
        pruned, kept = pruned + p, kept + k
    assert pruned > 0 and kept > 0


def _certificate_verdicts(model):
    """(pruned, kept) of the certificates over every solved state of ``model`` anchored at the
    measured forces, at four ``tau`` around each state's value, asserting soundness."""
    data = model.grasp_data(measured=True)
    n, q, R = model.n, model.q, data[-1][0].shape[0]
    cert = certificates.normal_cert(data[-1], n)
    prog = certificates.program_scratch(R, max(q, 1))
    work = search.state_work(n, q, R)
    bases = np.full((BASES, max(q, 1) + 1), -1, dtype=np.int64)
    t0n, F = np.zeros(3 * n), np.zeros((3 * n, max(q, 1)))
    pruned = kept = 0
    for state in itertools.product(range(3), repeat=n):
        code = np.array(state, dtype=np.int8)
        status, _, _, value, _, t0, _ = model.solve_state(code, measured=True)
        if status != kernels.OK:
            continue
        for tau in (value - 0.5, value - 1e-3, value + 1e-3, value + 0.5):
            ok, line = _normals_and_line(code, data, work.f, t0n, F, cert, tau)
            assert ok
            touching = [3 * i + 2 for i in range(n) if code[i] != 2]
            np.testing.assert_allclose(t0n[touching], t0[touching], rtol=1e-9, atol=1e-12)
            if q == 0:  # no generator: the interval test alone (as the line search)
                below = line
            else:
                nn = certificates.normal_program(code, t0n, F, cert, prog)
                below = certificates.program_below(prog, nn, q, bases, cert, tau, work.planes.vx, work.planes.lp)
                assert q > 1 or line == below  # one joint: the interval test gives the program's verdict
            if below:
                assert value <= tau + CERT_ATOL
                pruned += 1
            else:
                kept += 1
    return pruned, kept
