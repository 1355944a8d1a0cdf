"""Tests of the scenarios: profiles, registry, command line, and each scenario's physics.

The behavioural tests run short or coarsely analysed versions of the scenarios on the real
talon and check what the paper and physics say should happen: PGR dips under each of the
Figure 4 disturbances and recovers, PGR >= PCR at every analysed step, squeezing raises CR,
and during a pull-out CR reaches zero before the block really moves.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import scenarios
from scenarios import paper_disturbances as paper
from scenarios.base import Constant, Disturbance, Keyframes, Ramp, Scenario, ScenarioError, SmoothPulse
from talon.cli import main
from talon.outputs import MEASURE_ENTITIES, read_rrd
from talon.runner import BLOCK_MOVED_DISTANCE, format_summary, run_scenario

ROOT = Path(__file__).resolve().parents[1]

PGR_PCR_SLACK = 1e-9
"""PGR >= PCR - slack at every analysed step (the all-stick state is one of PGR's) [-]."""
DIP_FRACTION = 0.9
"""While a disturbance is held, PGR's median is below this fraction of its undisturbed value
(and every held sample below the undisturbed value itself) [-]."""
RECOVERY_RTOL = 0.05
"""After release, PGR's median returns to within this fraction of its undisturbed value [-]."""
SETTLE_MARGIN = 0.3
"""Time after a release before checking the recovery (the grasp re-settles) [s]."""
COARSE_PERIOD = 0.05
"""Analysis period of the behavioural tests, where per-step coverage is not the point [s]."""
HOLD_STILL = 1e-4
"""The block moves less than this while held without disturbance [m]."""


# ---------------------------------------------------------------- profiles (declarative base)
def test_smooth_pulse_rises_holds_and_releases():
    """A pulse is zero before and after, at its peak while held, monotone on its ramps."""
    p = SmoothPulse(start=1.0, rise=0.5, hold=0.25, fall=0.5, peak=3.0)
    t = np.linspace(0.0, 3.0, 3001)
    v = p(t)
    assert np.all(v[t <= 1.0] == 0.0) and np.all(v[t >= p.end] == 0.0)
    assert np.allclose(v[(t >= 1.5) & (t <= 1.75)], 3.0)
    assert np.all(np.diff(v[(t >= 1.0) & (t <= 1.5)]) >= 0) and np.all(np.diff(v[(t >= 1.75) & (t <= 2.25)]) <= 0)
    with pytest.raises(ScenarioError, match="rise"):
        SmoothPulse(0.0, 0.0, 1.0, 1.0)


def test_ramp_keyframes_constant():
    """Ramps hold their end values; keyframes interpolate linearly; constants are constant."""
    r = Ramp(1.0, 2.0, 0.0, 10.0)
    assert r(np.array([0.0, 1.0, 1.5, 2.0, 5.0])).tolist() == [0.0, 0.0, 5.0, 10.0, 10.0]
    k = Keyframes(((0.0, 1.0), (1.0, 3.0)))
    assert k(np.array([-1.0, 0.5, 2.0])).tolist() == [1.0, 2.0, 3.0]
    assert Constant(0.5)(np.zeros(4)).tolist() == [0.5] * 4
    with pytest.raises(ScenarioError):
        Keyframes(((1.0, 0.0), (0.0, 1.0)))


def test_scenario_sums_disturbances_and_validates():
    """The total wrench is the sum of the disturbances; bad fields raise ScenarioError."""
    a = Disturbance("a", (1, 0, 0, 0, 0, 0), Constant(2.0))
    b = Disturbance("b", (0, 0, 0, 0, 0, 1), Ramp(0.0, 1.0, 0.0, 1.0))
    sc = Scenario("x", "x", 1.0, Constant(0.6), (a, b))
    w = sc.disturbance_at(np.array([0.0, 0.5]))
    np.testing.assert_allclose(w, [[2, 0, 0, 0, 0, 0], [2, 0, 0, 0, 0, 0.5]])
    for bad in ({"duration": 0}, {"duration": float("nan")}, {"seed": -1}, {"analysis_period": 0.0}):
        with pytest.raises(ScenarioError):
            sc.with_options(**bad)


def test_paper_disturbances_are_four_and_released_one_by_one():
    """Four distinct disturbances, each back to zero before the next begins."""
    ds = paper.DISTURBANCES
    assert len(ds) == 4 and len({d.direction for d in ds}) == 4
    for prev, nxt in zip(ds, ds[1:], strict=False):
        assert prev.profile.end < nxt.profile.start
    assert ds[-1].profile.end < paper.SCENARIO.duration


# ---------------------------------------------------------------- registry and command line
def test_registry_names_and_files():
    """Every registered scenario has its own file, defines SCENARIO under that name, runs as a script."""
    assert set(scenarios.scenario_names()) >= {"hold", "paper-disturbances", "squeeze", "pull-out"}
    for name in scenarios.scenario_names():
        sc = scenarios.get_scenario(name)
        assert sc.name == name and sc.summary and "\n" not in sc.summary
        assert (ROOT / "scenarios" / f"{name.replace('-', '_')}.py").is_file()
    with pytest.raises(scenarios.UnknownScenarioError, match="available: hold"):
        scenarios.get_scenario("nope")


@pytest.mark.slow
def test_list_shows_one_line_each(capsys):
    """`talon run --list` prints one line per scenario with its summary."""
    assert main(["run", "--list"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [line.split()[0] for line in lines] == list(scenarios.scenario_names())


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["run", "nope"], "available: hold, paper-disturbances"),
        (["run"], "--list"),
        (["run", "hold", "--duration", "-1"], "--duration"),
        (["run", "hold", "--duration", "abc"], "--duration"),
        (["run", "hold", "--seed", "1.5"], "--seed"),
        (["run", "hold", "--analysis-period", "0"], "--analysis-period"),
        (["run", "hold", "--rrd", "."], "--rrd"),
        (["run", "hold", "--duration", "1e9"], "duration"),
    ],
)
def test_bad_input_is_one_line_and_status_2(argv, needle, capsys):
    """Unknown names and bad option values: one line on stderr naming the problem, exit 2."""
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err and "Traceback" not in err


