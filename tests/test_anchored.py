"""PCR and PGR anchored at the measured forces (robustness.anchored), against brute force and the
paper's measures."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from grasps import (
    STATES,
    random_grasp,
    ref_dmin,
    ref_frames,
    ref_inner_max_1d,
    ref_sigma,
    ref_state_quantities,
    ref_wrench,
    unit_normals,
    world_forces,
)

import robustness as rb
from robustness.anchored import MAX_ANCHORED_PGR_CONTACTS, anchored_pcr, anchored_pgr, preload

VALUE_RTOL = 1e-6
"""Relative agreement of two exact solutions of the same inner problem [-] (Clarabel's tolerance
after polishing, against a grid refined by golden section)."""

VALUE_ATOL = 1e-9
"""Absolute agreement of measure values near zero [N per unit of scaled wrench]."""

CASES = [(seed, n, rigid) for seed in range(4) for n in (3, 4, 5) for rigid in (True, False)]


def snap(g, **changes) -> rb.GraspSnapshot:
    return rb.GraspSnapshot(**{**g.kwargs(), **changes})


def ref_maps(g, states=None):
    frames = ref_frames(unit_normals(g))
    G, K, Jc, GKR, E = ref_state_quantities(g, states, frames)
    t = np.concatenate([frames[i].T @ g.forces[i] for i in range(g.n)])
    return frames, G, K, GKR, E, t


@pytest.mark.parametrize("seed,n,rigid", CASES)
def test_anchored_pcr_is_the_brute_force_over_y(seed, n, rigid):
    """One joint: ``max_y d_min(t + e y) / sigma`` on a fine grid, at the measured (balanced) forces."""
    g = random_grasp(seed, n, q=1, rigid=rigid)
    _, G, K, GKR, E, t = ref_maps(g)
    assert E.shape[1] == 1
    dmin, _ = ref_inner_max_1d(t, E[:, 0], g.friction, g.max_force)
    expected = dmin / ref_sigma(GKR, g.wrench_scale)
    got = anchored_pcr(snap(g)).value
    assert got == pytest.approx(expected, rel=VALUE_RTOL, abs=VALUE_ATOL)


@pytest.mark.parametrize("seed,n,rigid", CASES)
def test_anchored_pcr_is_at_least_cr(seed, n, rigid):
    """y = 0 is the measured forces: anchored PCR >= CR wherever f_max does not bind there (CR has
    no force limit), and the paper's PCR may be below CR when the forces hold preload."""
    g = random_grasp(seed, n, q=1, rigid=rigid)
    _, G, K, GKR, E, t = ref_maps(g)
    cr = rb.contact_robustness(snap(g)).value
    with_limit = ref_dmin(t, g.friction, g.max_force) / ref_sigma(GKR, g.wrench_scale)
    got = anchored_pcr(snap(g)).value
    assert got >= with_limit - VALUE_ATOL
    if with_limit == pytest.approx(cr, rel=1e-12):  # f_max does not bind at the measured forces
        assert got >= cr - VALUE_ATOL


def balanced_forces(g, y0, z=None):
    """World forces ``-G_K^R w + E y0 (+ z)`` of the grasp's stick state (contact frames inside)."""
    frames, G, K, GKR, E, t = ref_maps(g)
    tc = -GKR @ ref_wrench(g) + E @ y0 + (0.0 if z is None else z)
    return world_forces(frames, tc)


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("q,rigid", [(1, True), (2, False)])
def test_a_controllable_preload_changes_nothing(seed, q, rigid):
    """Forces ``t0 + E y0`` (preload inside F_a): both anchored measures equal the paper's."""
    g = random_grasp(seed, 4, q=q, rigid=rigid)
    w = ref_wrench(g)
    y0 = np.random.default_rng(seed).normal(size=q)
    s = snap(g, forces=balanced_forces(g, y0), wrench=w)
    a_pcr, a_pgr = anchored_pcr(s), anchored_pgr(s)
    assert a_pcr.preload_outside_fa == pytest.approx(0.0, abs=1e-9)
    pcr = rb.potential_contact_robustness(s).value
    pgr = rb.potential_grasp_robustness(s, method="exhaustive").value
    assert a_pcr.value == pytest.approx(pcr, rel=VALUE_RTOL, abs=VALUE_ATOL)
    assert a_pgr.value == pytest.approx(pgr, rel=VALUE_RTOL, abs=VALUE_ATOL)


def test_preload_outside_fa_is_what_was_added():
    """Forces ``t0 + E y0 + z`` with ``z`` internal (``G z = 0``) and orthogonal to F_a: the
    preload is ``E y0 + z`` and the part outside F_a is ``|z|``."""
    g = random_grasp(7, 4, q=1)
    frames, G, K, GKR, E, t = ref_maps(g)
    null = np.linalg.svd(G)[2][6:].T  # (3n, 3n - 6) basis of ker G
    z = null @ np.random.default_rng(7).normal(size=null.shape[1])
    z -= E @ (E.T @ z)
    z *= 0.3 / np.linalg.norm(z)
    y0 = np.array([0.5])
    s = snap(g, forces=balanced_forces(g, y0, z), wrench=ref_wrench(g))
    r = anchored_pcr(s)
    assert r.preload_outside_fa == pytest.approx(0.3, rel=1e-9)
    p = preload(s).reshape(-1)  # contact frames of the engine: compare norms and projections
    assert np.linalg.norm(p) == pytest.approx(np.linalg.norm(E @ y0 + z), rel=1e-9)


def test_anchored_pgr_is_the_best_state_and_detached_contacts_carry_nothing():
    """Anchored PGR is the maximum over the states of anchored values (brute force over the
    3^n states with the reference maps, one joint), at least anchored PCR; the contacts its
    arg-max detaches carry no force."""
    g = random_grasp(3, 3, q=1)
    w = ref_wrench(g)
    frames, G, K, GKR, E, t = ref_maps(g)
    e0 = np.linalg.solve(K, t - GKR @ (G @ t))
    best = -np.inf
    for states in itertools.product(STATES, repeat=g.n):
        _, G, Kc, _, GKRc, Ec = (None, *ref_state_quantities(g, states, frames))
        if GKRc is None:
            continue
        t0 = -GKRc @ w + (np.eye(3 * g.n) - GKRc @ G) @ Kc @ e0
        if Ec.shape[1] == 0:
            from grasps import ref_distances

            d = float(np.nanmin(ref_distances(t0, g.friction, g.max_force, states)))
        else:
            d, _ = ref_inner_max_1d(t0, Ec[:, 0], g.friction, g.max_force, states)
        best = max(best, d / ref_sigma(GKRc, g.wrench_scale))
    r = anchored_pgr(snap(g))
    assert r.value == pytest.approx(best, rel=VALUE_RTOL, abs=VALUE_ATOL)
    assert r.value >= anchored_pcr(snap(g)).value - VALUE_ATOL
    for i, st in enumerate(r.states):
        if st == "detach":
            np.testing.assert_allclose(r.forces[i], 0.0, atol=1e-9)


def test_bad_inputs():
    g = random_grasp(0, 3, q=1)
    with pytest.raises(rb.RobustnessError, match="max_force"):
        anchored_pcr(snap(g, max_force=None))
    with pytest.raises(rb.RobustnessError, match="solver"):
        anchored_pcr(snap(g), solver="simplex")
    big = random_grasp(0, MAX_ANCHORED_PGR_CONTACTS + 1, q=1)
    with pytest.raises(rb.RobustnessError, match="contacts"):
        anchored_pgr(snap(big))
