"""The JSON report: every figure, the ones in physics steps, the targets, the notes (:func:`build_report`)."""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

from .clock import MJSTEP_SCENE  # noqa: F401  (re-exported for the table)
from .config import AGREE_RTOL, RSS_ANALYSIS_PERIOD, RSS_SCENARIO, SCENARIO, Config, rel_diff
from .jsonio import json_safe
from .machine import changed_paths, git_info, machine_info
from .measures import MEASURE_FUNCS
from .realtime import RECORDER_CLASS, RECORDER_NOT_PER_STEP
from .scaling import CALL_TIMEOUT_S, GRASP_BUDGET_S, exact_summary
from .targets import evaluate_targets
from .timing import Timing

STEP_FIGURES = {
    "cr_talon_steps": "cr_talon_us",
    "pcr_talon_steps": "pcr_talon_us",
    "pgr_talon_steps": "pgr_talon_us",
    "analyze_talon_steps": "analyze_talon_us",
    "naive_pgr_talon_steps": "naive_pgr_talon_us",
    "pgr_n12_steps": "pgr_n12_us",
    "monitor_step_steps": "monitor_step_us",
    "recorder_step_steps": "recorder_step_us",
    "recorder_close_step_steps": "recorder_close_step_us",
}
"""Figure in physics steps -> the figure in microseconds it is ``/ mj_step_us`` of."""

REQUIRED_KEYS = (
    "mode",
    "mj_step_us",
    "mj_step",
    *STEP_FIGURES,
    "pgr_n12_us",
    "pgr_n12_factored_fraction",
    "monitor_step_us",
    "recorder_step_us",
    "rss_growth_mb_per_sim_min",
    "rss",
    "steps_of_minima",
    "steps_paired",
    "cr_talon_us",
    "pcr_talon_us",
    "pgr_talon_us",
    "analyze_talon_us",
    "cr_paper_us",
    "pcr_paper_us",
    "pgr_paper_us",
    "analyze_paper_us",
    "talon_grasp",
    "naive_pgr_talon_us",
    "pgr_speedup_vs_naive",
    "pgr_naive_rel_diff",
    "pgr_naive_agree",
    "pgr_scaling",
    "pgr_n12_ms",
    "pgr_q8_over_q3",
    "pgr_exact_small_n_agree",
    "pgr_exact_small_n_max_rel_diff",
    "realtime_factor",
    "peak_rss_mb",
    "realtime_sim_duration_s",
    "realtime_wall_s",
    "realtime",
    "cold_start_s",
    "warm_start_s",
    "startup",
    "targets",
    "targets_missed",
    "timings",
    "notes",
    "machine",
    "git",
    "bench_wall_s",
)
"""Keys every JSON report has (``null`` with an entry in ``notes`` when not measured)."""


