"""Memory: the resident set size of a process, and its growth over a long ``hold`` run (issue 9)."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from .config import REPO, RSS_ANALYSIS_PERIOD, RSS_SCENARIO, Config, progress
from .jsonio import json_safe


def _rss_mb() -> float | None:
    """Current resident set size of this process [MiB] (Linux ``/proc``; ``None`` elsewhere)."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return pages * os.sysconf("SC_PAGE_SIZE") / (1024.0 * 1024.0)


def rss_child(out_path: str, duration: float, sample_every: float) -> None:
    """Runs in a subprocess of its own: ``hold`` with the measures every ``RSS_ANALYSIS_PERIOD``,
    the resident set size sampled every ``sample_every`` of simulated time.

    The samples are taken in :meth:`talon.sim.TalonSim.step` (wrapped for this process only),
    so they follow simulated time whatever the run loop does around the step.
    """
    import talon.sim as sim_module
    from scenarios import get_scenario
    from talon.runner import run_scenario

    samples: list[tuple[float, float]] = []
    step = sim_module.TalonSim.step
    next_t = [0.0]

    def sampling_step(self, n: int = 1) -> None:
        step(self, n)
        t = self.time
        if t >= next_t[0]:
            rss = _rss_mb()
            if rss is not None:
                samples.append((t, rss))
            next_t[0] = t + sample_every

    sim_module.TalonSim.step = sampling_step
    t0 = time.perf_counter()
    s = run_scenario(
        get_scenario(RSS_SCENARIO),
        rrd_path=str(Path(out_path).with_suffix(".rrd")),
        duration=duration,
        analysis_period=RSS_ANALYSIS_PERIOD,
        progress=False,
    )
    out = {
        "scenario": s.scenario,
        "sim_duration_s": s.sim_duration,
        "analysed_steps": s.analysed,
        "loop_wall_s": s.wall_time,
        "call_wall_s": time.perf_counter() - t0,
        "samples": samples,
        "peak_rss_mb": max_rss_mb(),
    }
    Path(out_path).write_text(json.dumps(json_safe(out)))


def rss_growth(samples: list[tuple[float, float]], warmup: float) -> dict[str, Any]:
    """Growth of the RSS after ``warmup`` of simulated time [MiB per simulated minute]: the
    least-squares slope over the samples with ``t >= warmup``, and the end-to-end difference."""
    late = [(t, r) for t, r in samples if t >= warmup]
    if len(late) < 2 or late[-1][0] <= late[0][0]:
        return {"growth_mb_per_sim_min": None, "note": f"fewer than two RSS samples after {warmup:g} s simulated"}
    t = np.array([x[0] for x in late])
    r = np.array([x[1] for x in late])
    slope = float(np.polyfit(t, r, 1)[0])  # [MiB / s]
    return {
        "growth_mb_per_sim_min": 60.0 * slope,
        "end_to_end_mb_per_sim_min": 60.0 * (r[-1] - r[0]) / (t[-1] - t[0]),
        "rss_at_warmup_mb": float(r[0]),
        "rss_at_end_mb": float(r[-1]),
        "samples_used": len(late),
    }


RSS_TIMEOUT_S = 3600.0
"""The memory subprocess is stopped after this long [s]."""


def bench_rss(cfg: Config) -> dict[str, Any] | None:
    """The memory run in a subprocess (``None`` when ``cfg.rss_duration`` is ``None``)."""
    if cfg.rss_duration is None:
        return None
    with tempfile.TemporaryDirectory(prefix="bench_rss_") as tmp:
        out = Path(tmp) / "rss.json"
        cmd = [
            sys.executable,
            "-m",
            "talon.bench",
            "--rss-child",
            str(out),
            "--rss-duration",
            repr(cfg.rss_duration),
            "--rss-sample-every",
            repr(cfg.rss_sample_every),
        ]
        progress(
            f"rss: {RSS_SCENARIO}, {cfg.rss_duration:g} s simulated, measures every {RSS_ANALYSIS_PERIOD:g} s "
            "(subprocess; several minutes)"
        )
        try:
            proc = subprocess.run(cmd, cwd=REPO, stdout=subprocess.PIPE, timeout=RSS_TIMEOUT_S, check=False)
        except subprocess.TimeoutExpired:
            return {"error": f"timed out after {RSS_TIMEOUT_S:g} s"}
        if proc.returncode != 0 or not out.exists():
            return {"error": f"memory subprocess exited with status {proc.returncode}"}
        res = json.loads(out.read_text())
    res["warmup_s"] = cfg.rss_warmup
    res["analysis_period_s"] = RSS_ANALYSIS_PERIOD
    res.update(rss_growth([tuple(x) for x in res["samples"]], cfg.rss_warmup))
    return res


def max_rss_mb() -> float:
    """Peak resident set size of this process [MiB] (ru_maxrss is KiB on Linux, bytes on macOS)."""
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / (1024.0 * 1024.0) if sys.platform == "darwin" else rss / 1024.0
