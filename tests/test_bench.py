"""Tests for the benchmark (talon.bench, scripts/bench.py): the random-grasp generator, the JSON report and the
CLI (no timing asserts)."""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import robustness as rb
from talon.bench import compare, timing
from talon.bench.clock import MJSTEP_SCENE, MjStepClock
from talon.bench.config import REPO, Config
from talon.bench.grasps import RANDOM_MAX_FORCE, grasp_rank, random_grasp, scaling_seed, world_grasp_matrix
from talon.bench.jsonio import write_json
from talon.bench.machine import changed_paths, git_info
from talon.bench.measures import grasp_info, time_measures, time_naive
from talon.bench.memory import bench_rss, rss_growth
from talon.bench.realtime import LoopUnit, MethodClock, bench_realtime
from talon.bench.report import REQUIRED_KEYS, STEP_FIGURES, build_report
from talon.bench.scaling import bench_scaling
from talon.bench.table import format_table
from talon.bench.targets import TARGETS

SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "bench.py"


def _tiny_config():
    return dataclasses.replace(
        Config.make(quick=True),
        repeat=1,
        warmup=0,
        naive_repeat=1,
        contacts=(4,),
        scaling_repeat={4: 1},
        exact_contacts=(4,),
        realtime_duration=0.01,
        mj_step_samples=3,
        rss_duration=TINY_RSS_DURATION,
        rss_warmup=TINY_RSS_WARMUP,
        rss_sample_every=TINY_RSS_EVERY,
    )


TINY_RSS_DURATION = 0.4
"""Simulated time of the tiny memory run [s]."""
TINY_RSS_WARMUP = 0.3
"""Its samples from this simulated time on make the growth [s] (the scenario settles first)."""
TINY_RSS_EVERY = 0.02
"""Its sampling period in simulated time [s]."""
RATIO_RTOL = 1e-12
"""Relative tolerance of a figure in steps against its µs figure over the unit (floating point) [-]."""


