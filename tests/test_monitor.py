"""Tests of talon.monitor: the measures per analysed step, the warm start, the per-pad scatter."""

from __future__ import annotations

import math

import numpy as np
import pytest

import robustness as rb
from talon.monitor import (
    STATE_DETACH,
    STATE_NONE,
    STATE_SLIP,
    STATE_STICK,
    STATE_UNKNOWN,
    Monitor,
    period_steps,
)

PADS = ("p0", "p1", "p2", "p3", "p4", "p5")

MEASURE_RTOL = 1e-9
"""Relative agreement between the monitor's measures and a fresh engine call [-]."""
PGR_PCR_SLACK = 1e-9
"""PGR >= PCR - slack (the all-stick state is among PGR's states) [-]."""


class _Result:
    def __init__(self, value, n, states=(), star=None):
        self.value = value
        self.reason = None if value is not None else "not immobilised"
        self.distances = np.column_stack([np.arange(n) + 1.0, np.arange(n) + 0.5, np.full(n, np.nan)])
        self.states = tuple(states)
        self.forces_star_world = np.ones((n, 3)) if star is None else star
        self.y_star = np.array([0.25])


class _Recording:
    """Fake measures that remember the warm starts they were given."""

    def __init__(self, states, value=0.3):
        self.states = states
        self.value = value
        self.warm: list = []

    def measures(self):
        def cr(s):
            return _Result(0.1, s.n_contacts)

        def pcr(s):
            return _Result(0.2, s.n_contacts)

        def pgr(s, warm_start=None):
            self.warm.append(warm_start)
            return _Result(self.value, s.n_contacts, self.states if self.value is not None else ())

        return cr, pcr, pgr


def _subset(snap: rb.GraspSnapshot, idx: list[int]) -> rb.GraspSnapshot:
    rows = np.concatenate([[3 * i, 3 * i + 1, 3 * i + 2] for i in idx])
    return snap.replace(
        positions=snap.positions[idx],
        normals=snap.normals[idx],
        forces=snap.forces[idx],
        friction=snap.friction[idx],
        max_force=snap.max_force[idx],
        stiffness=snap.stiffness[idx],
        hand_jacobian=snap.hand_jacobian[rows],
    )


def test_values_equal_fresh_engine_calls(paper_snapshot):
    """The monitor's CR, PCR, PGR equal independent engine calls on the same snapshot, warm or not."""
    mon = Monitor(PADS)
    first = mon.analyse(paper_snapshot, range(6), step=0, t=0.0)
    second = mon.analyse(paper_snapshot, range(6), step=1, t=0.001)  # warm-started PGR
    assert mon.n_warm == 1
    fresh = rb.analyze(paper_snapshot)
    for s in (first, second):
        assert s.cr == pytest.approx(fresh.cr.value, rel=MEASURE_RTOL)
        assert s.pcr == pytest.approx(fresh.pcr.value, rel=MEASURE_RTOL)
        assert s.pgr == pytest.approx(fresh.pgr.value, rel=MEASURE_RTOL)
        assert s.pgr_states == tuple(fresh.pgr.states)
        assert s.pgr >= s.pcr - PGR_PCR_SLACK
        np.testing.assert_allclose(s.y_star, fresh.pgr.y_star, rtol=1e-6, atol=1e-9)


def test_anchored_monitor_equals_the_reference_tier(paper_snapshot):
    """With ``anchor="measured"`` the monitor's PCR and PGR are the anchored measures of the
    reference tier (robustness.anchored, every state by Clarabel); CR is unchanged."""
    from robustness.anchored import anchored_pcr, anchored_pgr

    mon = Monitor(PADS, anchor="measured")
    s = mon.analyse(paper_snapshot, range(6), step=0, t=0.0)
    assert s.cr == pytest.approx(rb.contact_robustness(paper_snapshot).value, rel=MEASURE_RTOL)
    assert s.pcr == pytest.approx(anchored_pcr(paper_snapshot).value, rel=1e-6)
    assert s.pgr == pytest.approx(anchored_pgr(paper_snapshot).value, rel=1e-6)
    assert s.pcr >= s.cr  # y = 0 is the measured forces
    with pytest.raises(ValueError, match="anchor"):
        Monitor(PADS, anchor="sensed")


