"""The validation study: event detection in closed form, the force distribution, Dask, the summary."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import numpy as np
import pytest

from talon.contacts import PadContactReader
from talon.studies.validation import (
    CONE_RTOL,
    LOSS_DISTANCE,
    TABLE_COLUMNS,
    GraspVariant,
    StudyConfig,
    Task,
    execute,
    force_distribution_check,
    ramp_events,
    read_table,
    settle,
    summarise,
    write_table,
)
from talon.studies.validation.table import COLUMN_TYPES

GRAVITY = 9.81
"""[m/s^2]"""

SLIP_RTOL = 0.02
"""Agreement of the detected slip with μ f_n: the cone tolerance plus MuJoCo's soft friction [-]."""

FD_RTOL = 0.25
"""Largest accepted relative error of the force distribution under a small pull [-]."""

SLAB_XML = """
<mujoco>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10" gravity="0 0 -{g}"/>
  <default><geom friction="{mu} 0.005 0.0001" solref="0.005 1" solimp="0.95 0.99 0.001"/></default>
  <worldbody>
    <geom name="pad" type="plane" size="1 1 0.1"/>
    <body name="block" pos="0 0 0.01">
      <freejoint/>
      <geom name="block" type="box" size="0.05 0.05 0.01" mass="{mass}"/>
    </body>
  </worldbody>
</mujoco>
"""


class SlabSim:
    """A block on one frictional plane: the members of the simulator contract a ramp uses, and
    no more (the test double shows the ramp needs nothing else of a simulator)."""

    def __init__(self, mu: float, mass: float) -> None:
        m = self.model = mujoco.MjModel.from_xml_string(SLAB_XML.format(g=GRAVITY, mu=mu, mass=mass))
        d = self.data = mujoco.MjData(m)
        for _ in range(500):
            mujoco.mj_step(m, d)
        G = mujoco.mjtObj.mjOBJ_GEOM
        self.reader = PadContactReader(m, [mujoco.mj_name2id(m, G, "pad")], [mujoco.mj_name2id(m, G, "block")])
        self.body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "block")
        self.dt = float(m.opt.timestep)

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            mujoco.mj_step(self.model, self.data)

    def sensed_contact_arrays(self):
        return self.reader.read_arrays(self.data)

    def set_disturbance(self, w) -> None:
        self.data.xfrc_applied[self.body] = w

    def block_position(self) -> np.ndarray:
        return self.data.xpos[self.body].copy()

    block_com = block_position

    def object_pose_in_palm(self):
        """The block's pose in the world (the plane is the "palm")."""
        return self.data.xipos[self.body].copy(), self.data.xquat[self.body].copy()

    def sliding_speeds(self, c) -> np.ndarray:
        """The block's tangential speed at each contact point (the plane does not move), from
        ``mj_objectVelocity`` (an independent route from the simulator's ``cvel``)."""
        v = np.empty(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, self.body, v, 0)
        point = v[3:] + np.cross(v[:3], c.position - self.data.xipos[self.body])
        tangential = point - (point * c.normal).sum(axis=1)[:, None] * c.normal
        return np.linalg.norm(tangential, axis=1)


@pytest.mark.parametrize(("mu", "mass"), [(0.5, 1.0), (1.0, 0.4)])
def test_block_pulled_sideways_slips_at_mu_fn(mu, mass):
    sim = SlabSim(mu, mass)
    fn = float(sim.sensed_contact_arrays().force[0] @ [0, 0, 1])
    assert fn == pytest.approx(mass * GRAVITY, rel=1e-6)  # settled: the normal force is the weight
    pull = np.array([1.0, 0, 0, 0, 0, 0])  # 1 N per unit s, along x, at the centre of mass
    ev = ramp_events(sim, pull, rate=2.0, cap=10)
    limit = mu * fn
    # The cone is reached within its tolerance just below μ f_n ...
    assert ev.s_slip == pytest.approx((1 - CONE_RTOL) * limit, rel=SLIP_RTOL)
    assert ev.s_slip <= limit
    # ... the block then slides ...
    assert ev.s_slip <= ev.s_slide <= (1 + SLIP_RTOL) * limit
    # ... driven by the excess force r t beyond μ f_n, it has moved x = r t^3 / (6 m) after t:
    # lost (x = LOSS_DISTANCE) at s = μ f_n + r (6 m LOSS_DISTANCE / r)^(1/3).
    rate = 2.0
    expected_loss = limit + rate * (6 * mass * LOSS_DISTANCE / rate) ** (1 / 3)
    assert ev.s_loss == pytest.approx(expected_loss, rel=SLIP_RTOL)
    assert ev.loss_kind == "moved"