@pytest.mark.parametrize(("n", "q", "joints"), [(4, 1, "rigid"), (6, 2, "finite"), (12, 3, "rigid")])
def test_random_grasp_is_deterministic_and_immobilised(n, q, joints):
    """Same seed -> the same grasp; it has rank G = 6, balances its wrench and lies inside its cones."""
    a, seed_a = random_grasp(n, q, 1234, joints)
    b, seed_b = random_grasp(n, q, 1234, joints)
    assert seed_a == seed_b >= 1234
    for name in ("positions", "normals", "forces", "friction", "hand_jacobian", "wrench"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert (a.joint_stiffness is None) == (joints == "rigid")
    assert a.n_contacts == n and a.n_joints == q
    assert grasp_rank(a) == 6
    assert rb.contact_robustness(a).immobilised
    G = world_grasp_matrix(a.positions, a.reference_point)
    np.testing.assert_allclose(G @ a.forces.reshape(-1), -a.wrench, atol=1e-9)
    fn = np.einsum("ij,ij->i", a.forces, a.normals)
    ft = np.linalg.norm(a.forces - fn[:, None] * a.normals, axis=1)
    assert np.all(fn > 0) and np.all(a.friction * fn > ft)
    assert np.all(np.linalg.norm(a.forces, axis=1) < RANDOM_MAX_FORCE)


def test_random_grasps_differ_across_seeds():
    """Different base seeds give different grasps."""
    a, _ = random_grasp(6, 1, scaling_seed(6, 1, 0), "rigid")
    b, _ = random_grasp(6, 1, scaling_seed(6, 1, 1), "rigid")
    assert not np.allclose(a.positions, b.positions)


def test_timeit_per_call_statistics_on_a_fake_clock(monkeypatch):
    """With a clock that each call advances by a known cost, timeit's calibration, samples and
    statistics are the hand-computed ones (warm-up and calibration calls are not sampled)."""
    now = [0]
    costs = iter([5000, 5000, 1000, 3000, 2000, 2000, 9000, 1000])  # ns: warm-up, calibration, 3 x 2 calls
    calls = []

    def fn():
        calls.append(1)
        now[0] += next(costs)

    monkeypatch.setattr(timing.time, "perf_counter_ns", lambda: now[0])
    t = timing.timeit(fn, repeat=3, warmup=1, min_sample_ns=10_000)
    assert len(calls) == 8  # 1 warm-up + 1 calibration + 3 samples of ceil(10000 / 5000) = 2 calls
    assert t.number == 2 and t.repeat == 3
    assert (t.median_us, t.min_us, t.max_us) == (2.0, 2.0, 5.0)  # samples 2.0, 2.0, 5.0 µs per call


def test_rss_growth_is_the_slope_after_the_warmup():
    """A ramp of 0.5 MiB per simulated second after a 60 s warm-up gives 30 MiB per simulated minute;
    the jump during the warm-up does not count."""
    samples = [(t, 100.0 if t < 30 else 200.0) for t in range(0, 60)]
    samples += [(60.0 + k, 250.0 + 0.5 * k) for k in range(61)]
    g = rss_growth(samples, 60.0)
    assert g["growth_mb_per_sim_min"] == pytest.approx(30.0, rel=1e-9)
    assert g["end_to_end_mb_per_sim_min"] == pytest.approx(30.0, rel=1e-9)
    assert g["rss_at_warmup_mb"] == 250.0 and g["rss_at_end_mb"] == 280.0 and g["samples_used"] == 61
    flat = rss_growth([(t, 300.0) for t in range(0, 120)], 60.0)
    assert flat["growth_mb_per_sim_min"] == pytest.approx(0.0, abs=1e-9)
    assert rss_growth([(0.0, 1.0), (10.0, 2.0)], 60.0)["growth_mb_per_sim_min"] is None


def test_method_clock_counts_outermost_calls_only():
    """Methods that call each other are timed once per outer call; skipped methods are not timed."""

    class Sink:
        def __init__(self):
            self.n = 0
            self._buffer()  # inside a skipped method: not timed

        def log(self):
            self.n += 1
            self._buffer()

        def _buffer(self):
            self.n += 10

        def close(self):
            self.log()

    clock = MethodClock()
    clock.install(Sink, skip=("__init__", "close"))
    sink = Sink()
    for _ in range(3):
        sink.log()
    sink._buffer()
    sink.close()
    assert sink.n == 10 + 3 * 11 + 10 + 11  # behaviour unchanged
    assert sorted(clock.methods) == ["_buffer", "log"]
    assert clock.calls == 3 + 1  # close() and what it calls are not timed, like __init__
    assert clock.seconds > 0


def test_paired_timing_is_the_median_of_the_per_sample_ratios():
    """With a clock, timeit pairs each sample with one of mj_step timed just before it: the
    figure in steps is the median of the ratios of the recorded samples (not the ratio of the
    medians), and the same function timed without a clock has no steps."""
    clock = MjStepClock()
    t = timing.timeit(lambda: sum(range(2000)), repeat=7, warmup=1, min_sample_ns=200_000, clock=clock)
    assert len(t.samples_us) == len(t.unit_samples_us) == 7
    assert list(t.unit_samples_us) == clock.samples[-7:]  # the unit samples are the clock's own
    ratios = [a / b for a, b in zip(t.samples_us, t.unit_samples_us, strict=True)]
    assert t.steps == pytest.approx(statistics.median(ratios))
    assert t.unit_us == pytest.approx(statistics.median(t.unit_samples_us))
    assert t.median_us == pytest.approx(statistics.median(t.samples_us))
    plain = timing.timeit(lambda: sum(range(2000)), repeat=3)
    assert plain.steps is None and plain.unit_us is None and plain.unit_samples_us == ()


def test_loop_unit_pairs_each_chunk_of_steps_with_the_unit_after_it():
    """LoopUnit, installed on a per-step method, times one unit sample after every ``every``-th
    call and pairs it with the chunk's wall time per call, leaving its own samples out of it."""

    class Loop:
        def step(self):
            t = time.perf_counter()
            while time.perf_counter() - t < 2e-4:  # 0.2 ms of work per step
                pass

    clock = MjStepClock()
    unit = LoopUnit(clock, every=4, calls=20)
    unit.install(Loop, "step")
    loop = Loop()
    t0 = time.perf_counter()
    for _ in range(4 * 7):
        loop.step()
    wall = time.perf_counter() - t0
    assert len(unit.chunks) == 6 and len(clock.samples) == 7  # the first sample opens the first chunk
    assert [u for _, u in unit.chunks] == clock.samples[1:]
    # each chunk is its 4 steps' work (200 us each); counting the unit's 20 mj_step calls would
    # add 5 units per call
    per_call = [w for w, _ in unit.chunks]
    assert min(per_call) >= 200.0 and statistics.median(per_call) < 200.0 + 2.5 * min(clock.samples)
    assert 0.0 < unit.injected_s < wall
    assert unit.steps == pytest.approx(statistics.median(w / u for w, u in unit.chunks))


def test_mj_step_clock_times_the_soft_scene():
    """The unit's scene is today's soft-contact talon scene, settled with the block in the claw."""
    assert MJSTEP_SCENE == REPO / "models" / "talon_scene.xml"
    clock = MjStepClock()
    a = clock.sample(2, per_sample=10)
    b = clock.sample(3, per_sample=10)
    s = clock.summary(a, b)
    assert s["samples"] == 5 and len(clock.samples) == 5
    assert s["median_us"] == statistics.median(a + b) and s["median_start_us"] == statistics.median(a)
    assert s["contacts_at_end"] > 0  # the pads touch the block after settling
    assert s["timestep_s"] == pytest.approx(1e-3)
    assert s["scene_sha256"] == hashlib.sha256(MJSTEP_SCENE.read_bytes()).hexdigest()


def _git(repo, *args):
    subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True)


