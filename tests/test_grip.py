"""The robustness-optimal grip controller (talon/grip.py): the set-point law, the limits, the CLI.

The set-point law is checked two independent ways: against the linear equilibrium equations it
was derived from, solved as one dense linear system (no algebra shared with the law), and
against a finite difference in the simulator (change the set-point a little, let the grasp
settle, compare the measured change of the internal force with the prediction).
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

import robustness as rb
from robustness import maps
from talon.grip import (
    GripConfig,
    GripController,
    _ball_interval,
    internal_force,
    setpoint_map,
)
from tests.grasps import random_grasp

MAP_RTOL = 1e-8
"""Relative agreement of the law's map with the dense equilibrium solve [-]."""

FD_STEP = 2e-3
"""Set-point change of the finite difference [rad]."""

FD_SETTLE = 0.05
"""Time the simulated grasp is given to settle after the set-point change [s]."""

FD_RTOL = 0.02
"""Agreement of the measured internal-force change with the law's prediction [-]: 2 %."""

FD_FORCE_ATOL = 0.1
"""Agreement of each measured contact-force component change with ``A dq_r`` [N]. Loose: the
largest predicted change is 0.33 N, and the forces outside F_a (the tangential ones MuJoCo's
friction lets creep, which the stick model takes as springs) keep moving after the change while
the internal-force coordinate the law predicts stays within 0.5 % of it."""

F_MAX_ATOL = 1e-6
"""A pad force above f_max by more than this counts as exceeding it [N]."""

CONTACT_FLOOR_ATOL = 0.01
"""A pad's sensed normal force may fall this far below the controller's contact floor [N]."""

SETTLE_TOLERANCE = 0.02
"""The step response counts as settled within this fraction of the step [-]."""


# ------------------------------------------------------------------ the law against its equations
def _dense_setpoint_response(G, J, ks, Rq):
    """Solve the quasi-static equilibrium for a unit set-point change, column by column:

    dt = K_s (J dq - G^T du),  J^T dt = R_q (dq_r - dq),  G dt = 0,
    unknowns (dt, dq, du); returns dt per unit dq_r, shape (3n, q).
    """
    n3, q = J.shape
    Ks = np.diag(ks)
    rows = n3 + q + 6
    cols = n3 + q + 6
    out = np.zeros((n3, q))
    for j in range(q):
        M = np.zeros((rows, cols))
        rhs = np.zeros(rows)
        # dt - K_s J dq + K_s G^T du = 0
        M[:n3, :n3] = np.eye(n3)
        M[:n3, n3 : n3 + q] = -Ks @ J
        M[:n3, n3 + q :] = Ks @ G.T
        # J^T dt + R_q dq = R_q e_j
        M[n3 : n3 + q, :n3] = J.T
        M[n3 : n3 + q, n3 : n3 + q] = Rq
        rhs[n3 : n3 + q] = Rq[:, j]
        # G dt = 0
        M[n3 + q :, :n3] = G
        x = np.linalg.lstsq(M, rhs, rcond=None)[0]
        out[:, j] = x[:n3]
    return out


@pytest.mark.parametrize("seed", range(6))
def test_setpoint_map_solves_the_equilibrium_equations(seed):
    g = random_grasp(seed, 5, q=1, rigid=False)
    snap = rb.GraspSnapshot(**g.kwargs())
    model = rb.GraspModel(snap)
    smap = setpoint_map(model)
    assert smap is not None
    # the reference maps in SI, from the snapshot itself (the engine works in its own units)
    frames = maps.contact_frames(snap.normals)
    G = maps.grasp_matrix(snap.positions, frames, snap.reference_point)
    J = maps.contact_jacobian(snap.hand_jacobian, frames)
    ks = maps.contact_stiffness(snap.stiffness)
    expected = _dense_setpoint_response(G, J, ks, snap.joint_stiffness)
    scale = np.abs(expected).max()
    assert np.allclose(smap.A, expected, rtol=0, atol=MAP_RTOL * scale)
    # the set-point moves only internal forces, inside F_a: G A = 0 and A = E E^T A
    assert np.abs(G @ smap.A).max() <= MAP_RTOL * scale * np.abs(G).max()
    assert np.allclose(smap.E @ (smap.E.T @ smap.A), smap.A, atol=MAP_RTOL * scale)