def test_a_ramp_below_the_friction_limit_is_censored():
    limit = 0.5 * 1.0 * GRAVITY
    pull = np.array([1.0, 0, 0, 0, 0, 0])
    ev = ramp_events(SlabSim(0.5, 1.0), pull, rate=4.0, cap=0.8 * limit)
    assert ev.s_slip is None and ev.s_slide is None and ev.s_loss is None and ev.s_detach is None
    assert ev.s_end == pytest.approx(0.8 * limit)


def test_force_distribution_matches_the_stiffness_model_for_a_small_pull():
    task = Task(GraspVariant(2.5, 0.78), 0, (0.0, 1.0, 0.0, 0.0, 0.0, 0.0))
    sim, snap, pads, ws = settle(task)
    before = sim.data.qpos.copy()
    err = force_distribution_check(sim, snap, pads, 0.05 * ws * np.asarray(task.direction))
    assert err < FD_RTOL
    np.testing.assert_array_equal(sim.data.qpos, before)  # the simulator's state is restored
    # A large pull (beyond where the first pad reaches its cone) departs from the linear model.
    assert force_distribution_check(sim, snap, pads, 5.0 * ws * np.asarray(task.direction)) > err


def _strip(rows):
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]


def test_dask_with_two_workers_gives_the_same_table_as_one(tmp_path):
    config = StudyConfig(variants=(GraspVariant(2.5, 0.78),), n_directions=2, seed=3, cap=3.0, quasi_static=0)
    tasks = config.tasks()
    one = execute(tasks, workers=1, progress=False)
    two = execute(tasks, workers=2, progress=False)
    assert _strip(one) == _strip(two)
    write_table(one, tmp_path / "a.csv")
    write_table(two, tmp_path / "b.csv")
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()
    # The table reads back as written; the ramps capped at s = 3 are censored, not numbers.
    back = read_table(tmp_path / "a.csv")
    assert [r["s_loss"] for r in back] == [r["s_loss"] for r in one]
    assert all(r["s_end"] <= 3.0 for r in back)
    # The row of a task is the table's schema (and its wall time); each cell reads back as its type.
    assert all(set(r) == set(TABLE_COLUMNS) | {"wall_time"} for r in one)
    assert _strip(back) == _strip(one)
    assert all(isinstance(r[c], COLUMN_TYPES[c]) for r in back for c in TABLE_COLUMNS if r[c] is not None)
    # A row gives its task back (what --from-table re-runs for the recording).
    for r, t in zip(back, tasks, strict=True):
        again = Task.of_row(r)
        assert (again.direction_index, again.direction, again.rate, again.cap, again.analysis_period) == (
            t.direction_index, t.direction, t.rate, t.cap, t.analysis_period
        )  # fmt: skip
        assert (again.variant.squeeze, again.variant.friction, again.grip_policy) == (2.5, 0.78, "fixed")


def _row(grasp, direction, cr, pgr, s_slip, s_loss, s_end=30.0):
    return {
        "grasp": grasp, "squeeze_deg": 1.0, "friction": 0.5, "contacts": 6, "direction": direction,
        "cr": cr, "pcr": cr, "pgr": pgr, "epsilon_l1": cr / 10, "sigma_min_g": 0.5, "isotropy_g": 0.2,
        "length": 0.05, "fd_rel_error": 0.1, "s_slip": s_slip, "s_loss": s_loss, "s_end": s_end,
        "s_cr0": None, "s_pcr0": None, "s_pgr0": None, "rate": 10.0, "cap": 30.0, "analysis_period": 0.01,
    }  # fmt: skip


