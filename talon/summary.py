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
    """Minimum and final value of a measure over the analysed steps (``None`` if never valued)."""

    minimum: float | None
    final: float | None
    valued_steps: int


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

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-serialisable)."""
        return asdict(self)


class RunStats:
    """Running statistics of the loop (constant memory), turned into a :class:`RunSummary` at the end."""

    def __init__(self) -> None:
        self.minimum = dict.fromkeys(MEASURES, math.inf)
        self.final: dict[str, float | None] = dict.fromkeys(MEASURES)
        self.valued = dict.fromkeys(MEASURES, 0)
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
            key = f"{name}_zero"
            if key not in self.events and (force > 0.0 or moment > 0.0) and not v > MEASURE_ZERO:
                new.append(self._event(key, s.step, s.t, force, moment, disp))
        events = tuple(new + self._pending)
        self._pending.clear()
        return events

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
            m: MeasureStats(None if not self.valued[m] else self.minimum[m], self.final[m], self.valued[m])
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
        )


def _fmt(v: float | None, spec: str = ".4g") -> str:
    return "—" if v is None or not np.isfinite(v) else format(v, spec)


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
        f"wall time             {s.wall_time:.2f} s ({_fmt(s.step_cost * 1e6, '.0f')} µs/step, "
        f"measures {_fmt(s.analysis_cost * 1e6, '.0f')} µs/analysed step)",
        f"real-time factor      {s.real_time_factor:.2f}x",
    ]
    if s.events:
        lines += ["", f"{'event':<14}{'t [s]':>9}{'force [N]':>11}{'moment [N·m]':>14}{'disp [mm]':>11}"]
        for ev in sorted(s.events.values(), key=lambda e: e.step):
            lines.append(f"{ev.name:<14}{ev.t:>9.3f}{ev.force:>11.3f}{ev.moment:>14.4f}{ev.displacement * 1e3:>11.3f}")
    lines.append("")
    lines.append(f"recording: {s.rrd_path}" + (f"   JSON lines: {s.jsonl_path}" if s.jsonl_path else ""))
    return "\n".join(lines)