def test_y_star_coordinates_are_the_engines():
    """t0 + E y* is PCR's optimised force: y_now and y* live in the engine's basis."""
    g = random_grasp(3, 6, q=1, rigid=False)
    snap = rb.GraspSnapshot(**g.kwargs())
    pcr = rb.potential_contact_robustness(snap)
    smap = setpoint_map(snap)
    t_star = np.einsum("nji,nj->ni", smap.frames, pcr.forces_star_world).reshape(-1)
    assert np.allclose(smap.t0 + smap.E @ pcr.y_star, t_star, atol=1e-9 * np.abs(t_star).max())
    assert np.allclose(internal_force(smap, t_star), pcr.y_star, atol=1e-9 * abs(pcr.y_star).max())


# ------------------------------------------------------------------ the law in the simulator
@pytest.fixture(scope="module")
def settled():
    from scenarios.common import HOLD_GRIP
    from talon.sim import TalonSim

    def make(grip=HOLD_GRIP):
        sim = TalonSim()
        sim.reset()
        sim.set_grip(grip)
        sim.settle(0.5)
        return sim

    return make


def test_setpoint_law_matches_a_finite_difference_in_the_simulator(settled):
    from scenarios.common import HOLD_GRIP

    sim = settled()
    snap = sim.snapshot()
    smap = setpoint_map(snap)
    y0 = internal_force(smap)
    for dq in (FD_STEP, -FD_STEP):
        moved = settled()
        moved.set_grip(HOLD_GRIP + dq)
        moved.settle(FD_SETTLE)
        t1 = rb.GraspModel(moved.snapshot()).t
        measured = smap.E.T @ (t1 - smap.t0) - y0
        predicted = smap.B[:, 0] * dq
        assert abs(measured[0] - predicted[0]) <= FD_RTOL * abs(predicted[0])
        assert np.abs((t1 - smap.t) - smap.A[:, 0] * dq).max() <= FD_FORCE_ATOL


# ------------------------------------------------------------------ limits
def test_ball_interval_against_brute_force():
    rng = np.random.default_rng(0)
    s_grid = np.linspace(-30.0, 30.0, 600001)
    for _ in range(30):
        p = rng.normal(scale=5.0, size=3)
        a = rng.normal(size=3)
        r = rng.uniform(1.0, 12.0)
        lo, hi = _ball_interval(p, a, r)
        norms = np.linalg.norm(p[None] + s_grid[:, None] * a[None], axis=1)
        inside = s_grid[norms <= r]
        if inside.size:
            assert lo == pytest.approx(inside.min(), abs=2e-4) and hi == pytest.approx(inside.max(), abs=2e-4)
        else:  # no step meets the limit: the closest one
            assert lo == hi == pytest.approx(s_grid[np.argmin(norms)], abs=2e-4)


def _target(y):
    return SimpleNamespace(value=1.0, y_star=np.atleast_1d(np.asarray(y, dtype=float)), reason=None)


def test_holds_and_says_so_when_y_star_is_undefined(settled):
    sim = settled()
    snap = sim.snapshot()
    c = GripController("optimal", 0.6545)
    up = _target(internal_force(setpoint_map(snap)) + 5.0)
    c.update(snap, up, None, 0.0)
    c.update(snap, up, None, 0.001)
    moved = c.setpoint
    assert moved > 0.6545
    undefined = SimpleNamespace(value=None, y_star=None, reason="not immobilised")
    for k in range(3):
        assert c.update(snap, undefined, None, 0.002 + k * 1e-3) == moved
    assert c.last.status == "hold" and "not immobilised" in c.last.reason
    assert c.update(None, None, None, 0.01) == moved
    c.update(snap, _target(0.0), None, 0.011)
    events = [e["name"] for e in c.pop_events()]
    assert events == ["grip_hold", "grip_resume"]  # one hold for the whole spell, then resumed


