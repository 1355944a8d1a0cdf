"""Tests for talon.bench.floors (scripts/floors.py): its brute-force table of every state against the search's bounds
(no timing asserts)."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import robustness as rb
from robustness.engine import GraspModel
from talon.bench import floors
from talon.bench.grasps import random_grasp

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"

BOUND_RTOL = 1e-9
"""A bound may fall below the value it bounds by this relative amount (the bounds and the values
come from different factorisations) [-]."""

METHOD_RTOL = 1e-8
"""The brute force over the compiled maps and the exhaustive baseline (reference maps, Clarabel)
agree to this relative difference [-]."""

MIN_IMMOBILISING_STATES = 100
"""The paper's grasp has more states that pass eq. 12 than this (550 of its 729) [-]."""

CLI_TIMEOUT_S = 300.0
"""Longest the talon-only run of the script may take in a test (a generous cap: it takes seconds) [s]."""

SIGMA_LAMBDA_RTOL = 1e-6
"""``sigma sqrt(lambda_min)`` may differ from 1 by this much in near-singular states, where the two
are computed from different factorisations of ``G_C G_C^T`` [-]."""


@pytest.fixture(scope="module")
def grasps():
    return [random_grasp(n, q, seed=s)[0] for n, q, s in ((4, 1, 1), (5, 2, 3))] + [
        rb.load_snapshot(rb.paper_grasp_path())
    ]


def test_every_bound_of_the_table_bounds_its_state_and_the_pgr_is_their_maximum(grasps):
    """Per state, solved by brute force: each kind of bound is at least the state's value
    ``numerator / sigma``, and the best value is the search's PGR (an exhaustive check of the
    table the floors are read from)."""
    for snap in grasps:
        table = floors.state_table(snap)
        num, sig, D, lam = table["numerator"], table["sigma"], table["D"], table["lambda_min"]
        ok = np.isfinite(num)
        assert ok.any()
        value = num[ok] / sig[ok]
        slack = BOUND_RTOL * np.maximum(np.abs(value), 1.0)
        assert np.all(table["rayleigh"][ok] >= value - slack)
        assert np.all(D[ok] * np.sqrt(lam[ok]) >= value - slack)  # sigma >= 1 / sqrt(lambda_min)
        assert np.all(D[ok] >= num[ok] - slack)  # the caps bound the numerator
        # the best state by brute force is the PGR of the independent baseline (reference maps, Clarabel)
        baseline = rb.potential_grasp_robustness(snap, method="exhaustive").value / GraspModel(snap).scaling.force
        assert np.max(value) == pytest.approx(baseline, rel=METHOD_RTOL)
        assert table["pgr"] == pytest.approx(baseline, rel=METHOD_RTOL)


def test_lambda_min_is_the_exact_sigma_bound_where_theory_says_so():
    """With one stiffness for every direction and rigid joints (the paper's grasp), ``K = k I`` on
    the active directions, so ``sigma^2 = lambda_max((G_C G_C^T)^-1) = 1 / lambda_min``: the
    table's ``lambda_min`` (LAPACK) and ``sigma`` (the compiled maps) must meet in every state."""
    snap = rb.load_snapshot(rb.paper_grasp_path())
    assert snap.joint_stiffness is None and np.all(snap.stiffness == snap.stiffness[0, 0])
    table = floors.state_table(snap)
    ok = np.isfinite(table["numerator"])
    assert ok.sum() > MIN_IMMOBILISING_STATES
    np.testing.assert_allclose(table["sigma"][ok] * np.sqrt(table["lambda_min"][ok]), 1.0, rtol=SIGMA_LAMBDA_RTOL)


