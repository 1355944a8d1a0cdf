"""The monitored step: ``paper-disturbances`` with CR, PCR and PGR every step and a Rerun recording, in a
subprocess of its own, with the recorder's share and the unit timed inside the loop."""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from .clock import MjStepClock
from .config import REPO, SCENARIO, Config, progress
from .jsonio import json_safe
from .memory import max_rss_mb

RECORDER_CLASS = "Recorder"
"""Class of :mod:`talon.outputs.recorder` whose methods make up the recording's share of a step."""

RECORDER_NOT_PER_STEP = ("__init__", "close", "__exit__")
"""Its methods that run before or after the loop (not part of a step's wall time)."""


REALTIME_TIMEOUT_S = 3600.0
"""The real-time subprocess is stopped after this long (something is badly wrong) [s]."""

REALTIME_UNIT_SAMPLES = 15
"""Samples of the unit the real-time subprocess times just before and just after its run [-]."""

REALTIME_UNIT_EVERY, REALTIME_UNIT_CALLS = 100, 50
"""Inside the scenario's loop, one sample of the unit (this many mj_step calls) after every this
many steps, paired with those steps: about 1 % of the loop's time, taken out of its figures [-]."""

REALTIME_MIN_CHUNKS = 5
"""Fewest paired chunks for ``monitor_step_steps`` from inside the loop; a shorter run divides by
the unit timed before and after it [-]."""