@pytest.mark.slow
def test_git_info_lists_only_benchmarked_changes(tmp_path):
    """Changed and new files under robustness/, talon/, scenarios/ are listed, others are not;
    _changed_paths sees what a commit between two snapshots changed."""
    for rel in ("robustness/a.py", "talon/b.py", "docs/c.md", "tests/test_d.py"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("x = 1\n")
    _git(tmp_path, "init", "-q")
    _git(tmp_path, "add", ".")
    _git(tmp_path, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "one")
    clean = git_info(tmp_path)
    assert clean["dirty"] is False and clean["modified"] == [] and len(clean["commit"]) == 40
    for rel in ("robustness/a.py", "docs/c.md", "tests/test_d.py"):
        (tmp_path / rel).write_text("x = 2\n")
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "scenarios" / "new.py").write_text("y = 1\n")
    dirty = git_info(tmp_path)
    assert dirty["dirty"] is True and sorted(dirty["modified"]) == ["robustness/a.py", "scenarios/new.py"]
    _git(tmp_path, "add", ".")
    _git(tmp_path, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "two")
    (tmp_path / "talon" / "b.py").write_text("x = 3\n")
    end = git_info(tmp_path)
    assert end["modified"] == ["talon/b.py"]
    changed = changed_paths(dirty, end, tmp_path)
    assert changed == ["robustness/a.py", "scenarios/new.py", "talon/b.py"]


