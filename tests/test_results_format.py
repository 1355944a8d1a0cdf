"""How results print: ``print(analysis)`` is the ``talon analyze`` table, ``repr`` is one short line;
the run summary names y* without calling the fixed grip's gap an error and prints a rounding zero as 0."""

from __future__ import annotations

import json

import numpy as np
import pytest

import robustness as rb
from robustness.results import Binding, CRResult, GraspAnalysis, PCRResult, PGRResult
from talon.cli import main
from talon.summary import MEASURE_ZERO, GripStats, MeasureStats, RunSummary, format_summary

REPR_MAX_CHARS = 200
"""Longest accepted one-line repr of a result [characters]."""

# The two-pinch grasp of tests/test_analyze_cli.py: contacts at (+-a, 0, 0), (0, +-b, 0),
# squeeze 5 N, each lifting a quarter of 1 kg, mu = 0.8, f_max = 20 N, one closing joint.
PINCH_FILE = {
    "contacts": [
        {"position": [0.05, 0, 0], "normal": [-1, 0, 0], "force": [-5, 0, 2.4525], "friction": 0.8, "max_force": 20},
        {"position": [-0.05, 0, 0], "normal": [1, 0, 0], "force": [5, 0, 2.4525], "friction": 0.8, "max_force": 20},
        {"position": [0, 0.04, 0], "normal": [0, -1, 0], "force": [0, -5, 2.4525], "friction": 0.8, "max_force": 20},
        {"position": [0, -0.04, 0], "normal": [0, 1, 0], "force": [0, 5, 2.4525], "friction": 0.8, "max_force": 20},
    ],
    "reference_point": [0, 0, 0],
    "hand_jacobian": [[-1], [0], [0], [1], [0], [0], [0], [-1], [0], [0], [1], [0]],
}  # fmt: skip


def _grasp_files(tmp_path):
    """The shipped paper grasp, the two-pinch grasp, the pinch without f_max (CR only) and a single
    contact (not immobilised)."""
    pinch = tmp_path / "pinch.json"
    pinch.write_text(json.dumps(PINCH_FILE))
    no_fmax = tmp_path / "no_fmax.json"
    without = [{k: v for k, v in c.items() if k != "max_force"} for c in PINCH_FILE["contacts"]]
    no_fmax.write_text(json.dumps(dict(PINCH_FILE, contacts=without)))
    single = tmp_path / "single.json"
    single.write_text(json.dumps({"contacts": PINCH_FILE["contacts"][:1]}))
    return [rb.paper_grasp_path(), pinch, no_fmax, single]


def _cli_output(capsys, path) -> str:
    capsys.readouterr()
    main(["analyze", str(path)])
    return capsys.readouterr().out


def test_print_of_an_analysis_is_the_cli_table(tmp_path, capsys):
    """For each file, ``talon analyze FILE`` prints a line about the grasp, then exactly
    ``str(rb.analyze(snapshot))``, then the classical metrics."""
    for path in _grasp_files(tmp_path):
        snap = rb.load_snapshot(path)
        text = str(rb.analyze(snap))
        out = _cli_output(capsys, path)
        head, rest = out.split("\n\n", 1)
        assert head.startswith(f"Grasp: {snap.n_contacts} contacts,") and "\n" not in head
        assert rest.startswith(text + "\n\nClassical metrics"), (path, out)


def test_print_of_the_paper_analysis_reads_as_a_table(paper_snapshot):
    """The paper grasp: a row per measure with its value, the PGR search and one row per contact."""
    a = rb.analyze(paper_snapshot)
    lines = str(a).splitlines()
    assert lines[0].split() == ["measure", "value", "d_min", "[N]", "sigma_max", "binding", "constraint"]
    for res, line in zip((a.cr, a.pcr, a.pgr), lines[1:4], strict=True):
        assert line.split()[:2] == [res.name, format(res.value, ".6g")]
        assert line.endswith(f"contact {res.binding.contact} {res.binding.constraint}")
    assert f"PGR search: {3**6} states" in str(a)
    rows = lines[-6:]
    assert [r.split()[:2] for r in rows] == [[str(i), s] for i, s in enumerate(a.pgr.states)]
    assert "array(" not in str(a)


