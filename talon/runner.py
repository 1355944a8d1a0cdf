"""Run a scenario: simulate, monitor CR/PCR/PGR, record to Rerun and JSON lines, summarise.

:func:`run_scenario` is what ``talon run NAME``, ``python scenarios/NAME.py`` and the benchmark
call. It composes small parts:

1. :func:`with_overrides` and :class:`RunPlan`: the scenario with the caller's options, and its
   profiles (grip set-point, disturbance) tabulated once for every control step;
2. the simulator, settled on the initial grip (:func:`make_sim`, :func:`settle`);
3. the outputs (:class:`~talon.outputs.Sinks`: the Rerun recorder, the JSON lines, any extra
   sink), checked before anything starts (:mod:`talon.outputs`), opened together and closed
   together whatever happens;
4. the loop (:class:`_Loop`), one :class:`~talon.step_record.StepRecord` per control step for
   every sink, under :func:`talon.interrupts.deferred`: Ctrl-C, SIGTERM or SIGHUP finish the step
   in progress and close the files with all that was buffered;
5. the :class:`~talon.summary.RunSummary`, handed to ``report`` on every exit path.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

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

__all__ = [
    "BLOCK_MOVED_DISTANCE",
    "MEASURES",
    "MEASURE_ZERO",
    "Event",
    "GripStats",
    "MeasureStats",
    "RunInterrupted",
    "RunPlan",
    "RunSummary",
    "StepRecord",
    "default_rrd_path",
    "format_summary",
    "make_sim",
    "run_scenario",
    "with_overrides",
]

PROGRESS_EVERY = 50
"""Steps between two progress-bar updates [-]."""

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
    scenario: Any, *, duration: float | None = None, seed: int | None = None, analysis_period: float | None = None
) -> Any:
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

    scenario: Any
    dt: float
    times: np.ndarray
    grip: np.ndarray
    wrench: np.ndarray
    force: np.ndarray
    moment: np.ndarray

    @classmethod
    def tabulate(cls, scenario: Any, dt: float) -> RunPlan:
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


def run_scenario(
    scenario: Any,
    rrd_path: str | Path | None = None,
    jsonl_path: str | Path | None = None,
    duration: float | None = None,
    seed: int | None = None,
    progress: bool = True,
    *,
    spawn: bool = False,
    analysis_period: float | None = None,
    batch: int | None = None,
    sim_factory: Callable[..., Any] | None = None,
    measures: tuple[Callable, Callable, Callable] | None = None,
    sinks: Iterable[Any] = (),
    report: Callable[[RunSummary], None] | None = None,
    frame_period: float | None = None,
    grip_policy: str = "fixed",
    grip_config: Any = None,
) -> RunSummary:
    """Simulate a scenario with the monitor and the recorder.

    Args:
        scenario: A :class:`scenarios.base.Scenario` (look a name up with ``scenarios.get_scenario``).
        rrd_path: Rerun file to write (``runs/<name>.rrd`` when ``None``).
        jsonl_path: JSON lines file (one object per analysed step), or ``None`` for none.
        duration: Override of the scenario's duration [s].
        seed: Override of the scenario's seed.
        progress: Show a tqdm progress bar.
        spawn: Also stream to a Rerun viewer it opens.
        analysis_period: Override of the time between analyses [s] (default: every step).
        batch: Steps buffered between two Rerun flushes (default: 10 s simulated, 1 s with ``spawn``).
        sim_factory: ``f(sensor=..., seed=...) -> TalonSim``-like object (tests, other models).
        measures: ``(cr, pcr, pgr)`` functions instead of the engine's (see :class:`Monitor`).
        sinks: More outputs, each with ``write(record)`` and ``close()``, closed with the files.
        report: Called with the summary once the outputs are closed, on every exit path (an
            error, a stop signal, the end), before the exception if any propagates.
        frame_period: Time between two 3D frames of the recording (body poses, contacts, force
            arrows) [s]; the time series keep every step (default: every step).
        grip_policy: ``fixed`` (the scenario's set-point profile), ``optimal`` (track PCR's y*)
            or ``optimal:pgr`` (track the y* of PGR's arg-max state): see :mod:`talon.grip`.
        grip_config: A :class:`talon.grip.GripConfig` (the controller's tuning), or ``None``.

    Returns:
        The :class:`RunSummary`.

    Raises:
        RunInterrupted: a stop signal ended the run, after closing the files (it carries the summary).
        talon.errors.ConfigError: an output cannot be written (checked before the run starts).
        talon.errors.OutputError: an output could not be written during the run (e.g. a full disk).
        scenarios.base.ScenarioError: an override is out of range.
    """
    from robustness.runtime import single_threaded_blas

    from .errors import ConfigError
    from .grip import GRIP_POLICIES, GripController
    from .monitor import Monitor, period_steps
    from .outputs import output_problems

    single_threaded_blas()
    if isinstance(scenario, str):
        raise ConfigError("scenario", scenario, "must be a Scenario object (look names up with scenarios.get_scenario)")
    if grip_policy not in GRIP_POLICIES:
        raise ConfigError("grip_policy", grip_policy, f"must be one of {', '.join(GRIP_POLICIES)}")
    sc = with_overrides(scenario, duration=duration, seed=seed, analysis_period=analysis_period)
    rrd = Path(rrd_path) if rrd_path is not None else default_rrd_path(sc.name)
    for problem in output_problems({"--rrd": rrd, "--jsonl": jsonl_path}):
        raise ConfigError(*problem)

    sim = make_sim(sc, sim_factory)
    plan = RunPlan.tabulate(sc, sim.dt)
    held = settle(sim, plan)
    monitor = Monitor(sim.pad_names, analysis_every=period_steps(sc.analysis_period, plan.dt), measures=measures)
    if measures is None:
        _compile_kernels(progress)
    warm_up = getattr(sim, "warm_up", None)  # the simulator's own compiled readouts
    if warm_up is not None:
        warm_up()
    if batch is None:
        batch = max(1, int(round((SPAWN_FLUSH_PERIOD if spawn else RRD_FLUSH_PERIOD) / plan.dt)))
    if frame_period is not None and not (math.isfinite(frame_period) and frame_period > 0):
        raise ConfigError("--frame-period", frame_period, "must be a number of seconds > 0")
    recording = {"spawn": spawn, "batch": batch, "frame_every": period_steps(frame_period, plan.dt)}
    # The grip controller starts from the settled set-point; with the fixed policy it only
    # observes y_now and y* (on the steps written to the JSON lines and on the last one).
    controller = GripController(
        grip_policy, plan.initial_grip, setpoint_range=getattr(sim, "_ctrl_range", None), config=grip_config
    )
    observe = controller.active or jsonl_path is not None
    return _run(
        plan, sim, monitor, held, rrd, jsonl_path, recording, list(sinks), progress, report, (controller, observe)
    )


def make_sim(sc: Any, sim_factory: Callable[..., Any] | None = None) -> Any:
    """The simulator of a scenario: its sensing options and its seed."""
    sensor = None if sc.sensing.ground_truth else sc.sensing
    if sim_factory is None:
        from .sim import TalonSim

        sim_factory = TalonSim
    return sim_factory(sensor=sensor, seed=sc.seed)


def settle(sim: Any, plan: RunPlan) -> np.ndarray:
    """Reset, hold the initial grip for the scenario's settling time; the block's held position. Shape (3,) [m]."""
    sim.reset()
    sim.set_disturbance(np.zeros(6))
    sim.set_grip(plan.initial_grip)
    if plan.scenario.settle > 0:
        sim.settle(plan.scenario.settle)
    return np.array(sim.block_pose()[0], dtype=float)


def _run(
    plan: RunPlan,
    sim: Any,
    monitor: Any,
    held: np.ndarray,
    rrd: Path,
    jsonl_path: str | Path | None,
    recording: dict[str, Any],
    extra: list[Any],
    progress: bool,
    report: Callable[[RunSummary], None] | None,
    grip: tuple[Any, bool],
) -> RunSummary:
    """Open the outputs, run the loop, close the outputs, summarise: whatever happens, in this order."""
    from . import interrupts

    sc = plan.scenario
    controller, observe = grip
    stats = RunStats(controller.policy)
    stats.start_grip(plan.initial_grip)
    loop = None
    with interrupts.deferred() as stop:
        try:
            sinks = _open_sinks(plan, sim, rrd, jsonl_path, recording, extra, controller.policy)
            try:
                loop = _Loop(plan, sim, monitor, held, sinks, stats, stop, progress, controller, observe)
                loop.run()
            except BaseException as exn:
                stop.protected = True  # closing completes, whatever the signals
                # The third stop signal abandons the step in progress (from inside compiled code
                # it surfaces as a SystemError); anything else is not ours to swallow, and is the
                # error to report even if closing fails too.
                aborted = isinstance(exn, KeyboardInterrupt | SystemError) and stop.count >= interrupts.ABORT_AT_SIGNAL
                _close_outputs(sinks, loop, quiet=not aborted)
                if not aborted:
                    raise
            else:
                stop.protected = True
                _close_outputs(sinks, loop, quiet=False)
        finally:
            summary = stats.summary(
                sc.name,
                dt=plan.dt,
                wall=0.0 if loop is None else loop.wall_time,
                analysis_time=monitor.analysis_time,
                n_analysed=monitor.n_analysed,
                warm_starts=monitor.n_warm,
                stopped=loop is not None and loop.stopped_early,
                interrupted=stop.requested or loop is None or not loop.finished,
                rrd_path=str(rrd),
                jsonl_path=None if jsonl_path is None else str(jsonl_path),
            )
            if report is not None and (loop is not None or stats.steps):
                report(summary)
    if summary.interrupted and stop.requested:
        raise RunInterrupted(summary)
    return summary


def _close_outputs(sinks: Any, loop: _Loop | None, *, quiet: bool) -> None:
    """Close the sinks and the progress bar; with ``quiet``, a failure to close is a warning (an
    error already on its way out is the one to report)."""
    try:
        sinks.close()
    except Exception as exn:
        if not quiet:
            raise
        print(f"warning: closing the outputs: {exn}", file=sys.stderr)
    finally:
        if loop is not None:
            loop.close_progress()


def _open_sinks(
    plan: RunPlan,
    sim: Any,
    rrd: Path,
    jsonl_path: str | Path | None,
    recording: dict[str, Any],
    extra: list[Any],
    grip_policy: str = "fixed",
) -> Any:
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
                    gravity=_gravity(sim),
                    **recording,
                )
            )
        except OSError as exn:
            raise ConfigError("--rrd", str(rrd), f"must be a writable file path ({exn.strerror or exn})") from exn
        if jsonl_path is not None:
            try:
                sinks.add(JsonlWriter(jsonl_path, pad_names=tuple(sim.pad_names)))
            except OSError as exn:
                raise ConfigError(
                    "--jsonl", str(jsonl_path), f"must be a writable file path ({exn.strerror or exn})"
                ) from exn
        for sink in extra:
            sinks.add(sink)
    except BaseException:
        try:
            sinks.close()
        except Exception as exn:  # the error that stopped the opening is the one to report
            print(f"warning: closing the outputs: {exn}", file=sys.stderr)
        raise
    return sinks


class _Loop:
    """The control loop: one simulation step, the measures when due, one record for the sinks."""

    def __init__(
        self,
        plan: RunPlan,
        sim: Any,
        monitor: Any,
        held: np.ndarray,
        sinks: Any,
        stats: RunStats,
        stop: Any,
        progress: bool,
        controller: Any = None,
        observe_grip: bool = False,
    ) -> None:
        self.plan, self.sim, self.monitor, self.held = plan, sim, monitor, held
        self.controller, self.observe_grip = controller, observe_grip
        self.active = controller is not None and controller.active
        self.sinks, self.stats, self.stop = sinks, stats, stop
        self.contacts_now = _contact_arrays_source(sim)
        position = getattr(sim, "block_position", None)  # a TalonSim's; another simulator's block_pose
        self.block_position = position if position is not None else lambda: np.asarray(sim.block_pose()[0], float)
        self.stopped_early = False
        self.finished = False
        self._max_force_seen: Any = None
        self._wall0 = time.perf_counter()
        self._wall1: float | None = None
        # The profiles as Python floats (the same values, cheaper per step than numpy scalars).
        self.grip, self.times, self.force, self.moment = (
            a.tolist() for a in (plan.grip, plan.times, plan.force, plan.moment)
        )
        self.bar = None
        if progress:
            from tqdm import tqdm

            self.bar = tqdm(
                total=plan.n_steps,
                desc=plan.scenario.name,
                unit="step",
                unit_scale=True,
                leave=True,
                dynamic_ncols=True,
            )

    def run(self) -> None:
        """Every step of the plan, until the end, the block is lost or a stop is requested.

        The last step run is always analysed, so that the final values describe the final state
        and pending events reach the JSON lines.
        """
        last = self.plan.n_steps - 1
        stop_disp = self.plan.scenario.stop_displacement
        self._wall0 = time.perf_counter()
        try:
            self._steps(last, stop_disp)
        finally:
            self._wall1 = time.perf_counter()
        self.finished = not self.stop.requested

    @property
    def wall_time(self) -> float:
        """Wall time of the loop so far (simulation, measures, recording; not the closing) [s]."""
        return (self._wall1 if self._wall1 is not None else time.perf_counter()) - self._wall0

    def _steps(self, last: int, stop_disp: float | None) -> None:
        for k in range(self.plan.n_steps):
            final = k == last or self.stop.requested
            record = self.step(k, final, stop_disp)
            self.stop.protected = True  # the outputs are written in full, or not at all
            try:
                self.sinks.write(record)
            finally:
                self.stats.written(k, record.analysed)
            self.stop.protected = False
            self.update_progress(k, record)
            if stop_disp is not None and record.displacement > stop_disp:
                self.stopped_early = k < last
                self.stats.lost_force = self.force[k]
                break
            if final:
                break

    def step(self, k: int, final: bool, stop_disp: float | None) -> StepRecord:
        """Simulate step ``k`` and evaluate what is due; the step's record."""
        sim, stats = self.sim, self.stats
        w = self.plan.wrench[k]
        # The grip set-point of this step: the scenario's, or the one the grip controller
        # commanded at the last analysed step.
        setpoint = self.controller.setpoint if self.active else self.grip[k]
        if stats.grip is not None:
            stats.grip.applied(setpoint)
        sim.set_grip(setpoint)
        sim.set_disturbance(w)
        sim.step()
        t, force, moment = self.times[k], self.force[k], self.moment[k]
        # The contacts as sensed (ground truth with ideal sensing): the forces the measures see,
        # and the same contacts the snapshot is built from (cached by the simulator per step).
        pads, positions, normals, forces = self.contacts_now()
        block = self.block_position()
        d = block - self.held
        disp = math.sqrt(d @ d)
        stats.step(k, t, force, moment, disp)
        stats.pad_forces(forces)
        sample, events, grip = None, (), None
        lost = stop_disp is not None and disp > stop_disp
        if self.monitor.due(k) or final or lost:
            snap = sim.snapshot() if pads.shape[0] else None
            sample = self.monitor.analyse(snap, _snapshot_pads(snap, pads), step=k, t=t)
            events = stats.sample(sample, force, moment, disp)
            if snap is not None and snap.max_force is not None and snap.max_force is not self._max_force_seen:
                stats.max_force = float(np.max(snap.max_force))
                self._max_force_seen = snap.max_force  # the simulator's constant array: once per run
            # The one place the grip set-point is decided: it applies from the next step on.
            if self.controller is not None and (self.active or self.observe_grip or final or lost):
                c = self.controller
                c.update(snap, sample.pcr_result, sample.pgr_result, t, model=sample.model, observe=not self.active)
                grip = c.last
                if stats.grip is not None:
                    stats.grip.update(grip)
                more = [stats.grip_event(ev, k, force, moment, disp) for ev in c.pop_events()]
                if more:
                    events = (*events, *more)
        gpos, gquat = sim.geom_poses()
        return StepRecord(
            step=k,
            t=t,
            grip_setpoint=setpoint,
            disturbance=w,
            block_position=block,
            displacement=disp,
            joint_angles=np.asarray(sim.joint_angles(), dtype=float),
            geom_positions=gpos,
            geom_quats_wxyz=gquat,
            contact_pads=pads,
            contact_positions=positions,
            contact_normals=normals,
            contact_forces=forces,
            sample=sample,
            events=events,
            y_now=None if grip is None or not grip.y_now.size else grip.y_now,
            y_star=None if grip is None or not grip.y_star.size else grip.y_star,
            grip=grip,
        )

    def update_progress(self, k: int, record: StepRecord) -> None:
        if self.bar is not None and (k + 1) % PROGRESS_EVERY == 0:
            pgr = self.stats.final["pgr"]
            self.bar.set_postfix_str(f"PGR {'—' if pgr is None else format(pgr, '.4f')}", refresh=False)
            self.bar.update(PROGRESS_EVERY)

    def close_progress(self) -> None:
        if self.bar is not None:
            self.bar.update(self.stats.steps - self.bar.n)
            self.bar.close()
            self.bar = None


COMPILE_NOTICE_S = 1.0
"""A warm-up analysis longer than this [s] was numba compiling the kernels: say so."""


def _compile_kernels(progress: bool) -> None:
    """Analyse the paper's grasp (a data file of the engine; the simulator and its sensor noise
    are left alone) once before the timed loop, so that the first run after installation
    compiles the engine's kernels here (numba caches them on disk) rather than inside the loop,
    its progress bar and its real-time factor."""
    import robustness as rb

    t0 = time.perf_counter()
    rb.analyze(rb.load_snapshot(rb.paper_grasp_path()))
    took = time.perf_counter() - t0
    if progress and took > COMPILE_NOTICE_S:
        print(
            f"compiled the robustness kernels in {took:.0f} s (first run after installation; cached now)",
            file=sys.stderr,
        )


def _contact_arrays_source(sim: Any) -> Callable[[], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """``f() -> (pads (k,), positions (k, 3) [m], normals (k, 3), forces (k, 3) [N])`` of the sensed contacts now.

    A :class:`~talon.sim.TalonSim` gives them as arrays; another simulator's list of
    :class:`~talon.contacts.PadContact` (``sensed_contacts`` or ``pad_contacts``) is stacked.
    """
    arrays = getattr(sim, "sensed_contact_arrays", None)
    if arrays is not None:

        def from_arrays() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
            a = arrays()
            return a.index, a.position, a.normal, a.force

        return from_arrays
    contacts_now = getattr(sim, "sensed_contacts", sim.pad_contacts)

    def from_list() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        contacts = contacts_now()
        kc = len(contacts)
        pads = np.fromiter((c.index for c in contacts), dtype=np.int64, count=kc)
        rows = [np.array([getattr(c, f) for c in contacts], dtype=float).reshape(kc, 3) for f in ("position", "normal")]
        force = np.array([c.force for c in contacts], dtype=float).reshape(kc, 3)
        return pads, rows[0], rows[1], force

    return from_list


def _gravity(sim: Any) -> np.ndarray | None:
    """The simulator's gravity vector, if it has a MuJoCo model."""
    model = getattr(sim, "model", None)
    opt = getattr(model, "opt", None)
    return None if opt is None else np.array(opt.gravity, dtype=float)


def _snapshot_pads(snap: Any, c_pads: np.ndarray) -> np.ndarray:
    """Pad index of each snapshot contact: the snapshot is built from the same sensed contacts."""
    if snap is None:
        return np.zeros(0, dtype=np.int64)
    if snap.n_contacts != c_pads.shape[0]:
        raise RuntimeError(
            f"snapshot has {snap.n_contacts} contacts but the simulator reports {c_pads.shape[0]} pad contacts"
        )
    return c_pads
