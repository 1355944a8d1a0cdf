"""The benchmark's command line: ``scripts/bench.py`` and ``python -m talon.bench``."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from .clock import MJSTEP_PER_SAMPLE, MJSTEP_SCENE, MjStepClock
from .compare import DATA_DIRS, DEFAULT_BLOCKS, PACKAGES, compare_trees, format_compare
from .config import QUICK_DURATION, RSS_DURATION, RSS_SAMPLE_EVERY, SCENARIO, Config, progress
from .grasps import talon_snapshot
from .jsonio import write_json
from .machine import git_info
from .measures import MEASURE_FUNCS, grasp_info, profile, time_measures, time_naive
from .memory import bench_rss, rss_child
from .realtime import bench_realtime, realtime_child
from .report import build_report
from .scaling import bench_scaling
from .startup import bench_startup
from .table import format_table


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="scripts/bench.py",
        description="Benchmark CR/PCR/PGR on the talon grasp, the exhaustive baseline, PGR scaling on random "
        "grasps and the real-time factor of the paper's scenario; print a table, optionally write JSON.",
    )
    p.add_argument("--json", metavar="PATH", help="write the JSON report to PATH ('-': stdout, table to stderr)")
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"< 1 min: fewer repetitions, one seed, scaling up to 10 contacts, {QUICK_DURATION:g} s of the scenario, "
        "no memory run",
    )
    p.add_argument(
        "--profile",
        choices=tuple(MEASURE_FUNCS),
        help="print a cProfile of one measure on the talon grasp and exit (no benchmark)",
    )
    p.add_argument("--profile-calls", type=_positive_int, default=200, metavar="N", help="calls profiled (200)")
    p.add_argument(
        "--compare-tree",
        metavar="DIR",
        help=f"time the monitored step of {SCENARIO} of the source tree DIR (A, before) and of this one (B, after) "
        "interleaved in one process, A, B, A, B ..., and print the median ratio B/A (no other measurement)",
    )
    p.add_argument(
        "--compare-blocks",
        type=_positive_int,
        default=DEFAULT_BLOCKS,
        metavar="N",
        help=f"runs of each tree with --compare-tree ({DEFAULT_BLOCKS})",
    )
    p.add_argument(
        "--compare-duration",
        type=_positive_float,
        metavar="S",
        help="simulated time of each run with --compare-tree [s] (default: the scenario's)",
    )
    p.add_argument(
        "--hands",
        action="store_true",
        help="only the per-hand rows (CR, PCR, PGR and the monitored step of every shipped hand, in mj_step of "
        "its own scene): print them as a table (and JSON with --json)",
    )
    p.add_argument(
        "--startup",
        action="store_true",
        help="only the start-up figures (cold and warm, in subprocesses; about a minute of CPU): print them as JSON",
    )
    # Internal: the real-time measurement's own subprocess.
    p.add_argument("--realtime-child", metavar="OUT", help=argparse.SUPPRESS)
    p.add_argument("--realtime-rrd", help=argparse.SUPPRESS)
    p.add_argument("--realtime-duration", type=float, help=argparse.SUPPRESS)
    p.add_argument("--realtime-progress", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--rss-child", metavar="OUT", help=argparse.SUPPRESS)
    p.add_argument("--rss-duration", type=float, default=RSS_DURATION, help=argparse.SUPPRESS)
    p.add_argument("--rss-sample-every", type=float, default=RSS_SAMPLE_EVERY, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.json is not None and args.json != "-":
        parent = Path(args.json).resolve().parent
        if not parent.is_dir():
            p.error(f"--json: directory {str(parent)!r} does not exist")
    if args.compare_tree is not None:
        tree = Path(args.compare_tree)
        missing = [top for top in (*PACKAGES, *DATA_DIRS) if not (tree / top).is_dir()]
        if missing:
            p.error(f"--compare-tree: {str(tree)!r} has no {', '.join(missing)} folder (not a source tree)")
    return args


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}") from None
    if not v > 0.0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return v


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {v}")
    return v


def _mj_clock() -> tuple[MjStepClock | None, str | None]:
    try:
        return MjStepClock(), None
    except Exception as exn:  # MuJoCo or the scene is missing: no figures in steps, and why
        return None, f"not measured ({type(exn).__name__}: {exn}): no figure in physics steps"


def run(cfg: Config) -> dict[str, Any]:
    """Every measurement of the benchmark, then the report."""
    import robustness as rb

    t_start = time.perf_counter()
    load_start = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    git_start = git_info()
    clock, clock_note = _mj_clock()
    notes = {} if clock_note is None else {"mj_step_us": clock_note}
    progress(f"mj_step of {MJSTEP_SCENE.name}: {cfg.mj_step_samples} x {MJSTEP_PER_SAMPLE} calls")
    mj_start = [] if clock is None else clock.sample(cfg.mj_step_samples)
    snap, source, note = talon_snapshot()
    if note is not None:
        notes["talon_grasp"] = note
    progress(f"talon grasp: {source}, {snap.n_contacts} contacts")
    talon_grasp = grasp_info(snap, source, note)
    talon = time_measures(snap, cfg, "talon", clock)
    paper_snap = rb.load_snapshot(rb.paper_grasp_path())
    paper_grasp = grasp_info(paper_snap, "paper reconstruction", None)
    paper = time_measures(paper_snap, cfg, "paper", clock)
    naive = time_naive(snap, cfg, clock)
    scaling = bench_scaling(cfg, clock)
    realtime = bench_realtime(cfg)
    mj_end = [] if clock is None else clock.sample(cfg.mj_step_samples)
    rss = bench_rss(cfg)
    startup = None if cfg.quick else bench_startup()
    return build_report(
        cfg,
        talon=talon,
        talon_grasp=talon_grasp,
        paper=paper,
        paper_grasp=paper_grasp,
        naive=naive,
        scaling=scaling,
        realtime=realtime,
        wall_s=time.perf_counter() - t_start,
        notes=notes,
        load_start=load_start,
        git_start=git_start,
        mj_step=None if clock is None else clock.summary(mj_start, mj_end),
        rss=rss,
        startup=startup,
    )


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from robustness.runtime import single_threaded_blas

    single_threaded_blas()  # as the talon command and scenario runs do (see robustness/runtime.py)
    if args.realtime_child is not None:
        realtime_child(args.realtime_child, args.realtime_rrd, args.realtime_duration, args.realtime_progress)
        return 0
    if args.rss_child is not None:
        rss_child(args.rss_child, args.rss_duration, args.rss_sample_every)
        return 0
    if args.profile is not None:
        print(profile(args.profile, args.profile_calls))
        return 0
    if args.hands:
        from .hands import bench_hands, format_hands

        result = bench_hands(Config.make(args.quick))
        print(format_hands(result), file=sys.stderr if args.json == "-" else sys.stdout)
        if args.json is not None:
            write_json(result, args.json)
        return 0
    if args.startup:
        result = bench_startup()
        print(json.dumps(result, indent=1))
        if args.json is not None:
            write_json(result, args.json)
        return 0
    if args.compare_tree is not None:
        result = compare_trees(Path(args.compare_tree), args.compare_blocks, args.compare_duration)
        print(format_compare(result), file=sys.stderr if args.json == "-" else sys.stdout)
        if args.json is not None:
            write_json(result, args.json)
        return 0
    report = run(Config.make(args.quick))
    table = format_table(report)
    print(table, file=sys.stderr if args.json == "-" else sys.stdout)
    if args.json is not None:
        write_json(report, args.json)
        if args.json != "-":
            progress(f"wrote {args.json}")
    if report["targets_missed"]:
        progress("targets missed: " + ", ".join(report["targets_missed"]))
    return 0