def build_report(
    cfg: Config,
    *,
    talon: dict[str, Timing] | None,
    talon_grasp: dict[str, Any] | None,
    paper: dict[str, Timing] | None,
    paper_grasp: dict[str, Any] | None,
    naive: tuple[Timing, float | None, float | None] | None,
    scaling: dict[str, Any] | None,
    realtime: dict[str, Any] | None,
    wall_s: float | None,
    notes: dict[str, str] | None = None,
    mj_step: dict[str, Any] | None = None,
    rss: dict[str, Any] | None = None,
    startup: dict[str, Any] | None = None,
    load_start: list[float] | None = None,
    git_start: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The JSON report: every key of ``REQUIRED_KEYS`` (``None`` plus a note when not measured)."""
    notes = dict(notes or {})
    r: dict[str, Any] = {"mode": "quick" if cfg.quick else "full"}
    timings: dict[str, Any] = {}
    for label, tm in (("talon", talon), ("paper", paper)):
        for short in MEASURE_FUNCS:
            key = f"{short}_{label}_us"
            t = None if tm is None else tm.get(short)
            r[key] = None if t is None else t.median_us
            if t is not None:
                timings[key] = t.to_dict()
            elif key not in notes:
                notes[key] = "not measured"
    r["talon_grasp"] = talon_grasp
    r["paper_grasp"] = paper_grasp
    if naive is not None:
        t, v_naive, v_ours = naive
        timings["naive_pgr_talon_us"] = t.to_dict()
        r["naive_pgr_talon_us"] = t.median_us
        pgr = r.get("pgr_talon_us")
        r["pgr_speedup_vs_naive_us"] = t.median_us / pgr if pgr else None
        pgr_steps = (timings.get("pgr_talon_us") or {}).get("steps")
        paired = t.steps is not None and pgr_steps  # both over the unit timed beside them
        r["pgr_speedup_vs_naive"] = t.steps / pgr_steps if paired else r["pgr_speedup_vs_naive_us"]
        if paired:
            notes.setdefault(
                "pgr_speedup_vs_naive",
                "naive_pgr_talon_steps / pgr_talon_steps, each over the unit timed beside it (the two are timed "
                "minutes apart); pgr_speedup_vs_naive_us is the ratio of their microseconds",
            )
        fastest = timings.get("pgr_talon_us", {}).get("min_us")
        r["pgr_speedup_vs_naive_of_minima"] = t.min_us / fastest if fastest else None
        d = rel_diff(v_naive, v_ours)
        r["pgr_naive_value"], r["pgr_pruned_value"] = v_naive, v_ours
        r["pgr_naive_rel_diff"] = d
        r["pgr_naive_agree"] = d is not None and d <= AGREE_RTOL
    else:
        for key in ("naive_pgr_talon_us", "pgr_speedup_vs_naive", "pgr_naive_rel_diff", "pgr_naive_agree"):
            r[key] = None
            notes.setdefault(key, "not measured")
    r["pgr_scaling"] = scaling
    joints = (scaling or {}).get("joints") or {}
    r["pgr_q8_over_q3"] = joints.get("q8_over_q3")
    if r["pgr_q8_over_q3"] is None:
        notes.setdefault("pgr_q8_over_q3", "not measured" + (f": {joints['error']}" if joints.get("error") else ""))
    r["pgr_n12_ms"], r["pgr_n12_is_lower_bound"] = None, False
    if scaling is not None:
        n12 = [row for row in scaling["rows"] if row["n"] == 12]
        worst = [row["worst_ms"] for row in n12 if row["worst_ms"] is not None]
        if worst:
            r["pgr_n12_ms"] = max(worst)
            r["pgr_n12_is_lower_bound"] = any(
                row["worst_is_lower_bound"] and row["worst_ms"] == r["pgr_n12_ms"] for row in n12
            )
        else:
            notes.setdefault("pgr_n12_ms", "not measured: no 12-contact grasp in this run (--quick stops at 10)")
        agree, maxdiff, count = exact_summary(scaling)
        r["pgr_exact_small_n_agree"], r["pgr_exact_small_n_max_rel_diff"] = agree, maxdiff
        r["pgr_exact_small_n_checked"] = count
    else:
        r["pgr_exact_small_n_agree"] = r["pgr_exact_small_n_max_rel_diff"] = None
        r["pgr_exact_small_n_checked"] = 0
        notes.setdefault("pgr_scaling", "not measured")
        notes.setdefault("pgr_n12_ms", "not measured")
    if r["pgr_n12_is_lower_bound"]:
        notes["pgr_n12_ms"] = "a 12-contact PGR call overran the cap and was stopped: the figure is a lower bound"
    notes.setdefault(
        "pgr_n12_ms_definition", "worst per-grasp median PGR time over every 12-contact random grasp (all q, seeds)"
    )
    r["pgr_n12_us"] = None if r["pgr_n12_ms"] is None else 1e3 * r["pgr_n12_ms"]
    n12_frac = [row["factored_fraction_max"] for row in (scaling or {}).get("rows", []) if row["n"] == 12]
    n12_frac = [f for f in n12_frac if f is not None]
    r["pgr_n12_factored_fraction"] = max(n12_frac) if n12_frac else None
    if r["pgr_n12_factored_fraction"] is None:
        notes.setdefault(
            "pgr_n12_factored_fraction",
            "not measured: no 12-contact grasp in this run, or PGRResult has no states_factored",
        )
    notes.setdefault(
        "pgr_n12_factored_fraction_definition",
        "largest states_factored / 3^12 over the 12-contact random grasps (states whose G K G^T was factored)",
    )
    rt = realtime or {}
    r["realtime"] = realtime
    r["realtime_factor"] = rt.get("realtime_factor")
    r["peak_rss_mb"] = rt.get("peak_rss_mb")
    r["realtime_sim_duration_s"] = rt.get("sim_duration_s")
    r["realtime_wall_s"] = rt.get("loop_wall_s")
    if realtime is None:
        notes.setdefault("realtime_factor", "not measured")
    elif "error" in realtime:
        notes["realtime_factor"] = f"scenario run failed: {realtime['error']}"
    elif cfg.realtime_duration is not None:
        notes["realtime_factor"] = f"--quick: {cfg.realtime_duration:g} s simulated instead of the scenario's duration"
    notes.setdefault("peak_rss_mb", "ru_maxrss of the scenario's own subprocess [MiB]")
    r["monitor_step_us"] = rt.get("step_cost_us")
    r["recorder_step_us"] = rt.get("recorder_step_us")
    r["recorder_close_step_us"] = rt.get("recorder_close_step_us")
    notes.setdefault(
        "recorder_close_step_us",
        f"time in {RECORDER_CLASS}.close per step of that run: the last flush (a run longer than one batch "
        "flushes inside the loop, where recorder_step_us counts it)",
    )
    notes.setdefault(
        "monitor_step_us",
        f"wall time per step of {SCENARIO} (CR, PCR, PGR every step, recording on), its own subprocess",
    )
    notes.setdefault(
        "recorder_step_us",
        f"time in talon.outputs.recorder.{RECORDER_CLASS}'s methods during the loop "
        f"(not {', '.join(RECORDER_NOT_PER_STEP)}) "
        "per step of that run",
    )
    if realtime is not None and "error" not in realtime and r["recorder_step_us"] is None:
        notes["recorder_step_us"] = f"not measured: talon.outputs.recorder has no {RECORDER_CLASS}"
    r["rss"] = rss
    r["rss_growth_mb_per_sim_min"] = None if rss is None else rss.get("growth_mb_per_sim_min")
    if rss is None:
        notes.setdefault("rss_growth_mb_per_sim_min", "not measured (full run only)")
    elif "error" in rss:
        notes["rss_growth_mb_per_sim_min"] = f"memory run failed: {rss['error']}"
    elif r["rss_growth_mb_per_sim_min"] is None:
        notes["rss_growth_mb_per_sim_min"] = f"not measured: {rss.get('note')}"
    else:
        notes.setdefault(
            "rss_growth_mb_per_sim_min",
            f"{RSS_SCENARIO}, {rss['sim_duration_s']:g} s simulated, measures every {RSS_ANALYSIS_PERIOD:g} s: "
            f"least-squares slope of the RSS after {rss['warmup_s']:g} s simulated [MiB per simulated minute]",
        )
    _startup_figures(r, startup, notes)
    r["mj_step"] = mj_step
    unit = None if mj_step is None else mj_step.get("median_us")
    r["mj_step_us"] = unit
    if unit is None:
        notes.setdefault("mj_step_us", "not measured: no figure in physics steps")
    paired = _paired_steps(timings, rt, scaling, r)
    for key, us in STEP_FIGURES.items():
        r[key] = paired[key] if key in paired else (None if unit is None or r.get(us) is None else r[us] / unit)
    r["steps_paired"] = sorted(paired)
    notes.setdefault(
        "steps_paired",
        "these figures are in steps of mj_step timed beside them (in-process and in the 12-contact grasps' "
        "children: one unit sample before each sample of the figure, the median of the ratios; the scenario's "
        "step: paired inside its loop (LoopUnit); the recorder's shares: over the unit its subprocess timed just "
        "before and after the run); the others are their µs over mj_step_us",
    )
    # The same ratios of the fastest samples: on a loaded machine the medians of the unit and of
    # the measures are inflated by different amounts, the minima much less.
    unit_min = None if mj_step is None else mj_step.get("min_us")
    r["steps_of_minima"] = {
        key: timings[us]["min_us"] / unit_min
        for key, us in STEP_FIGURES.items()
        if unit_min and us in timings and timings[us].get("min_us") is not None
    }
    notes.setdefault(
        "steps_of_minima",
        "fastest sample of a figure over the fastest sample of mj_step (information; the targets use the medians)",
    )
    r["timings"] = timings
    r["targets"] = evaluate_targets(r)
    r["targets_missed"] = [k for k, v in r["targets"].items() if v["measured"] and not v["met"]]
    r["targets_not_measured"] = [k for k, v in r["targets"].items() if not v["measured"]]
    r["notes"] = notes
    r["config"] = {k: v for k, v in asdict(cfg).items() if k != "scaling_repeat"} | {
        "scaling_repeat": {str(k): v for k, v in cfg.scaling_repeat.items()},
        "call_timeout_s": CALL_TIMEOUT_S[cfg.quick],
        "grasp_budget_s": GRASP_BUDGET_S[cfg.quick],
    }
    r["machine"] = machine_info() | {"load_average_start": load_start}
    r["git"] = git_info()
    if git_start is not None:
        r["git"]["at_start"] = git_start
        changed = changed_paths(git_start, r["git"])
        r["git"]["changed_during_run"] = changed
        if changed:
            notes["git"] = (
                f"benchmarked code changed during the run ({', '.join(changed)}): the in-process figures use "
                "the code imported at the start, the real-time subprocess the code of its own start"
            )
    r["bench_wall_s"] = wall_s
    missing = [k for k in REQUIRED_KEYS if k not in r]
    if missing:  # a programming error in this package
        raise AssertionError(f"report lacks keys {missing}")
    return json_safe(r)


def _paired_steps(timings: dict[str, Any], rt: dict[str, Any], scaling: dict[str, Any] | None, r: dict[str, Any]):
    """The figures in physics steps whose unit was timed beside them (see :func:`timeit`):
    the timed calls of this process, the scenario's step over the unit of its own subprocess,
    and the worst 12-contact grasp's calls over the unit timed before each, in their child."""
    timed = {key: (timings.get(us) or {}).get("steps") for key, us in STEP_FIGURES.items()}
    out = {key: steps for key, steps in timed.items() if steps is not None}
    if rt.get("mj_step_us"):  # the unit of the subprocess, and inside its loop where there is one
        for key in ("monitor_step_steps", "recorder_step_steps", "recorder_close_step_steps"):
            us = r.get(STEP_FIGURES[key])
            if us is not None:
                out[key] = us / rt["mj_step_us"]
        if rt.get("monitor_step_steps") is not None:
            out["monitor_step_steps"] = rt["monitor_step_steps"]
    n12 = [row["worst_steps"] for row in (scaling or {}).get("rows", []) if row["n"] == 12 and row["measured"]]
    if n12 and all(x is not None for x in n12):
        out["pgr_n12_steps"] = max(n12)
    return out


STARTUP_KEYS = {"start_s": "start_s", "cpu_s": "start_cpu_s", "peak_rss_mb": "start_peak_rss_mb"}
"""Figure of a start-up run (:mod:`.startup`) -> the report's key after ``cold_`` or ``warm_``."""


def _startup_figures(r: dict[str, Any], startup: dict[str, Any] | None, notes: dict[str, str]) -> None:
    """``cold_start_s``, ``warm_start_s`` and their CPU times, peak RSS and the cold run's longest
    silence into the report (``None`` with a note when not measured)."""
    r["startup"] = startup
    for kind in ("cold", "warm"):
        run = (startup or {}).get(kind) or {}
        for src, key in STARTUP_KEYS.items():
            r[f"{kind}_{key}"] = run.get(src)
        if startup is None:
            notes.setdefault(f"{kind}_start_s", "not measured (full run only)")
        elif "error" in run:
            notes[f"{kind}_start_s"] = f"start-up run failed: {run['error']}"
    cold = (startup or {}).get("cold") or {}
    r["cold_start_max_silence_s"] = cold.get("max_silence_s")
    r["cold_start_first_output_s"] = cold.get("first_output_s")
    if startup is not None:
        notes.setdefault(
            "cold_start_s",
            f"{startup['command']} in a subprocess, empty NUMBA_CACHE_DIR: wall time to its first simulated step "
            "(the process's wall time minus its loop's); warm_start_s: the same again with the cache it filled; "
            "*_cpu_s: user + system of the process and its children; *_peak_rss_mb: the largest process's",
        )
