"""The quasi-static protocol: load stepping with continuation, holds until rest, bisection.

For one settled grasp and one load direction (``wrench_per_s``, the wrench on the object per unit
``s``), :func:`quasi_static_events` raises ``s`` level by level, ``s_{k+1} = min(cap, s_k +
max(step_floor, step_ratio s_k))``. Each *run* moves the load to the next level along a half cosine
and holds it until the object is at rest (:class:`~.events.RestTolerances`, not a fixed time); the
events seen during a run (:mod:`.events`) happened between the last two rest states, and each is
then located by bisection between them to ``bisection_tol`` (every bisection run starts from the
rest state at the bracket's lower end), before the continuation resumes from the rest state
reached. The loss, ``s_loss``, is the least ``s`` at which the object has no static equilibrium in
the hand under the held load: a run that does not come to rest within ``no_rest_time`` after the
load stopped moving, or in which the object leaves the hand; it is located the same way, and it
ends the protocol. A bisection run that loses the object counts as having seen every event it
watches (beyond the loss, events do not count), so no event is reported above ``s_loss``.

Events already present at ``s = 0`` (the settled state, before the first run) count at 0. An
event not seen by the end (the loss, or the cap) is censored (``None``). :func:`settle_to_rest`
settles the grasp before the first level by the same rest criterion.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import GraspLostError
from ...loop import Controller, Hook, Loop, Step
from .design import (
    BISECTION_TOL,
    NO_REST_TIME,
    RAMP_CAP,
    RAMP_RATE,
    REST_ANGULAR_SPEED,
    REST_FORCE_RATE,
    REST_PAD_SPEED,
    REST_SPEED,
    REST_WINDOW,
    RISE_TIME,
    STEP_FLOOR,
    STEP_RATIO,
)
from .events import EVENTS, EventWatch, LevelLoad, RestTolerances, RestWatch, palm_pose_change

if TYPE_CHECKING:
    from robustness.snapshot import GraspSnapshot

    from ...outputs.sinks import Sink
    from ...simulator import Simulator

__all__ = ["DEFAULT_REST", "ProtocolEvents", "ProtocolSettings", "quasi_static_events", "settle_to_rest"]

DEFAULT_REST = RestTolerances(REST_SPEED, REST_ANGULAR_SPEED, REST_PAD_SPEED, REST_FORCE_RATE, REST_WINDOW)
"""The study's rest criterion (:data:`~.design.REST_SPEED` and the others)."""

LOSS = "loss"


@dataclass(frozen=True)
class ProtocolSettings:
    """How the protocol steps, holds and bisects (the defaults are the study's named constants).

    Attributes:
        step_ratio, step_floor: A level is ``max(step_floor, step_ratio s)`` above the last [-, scaled units].
        bisection_tol: Width of the final bracket of every event [scaled units].
        rate: Largest rate of the load between levels [scaled units/s]; rise_time: shortest rise [s].
        no_rest_time: Time to come to rest after the rise, else no equilibrium (a loss) [s].
        cap: Largest ``s`` [scaled units].
        rest: The rest criterion.
    """

    step_ratio: float = STEP_RATIO
    step_floor: float = STEP_FLOOR
    bisection_tol: float = BISECTION_TOL
    rate: float = RAMP_RATE
    rise_time: float = RISE_TIME
    no_rest_time: float = NO_REST_TIME
    cap: float = RAMP_CAP
    rest: RestTolerances = DEFAULT_REST

    def refined(self, factor: float) -> ProtocolSettings:
        """The step and the rest tolerances times ``factor`` (the quasi-static check's)."""
        return replace(
            self, step_ratio=self.step_ratio * factor, step_floor=self.step_floor * factor,
            rest=self.rest.scaled(factor),
        )  # fmt: skip


@dataclass
class ProtocolEvents:
    """What the protocol found. Magnitudes are ``s`` [scaled units]; ``None`` means censored.

    Attributes:
        s_slip, slip_pad: A pad present at ``s = 0`` at its friction cone.
        s_slide, slide_pad: The object sliding against a pad present at ``s = 0``.
        s_detach, detach_pad: A pad present at ``s = 0`` no longer touching.
        s_new_contact, new_contact_pad: A pad touching that did not at ``s = 0``.
        s_moved, moved_kind: Moved 2 mm (``"moved"``) or turned 2° (``"turned"``), never a loss.
        s_loss, loss_kind: No static equilibrium: ``"no_rest"`` (not at rest in time) or
            ``"left"`` (the object left the hand).
        s_rest: The largest level held at rest; rest_distance [m], rest_angle [rad]: the object's
            displacement and rotation relative to the palm there, since ``s = 0``.
        s_cr0, s_pcr0, s_pgr0: Where CR, PCR, PGR, evaluated at every rest state, first reached
            zero (linear interpolation between the two rest states around it; NaN counts as zero).
        s_end: The last level run; levels: how many; steps: physics steps of the continuation;
            bisection_steps: of the bisections; runs: holds run in all.
    """

    s_slip: float | None = None
    slip_pad: int | None = None
    s_slide: float | None = None
    slide_pad: int | None = None
    s_detach: float | None = None
    detach_pad: int | None = None
    s_new_contact: float | None = None
    new_contact_pad: int | None = None
    s_moved: float | None = None
    moved_kind: str | None = None
    s_loss: float | None = None
    loss_kind: str | None = None
    s_rest: float = 0.0
    rest_distance: float = 0.0
    rest_angle: float = 0.0
    s_cr0: float | None = None
    s_pcr0: float | None = None
    s_pgr0: float | None = None
    s_end: float = 0.0
    levels: int = 0
    steps: int = 0
    bisection_steps: int = 0
    runs: int = 0

    def note(self, event: str, s: float, what: Any) -> None:
        """Event ``event`` at ``s``, with its pad or kind ``what``."""
        fields = {
            "slip": ("s_slip", "slip_pad"), "slide": ("s_slide", "slide_pad"), "detach": ("s_detach", "detach_pad"),
            "new_contact": ("s_new_contact", "new_contact_pad"), "moved": ("s_moved", "moved_kind"),
            LOSS: ("s_loss", "loss_kind"),
        }  # fmt: skip
        name, extra = fields[event]
        setattr(self, name, float(s))
        setattr(self, extra, what)


