"""Run a scenario: simulate, monitor CR/PCR/PGR, record to Rerun and JSON lines, summarise.

:func:`run_scenario` is what ``talon run NAME``, ``python scenarios/NAME.py`` and the benchmark
call. The scenario's profiles are tabulated once before the loop; each control step then costs
one MuJoCo step, one snapshot, the measures (on analysed steps) and a few microseconds of
buffering. Ctrl-C or an error mid-run still closes the ``.rrd`` and JSON lines files, so that
what was recorded stays readable.
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "BLOCK_MOVED_DISTANCE",
    "Event",
    "GripStats",
    "MeasureStats",
    "RunInterrupted",
    "RunSummary",
    "default_rrd_path",
    "format_summary",
    "run_scenario",
]

BLOCK_MOVED_DISTANCE = 2e-3
"""The block "has really moved" once its centre is this far from its held pose [m]."""

MEASURE_ZERO = 1e-9
"""A measure at or below this counts as zero (its solvers return ~1e-17 for an exact zero) [-]."""

PROGRESS_EVERY = 50
"""Steps between two progress-bar updates [-]."""

MEASURES = ("cr", "pcr", "pgr")


@dataclass(frozen=True)
class Event:
    """Something that happened once during a run, with the disturbance acting at that moment.

    Attributes:
        name: ``cr_zero``, ``pcr_zero``, ``pgr_zero`` (the measure first reached zero, within
            ``MEASURE_ZERO``, or lost its value while a disturbance acted) or ``block_moved`` (displacement > 2 mm).
        step: Control step [-]; t: simulated time [s].
        force: Disturbance force magnitude then [N]; moment: disturbance moment magnitude [N·m].
        displacement: Block displacement then [m].
    """

    name: str
    step: int
    t: float
    force: float
    moment: float
    displacement: float


@dataclass(frozen=True)
class MeasureStats:
    """Minimum and final value of a measure over the analysed steps (``None`` if never valued), and
    the number of analysed steps at which it was at or below zero (``MEASURE_ZERO``) or had no value."""

    minimum: float | None
    final: float | None
    valued_steps: int
    zero_steps: int = 0


@dataclass(frozen=True)
class RunSummary:
    """What a run did and how fast.

    Attributes:
        scenario: Scenario name.
        sim_duration: Simulated (recorded) time [s]; steps: control steps run; analysed: steps
            on which the measures were evaluated.
        dt: Control step [s].
        wall_time: Wall time of the loop (simulation, measures, recording) [s].
        real_time_factor: ``sim_duration / wall_time`` (> 1 is faster than real time) [-].
        step_cost: Wall time per control step [s]; analysis_cost: time in the measures per
            analysed step [s].
        measures: ``cr``, ``pcr``, ``pgr`` -> :class:`MeasureStats`.
        peak_force, peak_moment: Largest disturbance force [N] and moment [N·m].
        max_displacement, final_displacement: Block distance from its held pose [m].
        events: Event name -> :class:`Event`, first occurrence only.
        warm_starts: PGR calls given the previous arg-max state.
        stopped_early: The block was lost (scenario's ``stop_displacement``) before the end.
        interrupted: The run was stopped by Ctrl-C (or an error) before the end.
        rrd_path, jsonl_path: Files written.
        grip_policy: How the grip set-point was decided (:data:`talon.grip.GRIP_POLICIES`).
        grip: The grip controller's figures (:class:`GripStats`).
        peak_pad_force: Largest sensed force of any pad over the run [N]; max_force: the pads'
            force limit ``f_max`` [N] (``None`` if the snapshots have none).
        lost_force: Disturbance force when the run stopped because the block was lost [N]
            (``None`` if it was not).
    """

    scenario: str
    sim_duration: float
    steps: int
    analysed: int
    dt: float
    wall_time: float
    real_time_factor: float
    step_cost: float
    analysis_cost: float
    measures: dict[str, MeasureStats]
    peak_force: float
    peak_moment: float
    max_displacement: float
    final_displacement: float
    events: dict[str, Event] = field(default_factory=dict)
    warm_starts: int = 0
    stopped_early: bool = False
    interrupted: bool = False
    rrd_path: str | None = None
    jsonl_path: str | None = None
    grip_policy: str = "fixed"
    grip: GripStats | None = None
    peak_pad_force: float = 0.0
    max_force: float | None = None
    lost_force: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-serialisable)."""
        return asdict(self)


@dataclass(frozen=True)
class GripStats:
    """What the grip controller did over a run (see :mod:`talon.grip`).

    Attributes:
        y_now, y_star: Internal force and its target at the last analysed step where both were
            defined (engine coordinates) [N], ``None`` if never.
        tracking_error: ``|y_now - y*| / |y*|`` then [-].
        setpoint_initial, setpoint_final, setpoint_min, setpoint_max: Set-point applied [rad] (the
            scenario's profile with the fixed policy), first, last, smallest and largest.
        updates: Controller updates (analysed steps); held: updates that kept the set-point
            because y* was undefined or the grasp not immobilised; limited: updates cut by a
            limit, per limit (``rate``, ``f_max``, ``contact``, ``range``).
    """

    y_now: list[float] | None
    y_star: list[float] | None
    tracking_error: float | None
    setpoint_initial: float
    setpoint_final: float
    setpoint_min: float
    setpoint_max: float
    updates: int
    held: int
    limited: dict[str, int]


class _GripStats:
    def __init__(self, setpoint: float) -> None:
        self.initial = self.lo = self.hi = self.final = setpoint
        self.y_now: np.ndarray | None = None
        self.y_star: np.ndarray | None = None
        self.updates = self.held = 0
        self.limited: dict[str, int] = {}

    def applied(self, setpoint: float) -> None:
        """The set-point applied during a step (the scenario's with the fixed policy)."""
        self.final = setpoint
        if setpoint < self.lo:
            self.lo = setpoint
        elif setpoint > self.hi:
            self.hi = setpoint

    def sample(self, g: Any) -> None:
        self.updates += 1
        if g.status != "fixed":  # the command for the next step
            self.applied(g.setpoint)
        if g.status == "hold":
            self.held += 1
        if g.limit is not None:
            self.limited[g.limit] = self.limited.get(g.limit, 0) + 1
        if g.y_now.size and g.y_star.size:
            self.y_now, self.y_star = g.y_now, g.y_star

    def result(self) -> GripStats:
        err = None
        if self.y_star is not None:
            ref = float(np.linalg.norm(self.y_star))
            err = float(np.linalg.norm(self.y_now - self.y_star)) / ref if ref > 0 else None
        return GripStats(
            None if self.y_now is None else self.y_now.tolist(),
            None if self.y_star is None else self.y_star.tolist(),
            err,
            self.initial,
            self.final,
            self.lo,
            self.hi,
            self.updates,
            self.held,
            dict(self.limited),
        )


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a run; the files were closed and ``summary`` describes what was recorded."""

    def __init__(self, summary: RunSummary) -> None:
        super().__init__("run interrupted")
        self.summary = summary


def default_rrd_path(scenario_name: str) -> Path:
    """``runs/<scenario>.rrd`` under the current directory."""
    return Path("runs") / f"{scenario_name}.rrd"


class _Stats:
    """Running statistics of the loop, turned into a :class:`RunSummary` at the end."""

    def __init__(self) -> None:
        self.minimum = dict.fromkeys(MEASURES, math.inf)
        self.final: dict[str, float | None] = dict.fromkeys(MEASURES)
        self.valued = dict.fromkeys(MEASURES, 0)
        self.zero = dict.fromkeys(MEASURES, 0)
        self.events: dict[str, Event] = {}
        self.analysed = 0
        self.steps = 0
        self.max_disp = 0.0
        self.final_disp = 0.0

    def sample(self, s: Any, force: float, moment: float, disp: float) -> list[dict[str, Any]]:
        self.analysed += 1
        new: list[dict[str, Any]] = []
        for name in MEASURES:
            v = getattr(s, name)
            if math.isfinite(v):
                self.valued[name] += 1
                self.minimum[name] = min(self.minimum[name], v)
                self.final[name] = v
            else:
                self.final[name] = None
            if not v > MEASURE_ZERO:
                self.zero[name] += 1
            key = f"{name}_zero"
            if key not in self.events and (force > 0.0 or moment > 0.0) and not v > MEASURE_ZERO:
                new.append(self._event(key, s.step, s.t, force, moment, disp))
        return new

    def moved(self, step: int, t: float, force: float, moment: float, disp: float) -> dict[str, Any] | None:
        if "block_moved" in self.events or disp <= BLOCK_MOVED_DISTANCE:
            return None
        return self._event("block_moved", step, t, force, moment, disp)

    def grip_event(self, ev: dict[str, Any], step: int, force: float, moment: float, disp: float) -> dict[str, Any]:
        """A grip controller's event (``grip_hold`` / ``grip_resume``, with its ``reason``) as a
        JSON lines event; the summary keeps the first of each."""
        e = Event(ev["name"], int(step), float(ev["t"]), float(force), float(moment), float(disp))
        self.events.setdefault(e.name, e)
        return {**asdict(e), "reason": ev.get("reason")}

    def _event(self, name: str, step: int, t: float, force: float, moment: float, disp: float) -> dict:
        ev = Event(name, int(step), float(t), float(force), float(moment), float(disp))
        self.events[name] = ev
        return asdict(ev)


class _StopRequest:
    """While a run lasts, the first SIGINT (Ctrl-C) or SIGTERM asks the loop to stop after the step
    in progress (files closed, summary kept); a second one interrupts at once.

    Deferring the first signal keeps it out of compiled code: a ``KeyboardInterrupt`` raised while a
    numba kernel is on the stack surfaces as a ``SystemError`` instead."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.requested = False
        self._previous: dict[int, Any] = {}

    def _handler(self, signum, frame) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def install(self) -> None:
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handler)

    def restore(self) -> None:
        for sig, previous in self._previous.items():
            signal.signal(sig, previous)
        self._previous.clear()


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
    grip_policy: str = "fixed",
    grip_config: Any = None,
) -> RunSummary:
    """Simulate a scenario with the monitor and the recorder.

    Args:
        scenario: A :class:`scenarios.base.Scenario`, or a scenario name.
        rrd_path: Rerun file to write (``runs/<name>.rrd`` when ``None``).
        jsonl_path: JSON lines file (one object per analysed step), or ``None`` for none.
        duration: Override of the scenario's duration [s].
        seed: Override of the scenario's seed.
        progress: Show a tqdm progress bar.
        spawn: Also stream to a Rerun viewer it opens.
        analysis_period: Override of the time between analyses [s] (default: every step).
        batch: Steps buffered between two Rerun flushes.
        sim_factory: ``f(sensor=..., seed=...) -> TalonSim``-like object (tests, other models).
        measures: ``(cr, pcr, pgr)`` functions instead of the engine's (see :class:`Monitor`).
        grip_policy: ``fixed`` (the scenario's set-point profile), ``optimal`` (track PCR's y*)
            or ``optimal:pgr`` (track the y* of PGR's arg-max state): see :mod:`talon.grip`.
        grip_config: A :class:`talon.grip.GripConfig` (the controller's tuning), or ``None``.

    Returns:
        The :class:`RunSummary`.

    Raises:
        RunInterrupted: on Ctrl-C, after closing the files (it carries the summary).
        scenarios.base.ScenarioError: an override is out of range.
    """
    from robustness.runtime import single_threaded_blas

    single_threaded_blas()
    from scenarios import get_scenario

    from .errors import ConfigError
    from .grip import GRIP_POLICIES, GripController
    from .monitor import Monitor, period_steps
    from .recording import DEFAULT_BATCH, JsonlWriter, Recorder

    if grip_policy not in GRIP_POLICIES:
        raise ConfigError("grip_policy", grip_policy, f"must be one of {', '.join(GRIP_POLICIES)}")
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    changes: dict[str, Any] = {}
    if duration is not None:
        changes["duration"] = duration
    if seed is not None:
        changes["seed"] = seed
    if analysis_period is not None:
        changes["analysis_period"] = analysis_period
    if changes:
        sc = sc.with_options(**changes)

    sim = _make_sim(sc, sim_factory)
    dt = float(sim.dt)
    n_steps = max(1, int(round(sc.duration / dt)))
    times = (np.arange(n_steps) + 1) * dt  # time at the end of each step, from the recording's start
    grip = sc.grip_at(times)
    wrench = sc.disturbance_at(times)  # (n_steps, 6)
    force_mag = np.linalg.norm(wrench[:, :3], axis=1)
    moment_mag = np.linalg.norm(wrench[:, 3:], axis=1)

    sim.reset()
    sim.set_disturbance(np.zeros(6))
    grip0 = float(sc.grip_at(np.zeros(1))[0])
    sim.set_grip(grip0)
    if sc.settle > 0:
        sim.settle(sc.settle)
    # The grip controller starts from the settled set-point; with the fixed policy it only
    # reports y_now and y* (on the steps written to the JSON lines and on the last one).
    controller = GripController(
        grip_policy, grip0, setpoint_range=getattr(sim, "_ctrl_range", None), config=grip_config
    )
    grip_stats = _GripStats(grip0)
    max_force = None
    held = np.array(sim.block_pose()[0], dtype=float)
    pad_names = tuple(sim.pad_names)
    monitor = Monitor(pad_names, analysis_every=period_steps(sc.analysis_period, dt), measures=measures)
    if measures is None:
        _compile_kernels(progress)
    rrd = Path(rrd_path) if rrd_path is not None else default_rrd_path(sc.name)
    props = {
        "scenario": sc.name,
        "summary": sc.summary,
        "duration [s]": sc.duration,
        "seed": sc.seed,
        "analysis period [s]": sc.analysis_period or dt,
        "description": sc.description,
        "grip policy": grip_policy,
    }
    try:
        recorder = Recorder(
            rrd,
            pad_names=pad_names,
            geometry=sim.geometry(),
            spawn=spawn,
            batch=batch or DEFAULT_BATCH,
            recording_name=sc.name,
            properties=props,
            gravity=_gravity(sim),
        )
    except OSError as exn:
        raise ConfigError("--rrd", str(rrd), f"must be a writable file path ({exn.strerror or exn})") from exn
    jsonl = None
    stats = _Stats()
    peak_pad = 0.0
    lost_force = None
    bar = None
    interrupted = stopped = False
    stop_request = _StopRequest()
    wall0 = time.perf_counter()
    try:
        try:
            jsonl = JsonlWriter(jsonl_path, pad_names=pad_names) if jsonl_path is not None else None
        except OSError as exn:
            raise ConfigError(
                "--jsonl", str(jsonl_path), f"must be a writable file path ({exn.strerror or exn})"
            ) from exn
        stop_request.install()
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=n_steps, desc=sc.name, unit="step", unit_scale=True, leave=True, dynamic_ncols=True)
        contacts_now = _contact_arrays_source(sim)
        stop_disp = sc.stop_displacement
        pending: list[dict[str, Any]] = []
        last = n_steps - 1
        # The profiles' values as Python floats (the same values, cheaper per step than numpy scalars).
        grip_k, time_k, force_k, moment_k = (a.tolist() for a in (grip, times, force_mag, moment_mag))
        for k in range(n_steps):
            w = wrench[k]
            g = controller.setpoint if controller.active else grip_k[k]
            grip_stats.applied(g)
            sim.set_grip(g)
            sim.set_disturbance(w)
            sim.step()
            t = time_k[k]
            # The contacts as sensed (ground truth with ideal sensing): the forces the measures see,
            # and the same contacts the snapshot is built from (cached by the simulator per step).
            c_pads, c_pos, c_force = contacts_now()
            kc = c_pads.shape[0]
            if kc:
                peak_pad = max(peak_pad, float(np.sqrt((c_force * c_force).sum(axis=1).max())))
            block_pos = np.asarray(sim.block_pose()[0], dtype=float)
            d = block_pos - held
            disp = math.sqrt(d @ d)
            stats.max_disp = max(stats.max_disp, disp)
            stats.final_disp = disp
            sample = None
            moved = stats.moved(k, t, force_k[k], moment_k[k], disp)
            if moved:
                pending.append(moved)  # written with the next analysed step's line
            joints = np.asarray(sim.joint_angles(), dtype=float)
            stop_now = stop_disp is not None and disp > stop_disp
            # The last step is always analysed: the final values describe the final state, and
            # events still pending reach the JSON lines.
            if monitor.due(k) or stop_now or k == last:
                snap = sim.snapshot() if kc else None
                sample = monitor.analyse(snap, _snapshot_pads(snap, c_pads), step=k, t=t)
                events = stats.sample(sample, force_k[k], moment_k[k], disp) + pending
                pending = []
                if snap is not None and snap.max_force is not None:
                    max_force = float(snap.max_force.max())
                # The one place the grip set-point is decided: it applies from the next step on.
                if controller.active or jsonl is not None or stop_now or k == last:
                    controller.update(
                        snap, sample.pcr_result, sample.pgr_result, t, model=sample.model, observe=not controller.active
                    )
                    grip_stats.sample(controller.last)
                    for ev in controller.pop_events():
                        events.append(stats.grip_event(ev, k, force_k[k], moment_k[k], disp))
                if jsonl is not None:
                    if snap is None:
                        z = np.zeros((0, 3))
                        pos = nor = frc = z
                    else:
                        pos, nor, frc = snap.positions, snap.normals, snap.forces
                    jsonl.write(
                        sample,
                        normals=nor,
                        positions=pos,
                        forces=frc,
                        block_position=block_pos,
                        displacement=disp,
                        disturbance=w,
                        joint_angles=joints,
                        grip_setpoint=g,
                        events=events,
                        grip=controller.last,
                        grip_policy=grip_policy,
                    )
            gpos, gquat = sim.geom_poses()
            recorder.log_step(
                k,
                t,
                geom_positions=gpos,
                geom_quats_wxyz=gquat,
                block_position=block_pos,
                disturbance=w,
                joint_angles=joints,
                grip_setpoint=g,
                displacement=disp,
                contact_pads=c_pads,
                contact_positions=c_pos,
                contact_forces=c_force,
                sample=sample,
            )
            if sample is not None and controller.last is not None:
                recorder.log_grip(k, t, controller.last)
            stats.steps = k + 1
            if bar is not None and (k + 1) % PROGRESS_EVERY == 0:
                pgr = stats.final["pgr"]
                bar.set_postfix_str(f"PGR {'—' if pgr is None else format(pgr, '.4f')}", refresh=False)
                bar.update(PROGRESS_EVERY)
            if stop_now:
                lost_force = force_k[k]
                stopped = k + 1 < n_steps
                break
            if stop_request.requested:
                interrupted = True
                break
    except KeyboardInterrupt:
        interrupted = True
    finally:
        stop_request.restore()
        wall = time.perf_counter() - wall0
        try:
            recorder.close()
        finally:
            if jsonl is not None:
                jsonl.close()
            if bar is not None:
                bar.update(stats.steps - bar.n)
                bar.close()
    summary = _summary(
        sc,
        stats,
        monitor,
        dt,
        wall,
        force_mag[: stats.steps],
        moment_mag[: stats.steps],
        stopped,
        interrupted,
        rrd,
        jsonl_path,
    )
    summary = replace(
        summary,
        grip_policy=grip_policy,
        grip=grip_stats.result(),
        peak_pad_force=peak_pad,
        max_force=max_force,
        lost_force=lost_force,
    )
    if interrupted:
        raise RunInterrupted(summary)
    return summary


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