class MethodClock:
    """Wall time spent in the methods of one class (outermost calls only, so a method that
    calls another is not counted twice), installed by replacing the class's functions."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.calls = 0
        self.methods: list[str] = []
        self._depth = 0

    def install(self, cls: type, skip: tuple[str, ...] = ("__init__",)) -> None:
        """Time every function of ``cls`` except the dunders; the methods in ``skip`` are not
        timed, and neither is what they call (the constructor's own set-up calls, say)."""
        import functools
        import inspect

        for name, fn in list(vars(cls).items()):
            if not inspect.isfunction(fn) or (name.startswith("__") and name not in skip):
                continue
            counted = name not in skip

            @functools.wraps(fn)
            def timed(*args, _fn=fn, _counted=counted, **kwargs):
                if self._depth:
                    return _fn(*args, **kwargs)
                self._depth += 1
                t0 = time.perf_counter()
                try:
                    return _fn(*args, **kwargs)
                finally:
                    if _counted:
                        self.seconds += time.perf_counter() - t0
                        self.calls += 1
                    self._depth -= 1

            setattr(cls, name, timed)
            if counted:
                self.methods.append(name)


class LoopUnit:
    """The unit timed inside a loop: installed on a class's per-step method, after every
    ``every``-th call it times one sample of ``calls`` mj_step calls on its own clock, and pairs
    it with the wall time per call of the chunk of calls since the previous sample (which does
    not count the samples themselves, kept apart in ``injected_s``)."""

    def __init__(self, clock: MjStepClock, every: int, calls: int) -> None:
        self.clock, self.every, self.calls = clock, every, calls
        self.chunks: list[tuple[float, float]] = []  # (wall per call of the chunk, unit) [µs]
        self.injected_s = 0.0
        self._count = 0
        self._since: float | None = None

    def install(self, cls: type, name: str) -> None:
        fn = getattr(cls, name)

        def counted(*args, _fn=fn, **kwargs):
            out = _fn(*args, **kwargs)
            self.tick()
            return out

        setattr(cls, name, counted)

    def tick(self) -> None:
        self._count += 1
        if self._count % self.every:
            return
        now = time.perf_counter()
        unit = self.clock.sample(1, per_sample=self.calls)[0]
        after = time.perf_counter()
        self.injected_s += after - now
        if self._since is not None:
            self.chunks.append((1e6 * (now - self._since) / self.every, unit))
        self._since = after

    @property
    def steps(self) -> float | None:
        """Median over the chunks of their wall time per call over their unit [physics steps]."""
        return statistics.median(w / u for w, u in self.chunks) if len(self.chunks) >= REALTIME_MIN_CHUNKS else None


def realtime_child(out_path: str, rrd_path: str, duration: float | None, show_progress: bool) -> None:
    """Runs in a subprocess of its own: the scenario, its wall time, the recorder's share and
    the process's peak RSS."""
    import talon.outputs.recorder as recording
    from scenarios import get_scenario
    from talon.runner import run_scenario

    clock = MethodClock()
    closing = [0.0]  # time in the recorder's close [s]: the last flush, which a run within one batch only has
    recorder_cls = getattr(recording, RECORDER_CLASS, None)
    if recorder_cls is not None:  # the share of the loop: construction and closing come before and after it
        clock.install(recorder_cls, skip=RECORDER_NOT_PER_STEP)
        close = getattr(recorder_cls, "close", None)
        if close is not None:

            def timed_close(*args, **kwargs):
                t = time.perf_counter()
                try:
                    return close(*args, **kwargs)
                finally:
                    closing[0] += time.perf_counter() - t

            recorder_cls.close = timed_close
    import talon.scenario_run

    unit_clock = MjStepClock()  # the unit, timed in this process before, during and after the run
    in_loop = LoopUnit(unit_clock, REALTIME_UNIT_EVERY, REALTIME_UNIT_CALLS)
    in_loop.install(talon.scenario_run.ScenarioHooks, "before_step")  # once per step of the run loop
    rss_before = max_rss_mb()
    unit_before = unit_clock.sample(REALTIME_UNIT_SAMPLES)
    t0 = time.perf_counter()
    s = run_scenario(get_scenario(SCENARIO), rrd_path=rrd_path, duration=duration, progress=show_progress)
    call_wall = time.perf_counter() - t0 - in_loop.injected_s
    unit_after = unit_clock.sample(REALTIME_UNIT_SAMPLES)
    loop_wall = s.wall_time - in_loop.injected_s  # without the unit's samples inside the loop
    out = {
        "mj_step_us": statistics.median(unit_before + unit_after),
        "mj_step_samples_us": unit_before + unit_after,
        "in_loop_chunks": in_loop.chunks,
        "in_loop_unit_s": in_loop.injected_s,
        "monitor_step_steps": in_loop.steps,
        "scenario": s.scenario,
        "sim_duration_s": s.sim_duration,
        "steps": s.steps,
        "analysed_steps": s.analysed,
        "loop_wall_s": loop_wall,
        "realtime_factor": s.sim_duration / loop_wall if loop_wall > 0 else None,
        "call_wall_s": call_wall,
        "realtime_factor_incl_setup": s.sim_duration / call_wall,
        "step_cost_us": 1e6 * loop_wall / s.steps if s.steps else None,
        "analysis_cost_us": 1e6 * s.analysis_cost,
        "recorder_wall_s": clock.seconds if recorder_cls is not None else None,
        "recorder_calls": clock.calls,
        "recorder_methods": clock.methods,
        "recorder_step_us": 1e6 * clock.seconds / s.steps if recorder_cls is not None and s.steps else None,
        "recorder_close_s": closing[0] if recorder_cls is not None else None,
        "recorder_close_step_us": 1e6 * closing[0] / s.steps if recorder_cls is not None and s.steps else None,
        "peak_rss_mb": max_rss_mb(),
        "rss_before_run_mb": rss_before,
        "rrd_bytes": Path(rrd_path).stat().st_size if Path(rrd_path).exists() else None,
        "final": {m: ms.final for m, ms in s.measures.items()},
        "minimum": {m: ms.minimum for m, ms in s.measures.items()},
        "stopped_early": s.stopped_early,
    }
    Path(out_path).write_text(json.dumps(json_safe(out)))


def bench_realtime(cfg: Config) -> dict[str, Any]:
    """Run the scenario in a subprocess (its own RSS), recording to a temporary .rrd."""
    with tempfile.TemporaryDirectory(prefix="bench_rt_") as tmp:
        out, rrd = Path(tmp) / "summary.json", Path(tmp) / f"{SCENARIO}.rrd"
        cmd = [sys.executable, "-m", "talon.bench", "--realtime-child", str(out), "--realtime-rrd", str(rrd)]
        if cfg.realtime_duration is not None:
            cmd += ["--realtime-duration", str(cfg.realtime_duration)]
        if sys.stderr.isatty():
            cmd.append("--realtime-progress")
        what = "the full scenario" if cfg.realtime_duration is None else f"{cfg.realtime_duration:g} s"
        progress(f"realtime: {SCENARIO}, {what}, CR+PCR+PGR every step, recording to .rrd (subprocess)")
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, cwd=REPO, stdout=subprocess.PIPE, timeout=REALTIME_TIMEOUT_S, check=False)
        except subprocess.TimeoutExpired:
            return {"error": f"timed out after {REALTIME_TIMEOUT_S:g} s"}
        process_wall = time.perf_counter() - t0
        if proc.returncode != 0 or not out.exists():
            return {"error": f"scenario subprocess exited with status {proc.returncode}"}
        res = json.loads(out.read_text())
        res["process_wall_s"] = process_wall
        res["duration_override_s"] = cfg.realtime_duration
        return res