def test_rate_limit_and_fixed_policy(settled):
    snap = settled().snapshot()
    cfg = GripConfig(gain=1.0, max_rate=0.5)
    c = GripController("optimal", 0.6545, config=cfg)
    c.update(snap, _target(1e3), None, 0.0)  # first update: no time elapsed, no move
    assert c.setpoint == 0.6545
    c.update(snap, _target(1e3), None, 0.004)
    assert c.setpoint == pytest.approx(0.6545 + 0.5 * 0.004) and c.last.limit == "rate"
    fixed = GripController("fixed", 0.6545)
    assert fixed.update(snap, _target(1e3), None, 0.004) == 0.6545 and fixed.last.y_now.size == 1


def test_bad_policy_and_config_are_clear_errors():
    with pytest.raises(ValueError, match="grip policy: got 'max'; must be one of fixed, optimal, optimal:pgr"):
        GripController("max", 0.6)
    with pytest.raises(ValueError, match="GripConfig.gain"):
        GripConfig(gain=0.0)


# ------------------------------------------------------------------ closed loop
def _inflated_pcr(factor):
    """PCR whose y* is ``factor`` times the engine's: a target far past every pad's f_max."""

    def pcr(grasp):
        r = rb.potential_contact_robustness(grasp)
        if r.y_star is None:
            return r
        return dataclasses.replace(r, y_star=r.y_star * factor)

    return pcr


@pytest.mark.slow
def test_controller_never_pushes_a_pad_past_f_max(tmp_path):
    from scenarios import get_scenario
    from talon.runner import run_scenario

    measures = (rb.contact_robustness, _inflated_pcr(4.0), rb.potential_grasp_robustness)
    s = run_scenario(
        get_scenario("hold"),
        rrd_path=tmp_path / "h.rrd",
        jsonl_path=tmp_path / "h.jsonl",
        duration=0.8,
        progress=False,
        measures=measures,
        grip_policy="optimal",
    )
    assert s.grip.limited.get("f_max", 0) > 0  # the target pushed the pads to their limit
    assert s.grip.setpoint_max > s.grip.setpoint_initial + 0.05  # it did squeeze hard
    assert s.max_force == 20.0
    assert s.peak_pad_force <= s.max_force + F_MAX_ATOL
    # the JSON lines and the recording carry y_now, y* and the commanded set-point
    import json

    from talon.outputs import read_rrd

    lines = [json.loads(x) for x in (tmp_path / "h.jsonl").read_text().splitlines()]
    assert len(lines) == s.analysed
    for a, b in zip(lines, lines[1:], strict=False):  # the set-point commanded at a step is applied at the next
        assert b["grip_setpoint"] == pytest.approx(a["grip"]["setpoint"], abs=1e-12)
    last = lines[-1]["grip"]
    assert last["policy"] == "optimal" and len(last["y_now"]) == len(last["y_star"]) == 1
    assert last["y_now"] == pytest.approx(s.grip.y_now) and last["setpoint"] == pytest.approx(s.grip.setpoint_final)
    temporal, _ = read_rrd(tmp_path / "h.rrd")
    for path in ("/grip/setpoint", "/grip/internal_force/y_now", "/grip/internal_force/y_star"):
        assert len(temporal[path]["step"]) == s.analysed