def _make_sim(sc: Any, sim_factory: Callable[..., Any] | None) -> Any:
    sensor = None
    if not sc.sensing.ideal:
        from .sensing import SensorModel

        s = sc.sensing
        sensor = SensorModel(
            in_plane_only=s.in_plane_only,
            force_noise=s.force_noise,
            position_noise=s.position_noise,
            moving_average=s.moving_average,
            seed=sc.seed,
        )
    if sim_factory is None:
        from .sim import TalonSim

        sim_factory = TalonSim
    return sim_factory(sensor=sensor, seed=sc.seed)


def _contact_arrays_source(sim: Any) -> Callable[[], tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``f() -> (pads (k,), positions (k, 3) [m], forces (k, 3) [N])`` of the sensed contacts now.

    A :class:`~talon.sim.TalonSim` gives them as arrays; another simulator's list of
    :class:`~talon.contacts.PadContact` (``sensed_contacts`` or ``pad_contacts``) is stacked.
    """
    arrays = getattr(sim, "sensed_contact_arrays", None)
    if arrays is not None:

        def from_arrays() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            a = arrays()
            return a.index, a.position, a.force

        return from_arrays
    contacts_now = getattr(sim, "sensed_contacts", sim.pad_contacts)

    def from_list() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        contacts = contacts_now()
        kc = len(contacts)
        c_pads = np.fromiter((c.index for c in contacts), dtype=np.int64, count=kc)
        c_pos = np.array([c.position for c in contacts], dtype=float).reshape(kc, 3)
        c_force = np.array([c.force for c in contacts], dtype=float).reshape(kc, 3)
        return c_pads, c_pos, c_force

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


def _summary(
    sc: Any,
    st: _Stats,
    monitor: Any,
    dt: float,
    wall: float,
    force: np.ndarray,
    moment: np.ndarray,
    stopped: bool,
    interrupted: bool,
    rrd: Path,
    jsonl_path: str | Path | None,
) -> RunSummary:
    sim_duration = st.steps * dt
    measures = {
        m: MeasureStats(None if not st.valued[m] else st.minimum[m], st.final[m], st.valued[m], st.zero[m])
        for m in MEASURES
    }
    return RunSummary(
        scenario=sc.name,
        sim_duration=sim_duration,
        steps=st.steps,
        analysed=st.analysed,
        dt=dt,
        wall_time=wall,
        real_time_factor=sim_duration / wall if wall > 0 else math.inf,
        step_cost=wall / st.steps if st.steps else math.nan,
        analysis_cost=monitor.analysis_time / monitor.n_analysed if monitor.n_analysed else math.nan,
        measures=measures,
        peak_force=float(force.max()) if force.size else 0.0,
        peak_moment=float(moment.max()) if moment.size else 0.0,
        max_displacement=st.max_disp,
        final_displacement=st.final_disp,
        events=dict(st.events),
        warm_starts=monitor.n_warm,
        stopped_early=stopped,
        interrupted=interrupted,
        rrd_path=str(rrd),
        jsonl_path=None if jsonl_path is None else str(jsonl_path),
    )


def _fmt(v: float | None, spec: str = ".4g") -> str:
    return "—" if v is None or not math.isfinite(v) else format(v, spec)


def _grip_lines(s: RunSummary) -> list[str]:
    """The summary's grip lines: policy, set-point, y_now against y*, peak pad force."""
    g = s.grip
    lines = [""]
    pad = f"peak pad force        {s.peak_pad_force:.3f} N"
    if s.max_force is not None:
        pad += f" (f_max {s.max_force:g} N{', EXCEEDED' if s.peak_pad_force > s.max_force else ''})"
    if g is None:
        return lines + [f"grip policy           {s.grip_policy}", pad]
    lines.append(
        f"grip policy           {s.grip_policy}: set-point {g.setpoint_initial:.4f} -> {g.setpoint_final:.4f} rad "
        f"(range {g.setpoint_min:.4f}..{g.setpoint_max:.4f})"
    )
    if g.y_star is not None:
        y_now = ", ".join(f"{v:.3f}" for v in g.y_now)
        y_star = ", ".join(f"{v:.3f}" for v in g.y_star)
        lines.append(
            f"internal force        y_now [{y_now}] N, y* [{y_star}] N (error {_fmt(g.tracking_error, '.1%')})"
        )
    if s.grip_policy != "fixed":
        limited = ", ".join(f"{k} {v}" for k, v in sorted(g.limited.items())) or "none"
        lines.append(f"controller updates    {g.updates} ({g.held} held; limited: {limited})")
    lines.append(pad)
    if s.lost_force is not None:
        lines.append(f"block lost at         {s.lost_force:.3f} N")
    return lines


def format_summary(s: RunSummary) -> str:
    """A readable table of the summary."""
    lines = [
        f"scenario {s.scenario}: {s.sim_duration:.3f} s simulated in {s.steps} steps "
        f"({s.analysed} analysed){'  [interrupted]' if s.interrupted else ''}"
        f"{'  [block lost: stopped early]' if s.stopped_early else ''}",
        "",
        f"{'measure':<8}{'min':>12}{'final':>12}{'valued steps':>14}",
    ]
    for m in MEASURES:
        ms = s.measures[m]
        lines.append(f"{m.upper():<8}{_fmt(ms.minimum):>12}{_fmt(ms.final):>12}{ms.valued_steps:>14}")
    lines += [
        "",
        f"peak disturbance      {s.peak_force:.3f} N, {s.peak_moment:.4f} N·m",
        f"block displacement    max {s.max_displacement * 1e3:.3f} mm, final {s.final_displacement * 1e3:.3f} mm",
        f"wall time             {s.wall_time:.2f} s ({s.step_cost * 1e6:.0f} µs/step, "
        f"measures {_fmt(s.analysis_cost * 1e6, '.0f')} µs/analysed step)",
        f"real-time factor      {s.real_time_factor:.2f}x",
    ]
    lines += _grip_lines(s)
    if s.events:
        lines += ["", f"{'event':<14}{'t [s]':>9}{'force [N]':>11}{'moment [N·m]':>14}{'disp [mm]':>11}"]
        for ev in sorted(s.events.values(), key=lambda e: e.step):
            lines.append(f"{ev.name:<14}{ev.t:>9.3f}{ev.force:>11.3f}{ev.moment:>14.4f}{ev.displacement * 1e3:>11.3f}")
    lines.append("")
    lines.append(f"recording: {s.rrd_path}" + (f"   JSON lines: {s.jsonl_path}" if s.jsonl_path else ""))
    return "\n".join(lines)
