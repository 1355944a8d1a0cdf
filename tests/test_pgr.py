"""PGR: brute-force state enumeration, pruned vs exhaustive, PGR >= PCR, permutations, paper."""

from __future__ import annotations

import functools
import itertools
import json

import numpy as np
import pytest
from grasps import (
    STATES,
    RefGrasp,
    paper_grasp_from_table,
    random_grasp,
    ref_distances,
    ref_immobilised,
    ref_pgr,
    ref_sigma,
    ref_state_quantities,
    ref_state_value,
    two_pinches,
)
from hypothesis import given, settings
from hypothesis import strategies as st

import robustness as rb

BRUTE_RTOL = 1e-9
"""Relative tolerance between the engine's PGR and my 3^n enumeration with 1-D brute force [-]."""

BRUTE_ATOL = 1e-10
"""Absolute floor for brute-force comparisons [same unit as the measure]."""

METHOD_RTOL = 1e-8
"""Relative agreement required between pruned and exhaustive PGR [-]."""

ORDER_ATOL = 1e-9
"""Slack allowed on PGR >= PCR (both exact up to solver tolerance) [-]."""

PAPER_PGR, RECON_PGR, RECON_PGR_SLIP = 0.1594, 0.150, 0.134
"""The paper's PGR (inner contacts slipping) and measures.md's reconstruction (inner contacts
detached; 0.134 with them slipping)."""

PAPER_PGR_ATOL = 0.0005
"""The reconstruction's PGR to its three printed digits [-]."""


def snap_of(g: RefGrasp, **extra) -> rb.GraspSnapshot:
    return rb.GraspSnapshot(**g.kwargs(), **extra)


def rel_close(a: float, b: float, rtol: float, atol: float = 0.0) -> bool:
    return abs(a - b) <= atol + rtol * max(abs(a), abs(b))


def ref_feasible_count(g: RefGrasp) -> int:
    """Number of states passing eq. 12 (G K(C) G^T invertible), by my own enumeration."""
    count = 0
    for states in itertools.product(STATES, repeat=g.n):
        G, K, *_ = ref_state_quantities(g, states)
        count += ref_immobilised(G, K)
    return count


# =============================================================================== brute force
@pytest.mark.parametrize(
    ("seed", "n", "shape", "rigid"),
    [
        (200, 3, "sphere", True),
        (201, 4, "box", True),
        (202, 4, "sphere", False),
        (203, 3, "box", False),
        (204, 5, "sphere", True),
    ],
)
def test_pgr_matches_state_enumeration(seed, n, shape, rigid):
    """PGR equals the max over all 3^n states of my brute-force per-state value (q = 1, so
    m <= 1 in every state); the reported states attain it; feasible count as eq. 12 says."""
    g = random_grasp(seed, n, q=1, shape=shape, rigid=rigid)
    best, results = ref_pgr(g)
    res = rb.potential_grasp_robustness(snap_of(g))
    assert res.immobilised
    assert rel_close(res.value, best.value, BRUTE_RTOL, BRUTE_ATOL), (res.value, best.value)
    assert len(res.states) == n and set(res.states) <= set(STATES)
    mine = ref_state_value(g, res.states)
    assert mine.value is not None
    assert rel_close(mine.value, res.value, BRUTE_RTOL, BRUTE_ATOL)
    assert res.states_total == 3**n
    assert res.states_solved < res.states_total
    assert rel_close(res.sigma_max, mine.sigma, 1e-8)


def test_pgr_two_pinches_all_stick():
    """Two pinches: detaching or slipping any contact only shrinks the margin, so the
    brute-force enumeration and the engine both pick all-stick, PGR = PCR (closed form)."""
    g = two_pinches()
    best, _ = ref_pgr(g)
    res = rb.potential_grasp_robustness(snap_of(g))
    pcr = rb.potential_contact_robustness(snap_of(g))
    assert best.states == ("stick",) * 4
    assert res.states == ("stick",) * 4
    assert rel_close(res.value, pcr.value, METHOD_RTOL)
    assert rel_close(res.value, best.value, BRUTE_RTOL)