def test_summary_counts_violations_and_keeps_censored_ramps_out_of_the_numbers():
    rows = [
        _row("a", 0, cr=1.0, pgr=2.0, s_slip=0.5, s_loss=4.0),  # a violation of Proposition 1
        _row("a", 1, cr=1.0, pgr=2.0, s_slip=3.0, s_loss=None),  # loss censored at the cap
        _row("b", 0, cr=2.0, pgr=3.0, s_slip=4.0, s_loss=6.0),
        _row("c", 0, cr=3.0, pgr=9.0, s_slip=5.0, s_loss=8.0),
    ]
    s = summarise(rows)
    a = s["per_grasp"][0]
    assert a["prop1_violations"] == 1 and a["violations"][0]["shortfall"] == pytest.approx(0.5)
    assert a["min_slip_over_cr"] == pytest.approx(0.5)
    assert a["loss_censored"] == 1 and a["mean_s_loss"] == 4.0  # the censored ramp is no number
    assert not s["proposition_1"]["holds"]
    assert s["per_grasp"][2]["pgr_below_every_loss"] is False  # PGR 9 above the loss at 8
    # CR ranks the three grasps as min s_loss does: rank correlation 1.
    assert s["spearman"]["cr"]["min_s_loss_capped"]["rho"] == pytest.approx(1.0)


@pytest.mark.slow
def test_validate_bad_option_is_one_line(capsys):
    from talon.cli import main

    assert main(["validate", "--directions", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--directions" in err[0]


@pytest.mark.slow
def test_robustness_imports_no_simulator_plotting_or_cluster():
    code = (
        "import sys, robustness, robustness.classical; "
        "bad = [m for m in ('mujoco', 'rerun', 'dask', 'distributed', 'matplotlib') if m in sys.modules]; "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_directions_are_unit_and_seeded():
    from talon.studies.validation import directions

    a, b = directions(5, 1), directions(8, 1)
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), 1.0, rtol=1e-12)
    np.testing.assert_array_equal(a, b[:5])  # a larger study extends a smaller one
    assert not np.allclose(directions(5, 2), a)


@pytest.mark.slow
def test_from_table_recomputes_the_summary_and_draws_the_figures(tmp_path):
    import json

    from talon.studies.validation import resummarise

    rows = [
        _row("a", 0, cr=1.0, pgr=2.0, s_slip=0.5, s_loss=4.0),
        _row("a", 1, cr=1.0, pgr=2.0, s_slip=3.0, s_loss=None),
        _row("b", 0, cr=2.0, pgr=3.0, s_slip=4.0, s_loss=6.0),
        _row("c", 0, cr=3.0, pgr=9.0, s_slip=5.0, s_loss=8.0),
    ]
    for r in rows:
        for c in TABLE_COLUMNS:
            r.setdefault(c, 0.0 if c.startswith("u") else None)
    write_table(rows, tmp_path / "results.csv")
    summary = resummarise(tmp_path)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["proposition_1"]["violations"] == summary["proposition_1"]["violations"] == 1
    assert on_disk["worst"]["grasp"] == "a" and on_disk["worst"]["direction"] == 0  # the violation
    for name in ("predicted_vs_actual.png", "rank_correlation.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
@pytest.mark.parametrize("model", ["lumped", "soft"])
def test_contact_model_option_reaches_the_simulator(model, monkeypatch):
    """``--contact-model`` is in every grasp of the study, and ``make_sim`` builds that scene."""
    import talon.studies.validation as tv
    from talon.cli import main
    from talon.studies.validation import task

    seen = {}

    def fake_run_study(config, out, **kw):
        seen["config"] = config
        return summarise([_row("a", 0, cr=1.0, pgr=2.0, s_slip=3.0, s_loss=4.0)])

    monkeypatch.setattr(tv, "run_study", fake_run_study)
    assert main(["validate", "--quick", "--contact-model", model, "--no-progress", "--out", "unused"]) == 0
    variants = seen["config"].variants
    assert variants and all(v.contact_model == model for v in variants)
    built = []

    def factory(**kwargs):
        from talon.sim import TalonSim

        built.append(kwargs)
        return TalonSim(**kwargs)

    sim = task.make_sim(variants[0], factory)
    assert built == [{"contact_model": model}] and sim.contact_model == model
    assert task.study_contact_model(sim, variants[0]) == model


@pytest.mark.parametrize("model", ["lumped", "soft"])
def test_study_friction_and_grip_reach_the_contacts_of_either_scene(model):
    """MuJoCo's own contacts (not only the geoms we wrote) carry the study's friction, and the
    thumb holds the study's set-point, on both scenes (their pads and block geoms differ)."""
    mu = 0.5
    variant = GraspVariant(1.0, mu, model)
    sim, _, pads, _ = settle(Task(variant, 0, (1.0, 0.0, 0.0, 0.0, 0.0, 0.0)))
    assert len(pads) > 0
    hand_block = [
        c
        for c in sim.data.contact[: sim.data.ncon]
        if {int(c.geom1), int(c.geom2)} & set(sim.ids.pads) and {int(c.geom1), int(c.geom2)} & set(sim.ids.block_geoms)
    ]
    assert hand_block, "no pad touches the block"
    assert all(c.friction[0] == pytest.approx(mu, rel=1e-12) for c in hand_block)
    assert sim.grip_setpoint == pytest.approx(np.radians(36.0), rel=1e-12)


@pytest.mark.slow
def test_worst_ramp_recording_holds_every_step_of_the_ramp(tmp_path):
    """``record_ramp`` writes the ramp it re-runs, one recorded step per simulated step."""
    from talon.outputs import read_rrd
    from talon.studies.validation import record_ramp

    task = Task(GraspVariant(2.5, 0.78), 0, (0.0, 1.0, 0.0, 0.0, 0.0, 0.0), cap=0.2, force_check=False)
    row = record_ramp(task, tmp_path / "worst.rrd")
    temporal, _ = read_rrd(tmp_path / "worst.rrd")
    steps = {int(k) for cols in temporal.values() for k in cols.get("step", [])}
    # Every ramp step is recorded, and the measures' sample at s = 0 one step before the first.
    assert row["steps"] > 0 and len(steps) == max(steps) - min(steps) + 1 == row["steps"] + 1


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["validate", "--grip-policy", "greedy"], "--grip-policy"),
        (["validate", "--grip-policy", ""], "--grip-policy"),
        (["validate", "--from-table", "--grip-policy", "optimal", "--out", "."], "--grip-policy"),
    ],
)
def test_validate_bad_grip_policy_is_one_line(argv, option, capsys, tmp_path, monkeypatch):
    from talon.cli import main

    monkeypatch.chdir(tmp_path)
    if "--from-table" in argv:
        (tmp_path / "results.csv").write_text("grasp\n")
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option in err[0] and "Traceback" not in err[0]


