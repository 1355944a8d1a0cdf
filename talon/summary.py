"""What a run reports at the end: the running statistics of the loop and the summary table."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "BLOCK_MOVED_DISTANCE",
    "MEASURES",
    "MEASURE_ZERO",
    "Event",
    "GripStats",
    "MeasureStats",
    "RunStats",
    "RunSummary",
    "format_summary",
]

BLOCK_MOVED_DISTANCE = 2e-3
"""The block "has really moved" once its centre is this far from its held pose [m]."""

MEASURE_ZERO = 1e-9
"""A measure at or below this counts as zero (its solvers return ~1e-17 for an exact zero) [-]."""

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
        interrupted: The run was stopped by a signal (Ctrl-C, SIGTERM, SIGHUP) or an error before the end.
        rrd_path, jsonl_path: Files written.
        grip_policy: How the grip set-point was decided (:data:`talon.grip.GRIP_POLICIES`).
        grip: The grip controller's figures (:class:`GripStats`), ``None`` if no step ran.
        anchor: Where PCR and PGR placed the forces (``model`` or ``measured``; see
            :class:`talon.monitor.Monitor`).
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
    anchor: str = "model"
    peak_pad_force: float = 0.0
    max_force: float | None = None
    lost_force: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-serialisable)."""
        return asdict(self)


class _GripStats:
    """Running figures of the grip controller (constant memory)."""

    def __init__(self, setpoint: float) -> None:
        self.initial = self.lo = self.hi = self.final = float(setpoint)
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

    def update(self, g: Any) -> None:
        """One controller update (a :class:`talon.grip.GripStep`)."""
        self.updates += 1
        if g.status != "fixed":  # the command from the next step on (the last one: where the run left it)
            self.applied(g.setpoint)
        if g.status == "hold":
            self.held += 1
        if g.limit is not None:
            self.limited[g.limit] = self.limited.get(g.limit, 0) + 1
        if g.y_now.size and g.y_star.size:
            self.y_now, self.y_star = g.y_now, g.y_star

    def result(self) -> GripStats:
        err = None
        if self.y_star is not None and self.y_now is not None:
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