# =============================================================================== paper
def test_paper_pgr():
    """The paper's grasp, pivot model: PGR = 0.150 with the inner pads detached (measures.md;
    the paper reports 0.1594 with the inner contacts slipping)."""
    snap = rb.load_snapshot(rb.paper_grasp_path())
    res = rb.potential_grasp_robustness(snap)
    pcr = rb.potential_contact_robustness(snap)
    g = paper_grasp_from_table()
    slip = ref_state_value(g, ("slip", "stick") * 3).value
    detach = ref_state_value(g, ("detach", "stick") * 3).value
    print(
        f"\nPGR: engine {res.value:.4f} states {res.states}\n"
        f"     brute force inner-detached {detach:.4f}, inner-slipping {slip:.4f}\n"
        f"     reconstruction {RECON_PGR} (slipping {RECON_PGR_SLIP})  paper {PAPER_PGR}\n"
        f"     PGR/PCR engine {res.value / pcr.value:.1f}  paper ~80"
    )
    assert abs(res.value - RECON_PGR) <= PAPER_PGR_ATOL
    assert abs(slip - RECON_PGR_SLIP) <= PAPER_PGR_ATOL  # my reference, the other state
    assert res.states == ("detach", "stick") * 3
    assert rel_close(res.value, detach, BRUTE_RTOL, BRUTE_ATOL)
    assert res.states_total == 729
    assert res.states_solved < res.states_total
    assert res.value >= pcr.value


def test_paper_pgr_exhaustive_and_feasible_count():
    """The paper's grasp: exhaustive = pruned, and states_feasible = my eq.-12 count."""
    snap = rb.load_snapshot(rb.paper_grasp_path())
    pruned = rb.potential_grasp_robustness(snap)
    exh = rb.potential_grasp_robustness(snap, method="exhaustive")
    assert rel_close(pruned.value, exh.value, METHOD_RTOL), (pruned.value, exh.value)
    feasible = ref_feasible_count(paper_grasp_from_table())
    assert exh.states_feasible == feasible
    assert pruned.states_feasible <= feasible  # pruned: among the states it checked
    assert exh.states_solved >= feasible


# =============================================================================== pruned vs exhaustive
PRUNE_CASES = [
    (210, 3, 1, True, "elliptic"),
    (211, 4, 1, False, "elliptic"),
    (212, 5, 2, True, "elliptic"),
    (213, 6, 1, True, "elliptic"),
    (214, 4, 0, True, "elliptic"),
    (215, 5, 1, True, "pyramidal"),
    (216, 4, 2, False, "pyramidal"),
]


@pytest.mark.parametrize(("seed", "n", "q", "rigid", "model"), PRUNE_CASES)
def test_pruned_equals_exhaustive(seed, n, q, rigid, model):
    """The pruned search finds the exhaustive maximum (1e-8 relative) while solving fewer
    inner problems than there are states."""
    g = random_grasp(seed, n, q=q, rigid=rigid, shape="box" if seed % 2 else "sphere")
    snap = snap_of(g, friction_model=model)
    pruned = rb.potential_grasp_robustness(snap, method="pruned")
    exh = rb.potential_grasp_robustness(snap, method="exhaustive")
    assert rel_close(pruned.value, exh.value, METHOD_RTOL), (pruned.value, exh.value)
    assert pruned.states_total == exh.states_total == 3**n
    assert pruned.states_solved < pruned.states_total
    # the arg-max states may differ by a tie; the pruned one must attain the value (my
    # brute-force reference of that state, m <= 1, elliptic)
    if q <= 1 and model == "elliptic":
        mine = ref_state_value(g, pruned.states).value
        assert rel_close(mine, pruned.value, BRUTE_RTOL, BRUTE_ATOL), (mine, pruned.value)


@pytest.mark.parametrize(("seed", "n", "q", "rigid", "model"), PRUNE_CASES[:4])
def test_pgr_state_counters(seed, n, q, rigid, model):
    """Counters: exhaustive states_feasible = my eq.-12 count; the pruned search checks each
    state at most once, so its feasible count (among checked states) cannot exceed the true
    count, and it solves at most the feasible states it checked."""
    g = random_grasp(seed, n, q=q, rigid=rigid, shape="box" if seed % 2 else "sphere")
    snap = snap_of(g, friction_model=model)
    pruned = rb.potential_grasp_robustness(snap, method="pruned")
    exh = rb.potential_grasp_robustness(snap, method="exhaustive")
    feasible = ref_feasible_count(g)
    assert exh.states_feasible == feasible
    assert exh.states_solved >= feasible
    assert pruned.states_feasible <= feasible, (pruned.states_feasible, feasible)
    assert pruned.states_solved <= pruned.states_feasible
    assert pruned.states_checked <= pruned.states_total