def test_print_of_each_measure(paper_snapshot):
    """``str`` of CR, PCR, PGR: the table's heading and the measure's row as in the whole table;
    PCR adds y*, PGR its search and states."""
    a = rb.analyze(paper_snapshot)
    whole = str(a).splitlines()
    for res, row in zip((a.cr, a.pcr, a.pgr), whole[1:4], strict=True):
        lines = str(res).splitlines()
        assert lines[:2] == [whole[0], row]
    assert "y* = [" in str(a.pcr) and "PGR search" not in str(a.pcr)
    assert "PGR search" in str(a.pgr) and str(a.pgr).splitlines()[-1].split()[:2] == ["5", a.pgr.states[5]]
    assert str(a.cr).splitlines()[-1].split()[0] == "5"  # CR: the per-contact distances, no states


def test_repr_is_one_short_line(paper_snapshot):
    """``repr`` of the analysis and of each measure: one line under 200 characters naming the values
    (the old dataclass dump was 3,660 characters of raw arrays)."""
    a = rb.analyze(paper_snapshot)
    for obj in (a, a.cr, a.pcr, a.pgr):
        r = repr(obj)
        assert "\n" not in r and len(r) < REPR_MAX_CHARS and "array(" not in r, r
    assert repr(a).startswith(f"GraspAnalysis(cr={a.cr.value:.4g}, pcr={a.pcr.value:.4g}, pgr={a.pgr.value:.4g}, ")
    assert "n=6 contacts" in repr(a) and ",".join(a.pgr.states) in repr(a)
    assert repr(a.cr).startswith(f"CRResult(value={a.cr.value:.4g}, ")
    assert f"checked={a.pgr.states_checked}/{3**6}" in repr(a.pgr)


def _hand_built(n: int, states: tuple[str, ...]) -> GraspAnalysis:
    """CR 0.5, PCR 0.75, PGR 1 of ``n`` contacts, every distance 1 N, forces (3, 4, 0) N (|p| = 5 N)."""
    common = dict(
        immobilised=True,
        reason=None,
        sigma_max=2.0,
        binding=Binding(0, "friction", 1.0),
        distances=np.ones((n, 3)),
        forces=np.tile([3.0, 4.0, 0.0], (n, 1)),
    )
    cr = CRResult(value=0.5, d_min=1.0, **common)
    pcr = PCRResult(value=0.75, d_min=1.5, y_star=np.array([2.0]), internal_dim=1, **common)
    pgr = PGRResult(
        value=1.0, d_min=2.0, y_star=np.array([3.0]), internal_dim=1, states=states, states_total=3**n,
        states_checked=5, states_feasible=4, states_solved=3, **common,
    )  # fmt: skip
    return GraspAnalysis(cr, pcr, pgr, n)


def test_table_of_a_hand_built_analysis():
    """Every line of the table of known values, written out by hand."""
    a = _hand_built(2, ("stick", "detach"))
    assert str(a).splitlines() == [
        "measure          value   d_min [N]   sigma_max  binding constraint",
        "CR                 0.5           1           2  contact 0 friction",
        "PCR               0.75         1.5           2  contact 0 friction",
        "PGR                  1           2           2  contact 0 friction",
        "",
        "Controllable internal forces: dim F_a = 1; PCR maximiser y* = [2.0]",
        "PGR search: 9 states, 5 checked (eq. 12), 4 feasible, 3 inner problems solved",
        "",
        "contact  PGR state       d_c       d_f   |p| [N]   (measured forces)",
        "0            stick         1         1         5",
        "1           detach         1         1         5",
    ]
    assert repr(a) == "GraspAnalysis(cr=0.5, pcr=0.75, pgr=1, n=2 contacts, states=stick,detach)"


