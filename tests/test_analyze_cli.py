"""`talon analyze`: table and --json output on hand-written files; bad files exit 2 cleanly."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from grasps import pinch_closed_form

import robustness as rb

CLI_TIMEOUT = 120.0
"""Wall-clock limit of one CLI run [s]."""

CLI_RTOL = 1e-9
"""Relative tolerance of numbers printed with --json against closed forms [-]."""

EXIT_BAD_INPUT = 2
"""Exit status of a bad input file (one line on stderr)."""

# The two-pinch grasp written out by hand: contacts at (+-a, 0, 0), (0, +-b, 0) with
# a = 0.05 m, b = 0.04 m, normals toward the centre, squeeze f = 5 N, each contact lifting a
# quarter of 1 kg (9.81 / 4 = 2.4525 N along +z), mu = 0.8, f_max = 20 N, unit stiffness,
# one joint closing every finger along its normal at 1 m/rad.
PINCH_FILE = {
    "contacts": [
        {"position": [0.05, 0, 0], "normal": [-1, 0, 0], "force": [-5, 0, 2.4525],
         "friction": 0.8, "max_force": 20, "stiffness": [1, 1]},
        {"position": [-0.05, 0, 0], "normal": [1, 0, 0], "force": [5, 0, 2.4525],
         "friction": 0.8, "max_force": 20, "stiffness": [1, 1]},
        {"position": [0, 0.04, 0], "normal": [0, -1, 0], "force": [0, -5, 2.4525],
         "friction": 0.8, "max_force": 20, "stiffness": [1, 1]},
        {"position": [0, -0.04, 0], "normal": [0, 1, 0], "force": [0, 5, 2.4525],
         "friction": 0.8, "max_force": 20, "stiffness": [1, 1]},
    ],
    "reference_point": [0, 0, 0],
    "hand_jacobian": [[-1], [0], [0], [1], [0], [0], [0], [-1], [0], [0], [1], [0]],
    "wrench_scale": [1, 1, 1, 1, 1, 1],
    "friction_model": "elliptic",
}  # fmt: skip

PINCH = dict(a=0.05, b=0.04, f=5.0, mu=0.8, fmax=20.0, mass=1.0)


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "talon.cli", "analyze", *args],
        capture_output=True,
        text=True,
        timeout=CLI_TIMEOUT,
        cwd=Path(__file__).parent,  # not the repo root: the installed package must be used
    )


def write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def assert_one_line_error(proc: subprocess.CompletedProcess, *fragments: str) -> None:
    assert proc.returncode == EXIT_BAD_INPUT, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    for frag in fragments:
        assert frag in lines[0], (frag, lines[0])


@pytest.mark.slow
def test_table_output(tmp_path):
    """Without --json: exit 0, a readable table naming CR, PCR and PGR, nothing on stderr."""
    path = write(tmp_path, "pinch.json", json.dumps(PINCH_FILE))
    proc = run_cli(str(path))
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    for label in ("CR", "PCR", "PGR"):
        assert label in proc.stdout
    assert "stick" in proc.stdout


@pytest.mark.slow
def test_json_output_matches_hand_derivation(tmp_path):
    """--json on the hand-written two-pinch file: CR, PCR, sigma_max from closed forms,
    dim F_a = 1, PGR states all stick, PGR = PCR."""
    path = write(tmp_path, "pinch.json", json.dumps(PINCH_FILE, indent=2))
    proc = run_cli(str(path), "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    for key in ("cr", "pcr", "pgr", "pgr_states", "sigma_max", "internal_dim", "d_min"):
        assert key in out, key
    h = pinch_closed_form(**PINCH)
    assert math.isclose(out["cr"], h["cr"], rel_tol=CLI_RTOL)
    assert math.isclose(out["pcr"], h["pcr"], rel_tol=CLI_RTOL)
    assert math.isclose(out["pgr"], h["pcr"], rel_tol=1e-8)
    assert math.isclose(out["sigma_max"], 1.0 / (math.sqrt(2.0) * 0.04), rel_tol=CLI_RTOL)
    assert out["internal_dim"] == 1
    assert out["pgr_states"] == ["stick"] * 4
    assert any(math.isclose(out["d_min"], d, rel_tol=CLI_RTOL) for d in (h["d_cr"], h["d_pcr"]))


@pytest.mark.slow
def test_json_paper_grasp():
    """--json on the shipped paper grasp: sigma_max 26.19, CR 7.64e-5, dim F_a = 1."""
    proc = run_cli(str(rb.paper_grasp_path()), "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert abs(out["sigma_max"] - 26.19) <= 0.01
    assert abs(out["cr"] - 7.64e-5) <= 0.005e-5
    assert out["internal_dim"] == 1
    assert out["pgr"] >= out["pcr"] >= out["cr"]
    assert abs(out["pcr"] - 0.019) <= 0.0005 and abs(out["pgr"] - 0.150) <= 0.0005
    assert out["pgr_states"] == ["detach", "stick"] * 3  # inner pads detached


@pytest.mark.slow
def test_not_json(tmp_path):
    """A file that is not JSON: exit 2, one line on stderr naming the file, no traceback."""
    path = write(tmp_path, "broken.json", '{"contacts": [ {"position": [0, 0')
    assert_one_line_error(run_cli(str(path)), "broken.json")


@pytest.mark.slow
def test_unknown_field(tmp_path):
    """An unknown per-contact field: exit 2, one line naming contacts[1].colour."""
    d = json.loads(json.dumps(PINCH_FILE))
    d["contacts"][1]["colour"] = "red"
    path = write(tmp_path, "unknown.json", json.dumps(d))
    assert_one_line_error(run_cli(str(path), "--json"), "contacts[1].colour")


@pytest.mark.slow
def test_unknown_top_level_field(tmp_path):
    """An unknown top-level field: exit 2, one line naming it."""
    d = dict(PINCH_FILE, gravity=[0, 0, -9.81])
    path = write(tmp_path, "unknown_top.json", json.dumps(d))
    assert_one_line_error(run_cli(str(path)), "gravity")


@pytest.mark.slow
@pytest.mark.parametrize("nan_text", ['"NaN"', "NaN"])
def test_nan_friction(tmp_path, nan_text):
    """Friction given as the string "NaN" or the bare NaN token: exit 2, one line naming
    contacts[2].friction."""
    text = json.dumps(PINCH_FILE).replace('"friction": 0.8', "@@", 3)
    text = text.replace("@@", '"friction": 0.8', 2).replace("@@", f'"friction": {nan_text}')
    path = write(tmp_path, "nan.json", text)
    assert_one_line_error(run_cli(str(path)), "contacts[2].friction")


@pytest.mark.slow
def test_missing_file(tmp_path):
    """A missing file: exit 2, one line naming it, no traceback."""
    assert_one_line_error(run_cli(str(tmp_path / "absent.json")), "absent.json")


@pytest.mark.slow
def test_binary_and_deeply_nested_files(tmp_path):
    """A file that is not UTF-8 text, and JSON nested too deeply to parse: exit 2, one line."""
    binary = tmp_path / "binary.json"
    binary.write_bytes(b"\xff\xfe\x00{")
    assert_one_line_error(run_cli(str(binary)), "binary.json", "UTF-8")
    deep = write(tmp_path, "deep.json", "[" * 100_000)
    assert_one_line_error(run_cli(str(deep)), "deep.json", "nested")


@pytest.mark.slow
def test_usage_error_is_one_line():
    """A missing FILE argument: argparse's message on one line, exit 2."""
    assert_one_line_error(run_cli(), "FILE")