def test_warm_start_does_not_change_the_answer():
    """warm_start (the previous arg-max, or a poor guess) changes speed only, not the value."""
    snap = snap_of(random_grasp(220, 5, q=1))
    cold = rb.potential_grasp_robustness(snap)
    warm = rb.potential_grasp_robustness(snap, warm_start=cold.states)
    poor = rb.potential_grasp_robustness(snap, warm_start=("detach",) * 5)
    assert rel_close(warm.value, cold.value, METHOD_RTOL)
    assert rel_close(poor.value, cold.value, METHOD_RTOL)
    assert warm.states_solved <= cold.states_solved
    # the hint is the arg-max: its maximiser, forces and sigma are those of the cold search
    assert warm.states == cold.states
    np.testing.assert_allclose(warm.forces_star_world, cold.forces_star_world, rtol=METHOD_RTOL, atol=1e-12)
    np.testing.assert_allclose(warm.y_star, cold.y_star, rtol=METHOD_RTOL, atol=1e-12)
    assert rel_close(warm.sigma_max, cold.sigma_max, METHOD_RTOL)


@pytest.mark.parametrize(("seed", "q", "rigid"), [(250, 0, True), (251, 1, False), (252, 2, True), (253, 3, False)])
def test_warm_start_any_hint_gives_the_exhaustive_answer(seed, q, rigid):
    """The hint is only a first incumbent: the good one (the arg-max), a feasible poor one (all
    stick, PCR's state) and an infeasible one (all detached) give the exhaustive value, for 0 to
    3 joints; the good one needs no more inner solves than none."""
    n = 5
    snap = snap_of(random_grasp(seed, n, q=q, rigid=rigid))
    exhaustive = rb.potential_grasp_robustness(snap, method="exhaustive")
    cold = rb.potential_grasp_robustness(snap)
    for hint in (cold.states, ("stick",) * n, ("detach",) * n, np.array([1, 0, 2, 0, 1], dtype=np.int8)):
        warm = rb.potential_grasp_robustness(snap, warm_start=hint)
        assert rel_close(warm.value, exhaustive.value, METHOD_RTOL), (hint, warm.value, exhaustive.value)
    assert rb.potential_grasp_robustness(snap, warm_start=cold.states).states_solved <= cold.states_solved


# =============================================================================== orderings
@pytest.mark.parametrize("seed", range(230, 242))
def test_pgr_at_least_pcr(seed):
    """PGR >= PCR (all-stick is one of the states) on random grasps, q in {0, 1, 2}."""
    n = 3 + seed % 4
    q = seed % 3
    g = random_grasp(seed, n, q=q, rigid=bool(seed % 2), shape="box" if seed % 5 == 0 else "sphere")
    snap = snap_of(g)
    pcr = rb.potential_contact_robustness(snap)
    pgr = rb.potential_grasp_robustness(snap)
    assert pgr.value >= pcr.value - ORDER_ATOL * max(1.0, abs(pcr.value)), (pgr.value, pcr.value)


# =============================================================================== permutation
def permuted(g: RefGrasp, perm: np.ndarray) -> RefGrasp:
    """The same grasp with its contacts listed in the order ``perm``."""
    rows = np.concatenate([np.arange(3 * i, 3 * i + 3) for i in perm])
    return RefGrasp(
        positions=g.positions[perm],
        normals=g.normals[perm],
        forces=g.forces[perm],
        friction=g.friction[perm],
        max_force=g.max_force[perm],
        stiffness=g.stiffness[perm],
        reference_point=g.reference_point,
        hand_jacobian=g.hand_jacobian[rows],
        joint_stiffness=g.joint_stiffness,
        wrench=g.wrench,
        wrench_scale=g.wrench_scale,
    )