def test_report_has_every_key_and_targets(tmp_path):
    """A tiny end-to-end run (paper grasp, one random grasp, 10 ms of the scenario, 0.4 s of hold)
    writes every required key, and every figure in steps is its µs figure over the unit."""
    cfg = _tiny_config()
    snap = rb.load_snapshot(rb.paper_grasp_path())
    clock = MjStepClock()
    start = clock.sample(cfg.mj_step_samples, per_sample=20)
    timings = time_measures(snap, cfg, "paper")
    scaling = bench_scaling(cfg)
    small, _ = random_grasp(4, 1, seed=1)  # the real baseline on the talon is much slower
    naive = time_naive(small, cfg)  # exhaustive vs pruned PGR on a 4-contact grasp
    realtime = bench_realtime(cfg)
    assert "error" not in realtime, realtime
    rss = bench_rss(cfg)
    assert "error" not in rss, rss
    end = clock.sample(cfg.mj_step_samples, per_sample=20)
    report = build_report(
        cfg,
        talon=timings,
        talon_grasp=grasp_info(snap, "paper reconstruction", None),
        paper=timings,
        paper_grasp=None,
        naive=naive,
        scaling=scaling,
        realtime=realtime,
        wall_s=1.0,
        mj_step=clock.summary(start, end),
        rss=rss,
    )
    path = tmp_path / "bench.json"
    write_json(report, str(path))
    data = json.loads(path.read_text())
    assert set(REQUIRED_KEYS) <= set(data)
    assert set(data["targets"]) == {t.key for t in TARGETS}
    for t in data["targets"].values():
        assert isinstance(t["met"], bool) and {"value", "limit", "comparison"} <= set(t)
        if t["measured"]:  # met is the comparison of the value with the limit
            assert t["met"] == (t["value"] <= t["limit"] if t["comparison"] == "<=" else t["value"] >= t["limit"])
    # The unit, and each figure in steps, recomputed from the raw samples and timings: these
    # timings were taken without a clock, so their figures are over the run's unit ...
    unit = statistics.median(clock.samples)
    assert data["mj_step_us"] == pytest.approx(unit, rel=RATIO_RTOL)
    raw_us = {
        "cr_talon_steps": data["timings"]["cr_talon_us"]["median_us"],
        "pcr_talon_steps": data["timings"]["pcr_talon_us"]["median_us"],
        "pgr_talon_steps": data["timings"]["pgr_talon_us"]["median_us"],
        "naive_pgr_talon_steps": data["timings"]["naive_pgr_talon_us"]["median_us"],
    }
    for key, us in raw_us.items():
        assert data[key] == pytest.approx(us / unit, rel=1e-9), key
    # ... and the scenario's over the unit its own subprocess timed before and after its run.
    assert realtime["mj_step_us"] == pytest.approx(statistics.median(realtime["mj_step_samples_us"]), rel=1e-12)
    per_step = {
        "monitor_step_steps": 1e6 * realtime["loop_wall_s"] / realtime["steps"],
        "recorder_step_steps": 1e6 * realtime["recorder_wall_s"] / realtime["steps"],
    }
    for key, us in per_step.items():
        assert data[key] == pytest.approx(us / realtime["mj_step_us"], rel=1e-9), key
    assert data["steps_paired"] == ["monitor_step_steps", "recorder_close_step_steps", "recorder_step_steps"]
    unit_min = min(clock.samples)
    assert set(data["steps_of_minima"]) == {
        "cr_talon_steps",
        "pcr_talon_steps",
        "pgr_talon_steps",
        "analyze_talon_steps",
        "naive_pgr_talon_steps",
    }
    for key, of_min in data["steps_of_minima"].items():
        us = key.removesuffix("_steps") + "_us"
        assert of_min == pytest.approx(data["timings"][us]["min_us"] / unit_min, rel=RATIO_RTOL), key
    assert data["pgr_n12_steps"] is None and data["pgr_n12_factored_fraction"] is None  # no 12-contact grasp
    assert "write" in realtime["recorder_methods"] and "close" not in realtime["recorder_methods"]
    assert 0 < realtime["recorder_wall_s"] < realtime["loop_wall_s"]  # a share of the loop
    assert data["pgr_n12_ms"] is None and "pgr_n12_ms" in data["notes"]
    assert not data["targets"]["pgr_n12_steps"]["met"] and not data["targets"]["pgr_n12_steps"]["measured"]
    assert data["pgr_naive_agree"] is True
    assert data["pgr_exact_small_n_agree"] is True and data["pgr_exact_small_n_checked"] == 3
    row = data["pgr_scaling"]["rows"][0]
    assert row["n"] == 4 and row["states_total"] == 81 and row["states_solved_median"] >= 1
    for row in data["pgr_scaling"]["rows"]:  # every state checked was factored; none twice
        (g,) = row["grasps"]
        assert g["states_checked"] <= g["states_factored"] <= row["states_total"]
        assert row["factored_fraction_max"] == g["states_factored"] / row["states_total"]
    assert data["realtime_sim_duration_s"] > 0 and data["peak_rss_mb"] > 0
    # The memory run: samples along simulated time, and the growth is their slope after the warm-up.
    ts = [t for t, _ in data["rss"]["samples"]]
    assert all(b - a >= TINY_RSS_EVERY * (1 - 1e-9) for a, b in zip(ts, ts[1:], strict=False))
    assert ts[-1] >= TINY_RSS_DURATION  # the scenario settles before its duration starts
    late = np.array([x for x in data["rss"]["samples"] if x[0] >= TINY_RSS_WARMUP])
    slope = np.polyfit(late[:, 0], late[:, 1], 1)[0]
    assert data["rss_growth_mb_per_sim_min"] == pytest.approx(60.0 * slope, rel=1e-9, abs=1e-9)
    assert data["machine"]["cpu_count"] >= 1 and "OPENBLAS_CORETYPE" in data["machine"]
    table = format_table(data)
    for key, t in data["targets"].items():  # each target has its row, marked as the JSON says
        row = next(line for line in table.splitlines() if line.startswith(key))
        assert row.rstrip().endswith("✓" if t["met"] else ("✗" if t["measured"] else "–")), row
    pcr_row = next(line for line in table.splitlines() if line.startswith("pcr_talon_steps"))
    assert f"{data['pcr_talon_steps']:.2f}" in pcr_row and f"{data['pcr_talon_us']:.1f}" in pcr_row