def test_step_response_settles_without_overshoot(settled):
    """A 5 N step of the target internal force: y_now rises to it without oscillating."""
    sim = settled()
    c = GripController("optimal", sim.grip_setpoint)
    y_start = internal_force(setpoint_map(sim.snapshot()))[0]
    target = y_start + 5.0
    ys, sps = [], []
    dt = sim.dt
    for k in range(300):
        sim.set_grip(c.setpoint)
        sim.step()
        snap = sim.snapshot()
        c.update(snap, _target(target), None, (k + 1) * dt)
        ys.append(c.last.y_now[0])
        sps.append(c.setpoint)
    ys = np.array(ys)
    err = (ys - target) / (target - y_start)
    assert err.max() <= SETTLE_TOLERANCE  # no overshoot beyond the band
    settled_at = np.flatnonzero(np.abs(err) > SETTLE_TOLERANCE)
    settle_time = (settled_at[-1] + 1) * dt if settled_at.size else 0.0
    assert settle_time <= 0.15  # sim time [s]: the loop's time constant is gain^-1 updates = 20 ms
    assert np.ptp(sps[-50:]) <= 1e-4  # the set-point has stopped moving
    assert np.all(np.diff(sps) >= -1e-9)  # monotone: no oscillation of the command


def test_never_opens_past_contact(settled):
    """A target far below (open the hand): every pad stays in contact, above the floor."""
    sim = settled()
    cfg = GripConfig()
    c = GripController("optimal", sim.grip_setpoint, config=cfg)
    n0 = sim.snapshot().n_contacts
    fn_min = math.inf
    for k in range(300):
        sim.set_grip(c.setpoint)
        sim.step()
        snap = sim.snapshot()
        c.update(snap, _target(-100.0), None, (k + 1) * sim.dt)
        assert snap.n_contacts == n0
        fn_min = min(fn_min, float((snap.forces * snap.normals).sum(axis=1).min()))
    assert c.last.limit == "contact"
    # The floor holds on the linear prediction, approached by a fraction of the gap: on the
    # default lumped contacts (no creep) the sensed normal force settles on it (0.5000 N measured;
    # before the gradual approach a pad lagging the set-point let go); on the soft contacts the
    # forces outside F_a creep and it dips below it (0.44 N), never to zero.
    assert fn_min >= cfg.contact_force_min - CONTACT_FLOOR_ATOL


# ------------------------------------------------------------------ command line
def test_cli_grip_policies_are_the_controllers():
    from talon.commands.run import GRIP_POLICY_CHOICES
    from talon.grip import GRIP_POLICIES

    assert GRIP_POLICY_CHOICES == GRIP_POLICIES


@pytest.mark.parametrize(
    "argv",
    [["run", "hold", "--grip-policy", "best"], ["compare-grip", "hold", "--optimal", "fixed"]],
)
def test_bad_grip_policy_is_a_one_line_error(argv, capsys):
    from talon.cli import main

    with pytest.raises(SystemExit) as exn:
        main(argv)
    assert exn.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "invalid choice" in err and "optimal:pgr" in err and "Traceback" not in err


@pytest.mark.slow
def test_compare_grip_bad_contact_model_is_a_one_line_error(capsys):
    from talon.cli import main
    from talon.model import CONTACT_MODELS

    assert main(["compare-grip", "hold", "--contact-model", "rigid"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == [
        "talon compare-grip: error: --contact-model: got 'rigid'; must be one of: " + ", ".join(CONTACT_MODELS)
    ]


def test_comparison_shows_a_pure_moment_event_by_its_moment():
    """The twist has no force: the table gives the moment CR reached zero at, not '0.00'."""
    from talon.commands.compare_grip import comparison_rows
    from talon.summary import Event, MeasureStats

    def summary(event):
        ms = MeasureStats(0.0, 0.1, 10, 2)
        return SimpleNamespace(
            measures=dict.fromkeys(("cr", "pcr", "pgr"), ms),
            events={"cr_zero": event},
            analysed=10,
            peak_pad_force=5.0,
            max_force=20.0,
            max_displacement=0.0,
            final_displacement=0.0,
            stopped_early=False,
            lost_force=None,
            peak_force=3.0,
            grip=None,
        )

    twist = Event("cr_zero", 5, 0.005, 0.0, 0.069, 0.0)
    pull = Event("cr_zero", 5, 0.005, 3.06, 0.0, 0.0)
    rows = dict(comparison_rows([summary(twist), summary(pull)]))
    assert rows["CR zero at force [N] (or moment)"] == ["0.069 N·m", "3.06"]