class _ControlEvery(Hook):
    """Asks for the grip controller after every ``every``-th step of the loop (and at its start)."""

    def __init__(self, every: int) -> None:
        self.every = every

    def after_step(self, step: Step) -> None:
        step.control = (step.k + 1) % self.every == 0


class _Measures(Hook):
    """Records ``(s, CR, PCR, PGR)`` of every analysed step."""

    def __init__(self, load: LevelLoad) -> None:
        self.load, self.rows = load, []

    def observe(self, step: Step) -> None:
        m = step.sample
        if m is not None:
            self.rows.append((self.load.s, m.cr, m.pcr, m.pgr))


class _Runs:
    """The hooks of one kind of run (continuation or bisection) and how to run one."""

    def __init__(self, sim: Simulator, wrench_per_s: np.ndarray, settings: ProtocolSettings, watch: EventWatch,
                 analyse: bool = False) -> None:  # fmt: skip
        self.sim, self.settings = sim, settings
        self.load = LevelLoad(sim, wrench_per_s)
        self.watch = EventWatch(sim, watch.original, watch.pose0)
        self.rest = RestWatch(sim, settings.rest, analyse=analyse)
        self.n_hold = int(round(settings.no_rest_time / sim.dt))

    def run(self, loop: Loop, s_from: float, s_to: float, watch: frozenset[str]) -> tuple[str, dict[str, Any]]:
        """One run on ``loop`` (whose hooks include this object's): ``(outcome, events seen)``."""
        st = self.settings
        rise = max(st.rise_time, 0.5 * math.pi * abs(s_to - s_from) / st.rate)
        n_rise = max(1, int(round(rise / self.sim.dt)))
        k0 = loop.steps_run
        self.load.arm(s_from, s_to, k0, n_rise)
        self.watch.arm(watch - {LOSS})
        self.rest.arm(k0, n_rise)
        loop.run(n_rise + self.n_hold)
        return self.rest.outcome or "no_rest", dict(self.watch.seen)


def settle_to_rest(sim: Simulator, rest: RestTolerances, min_time: float, max_time: float) -> tuple[bool, float]:
    """Hold the present set-point and load until the object is at rest, at least ``min_time`` and at
    most ``max_time`` [s]; returns ``(at rest, seconds held)``.

    Raises:
        GraspLostError: the object left the hand while settling.
    """
    watch = RestWatch(sim, rest)
    loop = Loop(sim, (watch,))
    watch.arm(0, int(round(min_time / sim.dt)))
    loop.run(max(1, int(round(max_time / sim.dt))))
    if watch.outcome == "left":
        sim.check_grasp()
        raise GraspLostError("object", "no pad touches it after settling", "a grasp that holds it at rest")
    return watch.outcome == "rest", loop.steps_run * sim.dt


