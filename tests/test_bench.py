"""Tests for scripts/bench.py: the random-grasp generator, the JSON report and the CLI (no timing asserts)."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import robustness as rb

SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "bench.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["bench_script"] = module  # dataclasses need the module registered
    spec.loader.exec_module(module)
    return module


def _tiny_config(bench):
    return dataclasses.replace(
        bench.Config.make(quick=True),
        repeat=1,
        warmup=0,
        naive_repeat=1,
        contacts=(4,),
        scaling_repeat={4: 1},
        exact_contacts=(4,),
        realtime_duration=0.01,
    )


@pytest.mark.parametrize(("n", "q", "joints"), [(4, 1, "rigid"), (6, 2, "finite"), (12, 3, "rigid")])
def test_random_grasp_is_deterministic_and_immobilised(bench, n, q, joints):
    """Same seed -> the same grasp; it has rank G = 6, balances its wrench and lies inside its cones."""
    a, seed_a = bench.random_grasp(n, q, 1234, joints)
    b, seed_b = bench.random_grasp(n, q, 1234, joints)
    assert seed_a == seed_b >= 1234
    for name in ("positions", "normals", "forces", "friction", "hand_jacobian", "wrench"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert (a.joint_stiffness is None) == (joints == "rigid")
    assert a.n_contacts == n and a.n_joints == q
    assert bench.grasp_rank(a) == 6
    assert rb.contact_robustness(a).immobilised
    G = bench._world_grasp_matrix(a.positions, a.reference_point)
    np.testing.assert_allclose(G @ a.forces.reshape(-1), -a.wrench, atol=1e-9)
    fn = np.einsum("ij,ij->i", a.forces, a.normals)
    ft = np.linalg.norm(a.forces - fn[:, None] * a.normals, axis=1)
    assert np.all(fn > 0) and np.all(a.friction * fn > ft)
    assert np.all(np.linalg.norm(a.forces, axis=1) < bench.RANDOM_MAX_FORCE)


def test_random_grasps_differ_across_seeds(bench):
    """Different base seeds give different grasps."""
    a, _ = bench.random_grasp(6, 1, bench.scaling_seed(6, 1, 0), "rigid")
    b, _ = bench.random_grasp(6, 1, bench.scaling_seed(6, 1, 1), "rigid")
    assert not np.allclose(a.positions, b.positions)


def test_timeit_reports_per_call_statistics(bench):
    """timeit returns min <= median <= max over the requested number of samples."""
    t = bench.timeit(lambda: sum(range(100)), repeat=5, warmup=1, min_sample_ns=10_000)
    assert t.repeat == 5 and t.number >= 1
    assert 0 < t.min_us <= t.median_us <= t.max_us


def test_report_has_every_key_and_targets(bench, tmp_path):
    """A tiny end-to-end run (paper grasp, one random grasp, 10 ms of the scenario) writes every required key."""
    cfg = _tiny_config(bench)
    snap = rb.load_snapshot(rb.paper_grasp_path())
    timings = bench.time_measures(snap, cfg, "paper")
    scaling = bench.bench_scaling(cfg)
    small, _ = bench.random_grasp(4, 1, seed=1)  # the real baseline on the talon takes ~0.5 s
    naive = bench.time_naive(small, cfg)  # exhaustive vs pruned PGR on a 4-contact grasp
    realtime = bench.bench_realtime(cfg)
    assert "error" not in realtime, realtime
    report = bench.build_report(
        cfg,
        talon=timings,
        talon_grasp=bench._grasp_info(snap, "paper reconstruction", None),
        paper=timings,
        paper_grasp=None,
        naive=naive,
        scaling=scaling,
        realtime=realtime,
        wall_s=1.0,
    )
    path = tmp_path / "bench.json"
    bench.write_json(report, str(path))
    data = json.loads(path.read_text())
    assert set(bench.REQUIRED_KEYS) <= set(data)
    assert set(data["targets"]) == {t.key for t in bench.TARGETS}
    for t in data["targets"].values():
        assert isinstance(t["met"], bool) and {"value", "limit", "comparison"} <= set(t)
    assert data["pgr_n12_ms"] is None and "pgr_n12_ms" in data["notes"]
    assert not data["targets"]["pgr_n12_ms"]["met"]
    assert data["pgr_naive_agree"] is True
    assert data["pgr_exact_small_n_agree"] is True and data["pgr_exact_small_n_checked"] == 3
    row = data["pgr_scaling"]["rows"][0]
    assert row["n"] == 4 and row["states_total"] == 81 and row["states_solved_median"] >= 1
    assert data["realtime_sim_duration_s"] > 0 and data["peak_rss_mb"] > 0
    assert data["machine"]["cpu_count"] >= 1 and "OPENBLAS_CORETYPE" in data["machine"]
    assert all(path.startswith(bench.BENCHMARKED_PATHS) for path in data["git"]["modified"])
    table = bench.format_table(data)
    for key, t in data["targets"].items():  # each target has its row, marked as the JSON says
        row = next(line for line in table.splitlines() if line.startswith(key))
        assert row.rstrip().endswith("✓" if t["met"] else ("✗" if t["measured"] else "–")), row


def test_report_marks_unmeasured_figures(bench):
    """With nothing measured, every figure is null with a note, and no target is met."""
    data = bench.build_report(
        _tiny_config(bench),
        talon=None,
        talon_grasp=None,
        paper=None,
        paper_grasp=None,
        naive=None,
        scaling=None,
        realtime=None,
        wall_s=None,
    )
    assert set(bench.REQUIRED_KEYS) <= set(data)
    for key in ("pcr_talon_us", "pgr_speedup_vs_naive", "realtime_factor", "pgr_n12_ms"):
        assert data[key] is None and key in data["notes"]
    assert not any(t["met"] for t in data["targets"].values())
    assert data["targets_not_measured"] == [t.key for t in bench.TARGETS]
    bench.format_table(data)


def test_cli_help_and_bad_arguments():
    """--help exits 0 and names the options; a bad option or a missing --json directory exits 2."""
    ok = subprocess.run([sys.executable, str(SCRIPT), "--help"], capture_output=True, text=True, check=False)
    assert ok.returncode == 0 and "--json" in ok.stdout and "--quick" in ok.stdout
    bad = subprocess.run([sys.executable, str(SCRIPT), "--nope"], capture_output=True, text=True, check=False)
    assert bad.returncode == 2 and "unrecognized arguments" in bad.stderr
    missing = subprocess.run(
        [sys.executable, str(SCRIPT), "--json", "/nonexistent-dir/x.json"], capture_output=True, text=True, check=False
    )
    assert missing.returncode == 2 and "does not exist" in missing.stderr
