"""Run a scenario: simulate, monitor CR/PCR/PGR, record to Rerun and JSON lines, summarise.

:func:`run_scenario` is what ``talon run NAME``, ``python scenarios/NAME.py`` and the benchmark
call. It composes small parts:

1. :func:`with_overrides` and :class:`RunPlan`: the scenario with the caller's options, and its
   profiles (grip set-point, disturbance) tabulated once for every control step;
2. the simulator, settled on the initial grip (:func:`make_sim`, :func:`settle`);
3. the outputs (:class:`~talon.outputs.Sinks`: the Rerun recorder, the JSON lines, any extra
   sink), checked before anything starts (:mod:`talon.outputs`), opened together and closed
   together whatever happens;
4. the run loop (:class:`talon.loop.Loop`) configured by the scenario's hooks
   (:mod:`talon.scenario_run`), one :class:`~talon.step_record.StepRecord` per control step for
   every sink, under :func:`talon.interrupts.deferred`: Ctrl-C, SIGTERM or SIGHUP finish the step
   in progress and close the files with all that was buffered;
5. the :class:`~talon.summary.RunSummary`, handed to ``report`` on every exit path.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .scenario_run import ScenarioGrip, ScenarioHooks
from .step_record import StepRecord
from .summary import (
    BLOCK_MOVED_DISTANCE,
    MEASURE_ZERO,
    MEASURES,
    Event,
    GripStats,
    MeasureStats,
    RunStats,
    RunSummary,
    format_summary,
)

if TYPE_CHECKING:
    from scenarios.base import Scenario

    from .monitor import Monitor
    from .outputs import Sinks
    from .simulator import Simulator

__all__ = [
    "BLOCK_MOVED_DISTANCE",
    "MEASURES",
    "MEASURE_ZERO",
    "Event",
    "GripStats",
    "MeasureStats",
    "RunInterrupted",
    "RunOptions",
    "RunPlan",
    "RunSummary",
    "StepRecord",
    "default_rrd_path",
    "format_summary",
    "make_sim",
    "run_scenario",
    "with_overrides",
]

RRD_FLUSH_PERIOD = 10.0
"""Simulated time between two sends of the buffered series to the recording [s] (see
:data:`talon.outputs.DEFAULT_BATCH`: fewer, larger chunks keep a long run's memory flat)."""

SPAWN_FLUSH_PERIOD = 1.0
"""The same while a viewer watches live (``spawn``): the viewer lags by at most this much [s]."""


class RunInterrupted(KeyboardInterrupt):
    """A stop signal ended a run; the files were closed and ``summary`` describes what was recorded."""

    def __init__(self, summary: RunSummary) -> None:
        super().__init__("run interrupted")
        self.summary = summary


def default_rrd_path(scenario_name: str) -> Path:
    """``runs/<scenario>.rrd`` under the current directory."""
    return Path("runs") / f"{scenario_name}.rrd"


def with_overrides(
    scenario: Scenario, *, duration: float | None = None, seed: int | None = None, analysis_period: float | None = None
) -> Scenario:
    """The scenario with the options that are not ``None`` changed (and validated again).

    Raises:
        scenarios.base.ScenarioError: an option is out of range.
    """
    changes = {
        k: v for k, v in (("duration", duration), ("seed", seed), ("analysis_period", analysis_period)) if v is not None
    }
    return scenario.with_options(**changes) if changes else scenario


@dataclass(frozen=True)
class RunPlan:
    """A scenario's profiles tabulated on its control steps, before the run.

    Attributes:
        scenario: The scenario, overrides applied.
        dt: Control step [s].
        times: Time at the end of each step, from the recording's start. Shape (n,) [s].
        grip: Grip set-point of each step. Shape (n,) [rad].
        wrench: Disturbance of each step at the block's COM. Shape (n, 6) [N, N·m].
        force, moment: Its force and moment magnitudes. Shape (n,) [N], [N·m].
    """

    scenario: Scenario
    dt: float
    times: np.ndarray
    grip: np.ndarray
    wrench: np.ndarray
    force: np.ndarray
    moment: np.ndarray

    @classmethod
    def tabulate(cls, scenario: Scenario, dt: float) -> RunPlan:
        """Evaluate the scenario's profiles once for every control step of length ``dt`` [s]."""
        n_steps = max(1, int(round(scenario.duration / dt)))
        times = (np.arange(n_steps) + 1) * dt
        wrench = np.asarray(scenario.disturbance_at(times), dtype=float)  # (n, 6)
        return cls(
            scenario=scenario,
            dt=float(dt),
            times=times,
            grip=np.asarray(scenario.grip_at(times), dtype=float),
            wrench=wrench,
            force=np.linalg.norm(wrench[:, :3], axis=1),
            moment=np.linalg.norm(wrench[:, 3:], axis=1),
        )

    @property
    def n_steps(self) -> int:
        """Number of control steps."""
        return int(self.times.shape[0])

    @property
    def initial_grip(self) -> float:
        """The grip set-point held while settling, before the first step [rad]."""
        return float(self.scenario.grip_at(np.zeros(1))[0])


@dataclass(frozen=True)
class RunOptions:
    """How :func:`run_scenario` runs a scenario: its outputs, its overrides, its parts.

    Attributes:
        rrd_path: Rerun file to write (``runs/<name>.rrd`` when ``None``).
        jsonl_path: JSON lines file (one object per analysed step), or ``None`` for none.
        duration: Override of the scenario's duration [s].
        seed: Override of the scenario's seed.
        analysis_period: Override of the time between analyses [s] (default: every step).
        progress: Show a tqdm progress bar.
        spawn: Also stream to a Rerun viewer it opens.
        batch: Steps buffered between two Rerun flushes (default: 10 s simulated, 1 s with ``spawn``).
        frame_period: Time between two 3D frames of the recording (body poses, contacts, force
            arrows) [s]; the time series keep every step (default: every step).
        grip_policy: ``fixed`` (the scenario's set-point profile), ``optimal`` (track PCR's y*)
            or ``optimal:pgr`` (track the y* of PGR's arg-max state): see :mod:`talon.grip`.
        grip_config: A :class:`talon.grip.GripConfig` (the controller's tuning), or ``None``.
        sim_factory: ``f(sensor=..., seed=...) -> Simulator`` (default :class:`~talon.sim.TalonSim`).
        measures: ``(cr, pcr, pgr)`` functions instead of the engine's (see :class:`~talon.monitor.Monitor`).
        anchor: Where PCR and PGR place the forces: ``model`` (the paper's) or ``measured`` (the
            measured forces plus ``E y``; see :class:`~talon.monitor.Monitor`).
        sinks: More outputs, each with ``write(record)`` and ``close()``, closed with the files.
        report: Called with the summary once the outputs are closed, on every exit path (an
            error, a stop signal, the end), before the exception if any propagates.
    """

    rrd_path: str | Path | None = None
    jsonl_path: str | Path | None = None
    duration: float | None = None
    seed: int | None = None
    analysis_period: float | None = None
    progress: bool = True
    spawn: bool = False
    batch: int | None = None
    frame_period: float | None = None
    grip_policy: str = "fixed"
    grip_config: Any = None
    sim_factory: Callable[..., Simulator] | None = None
    measures: tuple[Callable, Callable, Callable] | None = None
    anchor: str = "model"
    sinks: tuple[Any, ...] = ()
    report: Callable[[RunSummary], None] | None = None


def run_scenario(scenario: Scenario, options: RunOptions | None = None, /, **changes: Any) -> RunSummary:
    """Simulate a scenario with the monitor and the recorder.

    Args:
        scenario: A :class:`scenarios.base.Scenario` (look a name up with ``scenarios.get_scenario``).
        options: The :class:`RunOptions` (default: every default).
        **changes: Fields of :class:`RunOptions` to change, e.g. ``rrd_path=..., progress=False``.

    Returns:
        The :class:`RunSummary`.

    Raises:
        RunInterrupted: a stop signal ended the run, after closing the files (it carries the summary).
        talon.errors.ConfigError: an output cannot be written (checked before the run starts).
        talon.errors.OutputError: an output could not be written during the run (e.g. a full disk).
        scenarios.base.ScenarioError: an override is out of range.
        TypeError: a keyword that is not a field of :class:`RunOptions`.
    """
    from robustness.runtime import single_threaded_blas
    from scenarios.adapt import adapt

    from .errors import ConfigError
    from .grip import GRIP_POLICIES, GripController
    from .monitor import Monitor, period_steps
    from .outputs import output_problems
    from .scenario_run import grasp_scale

    opts = replace(options or RunOptions(), **changes)
    single_threaded_blas()
    if isinstance(scenario, str):
        raise ConfigError("scenario", scenario, "must be a Scenario object (look names up with scenarios.get_scenario)")
    if opts.grip_policy not in GRIP_POLICIES:
        raise ConfigError("grip_policy", opts.grip_policy, f"must be one of {', '.join(GRIP_POLICIES)}")
    sc = with_overrides(scenario, duration=opts.duration, seed=opts.seed, analysis_period=opts.analysis_period)
    rrd = Path(opts.rrd_path) if opts.rrd_path is not None else default_rrd_path(sc.name)
    for problem in output_problems({"--rrd": rrd, "--jsonl": opts.jsonl_path}):
        raise ConfigError(*problem)
    frame_period = opts.frame_period
    if frame_period is not None and not (math.isfinite(frame_period) and frame_period > 0):
        raise ConfigError("--frame-period", frame_period, "must be a number of seconds > 0")

    sim = make_sim(sc, opts.sim_factory)
    sc = adapt(sc, grasp_scale(sim))  # the scenario's numbers for this hand and object
    plan = RunPlan.tabulate(sc, sim.dt)
    held = settle(sim, plan)
    monitor = Monitor(
        sim.pad_names,
        analysis_every=period_steps(sc.analysis_period, plan.dt),
        measures=opts.measures,
        anchor=opts.anchor,
    )
    _compile_kernels(opts.progress, sim, engine=opts.measures is None)
    batch = opts.batch
    if batch is None:
        batch = max(1, int(round((SPAWN_FLUSH_PERIOD if opts.spawn else RRD_FLUSH_PERIOD) / plan.dt)))
    recording = {"spawn": opts.spawn, "batch": batch, "frame_every": period_steps(frame_period, plan.dt)}
    # The grip controller starts from the settled set-point; with the fixed policy it only
    # observes y_now and y* (on the steps written to the JSON lines and on the last one).
    controller = GripController(
        opts.grip_policy,
        plan.initial_grip,
        setpoint_range=sim.setpoint_range,
        config=opts.grip_config,
        synergy=sim.synergy.direction if hasattr(sim, "synergy") else None,
    )
    parts = _Parts(plan, sim, monitor, held, rrd, ScenarioGrip(controller), recording)
    return _run(parts, opts, observe_grip=controller.active or opts.jsonl_path is not None)


def make_sim(sc: Scenario, sim_factory: Callable[..., Simulator] | None = None) -> Simulator:
    """The simulator of a scenario: its sensing options (the wrench estimated from the sensed
    contacts if they say so) and its seed."""
    sensor = None if sc.sensing.ground_truth else sc.sensing
    if sim_factory is None:
        from .sim import TalonSim

        sim_factory = TalonSim
    if sc.sensing.estimate_wrench:
        return sim_factory(sensor=sensor, seed=sc.seed, wrench_source=sc.sensing.wrench_source)
    return sim_factory(sensor=sensor, seed=sc.seed)


def settle(sim: Simulator, plan: RunPlan) -> np.ndarray:
    """Reset, hold the initial grip for the scenario's settling time; the block's held position. Shape (3,) [m]."""
    from . import loop

    sim.reset()
    sim.set_disturbance(np.zeros(6))
    sim.set_grip(plan.initial_grip)
    if plan.scenario.settle > 0:
        loop.settle(sim, plan.scenario.settle)
    return np.array(sim.block_pose().position, dtype=float)


@dataclass(frozen=True)
class _Parts:
    """What :func:`run_scenario` built for one run, before the outputs are opened."""

    plan: RunPlan
    sim: Simulator
    monitor: Monitor
    held: np.ndarray
    rrd: Path
    grip: ScenarioGrip
    recording: dict[str, Any]


def _run(parts: _Parts, opts: RunOptions, *, observe_grip: bool) -> RunSummary:
    """Open the outputs, run the loop, close the outputs, summarise: whatever happens, in this order."""
    from . import interrupts
    from .loop import Loop

    plan, sim, monitor = parts.plan, parts.sim, parts.monitor
    sc = plan.scenario
    stats = RunStats(parts.grip.controller.policy)
    stats.start_grip(plan.initial_grip)
    hooks: ScenarioHooks | None = None
    loop_start = time.perf_counter()
    loop_end: float | None = None
    finished = False
    with interrupts.deferred() as stop:
        try:
            sinks = _open_sinks(plan, sim, parts.rrd, opts, parts.grip.controller.policy, parts.recording)
            try:
                hooks = ScenarioHooks(plan, sim, monitor, stats, parts.grip, observe_grip, stop, opts.progress)
                loop = Loop(sim, (hooks,), monitor=monitor, controller=parts.grip, sinks=sinks, held=parts.held,
                            guard=stop)  # fmt: skip
                loop_start = time.perf_counter()
                try:
                    loop.run(plan.n_steps)
                finally:
                    loop_end = time.perf_counter()
                finished = not stop.requested
            except BaseException as exn:
                stop.protected = True  # closing completes, whatever the signals
                # The third stop signal abandons the step in progress (from inside compiled code
                # it surfaces as a SystemError); anything else is not ours to swallow, and is the
                # error to report even if closing fails too.
                aborted = isinstance(exn, KeyboardInterrupt | SystemError) and stop.count >= interrupts.ABORT_AT_SIGNAL
                _close_outputs(sinks, hooks, quiet=not aborted)
                if not aborted:
                    raise
            else:
                stop.protected = True
                _close_outputs(sinks, hooks, quiet=False)
        finally:
            ran = hooks is not None
            summary = stats.summary(
                sc.name,
                dt=plan.dt,
                wall=0.0 if not ran else (loop_end or time.perf_counter()) - loop_start,
                analysis_time=monitor.analysis_time,
                n_analysed=monitor.n_analysed,
                warm_starts=monitor.n_warm,
                stopped=ran and hooks.stopped_early,
                interrupted=stop.requested or not finished,
                rrd_path=str(parts.rrd),
                jsonl_path=None if opts.jsonl_path is None else str(opts.jsonl_path),
            )
            summary = replace(summary, anchor=opts.anchor)
            if opts.report is not None and (ran or stats.steps):
                opts.report(summary)
    if summary.interrupted and stop.requested:
        raise RunInterrupted(summary)
    return summary


def _close_outputs(sinks: Sinks, hooks: ScenarioHooks | None, *, quiet: bool) -> None:
    """Close the sinks and the progress bar; with ``quiet``, a failure to close is a warning (an
    error already on its way out is the one to report)."""
    try:
        sinks.close()
    except Exception as exn:
        if not quiet:
            raise
        print(f"warning: closing the outputs: {exn}", file=sys.stderr)
    finally:
        if hooks is not None:
            hooks.close_progress()


def _open_sinks(
    plan: RunPlan, sim: Simulator, rrd: Path, opts: RunOptions, grip_policy: str, recording: dict[str, Any]
) -> Sinks:
    """The Rerun recorder, the JSON lines writer and the extra sinks, opened together: if one cannot
    be opened, those already open are closed again."""
    from .errors import ConfigError
    from .outputs import JsonlWriter, Recorder, Sinks

    sc = plan.scenario
    sinks = Sinks()
    try:
        try:
            sinks.add(
                Recorder(
                    rrd,
                    pad_names=tuple(sim.pad_names),
                    geometry=sim.geometry(),
                    recording_name=sc.name,
                    properties={
                        "scenario": sc.name,
                        "summary": sc.summary,
                        "duration [s]": sc.duration,
                        "seed": sc.seed,
                        "analysis period [s]": sc.analysis_period or plan.dt,
                        "description": sc.description,
                        "grip policy": grip_policy,
                    },
                    gravity=sim.gravity,
                    look_at=sim.block_pose().position,  # the camera on this hand's object
                    joint_names=getattr(sim, "joint_names", None),
                    **recording,
                )
            )
        except OSError as exn:
            raise ConfigError("--rrd", str(rrd), f"must be a writable file path ({exn.strerror or exn})") from exn
        if opts.jsonl_path is not None:
            try:
                sinks.add(JsonlWriter(opts.jsonl_path, pad_names=tuple(sim.pad_names)))
            except OSError as exn:
                raise ConfigError(
                    "--jsonl", str(opts.jsonl_path), f"must be a writable file path ({exn.strerror or exn})"
                ) from exn
        for sink in opts.sinks:
            sinks.add(sink)
    except BaseException:
        try:
            sinks.close()
        except Exception as exn:  # the error that stopped the opening is the one to report
            print(f"warning: closing the outputs: {exn}", file=sys.stderr)
        raise
    return sinks


def _compile_kernels(progress: bool, sim: Simulator, *, engine: bool) -> None:
    """Compile (or load from numba's cache) what the timed loop runs compiled, before it starts, so
    that the first run after installation compiles here rather than inside the loop, its progress
    bar and its real-time factor: with ``engine``, the engine's kernels by analysing the paper's
    grasp (:func:`robustness.warm.warm_kernels`, on two cores where there are two; the simulator
    and its sensor noise are left alone), then the simulator's own readouts (``sim.warm_up``).

    While numba compiles, :func:`talon.compile_notice.compile_notice` says so on stderr from the
    first moment, and how long so far at least every ``TICK_S`` (a redrawn line on a terminal
    with ``progress``, else lines); a run whose kernels are all in the cache prints nothing."""
    from .compile_notice import compile_notice

    with compile_notice(sys.stderr, bar=progress):
        if engine:
            from robustness.warm import warm_kernels

            warm_kernels()
        sim.warm_up()