def quasi_static_events(
    sim: Simulator,
    wrench_per_s: np.ndarray,
    settings: ProtocolSettings = ProtocolSettings(),
    *,
    monitor: Any = None,
    snapshot: Callable[[], GraspSnapshot] | None = None,
    controller: Controller | None = None,
    control_every: int = 1,
    control: Callable[[], Hook] | None = None,
    sinks: Sink | None = None,
) -> ProtocolEvents:
    """Run the protocol (see the module docstring) from the simulator's present state, settled.

    Args:
        sim: The simulator, settled (its pads touching now are the original ones).
        wrench_per_s: World wrench on the object at its centre of mass per unit ``s``. Shape (6,) [N, N·m].
        settings: Steps, rest criterion, bisection tolerance, cap.
        monitor: Evaluates CR, PCR and PGR at ``s = 0`` and at every rest state of the continuation
            until all three reached zero (``None``: no measures); snapshot: what it analyses.
        controller: A grip controller updated every ``control_every`` steps of the continuation
            (and at ``s = 0``); control: a factory of the hook that drives a fresh one in each
            bisection run (see :func:`~.task.force_distribution_check`).
        sinks: Record every step of the continuation (not the bisections), ``s = 0`` first.
    """
    wrench_per_s = np.asarray(wrench_per_s, dtype=float)
    original = frozenset(sim.sensed_contact_arrays().index.tolist())
    pose0 = sim.object_pose_in_palm()
    seed = EventWatch(sim, original, pose0)
    main = _Runs(sim, wrench_per_s, settings, seed, analyse=monitor is not None)
    side = _Runs(sim, wrench_per_s, settings, seed)
    measures = _Measures(main.load)
    hooks: list[Hook] = [main.load, main.watch, main.rest, measures]
    if controller is not None:
        hooks.append(_ControlEvery(control_every))
    loop = Loop(sim, hooks, monitor=monitor, controller=controller, sinks=sinks, position=sim.block_com,
                snapshot=snapshot)  # fmt: skip
    ev = ProtocolEvents()
    main.watch.arm(frozenset(EVENTS))
    main.load.arm(0.0, 0.0, 0, 1)
    main.rest.arm(0, 0)
    start = loop.observe_start()
    pending = set(EVENTS) | {LOSS}
    for name, what in main.watch.seen.items():
        ev.note(name, 0.0, what)
        pending.discard(name)
    if not len(start.contacts.index):
        ev.note(LOSS, 0.0, "left")
        pending.discard(LOSS)
    s, state = 0.0, sim.get_state()
    while LOSS in pending and s < settings.cap:
        s_next = min(settings.cap, s + max(settings.step_floor, settings.step_ratio * s))
        outcome, seen = main.run(loop, s, s_next, frozenset(pending))
        ev.levels += 1
        ev.runs += 1
        ev.s_end = s_next
        newly = {e for e in seen if e in pending} | ({LOSS} if outcome != "rest" else set())
        if newly:
            after = sim.get_state() if outcome == "rest" else None
            located = _bisect(side, ev, state, s, s_next, newly, control)
            for e in newly:
                ev.note(e, located[e], outcome if e == LOSS else seen.get(e))
            pending -= newly
            if after is not None:
                sim.set_state(after)
        if outcome != "rest":
            break
        s, state = s_next, sim.get_state()
        ev.s_rest = s
        ev.rest_distance, ev.rest_angle = palm_pose_change(*pose0, *sim.object_pose_in_palm())
        main.rest.analyse = monitor is not None and None in _zeros(measures.rows)
    ev.s_cr0, ev.s_pcr0, ev.s_pgr0 = _zeros(measures.rows)
    ev.steps = loop.steps_run
    sim.set_disturbance(np.zeros(6))
    return ev


def _bisect(
    side: _Runs,
    ev: ProtocolEvents,
    state: np.ndarray,
    lo: float,
    hi: float,
    events: set[str],
    control: Callable[[], Hook] | None,
) -> dict[str, float]:
    """Each event's ``s`` by bisection in ``(lo, hi]`` from the rest state ``state`` at ``lo``: the
    midpoint of its final bracket (see the module docstring)."""
    sim, tol = side.sim, side.settings.bisection_tol
    brackets = {e: [lo, hi] for e in events}
    starts = {lo: state}
    hooks: tuple[Hook, ...] = (side.load, side.watch, side.rest)
    while True:
        open_ = [e for e in sorted(brackets) if brackets[e][1] - brackets[e][0] > tol]
        if not open_:
            break
        widest = max(open_, key=lambda e: brackets[e][1] - brackets[e][0])
        a, b = brackets[widest]
        m = 0.5 * (a + b)
        group = [e for e in open_ if brackets[e][0] == a and m < brackets[e][1]]
        sim.set_state(starts[a])
        loop = Loop(sim, hooks + (() if control is None else (control(),)))
        outcome, seen = side.run(loop, a, m, frozenset(group))
        ev.bisection_steps += loop.steps_run
        ev.runs += 1
        for e in group:
            hit = outcome != "rest" or e in seen
            brackets[e][1 if hit else 0] = m
        if outcome == "rest":
            starts[m] = sim.get_state()
    return {e: 0.5 * (a + b) for e, (a, b) in brackets.items()}


def _zeros(rows: list[tuple[float, Any, Any, Any]]) -> tuple[float | None, float | None, float | None]:
    """Where each measure of the rows ``(s, CR, PCR, PGR)`` first reached zero (NaN counts as zero),
    interpolated linearly from the row before; ``None`` where it never did."""
    out: list[float | None] = [None, None, None]
    for j in range(3):
        prev = None
        for row in rows:
            s, v = row[0], row[1 + j]
            if not (v is not None and v > 0.0):
                if prev is None or v is None or not math.isfinite(v):
                    out[j] = s
                else:
                    s0, v0 = prev
                    out[j] = s0 + (s - s0) * v0 / (v0 - v)
                break
            prev = (s, v)
    return out[0], out[1], out[2]