def test_report_marks_unmeasured_figures():
    """With nothing measured, every figure is null with a note, and no target is met."""
    data = build_report(
        _tiny_config(),
        talon=None,
        talon_grasp=None,
        paper=None,
        paper_grasp=None,
        naive=None,
        scaling=None,
        realtime=None,
        wall_s=None,
    )
    assert set(REQUIRED_KEYS) <= set(data)
    for key in ("pcr_talon_us", "pgr_speedup_vs_naive", "realtime_factor", "pgr_n12_ms", "mj_step_us"):
        assert data[key] is None and key in data["notes"]
    for key in STEP_FIGURES:
        assert data[key] is None
    assert not any(t["met"] for t in data["targets"].values())
    assert data["targets_not_measured"] == [t.key for t in TARGETS]
    format_table(data)


@pytest.mark.slow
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


FAKE_SUFFIX = "_abfake"
"""Suffix of the fake tree's renamed packages (not the real copy's, which a slow test imports)."""


def _fake_tree(root: Path) -> Path:
    """A tiny source tree with the three packages and a models folder, importing each other absolutely."""
    files = {
        "talon/__init__.py": "",
        "talon/helper.py": "NAME = __name__\n",
        "talon/runner.py": (
            "import talon.helper\n"
            "from talon import helper as h2\n"
            "from robustness import value\n"
            "import scenarios\n"
            "from . import helper as h3\n"
            "\n"
            "def where():\n"
            '    """talon.helper is named here; models/talon.xml and talon.xml are files."""\n'
            "    return (talon.helper.NAME, h2.NAME, h3.NAME, value(), scenarios.get_scenario('hold'),\n"
            "            'talon.xml', 'models/talon.xml', 'talon_scene')\n"
        ),
        "robustness/__init__.py": "def value():\n    return __name__\n",
        "scenarios/__init__.py": (
            "import importlib\n\n"
            "def get_scenario(name):\n"
            "    return importlib.import_module(f'scenarios.{name}').NAME\n"
        ),
        "scenarios/hold.py": "NAME = __name__\n",
        "models/talon.xml": "<mujoco/>\n",
    }
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    (root / "talon" / "__pycache__").mkdir()
    (root / "talon" / "__pycache__" / "junk.nbi").write_text("cache")
    return root


def test_rewrite_source_renames_absolute_imports_and_module_names_only():
    """Absolute imports and dotted module names are renamed; relative imports, attributes, paths,
    file names and longer identifiers are not."""
    src = (
        "import talon\nimport talon.runner as r\nfrom robustness.kernels import x\n    from scenarios import get\n"
        "from .grip import y\nimport robustness_extra\n"
        "a = talon.runner.run(self.talon.x, 'scenarios.hold', f'scenarios.{n}', 'models/talon.xml', 'talon.xml')\n"
    )
    assert compare.rewrite_source(src) == (
        "import talon_ab\nimport talon_ab.runner as r\nfrom robustness_ab.kernels import x\n"
        "    from scenarios_ab import get\nfrom .grip import y\nimport robustness_extra\n"
        "a = talon_ab.runner.run(self.talon.x, 'scenarios_ab.hold', f'scenarios_ab.{n}', 'models/talon.xml', "
        "'talon.xml')\n"
    )