def test_the_fractions_of_a_hand_made_table():
    """``bound_fractions`` on four states whose counts follow by hand (PGR 1): state 0 (caps 2,
    Rayleigh 1.5, lambda_min 0.25, numerator 1, sigma 2: value 0.5) beats the PGR only by the
    Rayleigh bound and by 3 x its numerator (1.5); state 1 (caps 4, lambda_min 1, numerator 1, sigma
    1: the arg-max) by every bound but the exact numerator (1, not above 1); state 2 fails eq. 12
    (NaN numerator); state 3 is the all-detached state (infinite caps, no bound, no warning)."""
    nan, inf = np.nan, np.inf
    table = {
        "D": np.array([2.0, 4.0, 1.0, inf]),
        "rayleigh": np.array([1.5, 3.0, 0.5, -inf]),
        "lambda_min": np.array([0.25, 1.0, 0.0, 0.0]),
        "numerator": np.array([1.0, 1.0, nan, nan]),
        "sigma": np.array([2.0, 1.0, nan, nan]),
        "pgr": 1.0,
    }
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        f = floors.bound_fractions(table)
    expected = {
        "rayleigh": 2,
        "lambda": 1,
        "caps_exact_sigma": 1,
        "numerator_x1": 0,
        "numerator_x1.5": 1,
        "numerator_x2": 1,
        "numerator_x3": 2,
    }
    assert f["beats_pgr"] == expected
    assert f["fraction"] == {k: v / 4 for k, v in expected.items()}
    assert f["states"] == 4 and f["states_eq12"] == 2
    assert f["caps_over_numerator_median"] == 3.0  # D / numerator: 2 and 4


def test_tighter_bounds_leave_fewer_states(grasps):
    """Where one bound is below another in every state, it leaves no more states: the Rayleigh
    quotients are at least lambda_min, ``1 / sigma <= sqrt(lambda_min)``, the caps bound the
    numerator, and K x the numerator grows with K."""
    for snap in grasps:
        c = floors.bound_fractions(floors.state_table(snap))["beats_pgr"]
        assert c["rayleigh"] >= c["lambda"] >= c["caps_exact_sigma"]
        assert c["lambda"] >= c["numerator_x1"]
        assert c["numerator_x3"] >= c["numerator_x2"] >= c["numerator_x1.5"] >= c["numerator_x1"]


def test_the_search_knowing_the_answer_factors_what_its_bound_leaves(grasps):
    """Started just below its own PGR, the compiled line search factors every state whose Rayleigh
    bound beats the PGR (brute force counts them) and at most those whose bound beats its start."""
    for snap in grasps:
        model = GraspModel(snap)
        if model.q > 1:
            continue  # the line search is the search of at most one joint
        count = floors.bound_fractions(floors.state_table(snap))["beats_pgr"]["rayleigh"]
        ub, _, start, factored = floors.search_at_pgr(model)
        assert count <= factored <= int(np.count_nonzero(ub > start))
        assert factored > 0


@pytest.mark.slow
def test_cli_help_and_bad_arguments():
    """--help exits 0 and names the options; a bad option, or a --json path in no directory, exits 2
    with one line (the latter before any work)."""
    ok = subprocess.run([sys.executable, str(SCRIPTS / "floors.py"), "--help"], capture_output=True, text=True)
    assert ok.returncode == 0 and "--n12" in ok.stdout and "--json" in ok.stdout
    bad = subprocess.run([sys.executable, str(SCRIPTS / "floors.py"), "--n13"], capture_output=True, text=True)
    assert bad.returncode == 2 and "unrecognized arguments: --n13" in bad.stderr
    nowhere = subprocess.run(
        [sys.executable, str(SCRIPTS / "floors.py"), "--json", "/nonexistent-dir/floors.json"],
        capture_output=True,
        text=True,
    )
    assert nowhere.returncode == 2 and "--json: the directory of '/nonexistent-dir/floors.json' does not exist" in (
        nowhere.stderr
    )
    assert "Traceback" not in nowhere.stderr


@pytest.mark.slow
def test_the_cli_writes_the_report_it_prints(tmp_path):
    """A run on the talon (seconds) writes JSON whose counts and timings are consistent: every
    fraction is a count over 3^6, the search knowing the answer factors at least what its bound
    leaves, and every timing is a number of steps (no timing is compared with anything)."""
    out = tmp_path / "floors.json"
    run = subprocess.run(
        [sys.executable, str(SCRIPTS / "floors.py"), "--no-progress", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=CLI_TIMEOUT_S,
    )
    assert run.returncode == 0, run.stderr
    report = json.loads(out.read_text(encoding="utf-8"))
    (talon,) = report["grasps"].values()
    assert talon["states"] == 3**6
    assert talon["fraction"] == {k: c / 3**6 for k, c in talon["beats_pgr"].items()}
    core = report["core"]
    assert core["line_search_at_pgr_factored"] >= talon["beats_pgr"]["rayleigh"]
    for key in ("pcr_call_steps", "pcr_api_floor_steps", "pcr_core_steps", "line_search_at_pgr_steps"):
        assert core[key] > 0.0
    assert "| rayleigh |" in run.stdout
