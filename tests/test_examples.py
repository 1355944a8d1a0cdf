"""Every script in examples/ runs, each as a subprocess with a small duration, and prints or writes
what its docstring and docs/examples.md say."""

from __future__ import annotations

import ast
import importlib.util
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from grasps import random_grasp, two_finger_pinch

import robustness as rb

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
DOCS_PAGE = ROOT / "docs" / "examples.md"

EXAMPLE_TIMEOUT = 600.0
"""Wall-time limit of one example [s] (a loaded machine; the kernels come from numba's cache)."""
PRINTED_RTOL = 1e-5
"""Relative agreement of a value printed with 6 significant digits and the computed one [-]."""
BALANCE_ATOL = 1e-12
"""Residual of the built grasp's force and moment balance [N, N·m]."""
RUN_DURATION = "0.05"
"""Simulated time of the scenario the run example runs [s]: a few dozen analysed steps."""

TESTED = ("analyze_grasp_file.py", "grasp_in_code.py", "plot_pgr_trace.py", "run_scenario_from_python.py")
"""The examples this module runs (a new one must be added here and tested)."""


def _run(script: str, *args: str, cwd: Path, expect: int = 0) -> str:
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=EXAMPLE_TIMEOUT,
    )
    assert proc.returncode == expect, f"{script}: exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def _printed(out: str, name: str) -> float:
    """The value printed on the line ``NAME = value ...``."""
    match = re.search(rf"^{re.escape(name)}\s*=\s*(\S+)", out, flags=re.MULTILINE)
    assert match, f"no line '{name} = ...' in:\n{out}"
    return float(match.group(1))


def test_every_example_is_tested_documented_and_explained():
    scripts = sorted(p.name for p in EXAMPLES.glob("*.py"))
    assert scripts == sorted(TESTED)
    page = DOCS_PAGE.read_text(encoding="utf-8")
    for script in scripts:
        doc = ast.get_docstring(ast.parse((EXAMPLES / script).read_text(encoding="utf-8")))
        assert doc and "Usage" in doc, script  # says what it shows and how to run it
        assert f"examples/{script}" in page, script


def _check_analysis_printout(out: str, snapshot: rb.GraspSnapshot) -> None:
    expected = rb.analyze(snapshot)
    for result in (expected.cr, expected.pcr, expected.pgr):
        assert _printed(out, result.name) == pytest.approx(result.value, rel=PRINTED_RTOL)
    states = expected.pgr.states
    assert "PGR's contact states: " + ", ".join(f"{i}:{s}" for i, s in enumerate(states)) in out
    released = [f"contact {i} ({s})" for i, s in enumerate(states) if s != "stick"]
    line = next(line for line in out.splitlines() if line.startswith("PGR lets go of: "))
    assert line == "PGR lets go of: " + (", ".join(released) if released else "none (every contact sticks)")


@pytest.mark.slow
def test_analyze_grasp_file(tmp_path):
    # The shipped paper grasp by default ...
    out = _run("analyze_grasp_file.py", cwd=tmp_path)
    assert str(rb.paper_grasp_path()) in out and "(6 contacts" in out
    _check_analysis_printout(out, rb.load_snapshot(rb.paper_grasp_path()))
    # ... or the file named on the command line.
    path = tmp_path / "grasp.json"
    path.write_text(json.dumps(random_grasp(5, 4, q=2).to_dict()))
    out = _run("analyze_grasp_file.py", str(path), cwd=tmp_path)
    assert "(4 contacts, 2 joint(s))" in out
    _check_analysis_printout(out, rb.load_snapshot(path))
    # A grasp that is not immobilised: the reason, exit status 1.
    path.write_text(json.dumps(two_finger_pinch().to_dict()))
    out = _run("analyze_grasp_file.py", str(path), cwd=tmp_path, expect=1)
    assert "not immobilised" in out


