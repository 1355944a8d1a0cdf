"""``talon snapshot``: settles the paper's scene and writes a snapshot ``talon analyze`` can read."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from robustness.snapshot_file import load_snapshot
from talon.cli import main

SETTLE = "0.3"  # [s] short settle: the grasp is at rest well before
PAPER_POSITIONS = (
    np.array([[-5.2, 7.2, 0], [-5.2, 8.9, 0], [5.2, 7.2, 1.6], [5.2, 8.9, 1.6], [5.2, 7.2, -1.6], [5.2, 8.9, -1.6]])
    / 100
)  # [m] the paper's table, hand frame = world frame of the scene
POSITION_TOL = 0.003  # [m]
EXIT_ERROR = 2


def test_writes_a_loadable_snapshot(tmp_path, capsys):
    """-o FILE writes a six-contact snapshot at the paper's contact points and reports it."""
    out = tmp_path / "grasp.json"
    assert main(["snapshot", "--settle", SETTLE, "-o", str(out)]) == 0
    snap = load_snapshot(out)
    assert snap.n_contacts == 6 and snap.n_joints == 1
    np.testing.assert_allclose(snap.positions, PAPER_POSITIONS, atol=POSITION_TOL)
    assert "6 contacts" in capsys.readouterr().err


def test_prints_json_without_output_file(capsys):
    """Without -o the snapshot goes to stdout as JSON in the file format."""
    assert main(["snapshot", "--settle", SETTLE, "--rigid-joints"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["contacts"]) == 6
    assert data["joint_stiffness"] is None


def test_sensor_options_reach_the_snapshot(tmp_path):
    """--in-plane-only gives zero out-of-plane forces; --pad-stiffness sets the stiffness."""
    out = tmp_path / "s.json"
    args = [
        "snapshot",
        "--settle",
        SETTLE,
        "-o",
        str(out),
        "--in-plane-only",
        "--force-noise",
        "0.01",
        "--seed",
        "1",
        "--pad-stiffness",
        "5000",
    ]
    assert main(args) == 0
    snap = load_snapshot(out)
    np.testing.assert_array_equal(snap.forces[:, 2], 0.0)
    np.testing.assert_array_equal(snap.stiffness, 5000.0)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--model", "/no/such/model.xml"], "--model: got /no/such/model.xml"),
        (["--settle", "-1"], "--settle: got -1.0"),
        (["--grip", "0.2"], "block displacement"),
        (["--moving-average", "0"], "--moving-average: got 0"),
    ],
)
def test_bad_input_is_one_line_and_status_2(args, message, capsys):
    """Bad input exits with status 2 and one line on stderr naming the problem."""
    assert main(["snapshot", *args]) == EXIT_ERROR
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
    assert "Traceback" not in err


@pytest.mark.slow
def test_command_line_entry_point_has_no_traceback():
    """Run as a program, a missing model gives exit status 2 and no traceback."""
    proc = subprocess.run(
        [sys.executable, "-m", "talon.cli", "snapshot", "--model", "/no/such.xml"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == EXIT_ERROR
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().startswith("talon snapshot: error: --model: got /no/such.xml")