@pytest.mark.slow
def test_unknown_option_is_one_line(capsys):
    """An unknown option: argparse's complaint on one line, exit status 2."""
    with pytest.raises(SystemExit) as exit_info:
        main(["run", "hold", "--bogus"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--bogus" in err


@pytest.mark.parametrize("option", ["--rrd", "--jsonl"])
def test_unwritable_output_is_one_line(option, tmp_path, capsys):
    """An output path that cannot be created: one line naming the option, exit 2, before anything
    is written (the other output is not created)."""
    bad = "/proc/no-such-dir/out." + ("rrd" if option == "--rrd" else "jsonl")
    argv = ["run", "hold", "--duration", "0.01", "--no-progress", option, bad]
    if option == "--jsonl":
        argv += ["--rrd", str(tmp_path / "ok.rrd")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and option in err and "Traceback" not in err
    assert not (tmp_path / "ok.rrd").exists()


@pytest.mark.slow
def test_script_bad_input_in_a_subprocess():
    """`python scenarios/pull_out.py --seed x`: one line, status 2, no traceback."""
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scenarios" / "pull_out.py"), "--seed", "x"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "--seed" in proc.stderr and "Traceback" not in proc.stderr


# ---------------------------------------------------------------- behaviour on the talon
def _rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def _pgr_pcr(rows):
    t = np.array([r["t"] for r in rows])
    pgr = np.array([np.nan if r["pgr"] is None else r["pgr"] for r in rows])
    pcr = np.array([np.nan if r["pcr"] is None else r["pcr"] for r in rows])
    return t, pgr, pcr


def assert_rrd_matches_jsonl(rrd: Path, rows: list[dict]) -> None:
    """The recording read back: one measure row per analysed step, equal to the JSON lines, and
    at every analysed step one force arrow per contact (the JSON lines list the contacts)."""
    temporal, _ = read_rrd(rrd)
    for name, entity in MEASURE_ENTITIES.items():
        got = np.array([v[0] for v in temporal[entity]["Scalars:scalars"]])
        want = np.array([np.nan if r[name] is None else r[name] for r in rows])
        np.testing.assert_array_equal(got, want)
        assert temporal[entity]["step"] == [r["step"] for r in rows]
    arrows = temporal["/world/forces"]
    per_step = dict(zip(arrows["step"], arrows["Arrows3D:vectors"], strict=True))
    for r in rows:
        if r["contacts"]:
            assert len(per_step[r["step"]]) == len(r["contacts"]), r["step"]
            forces = np.array([c["force"] for c in r["contacts"]])
            assert np.all(np.isfinite(forces))


@pytest.mark.slow
def test_hold_is_still_and_pgr_above_pcr(tmp_path):
    """Holding without disturbance: the block stays put, all six pads touch, PGR >= PCR > 0."""
    s = run_scenario(
        scenarios.get_scenario("hold"),
        rrd_path=tmp_path / "h.rrd",
        jsonl_path=tmp_path / "h.jsonl",
        duration=0.5,
        analysis_period=COARSE_PERIOD,
        progress=False,
    )
    rows = _rows(tmp_path / "h.jsonl")
    _, pgr, pcr = _pgr_pcr(rows)
    assert s.max_displacement < HOLD_STILL
    assert all(len(r["contacts"]) == 6 for r in rows)
    assert np.all(pcr > 0) and np.all(pgr >= pcr - PGR_PCR_SLACK)
    assert s.measures["pgr"].minimum == pytest.approx(pgr.min())
    assert_rrd_matches_jsonl(tmp_path / "h.rrd", rows)


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    summary = run_scenario(
        scenarios.get_scenario("paper-disturbances"),
        rrd_path=out / "p.rrd",
        jsonl_path=out / "p.jsonl",
        analysis_period=COARSE_PERIOD,
        progress=False,
    )
    return summary, _rows(out / "p.jsonl"), out / "p.rrd"


@pytest.mark.slow
def test_paper_figure4_pgr_dips_under_each_disturbance_and_recovers(paper_run):
    """Figure 4: PGR falls below its undisturbed value while each disturbance acts, then returns."""
    _, rows, _ = paper_run
    t, pgr, _ = _pgr_pcr(rows)
    first = paper.DISTURBANCES[0].profile
    baseline = np.median(pgr[t < first.start])
    assert baseline > 0
    for d in paper.DISTURBANCES:
        p = d.profile
        held = (t >= p.start + p.rise) & (t <= p.start + p.rise + p.hold)
        assert held.sum() >= 3
        assert np.nanmax(pgr[held]) < baseline, d.label
        assert np.median(pgr[held]) < DIP_FRACTION * baseline, d.label
        after = (t >= p.end + SETTLE_MARGIN) & (t <= p.end + paper.GAP)
        assert after.sum() >= 3
        assert np.median(pgr[after]) == pytest.approx(baseline, rel=RECOVERY_RTOL), d.label


@pytest.mark.slow
def test_paper_pgr_never_below_pcr_and_rrd_matches(paper_run):
    """PGR >= PCR at every analysed step; the .rrd measure series equal the JSON lines."""
    summary, rows, rrd = paper_run
    _, pgr, pcr = _pgr_pcr(rows)
    valued = ~np.isnan(pgr) & ~np.isnan(pcr)
    assert valued.all()
    assert np.all(pgr[valued] >= pcr[valued] - PGR_PCR_SLACK)
    assert_rrd_matches_jsonl(rrd, rows)
    assert summary.analysed == len(rows)
    assert summary.peak_force == pytest.approx(max(paper.PEAKS[k] for k in ("pull", "lateral", "push")))
    assert summary.max_displacement < BLOCK_MOVED_DISTANCE


@pytest.mark.slow
def test_squeeze_raises_cr(tmp_path):
    """Squeezing harder pushes the contacts into their cones: CR at the squeeze exceeds CR at hold."""
    from scenarios import squeeze

    s = run_scenario(
        scenarios.get_scenario("squeeze"),
        rrd_path=tmp_path / "s.rrd",
        jsonl_path=tmp_path / "s.jsonl",
        duration=2.5,
        analysis_period=COARSE_PERIOD,
        progress=False,
    )
    rows = _rows(tmp_path / "s.jsonl")
    t = np.array([r["t"] for r in rows])
    cr = np.array([r["cr"] for r in rows], dtype=float)
    fn = np.array([sum(np.dot(c["force"], c["normal"]) for c in r["contacts"]) for r in rows])
    hold, tight = t < 0.5, t > 2.0
    assert rows[-1]["grip_setpoint"] == pytest.approx(squeeze.SQUEEZE_GRIP)
    assert fn[tight].mean() > 1.5 * fn[hold].mean()  # the squeeze really loads the pads
    assert cr[tight].min() > cr[hold].max()
    assert s.max_displacement < BLOCK_MOVED_DISTANCE
    assert_rrd_matches_jsonl(tmp_path / "s.rrd", rows)


@pytest.mark.slow
def test_pull_out_reports_zero_crossings_and_when_the_block_moved(tmp_path):
    """Pull-out: events for CR, PCR, PGR reaching zero and the block moving 2 mm, in the summary
    and the JSON lines; CR (a sufficient condition) reaches zero before the block moves."""
    from scenarios import pull_out

    s = run_scenario(
        scenarios.get_scenario("pull-out"),
        rrd_path=tmp_path / "o.rrd",
        jsonl_path=tmp_path / "o.jsonl",
        analysis_period=COARSE_PERIOD,
        progress=False,
    )
    assert s.stopped_early and s.max_displacement > pull_out.LOST
    assert {"cr_zero", "pcr_zero", "pgr_zero", "block_moved"} <= set(s.events)
    moved = s.events["block_moved"]
    assert moved.displacement > BLOCK_MOVED_DISTANCE
    ramp = pull_out.SCENARIO.disturbances[0].profile
    assert moved.force == pytest.approx(float(ramp(np.array([moved.t]))[0]), rel=1e-9)
    assert s.events["cr_zero"].force < moved.force
    rows = _rows(tmp_path / "o.jsonl")
    assert_rrd_matches_jsonl(tmp_path / "o.rrd", rows)
    events = {e["name"]: e for r in rows for e in r.get("events", [])}
    assert set(events) == set(s.events)
    for name, ev in s.events.items():
        assert events[name]["force"] == pytest.approx(ev.force) and events[name]["step"] == ev.step
    table = format_summary(s)
    for name in ("cr_zero", "pcr_zero", "pgr_zero", "block_moved"):
        assert name in table


@pytest.mark.slow
def test_sensing_options_reach_the_sensor(tmp_path):
    """A scenario sensing in-plane forces only: every recorded contact force lies in the finger plane."""
    from scenarios import get_scenario
    from scenarios.base import Sensing

    sc = get_scenario("hold").with_options(
        sensing=Sensing(in_plane_only=True, force_noise=0.01), duration=0.05, analysis_period=0.01
    )
    run_scenario(sc, rrd_path=tmp_path / "s.rrd", jsonl_path=tmp_path / "s.jsonl", progress=False)
    forces = np.array([c["force"] for r in _rows(tmp_path / "s.jsonl") for c in r["contacts"]])
    assert forces.shape[0] > 0
    np.testing.assert_array_equal(forces[:, 2], 0.0)  # the finger plane is z = const
    assert np.abs(forces[:, :2]).max() > 0.1


def _imported_modules(path: Path) -> set[str]:
    """Every module a source file imports, anywhere in it (``__main__`` blocks and functions too)."""
    import ast

    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
    return names


def test_scenarios_import_nothing_from_the_commands():
    """Scenarios are declarative: no file of scenarios/ imports talon.commands (the CLI finds them
    through the registry, and a script reaches the CLI through talon.cli.scenario_main)."""
    files = sorted((ROOT / "scenarios").glob("*.py"))
    assert len(files) >= 5
    for path in files:
        bad = sorted(m for m in _imported_modules(path) if m == "talon.commands" or m.startswith("talon.commands."))
        assert not bad, f"{path.name} imports {bad}"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["hold", "paper-disturbances", "squeeze", "pull-out"])
def test_every_scenario_runs_as_a_script(name):
    """`python scenarios/NAME.py --help` works from the checkout: the script's own usage, exit 0."""
    script = ROOT / "scenarios" / f"{name.replace('-', '_')}.py"
    proc = subprocess.run([sys.executable, str(script), "--help"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"usage: scenarios/{script.name}") and f"'{name}'" in proc.stdout


@pytest.mark.slow
@pytest.mark.parametrize("argv", [["--bogus"], ["--rrd"], ["--duration"]])
def test_script_usage_errors_are_one_line(argv, capsys):
    """`python scenarios/NAME.py` with an unknown or incomplete option: one line, exit status 2."""
    from talon.cli import scenario_main

    with pytest.raises(SystemExit) as exc:
        scenario_main("hold", argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("scenarios/hold.py: error:")