MAX_RATE_SLACK = 1e-12
"""Rounding allowed on the controller's set-point travel against its rate limit [rad]."""


@pytest.mark.slow
def test_optimal_grip_study_records_its_policy_and_does_not_depend_on_workers(tmp_path):
    """A tiny study with the optimal grip: every row, the summary and the report name the policy;
    the grasp at s = 0 is the fixed study's (same predictions), the controller moved the set-point
    by no more than its rate limit allows over the ramp, and two Dask workers give the table of one."""
    import json

    from talon.grip import DEFAULT_MAX_RATE
    from talon.studies.validation import format_report, run_study

    base = StudyConfig(variants=(GraspVariant(2.5, 0.78),), n_directions=2, seed=3, cap=3.0, quasi_static=0)
    optimal = replace_policy(base, "optimal")
    summary = run_study(optimal, tmp_path, workers=1, progress=False, record=False)
    rows = read_table(tmp_path / "results.csv")
    assert [r["grip_policy"] for r in rows] == ["optimal", "optimal"]
    assert summary["grip_policies"] == ["optimal"]
    assert json.loads((tmp_path / "summary.json").read_text())["grip_policies"] == ["optimal"]
    assert "grip: optimal" in format_report(summary).splitlines()[0]
    fixed = execute(base.tasks(), workers=1, progress=False)
    q0 = np.radians(35.0 + 2.5)
    for f, o in zip(fixed, rows, strict=True):
        assert f["grip_policy"] == "fixed" and f["setpoint_min"] == f["setpoint_max"] == pytest.approx(q0)
        assert f["grip_updates"] is None
        for k in ("cr", "pcr", "pgr", "epsilon_l1", "contacts"):
            assert o[k] == f[k]  # the same settled grasp: the controller starts with the ramp
        duration = o["steps"] * 1e-3  # [s], one 1 ms step per ramp step
        assert o["grip_updates"] == o["steps"] // 10 + 1  # every analysed step (10 ms), s = 0 included
        assert o["setpoint_min"] == pytest.approx(q0, abs=MAX_RATE_SLACK)  # it squeezes, never opens here
        assert 0.0 < o["setpoint_max"] - q0 <= DEFAULT_MAX_RATE * duration + MAX_RATE_SLACK
    two = execute(optimal.tasks(), workers=2, progress=False)
    write_table(two, tmp_path / "two.csv")
    assert (tmp_path / "two.csv").read_text() == (tmp_path / "results.csv").read_text()