def test_repr_of_many_contacts_counts_the_states():
    """Fourteen contacts: the states are counted, the line stays short."""
    a = _hand_built(14, ("stick", "slip", "detach", "stick") * 3 + ("stick", "stick"))
    for obj in (a, a.pgr):
        r = repr(obj)
        assert "\n" not in r and len(r) < REPR_MAX_CHARS, r
        assert "states=8 stick/3 slip/3 detach" in r


def test_not_immobilised_prints_why():
    """A result without a value prints (and reprs) the reason."""
    n = 1
    cr = CRResult(
        value=None, immobilised=False, reason="not immobilised: rank", sigma_max=None, d_min=None, binding=None,
        distances=np.full((n, 3), np.nan), forces=np.zeros((n, 3)),
    )  # fmt: skip
    assert str(cr) == "CR: not immobilised: rank"
    assert repr(cr) == "CRResult(value=None, reason='not immobilised: rank')"
    assert str(GraspAnalysis(cr, None, None, n)) == "Result: not immobilised: rank"


# ---------------------------------------------------------------------- the run summary
def _summary(policy: str, y_now: float, y_star: float, cr_min: float) -> RunSummary:
    ms = MeasureStats(0.0287, 0.0287, 10, 0)
    grip = GripStats(
        y_now=[y_now], y_star=[y_star], tracking_error=abs(y_now - y_star) / abs(y_star), setpoint_initial=0.6,
        setpoint_final=0.6, setpoint_min=0.6, setpoint_max=0.6, updates=10, held=0, limited={},
    )  # fmt: skip
    return RunSummary(
        scenario="hold", sim_duration=0.05, steps=50, analysed=10, dt=1e-3, wall_time=1.0, real_time_factor=0.05,
        step_cost=0.02, analysis_cost=0.01, measures={"cr": MeasureStats(cr_min, 0.0287, 10, 1), "pcr": ms, "pgr": ms},
        peak_force=0.0, peak_moment=0.0, max_displacement=0.0, final_displacement=0.0, grip_policy=policy, grip=grip,
    )  # fmt: skip


def _line(text: str, start: str) -> str:
    (line,) = [ln for ln in text.splitlines() if ln.startswith(start)]
    return line


def test_fixed_grip_reports_y_star_without_an_error():
    """The fixed grip tracks nothing: y_now and PCR's y* are given, the gap is not called an error."""
    line = _line(format_summary(_summary("fixed", 12.344, 26.678, 0.01)), "internal force")
    assert "y_now [12.344] N" in line and "PCR's y* [26.678] N" in line
    assert "error" not in line and "%" not in line and "not tracked" in line


@pytest.mark.parametrize(("policy", "tracked"), [("optimal", "PCR's y*"), ("optimal:pgr", "PGR's y*")])
def test_a_tracking_grip_reports_its_error(policy, tracked):
    """A controller that tracks y*: the gap is its tracking error, |12.344 - 26.678| / 26.678 = 53.7 %."""
    line = _line(format_summary(_summary(policy, 12.344, 26.678, 0.01)), "internal force")
    assert f"{tracked} [26.678] N" in line and "tracking error 53.7%" in line


def test_values_within_rounding_of_zero_print_as_zero():
    """CR min -9.647e-17 (a solver's exact zero) prints as 0; MEASURE_ZERO is the bound; a real
    negative value and a value just above the bound keep their digits; a rounded -0.0001 N is 0.000."""
    for v in (-9.647e-17, 0.0, MEASURE_ZERO, -MEASURE_ZERO):
        row = _line(format_summary(_summary("fixed", 12.344, 26.678, v)), "CR ")
        assert row.split()[1] == "0", (v, row)
    for v, shown in ((2 * MEASURE_ZERO, "2e-09"), (-0.5, "-0.5")):
        assert _line(format_summary(_summary("fixed", 12.344, 26.678, v)), "CR ").split()[1] == shown
    line = _line(format_summary(_summary("fixed", -1e-4, 26.678, 0.0)), "internal force")
    assert "y_now [0.000] N" in line