@pytest.mark.parametrize("seed", [250, 251, 252])
def test_permuting_contacts(seed):
    """Listing the contacts in another order leaves CR, PCR, PGR unchanged and permutes the
    PGR states (the permuted-back states attain the maximum in the original order)."""
    g = random_grasp(seed, 5, q=1, rigid=(seed % 2 == 0))
    perm = np.random.default_rng(seed).permutation(5)
    a, b = rb.analyze(snap_of(g)), rb.analyze(snap_of(permuted(g, perm)))
    for x, y in ((a.cr, b.cr), (a.pcr, b.pcr), (a.pgr, b.pgr)):
        assert rel_close(x.value, y.value, 1e-7, 1e-12), (x.value, y.value)
    back = [None] * 5
    for k, i in enumerate(perm):
        back[i] = b.pgr.states[k]
    back = tuple(back)
    assert rel_close(ref_state_value(g, back).value, a.pgr.value, BRUTE_RTOL, BRUTE_ATOL)
    if back != a.pgr.states:  # only a tie may explain a difference
        assert rel_close(ref_state_value(g, a.pgr.states).value, a.pgr.value, BRUTE_RTOL)
    # the optimal forces follow their contacts
    np.testing.assert_allclose(b.pcr.forces_star_world, a.pcr.forces_star_world[perm], atol=1e-6)
    assert rel_close(a.pgr.d_min, b.pgr.d_min, 1e-7, 1e-12)


def test_pgr_result_fields():
    """PGR result: states, counts and binding are consistent and serialisable."""
    g = random_grasp(260, 4, q=1)
    res = rb.potential_grasp_robustness(snap_of(g))
    assert isinstance(res.states, tuple) and len(res.states) == 4
    assert res.states_total == 81
    assert 0 < res.states_feasible <= 81
    assert 0 < res.states_solved <= res.states_feasible
    assert res.binding.constraint in ("unilateral", "friction", "max_force")
    assert res.states[res.binding.contact] != "detach"
    if res.states[res.binding.contact] == "slip":
        assert res.binding.constraint != "friction"
    d = res.distances
    assert d.shape == (4, 3)
    for i, s in enumerate(res.states):
        if s == "detach":
            assert np.all(np.isnan(d[i]))
        elif s == "slip":
            assert np.isnan(d[i, 1]) and np.isfinite(d[i, 0])
            assert abs(res.forces[i, 0]) < 1e-9 and abs(res.forces[i, 1]) < 1e-9
    assert np.isclose(np.nanmin(d), res.d_min, rtol=1e-9, atol=1e-12)
    assert np.isclose(res.d_min / res.sigma_max, res.value, rtol=1e-12)
    out = json.loads(json.dumps(res.to_dict()))
    assert out["value"] == res.value and out["states"] == list(res.states)
    assert out["binding"]["contact"] == res.binding.contact
    np.testing.assert_array_equal(np.array(out["forces"]), res.forces)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(1000, 100000),
    n=st.integers(3, 4),
    q=st.integers(0, 2),
    rigid=st.booleans(),
    shape=st.sampled_from(["sphere", "box"]),
)
def test_pruned_equals_exhaustive_hypothesis(seed, n, q, rigid, shape):
    """Random grasps (hypothesis): pruned = exhaustive (1e-8 relative) and PGR >= PCR."""
    snap = snap_of(random_grasp(seed, n, q=q, rigid=rigid, shape=shape))
    pruned = rb.potential_grasp_robustness(snap)
    exh = rb.potential_grasp_robustness(snap, method="exhaustive")
    pcr = rb.potential_contact_robustness(snap)
    assert rel_close(pruned.value, exh.value, METHOD_RTOL), (pruned.value, exh.value)
    assert pruned.value >= pcr.value - ORDER_ATOL * max(1.0, abs(pcr.value))


def test_warm_start_of_wrong_length_is_a_clear_error():
    """A warm start with the wrong number of contact states raises the package's error."""
    snap = rb.load_snapshot(rb.paper_grasp_path())
    with pytest.raises(rb.RobustnessError, match="warm_start"):
        rb.potential_grasp_robustness(snap, warm_start=["stick"] * 5)