def replace_policy(config, policy):
    from dataclasses import replace

    return replace(config, grip_policy=policy)


# ---------------------------------------------------------------------- the quasi-static protocol's study


def _prow(grasp, direction, kind="random", **events):
    row = _row(grasp, direction, cr=1.0, pgr=2.0, s_slip=events.pop("s_slip", 3.0), s_loss=events.pop("s_loss", 5.0))
    row.update({"direction_kind": kind, **{f"u{i}": float(i == direction % 6) for i in range(6)}, **events})
    return row


def test_quasi_static_subset_has_every_grasp_and_its_worst_directions():
    config = StudyConfig(variants=(GraspVariant(1.0, 0.5), GraspVariant(5.0, 1.0)), n_directions=4,
                         adversarial=True, quasi_static=2)  # fmt: skip
    names = [v.name for v in config.variants]
    rows = []
    for g in names:
        rows += [
            _prow(g, 0), _prow(g, 1, s_slip=1.5), _prow(g, 2, s_loss=2.5), _prow(g, 3, s_slip=None, s_detach=1.2),
            _prow(g, -1, "min_s_lin", s_slip=2.0), _prow(g, -2, "+sv1"), _prow(g, -3, "-sv1"),
        ]  # fmt: skip
    picked = config.quasi_static_tasks(rows)
    keys = {(t.variant.name, t.direction_index) for t in picked}
    for g in names:
        assert (g, -1) in keys  # the linear model's worst direction
        assert (g, 3) in keys  # the smallest min(s_slip, s_detach) / CR: a detachment at 1.2
        assert (g, 2) in keys  # the smallest s_loss
    assert all(t.refinement == 0.5 and not t.force_check for t in picked)
    assert len(keys) == len(picked)  # no run twice
    assert len(picked) <= 2 * 3 + 2  # three worst per grasp, two random extras (one may be a worst one)
    for t in picked:  # the direction run is the row's, adversarial ones included
        r = next(r for r in rows if (r["grasp"], r["direction"]) == (t.variant.name, t.direction_index))
        assert t.direction == tuple(r[f"u{i}"] for i in range(6))


def test_proposition_1_counts_a_detachment_before_cr_and_moved_is_not_lost():
    rows = [
        _prow("a", 0, s_slip=None, s_detach=0.6, s_moved=0.8, s_loss=None),  # detached below CR = 1
        _prow("a", 1, s_slip=1.5, s_moved=2.0, s_loss=4.0),  # moved at 2, lost at 4
        _prow("a", 2, s_slip=1.5, s_moved=4.0, s_loss=4.0),  # moved as it was lost
    ]
    s = summarise(rows)
    a = s["per_grasp"][0]
    assert a["prop1_violations"] == 1 and a["violations"][0]["shortfall"] == pytest.approx(0.4)
    assert a["min_first_over_cr"] == pytest.approx(0.6)
    assert a["moved"] == 3 and a["moved_not_lost"] == 2
    assert s["loss_vs_moved"] == {"moved": 3, "moved_not_lost": 2, "lost": 2}


def test_quasi_static_check_allows_the_larger_of_2_percent_and_twice_the_bisection_tolerance():
    from talon.studies.validation import BISECTION_TOL, quasi_static_report

    small, large = 0.01, 10.0  # 2 % of 0.01 is below 2 BISECTION_TOL; 2 % of 10 is above
    base = [_prow("a", 0, s_slip=small, s_loss=large)]
    ok = [_prow("a", 0, s_slip=small + 1.9 * BISECTION_TOL, s_loss=large * 1.019)]
    bad_slip = [_prow("a", 0, s_slip=small + 2.1 * BISECTION_TOL, s_loss=large)]
    bad_loss = [_prow("a", 0, s_slip=small, s_loss=large * 1.021)]
    assert quasi_static_report(base, ok)["quasi_static"]
    assert not quasi_static_report(base, bad_slip)["quasi_static"]
    assert not quasi_static_report(base, bad_loss)["quasi_static"]
    censored = [_prow("a", 0, s_slip=small, s_loss=None)]
    assert quasi_static_report(base, censored)["failed_events"] == 1