def test_per_pad_data_follow_the_snapshot(paper_snapshot):
    """Normal forces, distances, states and optimised forces land on the right pads; others NaN."""
    mon = Monitor(PADS)
    s = mon.analyse(paper_snapshot, range(6), step=0, t=0.0)
    np.testing.assert_allclose(s.pad_normal_force, np.sum(paper_snapshot.forces * paper_snapshot.normals, axis=1))
    d = s.cr_result.distances
    np.testing.assert_allclose(s.pad_distance, np.minimum(d[:, 0], d[:, 1]))
    codes = {"stick": STATE_STICK, "slip": STATE_SLIP, "detach": STATE_DETACH}
    assert s.pad_state.tolist() == [codes[x] for x in s.pgr_states]
    np.testing.assert_allclose(s.pad_force_star, s.pgr_result.forces_star_world)


def test_scatter_onto_pads_with_fake_measures(paper_snapshot):
    """A snapshot of pads 0, 2, 5 fills those slots only; the others are 'no contact' / NaN."""
    fake = _Recording(("stick", "slip", "detach"))
    mon = Monitor(PADS, measures=fake.measures())
    snap = _subset(paper_snapshot, [0, 2, 5])
    s = mon.analyse(snap, [0, 2, 5], step=3, t=0.003)
    assert s.pad_state.tolist() == [STATE_STICK, STATE_NONE, STATE_SLIP, STATE_NONE, STATE_NONE, STATE_DETACH]
    assert np.isnan(s.pad_normal_force[[1, 3, 4]]).all()
    assert np.isfinite(s.pad_normal_force[[0, 2, 5]]).all()
    np.testing.assert_allclose(s.pad_distance[[0, 2, 5]], [0.5, 1.5, 2.5])  # fmin(d_c, d_f)
    assert np.isnan(s.pad_force_star[[1, 3, 4]]).all()
    assert (s.cr, s.pcr, s.pgr) == (0.1, 0.2, 0.3)


def test_warm_start_only_with_the_same_pads(paper_snapshot):
    """The previous arg-max state is passed on only while the same pads are in contact."""
    fake = _Recording(("stick",) * 6)
    mon = Monitor(PADS, measures=fake.measures())
    mon.analyse(paper_snapshot, range(6), step=0, t=0.0)
    mon.analyse(paper_snapshot, range(6), step=1, t=0.001)
    fake.states = ("slip", "stick", "detach")
    mon.analyse(_subset(paper_snapshot, [0, 1, 2]), [0, 1, 2], step=2, t=0.002)
    mon.analyse(_subset(paper_snapshot, [0, 1, 2]), [0, 1, 2], step=3, t=0.003)
    assert fake.warm == [None, ("stick",) * 6, None, ("slip", "stick", "detach")]
    assert mon.n_warm == 2


def test_previous_pgr_result_is_kept_until_contact_is_lost(paper_snapshot):
    """The last PGR result and its pads are at hand for the next call; a step without contact drops them."""
    mon = Monitor(PADS, measures=_Recording(("stick",) * 6).measures())
    s = mon.analyse(paper_snapshot, range(6), step=0, t=0.0)
    assert mon.previous_pgr[0] == tuple(range(6)) and mon.previous_pgr[1] is s.pgr_result
    mon.analyse(None, [], step=1, t=0.001)
    assert mon.previous_pgr is None


def test_not_immobilised_and_no_contact_give_nan_with_a_reason(paper_snapshot):
    """PGR without a value: NaN measures, pads in contact marked 'unknown', no warm start kept."""
    fake = _Recording((), value=None)
    mon = Monitor(PADS, measures=fake.measures())
    s = mon.analyse(paper_snapshot, range(6), step=0, t=0.0)
    assert math.isnan(s.pgr) and s.reason
    assert s.pad_state.tolist() == [STATE_UNKNOWN] * 6
    mon.analyse(paper_snapshot, range(6), step=1, t=0.001)
    assert fake.warm == [None, None]
    empty = mon.analyse(None, [], step=2, t=0.002)
    assert math.isnan(empty.cr) and math.isnan(empty.pcr) and math.isnan(empty.pgr)
    assert empty.reason == "no contact" and (empty.pad_state == STATE_NONE).all()


def test_analysis_period_in_steps():
    """A period is a whole number of steps >= 1; None means every step."""
    assert period_steps(None, 0.001) == 1
    assert period_steps(0.001, 0.001) == 1
    assert period_steps(0.01, 0.001) == 10
    assert period_steps(0.0004, 0.001) == 1
    mon = Monitor(PADS, analysis_every=10, measures=_Recording(()).measures())
    assert [k for k in range(35) if mon.due(k)] == [0, 10, 20, 30]
    with pytest.raises(ValueError, match="analysis_every"):
        Monitor(PADS, analysis_every=0, measures=_Recording(()).measures())