def test_renamed_copy_imports_beside_the_original(tmp_path, monkeypatch):
    """A fake tree copied under renamed packages imports as talon_abfake etc., each module under its
    new name, with its models beside it and no caches; the copy is kept and found again."""
    tree = _fake_tree(tmp_path / "tree")
    copy = compare.renamed_copy(tree, tmp_path / "work", suffix=FAKE_SUFFIX)
    assert compare.renamed_copy(tree, tmp_path / "work", suffix=FAKE_SUFFIX) == copy
    assert (copy / "models" / "talon.xml").is_file() and not (copy / f"talon{FAKE_SUFFIX}" / "__pycache__").exists()
    monkeypatch.syspath_prepend(str(copy))
    try:
        runner = importlib.import_module(f"talon{FAKE_SUFFIX}.runner")
        assert runner.where() == (
            f"talon{FAKE_SUFFIX}.helper",
            f"talon{FAKE_SUFFIX}.helper",
            f"talon{FAKE_SUFFIX}.helper",
            f"robustness{FAKE_SUFFIX}",
            f"scenarios{FAKE_SUFFIX}.hold",
            "talon.xml",
            "models/talon.xml",
            "talon_scene",
        )
    finally:
        for name in [m for m in sys.modules if m.split(".")[0].endswith(FAKE_SUFFIX)]:
            del sys.modules[name]


@pytest.mark.slow
def test_compare_tree_refuses_a_folder_that_is_not_a_source_tree(tmp_path):
    """--compare-tree names the folders it lacks, exit status 2, before any work."""
    run = subprocess.run(
        [sys.executable, str(SCRIPT), "--compare-tree", str(tmp_path)], capture_output=True, text=True, check=False
    )
    assert run.returncode == 2 and "--compare-tree" in run.stderr and "no talon, robustness" in run.stderr


@pytest.mark.slow
def test_compare_tree_with_itself_runs_interleaved(tmp_path):
    """This tree against a renamed copy of itself: two blocks of each, alternated, in one process;
    every block ratio is a positive number (no timing is compared with anything)."""
    out = tmp_path / "compare.json"
    run = subprocess.run(
        [
            sys.executable,
            str(SCRIPT),
            "--compare-tree",
            str(REPO),
            "--compare-blocks",
            "2",
            "--compare-duration",
            "0.05",
            "--json",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=False,
        timeout=COMPARE_TIMEOUT_S,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    data = json.loads(out.read_text())
    assert data["blocks"] == 2 and len(data["ratios"]) == 2 and all(r > 0 for r in data["ratios"])
    assert len(data["runs"]["A"]) == len(data["runs"]["B"]) == 2 and all(n > 0 for n in data["steps_per_run"])
    assert "B / A: median" in run.stdout


COMPARE_TIMEOUT_S = 1800.0
"""Longest the self-comparison may take (the first one compiles the copy's kernels) [s]."""


def test_targets_are_read_from_the_data_file():
    """The targets are the data file's, in its order; a bad entry is refused with one line naming it."""
    from talon.bench.targets import load_targets

    assert load_targets() == TARGETS and TARGETS[0].key == "pcr_talon_steps" and TARGETS[0].at_most
    assert all(t.measures for t in TARGETS)
    bad = '[[target]]\nkey = "x_steps"\ncomparison = "<"\nlimit = 1.0\nunit = "steps"\n'
    with pytest.raises(ValueError, match="target 'x_steps': comparison must be '<=' or '>='"):
        load_targets(bad)
    with pytest.raises(ValueError, match="target 0 lacks limit"):
        load_targets('[[target]]\nkey = "x"\ncomparison = "<="\nunit = "-"\n')


@pytest.mark.slow
def test_hand_rows_are_in_steps_of_the_hands_own_scene():
    """A per-hand row (``scripts/bench.py --hands``): its measures are those of the hand's settled
    grasp, and the monitored step, which contains one ``mj_step`` of the scene, costs more than one."""
    from talon.bench.config import Config
    from talon.bench.hands import bench_hands, format_hands

    result = bench_hands(Config.make(True), names=("three-finger", "no-such-hand"))
    row, bad = result["rows"]
    assert row["hand"] == "three-finger" and row["motors"] == 3 and row["internal_dim"] >= 2
    assert row["mj_step_us"] > 0 and all(row[f"{k}_steps"] > 0 for k in ("cr", "pcr", "pgr"))
    assert row["monitor_step_steps"] > 1.0
    assert "error" in bad and "no-such-hand" in bad["error"]
    assert "three-finger" in format_hands(result) and "no-such-hand" in format_hands(result)