def _load_example(script: str):
    spec = importlib.util.spec_from_file_location(script.removesuffix(".py"), EXAMPLES / script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_grasp_in_code(tmp_path):
    out = _run("grasp_in_code.py", cwd=tmp_path)
    example = _load_example("grasp_in_code.py")
    snap = example.box_grasp()
    # The grasp is what the docstring says: 3 contacts, 2 joints, the forces balance the weight.
    assert (snap.n_contacts, snap.n_joints) == (3, 2)
    r = snap.positions - snap.reference_point
    weight = np.array([0.0, 0.0, example.MASS * example.GRAVITY])
    np.testing.assert_allclose(snap.forces.sum(axis=0), weight, atol=BALANCE_ATOL)
    np.testing.assert_allclose(np.cross(r, snap.forces).sum(axis=0), np.zeros(3), atol=BALANCE_ATOL)
    # What it prints is the analysis of that grasp.
    analysis = rb.analyze(snap)
    for result in (analysis.cr, analysis.pcr, analysis.pgr):
        assert _printed(out, result.name) == pytest.approx(result.value, rel=PRINTED_RTOL)
    assert analysis.pcr.value <= analysis.pgr.value  # PGR's states include all-stick, whose value is PCR
    assert f"dim F_a = {analysis.pcr.internal_dim}" in out
    classical = rb.classical_metrics(snap)
    assert classical.force_closure
    assert _printed(out, "epsilon_l1") == pytest.approx(classical.epsilon_l1, rel=PRINTED_RTOL)


@pytest.mark.slow
def test_run_scenario_from_python(tmp_path):
    out = _run("run_scenario_from_python.py", "--duration", RUN_DURATION, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert "agree: yes" in out
    jsonl, rrd = tmp_path / "o" / "hold.jsonl", tmp_path / "o" / "hold.rrd"
    rows = [json.loads(line) for line in jsonl.read_text().splitlines()]
    pgr = [math.nan if r["pgr"] is None else r["pgr"] for r in rows]
    valued = [v for v in pgr if not math.isnan(v)]
    assert len(rows) > 1 and valued
    # The series it reports, from both readers, is the file's ...
    for source in ("JSON lines", "recording"):
        line = next(line for line in out.splitlines() if line.startswith(f"PGR from the {source}:"))
        match = re.search(r"(\d+) values, (\d+) with a value, minimum (\S+)", line)
        assert match, line
        assert (int(match.group(1)), int(match.group(2))) == (len(rows), len(valued))
        assert float(match.group(3)) == pytest.approx(min(valued), rel=PRINTED_RTOL)
    # ... and the recording, read by the project's own reader, holds the same series.
    from talon.outputs.readback import read_rrd

    temporal, _ = read_rrd(rrd)
    recorded = [math.nan if v is None else v[0] for v in temporal["/measures/pgr"]["Scalars:scalars"]]
    np.testing.assert_allclose(recorded, pgr, rtol=1e-12, equal_nan=True)


@pytest.mark.slow
def test_plot_pgr_trace(tmp_path):
    import matplotlib.image

    t = [0.002 * (k + 1) for k in range(6)]
    pgr = [0.5, 0.4, None, 0.3, 0.35, 0.45]
    lines = [
        json.dumps({"step": k, "t": t[k], "cr": 0.1, "pcr": None if v is None else 0.8 * v, "pgr": v})
        for k, v in enumerate(pgr)
    ]
    jsonl = tmp_path / "run.jsonl"
    jsonl.write_text("\n".join(lines) + "\n")
    png = tmp_path / "plots" / "pgr.png"
    out = _run("plot_pgr_trace.py", str(jsonl), str(png), cwd=tmp_path)
    assert f"wrote {png}: 6 points, PGR minimum 0.3" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = matplotlib.image.imread(png)
    assert image.shape[:2] == (400, 800)  # figsize (8, 4) at 100 dpi
    # The PGR line is drawn: pixels of matplotlib's tab:green (44, 160, 44).
    rgb = (image[:, :, :3] * 255).round()
    assert (np.abs(rgb - [44, 160, 44]).max(axis=2) <= 2).sum() > 100