def two_contact_file() -> dict:
    d = json.loads(json.dumps(PINCH_FILE))
    d["contacts"] = d["contacts"][:2]
    d["hand_jacobian"] = d["hand_jacobian"][:6]
    return d


@pytest.mark.slow
def test_not_immobilised_table(tmp_path):
    """Two contacts (rank G = 5): non-zero exit, a clear message, no traceback."""
    path = write(tmp_path, "two.json", json.dumps(two_contact_file()))
    proc = run_cli(str(path))
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr + proc.stdout
    text = (proc.stdout + proc.stderr).lower()
    assert "immobilis" in text or "rank" in text


@pytest.mark.slow
def test_not_immobilised_json(tmp_path):
    """Two contacts with --json: null measures with a reason, non-zero exit, no traceback."""
    path = write(tmp_path, "two.json", json.dumps(two_contact_file()))
    proc = run_cli(str(path), "--json")
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr
    out = json.loads(proc.stdout)
    assert out["cr"] is None and out["pcr"] is None and out["pgr"] is None
    assert isinstance(out.get("reason"), str) and out["reason"]


@pytest.mark.slow
def test_empty_contact_list(tmp_path):
    """A file with no contacts: non-zero exit, no traceback, a one-line message."""
    path = write(tmp_path, "empty.json", '{"contacts": []}')
    proc = run_cli(str(path))
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr + proc.stdout
    assert len([ln for ln in proc.stderr.splitlines() if ln.strip()]) <= 1


@pytest.mark.slow
def test_anchor_measured_adds_the_anchored_measures():
    """``--anchor measured --json``: anchored PCR and PGR beside the paper's; at the measured
    forces (y = 0) anchored PCR is at least CR, and anchored PGR at least anchored PCR."""
    import robustness as rb

    proc = run_cli(str(rb.paper_grasp_path()), "--json", "--anchor", "measured")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    a = out["anchored"]
    assert a["pcr"] >= out["cr"] and a["pgr"] >= a["pcr"]
    assert len(a["pgr_states"]) == 6 and a["preload_outside_fa"] > 0
    proc = run_cli(str(rb.paper_grasp_path()), "--anchor", "nowhere")
    assert proc.returncode == EXIT_BAD_INPUT and "--anchor" in proc.stderr