class RunStats:
    """Running statistics of the loop (constant memory), turned into a :class:`RunSummary` at the end."""

    def __init__(self, grip_policy: str = "fixed") -> None:
        self.minimum = dict.fromkeys(MEASURES, math.inf)
        self.final: dict[str, float | None] = dict.fromkeys(MEASURES)
        self.valued = dict.fromkeys(MEASURES, 0)
        self.zero = dict.fromkeys(MEASURES, 0)
        self.grip_policy = grip_policy
        self.grip: _GripStats | None = None
        self.peak_pad_force = 0.0
        self.max_force: float | None = None
        self.lost_force: float | None = None
        self.events: dict[str, Event] = {}
        self.analysed = 0
        self.steps = 0
        self.max_disp = 0.0
        self.final_disp = 0.0
        self.peak_force = 0.0
        self.peak_moment = 0.0
        self._pending: list[dict[str, Any]] = []  # events waiting for the next analysed step

    def step(self, step: int, t: float, force: float, moment: float, disp: float) -> None:
        """Account for one control step (its disturbance and the block's displacement)."""
        self.peak_force = max(self.peak_force, force)
        self.peak_moment = max(self.peak_moment, moment)
        self.max_disp = max(self.max_disp, disp)
        self.final_disp = disp
        if disp > BLOCK_MOVED_DISTANCE and "block_moved" not in self.events:
            self._pending.append(self._event("block_moved", step, t, force, moment, disp))

    def sample(self, s: Any, force: float, moment: float, disp: float) -> tuple[dict[str, Any], ...]:
        """Account for one analysed step; returns the events to report with it (as plain dicts)."""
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
        events = tuple(new + self._pending)
        self._pending.clear()
        return events

    def start_grip(self, setpoint: float) -> None:
        """The grip set-point the grasp was settled with [rad]: the grip figures start here."""
        self.grip = _GripStats(setpoint)

    def pad_forces(self, forces: np.ndarray) -> None:
        """Account for one step's sensed pad forces. Shape (k, 3) [N]."""
        if forces.shape[0]:  # a few pads: plain floats cost less than numpy calls
            self.peak_pad_force = max(self.peak_pad_force, *(math.hypot(*f) for f in forces.tolist()))

    def grip_event(self, ev: dict[str, Any], step: int, force: float, moment: float, disp: float) -> dict[str, Any]:
        """A grip controller's event (``grip_hold`` / ``grip_resume``, with its ``reason``) as a
        reported event; the summary keeps the first of each."""
        e = Event(ev["name"], int(step), float(ev["t"]), float(force), float(moment), float(disp))
        self.events.setdefault(e.name, e)
        return {**asdict(e), "reason": ev.get("reason")}

    def written(self, step: int, analysed: bool) -> None:
        """Step ``step`` reached the outputs: the summary counts the steps the files hold."""
        self.steps = step + 1
        self.analysed += analysed

    def _event(self, name: str, step: int, t: float, force: float, moment: float, disp: float) -> dict[str, Any]:
        ev = Event(name, int(step), float(t), float(force), float(moment), float(disp))
        self.events[name] = ev
        return asdict(ev)

    def summary(
        self,
        scenario: str,
        *,
        dt: float,
        wall: float,
        analysis_time: float,
        n_analysed: int,
        warm_starts: int,
        stopped: bool,
        interrupted: bool,
        rrd_path: str | None,
        jsonl_path: str | None,
    ) -> RunSummary:
        """The :class:`RunSummary` of the steps accounted for."""
        sim_duration = self.steps * dt
        measures = {
            m: MeasureStats(
                None if not self.valued[m] else self.minimum[m], self.final[m], self.valued[m], self.zero[m]
            )
            for m in MEASURES
        }
        return RunSummary(
            scenario=scenario,
            sim_duration=sim_duration,
            steps=self.steps,
            analysed=self.analysed,
            dt=dt,
            wall_time=wall,
            real_time_factor=sim_duration / wall if wall > 0 else math.inf,
            step_cost=wall / self.steps if self.steps else math.nan,
            analysis_cost=analysis_time / n_analysed if n_analysed else math.nan,
            measures=measures,
            peak_force=self.peak_force,
            peak_moment=self.peak_moment,
            max_displacement=self.max_disp,
            final_displacement=self.final_disp,
            events=dict(self.events),
            warm_starts=warm_starts,
            stopped_early=stopped,
            interrupted=interrupted,
            rrd_path=rrd_path,
            jsonl_path=jsonl_path,
            grip_policy=self.grip_policy,
            grip=None if self.grip is None else self.grip.result(),
            peak_pad_force=self.peak_pad_force,
            max_force=self.max_force,
            lost_force=self.lost_force,
        )


def _fmt(v: float | None, spec: str = ".4g") -> str:
    return "—" if v is None or not np.isfinite(v) else format(v, spec)


def _fmt_measure(v: float | None) -> str:
    """A measure's value; one within :data:`MEASURE_ZERO` of zero (a solver's ~1e-17 for an
    exact zero) prints as 0."""
    return "0" if v is not None and abs(v) <= MEASURE_ZERO else _fmt(v)


def _forces(y: list[float]) -> str:
    """An internal force [N] to the millinewton, without a sign on a rounded zero."""
    return ", ".join(f"{round(v, 3) + 0.0:.3f}" for v in y)


_TRACKED = {"optimal": "PCR's y*", "optimal:pgr": "PGR's y*"}
"""The y* each grip policy that tracks one tracks (:data:`talon.grip.GRIP_POLICIES`)."""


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
    if g.y_star is not None and g.y_now is not None:
        y = f"internal force        y_now [{_forces(g.y_now)}] N, "
        tracked = _TRACKED.get(s.grip_policy)
        if tracked is None:  # the fixed grip: y* is what PCR would command, nothing tracks it
            lines.append(y + f"PCR's y* [{_forces(g.y_star)}] N (not tracked: {s.grip_policy} grip)")
        else:
            lines.append(y + f"{tracked} [{_forces(g.y_star)}] N (tracking error {_fmt(g.tracking_error, '.1%')})")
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
        lines.append(f"{m.upper():<8}{_fmt_measure(ms.minimum):>12}{_fmt_measure(ms.final):>12}{ms.valued_steps:>14}")
    if s.anchor != "model":
        lines.append("(PCR and PGR anchored at the measured forces: --anchor measured)")
    lines += [
        "",
        f"peak disturbance      {s.peak_force:.3f} N, {s.peak_moment:.4f} N·m",
        f"block displacement    max {s.max_displacement * 1e3:.3f} mm, final {s.final_displacement * 1e3:.3f} mm",
        f"wall time             {s.wall_time:.2f} s ({_fmt(s.step_cost * 1e6, '.0f')} µs/step, "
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