def test_warm_start_on_the_paper_grasp_does_not_change_the_answer():
    """Warm-starting PGR from any state gives the same value (it only orders the search)."""
    snap = rb.load_snapshot(rb.paper_grasp_path())
    cold = rb.potential_grasp_robustness(snap)
    for start in (["detach"] * 6, ["slip"] * 6, list(cold.states)):
        warm = rb.potential_grasp_robustness(snap, warm_start=start)
        assert rel_close(warm.value, cold.value, METHOD_RTOL)


# ====================================================================== every path a user picks
PATH_CONTACTS = 4
"""Contacts of the grasps that try every solver path (3^4 = 81 states, each solved by the
exhaustive baseline) [-]."""

SIGMA_RTOL = 1e-9
"""Engine sigma_max vs the independent numpy reference of the same state [-]."""


@functools.cache
def _path_case(q: int, rigid: bool, model: str):
    g = random_grasp(2000 + 10 * q + rigid, PATH_CONTACTS, q=q, rigid=rigid, shape="box" if q % 2 else "sphere")
    snap = snap_of(g, friction_model=model)
    return g, snap, rb.potential_grasp_robustness(snap, method="exhaustive")


PATHS = [
    (q, rigid, model, solver)
    for q in range(6)
    for rigid in ((True,) if q == 0 else (True, False))
    for model in ("elliptic", "pyramidal")
    for solver in (("auto", "socp") + (("lp",) if model == "pyramidal" else ()))
]


@pytest.mark.parametrize(("q", "rigid", "model", "solver"), PATHS)
def test_every_solver_path_matches_the_exhaustive_baseline(q, rigid, model, solver):
    """q = 0..5 joints, rigid and finite joint stiffness, elliptic and pyramidal, every solver:
    compiled kernels (q <= 3, "auto"), the reference maps with Clarabel or the LP (q >= 4,
    "socp", "lp"). PGR equals the exhaustive baseline; its arg-max state's sigma_max equals the
    independent numpy reference's; PCR equals the conic solver's and is at most PGR."""
    g, snap, exhaustive = _path_case(q, rigid, model)
    pgr = rb.potential_grasp_robustness(snap, solver=solver)
    assert rel_close(pgr.value, exhaustive.value, METHOD_RTOL, BRUTE_ATOL), (pgr.value, exhaustive.value)
    assert pgr.states_checked <= pgr.states_total == 3**PATH_CONTACTS
    *_, GKR, _ = ref_state_quantities(g, pgr.states)
    assert GKR is not None  # the arg-max state is immobilising by the reference's own test
    assert rel_close(pgr.sigma_max, ref_sigma(GKR), SIGMA_RTOL)
    if model == "elliptic":  # d_min at the optimal forces, from the reference's own distances
        d = ref_distances(pgr.forces, g.friction, g.max_force, pgr.states)
        assert rel_close(float(np.nanmin(d)) / pgr.sigma_max, pgr.value, METHOD_RTOL, BRUTE_ATOL)
    pcr = rb.potential_contact_robustness(snap, solver=solver)
    conic = rb.potential_contact_robustness(snap, solver="socp")
    assert rel_close(pcr.value, conic.value, METHOD_RTOL, BRUTE_ATOL), (pcr.value, conic.value)
    assert pcr.internal_dim == conic.internal_dim <= q
    assert pgr.value >= pcr.value - ORDER_ATOL * max(1.0, abs(pcr.value))


@pytest.mark.parametrize(
    "hint", [[2, 0, 2, 0, 1, 3], [2, 0, 2, 1, -1, 0], [2, 0, 2, 0, 2, -3], [3, 0, 0, 0, 0, 0], [0.5] * 6, [True] * 6]
)
def test_warm_start_codes_out_of_range_are_an_error(hint):
    """A code outside 0-2 is refused in one line naming warm_start (it used to alias another state:
    [2, 0, 2, 0, 1, 3] has the flat index of the paper grasp's arg-max [2, 0, 2, 0, 2, 0], which was
    then marked done without being solved, and the PGR came out 4 % low)."""
    snap = rb.load_snapshot(rb.paper_grasp_path())
    with pytest.raises(rb.RobustnessError, match=r"^warm_start: states: codes must be 0 \(stick\), 1 \(slip\) or 2"):
        rb.potential_grasp_robustness(snap, warm_start=np.array(hint))
