"""The quasi-static protocol on scenes whose answer is known in closed form (tests/protocol_sims.py):
slip and loss of a block between two spring pads, a re-seat that is no loss, a new contact that is
no slip, and the protocol's own bookkeeping."""

from __future__ import annotations

import numpy as np
import pytest
from protocol_sims import pads_sim

from talon.studies.validation.design import BISECTION_TOL, CONE_RTOL, LOSS_DISTANCE
from talon.studies.validation.protocol import DEFAULT_REST, ProtocolSettings, quasi_static_events, settle_to_rest

SLIP_RTOL = 0.02
"""Agreement of the detected slip with μ Σ f_n: the cone tolerance plus the pads' motion during a rise [-]."""

RIG_RTOL = 0.03
"""Agreement of the rig's displacement with ``s / (2 k)``: the contacts' own compliance (MuJoCo's
solref, 5 ms) is in series with the pad springs [-]."""

K = 1000.0
"""Stiffness of each pad's spring [N/m] (the rig's default)."""


def _settled(sim):
    at_rest, seconds = settle_to_rest(sim, DEFAULT_REST, 0.05, 3.0)
    assert at_rest and seconds < 3.0
    c = sim.sensed_contact_arrays()
    return sim, c, (c.force * c.normal).sum(axis=1)


@pytest.mark.parametrize("mu", [0.5, 1.0])
def test_block_between_spring_pads_pulled_sideways_slips_and_is_lost_at_mu_sum_fn(mu):
    sim, c, fn = _settled(pads_sim(mu=mu))
    assert c.index.tolist() == [0, 1]
    limit = mu * fn.sum()  # each pad holds at most μ f_n along y; nothing else holds the block
    ev = quasi_static_events(sim, np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0]), ProtocolSettings(cap=3 * limit))
    # No static equilibrium beyond the friction limit: the loss, located by bisection.
    assert abs(ev.s_loss - limit) <= BISECTION_TOL
    assert ev.loss_kind in ("no_rest", "left")
    # The first pad at its cone just below it (the cone's tolerance), never above the loss.
    assert (1 - SLIP_RTOL) * (1 - CONE_RTOL) * limit <= ev.s_slip <= ev.s_loss + BISECTION_TOL / 2
    assert ev.s_rest < ev.s_loss and ev.rest_distance < LOSS_DISTANCE
    assert ev.s_new_contact is None
    assert ev.steps > 0 and ev.bisection_steps > 0 and ev.runs > ev.levels


def test_below_the_friction_limit_nothing_is_lost():
    sim, _, fn = _settled(pads_sim(mu=0.5))
    cap = 0.8 * 0.5 * fn.sum()
    ev = quasi_static_events(sim, np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0]), ProtocolSettings(cap=cap))
    assert ev.s_loss is None and ev.s_slip is None and ev.s_detach is None
    assert ev.s_end == pytest.approx(cap) and ev.s_rest == pytest.approx(cap)


def test_a_load_that_reseats_the_block_is_no_loss():
    """Pushed along the pads' normal, the block moves s / (2 k) on the pad springs until a post
    3 mm away stops it: it moves 2 mm (s_moved, the old "loss") and comes to rest on the post."""
    gap = 0.003
    sim, c, _ = _settled(pads_sim(mu=1.0, post_gap=gap))
    assert c.index.tolist() == [0, 1]  # the post does not touch at s = 0
    ev = quasi_static_events(sim, np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]), ProtocolSettings(cap=10.0))
    assert ev.s_moved == pytest.approx(2 * K * LOSS_DISTANCE, rel=RIG_RTOL) and ev.moved_kind == "moved"
    assert ev.s_new_contact == pytest.approx(2 * K * gap, rel=RIG_RTOL) and ev.new_contact_pad == 2
    assert ev.s_loss is None  # held at rest up to the cap
    assert ev.s_rest == pytest.approx(10.0) and ev.rest_distance == pytest.approx(gap, rel=RIG_RTOL)


def test_a_contact_made_during_loading_is_not_a_slip():
    """The post (friction 0.01) is touched at s = 2 k gap and is at once at its cone under the
    load's z component, which the two pads (friction 1) carry far from theirs."""
    gap = 0.001
    sim, _, _ = _settled(pads_sim(mu=1.0, post_gap=gap))
    ev = quasi_static_events(sim, np.array([1.0, 0.0, -0.3, 0.0, 0.0, 0.0]), ProtocolSettings(cap=4.0))
    assert ev.s_new_contact == pytest.approx(2 * K * gap, rel=RIG_RTOL) and ev.new_contact_pad == 2
    assert ev.s_slip is None and ev.s_loss is None
    # The new contact is at its cone (a rule over every touching pad would call this a slip).
    c = sim.sensed_contact_arrays()
    r = c.index.tolist().index(2)
    f, n = c.force[r], c.normal[r]
    fn = f @ n
    assert np.linalg.norm(f - fn * n) >= (1 - CONE_RTOL) * c.friction[r] * fn


def test_refined_settings_halve_the_step_and_the_rest_tolerances():
    base = ProtocolSettings()
    fine = base.refined(0.5)
    assert fine.step_ratio == base.step_ratio / 2 and fine.step_floor == base.step_floor / 2
    assert fine.rest.object_speed == base.rest.object_speed / 2
    assert fine.rest.force_rate == base.rest.force_rate / 2 and fine.rest.window == base.rest.window
    assert fine.bisection_tol == base.bisection_tol
