"""Tests for scripts/floors.py: its brute-force table of every state against the search's bounds
(no timing asserts)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import robustness as rb

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"

BOUND_RTOL = 1e-9
"""A bound may fall below the value it bounds by this relative amount (the bounds and the values
come from different factorisations) [-]."""

SIGMA_LAMBDA_RTOL = 1e-6
"""``sigma sqrt(lambda_min)`` may differ from 1 by this much in near-singular states, where the two
are computed from different factorisations of ``G_C G_C^T`` [-]."""


def _load(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def floors():
    return _load("floors_script", SCRIPTS / "floors.py")


@pytest.fixture(scope="module")
def grasps():
    bench = _load("bench_script", SCRIPTS / "bench.py")
    return [bench.random_grasp(n, q, seed=s)[0] for n, q, s in ((4, 1, 1), (5, 2, 3))] + [
        rb.load_snapshot(rb.paper_grasp_path())
    ]


def test_every_bound_of_the_table_bounds_its_state_and_the_pgr_is_their_maximum(floors, grasps):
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
        assert np.max(value) == pytest.approx(table["pgr"], rel=1e-9)


def test_lambda_min_is_the_exact_sigma_bound_where_theory_says_so(floors):
    """With one stiffness for every direction and rigid joints (the paper's grasp), ``K = k I`` on
    the active directions, so ``sigma^2 = lambda_max((G_C G_C^T)^-1) = 1 / lambda_min``: the
    table's ``lambda_min`` (LAPACK) and ``sigma`` (the compiled maps) must meet in every state."""
    snap = rb.load_snapshot(rb.paper_grasp_path())
    assert snap.joint_stiffness is None and np.all(snap.stiffness == snap.stiffness[0, 0])
    table = floors.state_table(snap)
    ok = np.isfinite(table["numerator"])
    assert ok.sum() > 100
    np.testing.assert_allclose(table["sigma"][ok] * np.sqrt(table["lambda_min"][ok]), 1.0, rtol=SIGMA_LAMBDA_RTOL)


def test_tighter_bounds_leave_fewer_states(floors, grasps):
    """The fractions follow the order of the bounds: Rayleigh >= exact lambda >= K x numerator,
    decreasing with K; the arg-max state's own Rayleigh bound beats (or equals) the PGR."""
    for snap in grasps:
        f = floors.bound_fractions(floors.state_table(snap))
        c = f["beats_pgr"]
        assert c["rayleigh"] >= c["lambda"] >= c["numerator_x3"] >= c["numerator_x2"]
        assert c["numerator_x2"] >= c["numerator_x1.5"] >= c["numerator_x1"]
        assert c["lambda"] >= c["caps_exact_sigma"]  # 1 / sigma <= sqrt(lambda_min)
        assert f["fraction"]["rayleigh"] == c["rayleigh"] / f["states"]
        assert f["caps_over_numerator_median"] >= 1.0  # the caps bound every numerator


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
