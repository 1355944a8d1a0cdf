"""One task of the validation study: settle the grasp, take the measures and the linear model,
check the force distribution, run the quasi-static protocol (:func:`run_task`, one row of the
results table).

``wrench_scale`` of the study is ``(1, 1, 1, L, L, L)`` with ``L`` the grasp's characteristic
length (the largest contact distance from the block's centre, as for ε): a unit of ``s`` is 1 N
of force or ``L`` N·m of moment, the same scaling the classical ε uses.

At ``s = 0`` the grasp's CR, PCR, PGR, ε (L1) and σ_min(G) are taken, and the force-distribution
check (:func:`force_distribution_check`) compares the change of the pad forces under a small
``δw`` with the stiffness model's prediction ``δt = −G_K^R δw``. Every simulation here runs on
the project's one loop (:mod:`talon.loop`); the protocol and its events are :mod:`.protocol`'s.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ...loop import Hook, Loop, Step
from ..contact_check import predicted_force_change
from .design import ADVERSARIAL, FD_HOLD, FD_MAGNITUDE, FD_RISE, SETTLE_MAX, SETTLE_MIN, GraspVariant, Task
from .protocol import ProtocolSettings, quasi_static_events, settle_to_rest

if TYPE_CHECKING:
    from robustness.snapshot import GraspSnapshot

    from ...grip import GripStep
    from ...simulator import Simulator

__all__ = [
    "RampGrip",
    "Settled",
    "settle_task",
    "task_direction",
    "force_distribution_check",
    "make_sim",
    "run_task",
    "settle",
    "study_contact_model",
    "study_wrench_scale",
]


def make_sim(variant: GraspVariant, sim_factory: Callable[..., Simulator] | None = None) -> Simulator:
    """A simulator of the variant's grasp with its friction, reset (not yet settled).

    The one place the simulator is built: ``sim_factory(**kwargs)`` (default ``TalonSim``)
    receives ``contact_model`` only when the variant names one.
    """
    if sim_factory is None:
        from ...sim import TalonSim

        sim_factory = TalonSim
    kwargs: dict[str, Any] = {}
    if variant.contact_model is not None:
        kwargs["contact_model"] = variant.contact_model
    sim = sim_factory(**kwargs)
    sim.set_friction(variant.friction)
    sim.reset()
    sim.set_grip(variant.grip)
    return sim


def study_contact_model(sim: Simulator, variant: GraspVariant) -> str:
    """The contact model a ramp ran on: the simulator's name for it, else the variant's, else
    ``"default"`` (a model file of the caller's)."""
    name = sim.contact_model or variant.contact_model
    return str(name) if name else "default"


def study_wrench_scale(snapshot: GraspSnapshot) -> np.ndarray:
    """``(1, 1, 1, L, L, L)`` with ``L`` the largest contact distance from the reference [N, N·m]."""
    from robustness.classical import default_characteristic_length

    L = default_characteristic_length(snapshot.positions, snapshot.reference_point)
    return np.array([1.0, 1.0, 1.0, L, L, L])


class Settled(NamedTuple):
    """A task's simulator settled by the protocol's rest criterion, and what was found there."""

    sim: Simulator
    snapshot: GraspSnapshot
    """The snapshot at rest, with the study's ``wrench_scale``."""
    pads: np.ndarray
    """The pad of each contact at rest (pad order). Shape (n,) int."""
    wrench_scale: np.ndarray
    """``(1, 1, 1, L, L, L)`` [N, N·m]."""
    at_rest: bool
    """Whether it came to rest within :data:`~.design.SETTLE_MAX`."""
    seconds: float
    """How long it was held [s]."""


def settle_task(task: Task) -> Settled:
    """The task's simulator, held undisturbed until at rest (the protocol's criterion, at least
    :data:`~.design.SETTLE_MIN`, at most :data:`~.design.SETTLE_MAX`)."""
    sim = make_sim(task.variant, task.sim_factory)
    sim.set_disturbance(np.zeros(6))
    rest = ProtocolSettings().refined(task.refinement).rest
    at_rest, seconds = settle_to_rest(sim, rest, SETTLE_MIN, SETTLE_MAX)
    pads = np.array([c.index for c in sim.pad_contacts()], dtype=np.int64)
    snap = sim.snapshot()
    ws = study_wrench_scale(snap)
    return Settled(sim, snap.replace(wrench_scale=ws), pads, ws, at_rest, seconds)


def settle(task: Task) -> tuple[Simulator, GraspSnapshot, np.ndarray, np.ndarray]:
    """The task's simulator, settled (:func:`settle_task`): ``(sim, snapshot, pads, wrench_scale)``."""
    return settle_task(task)[:4]


class _SmoothRise(Hook):
    """Before physics step ``k``: ``scale · (1 − cos(π a)) / 2 · dw`` with ``a = min(1, (k + 1) / n_rise)``."""

    def __init__(self, sim: Simulator, dw: np.ndarray, scale: float, n_rise: int) -> None:
        self.sim, self.dw, self.scale, self.n_rise = sim, dw, scale, n_rise

    def before_step(self, k: int) -> None:
        a = min(1.0, (k + 1) / self.n_rise)
        self.sim.set_disturbance(self.scale * (0.5 - 0.5 * math.cos(math.pi * a)) * self.dw)


def _pad_forces(sim: Simulator) -> dict[int, np.ndarray]:
    return {int(p.index): np.array(p.force) for p in sim.pad_contacts()}


def force_distribution_check(
    sim: Simulator,
    snapshot: GraspSnapshot,
    pads: Sequence[int],
    dw: np.ndarray,
    control: Callable[[], Hook] | None = None,
) -> float:
    """Relative error of the stiffness model's force distribution under a small disturbance.

    From the simulator's present state (restored afterwards), ``dw`` is applied with a smooth
    rise over :data:`~.design.FD_RISE` and held for :data:`~.design.FD_HOLD`; the measured change
    of the pad forces is their difference from an undisturbed run of the same length (which
    removes the grasp's own drift). The prediction is ``δt = −G_K^R δw`` of ``snapshot`` (all
    contacts sticking, ``K`` composite with the servo stiffness, eq. 5:
    :func:`talon.studies.contact_check.predicted_force_change`), turned into world forces.

    With ``control`` (a factory called at the start of each of the two runs, returning the hook
    that drives a grip controller, e.g. :meth:`RampGrip.hook`), the controller acts in both runs
    the same way, from the same state: the error then also holds what the controller's response
    to the disturbance adds to the stiffness model's (the model holds the set-point fixed).

    Args:
        sim: A settled simulator.
        snapshot: Its grasp snapshot now; ``pads``: the pad of each snapshot contact.
        dw: The disturbance wrench at the block's centre of mass. Shape (6,) [N, N·m].
        control: See above (default: the set-point held).

    Returns:
        ``‖Δf_measured − Δf_predicted‖ / ‖Δf_predicted‖`` over the stacked pad forces [-];
        NaN when a pad came or went during the check.
    """
    n_rise = int(round(FD_RISE / sim.dt))
    n_hold = int(round(FD_HOLD / sim.dt))
    state = sim.get_state()
    runs = []
    for scale in (0.0, 1.0):
        sim.set_state(state)  # the set-point (MuJoCo's ctrl) included
        hooks = (_SmoothRise(sim, dw, scale, n_rise),) + (() if control is None else (control(),))
        Loop(sim, hooks, sense=False).run(n_rise + n_hold)
        runs.append(_pad_forces(sim))
    sim.set_state(state)
    sim.set_disturbance(np.zeros(6))
    pads = [int(p) for p in pads]
    if any(sorted(r) != sorted(pads) for r in runs):
        return float("nan")
    measured = np.array([runs[1][p] - runs[0][p] for p in pads])  # (n, 3) world [N]
    dt, _, frames = predicted_force_change(snapshot, dw)  # (3n,) contact frames
    predicted = np.einsum("nij,nj->ni", frames, dt.reshape(-1, 3))
    return float(np.linalg.norm(measured - predicted) / np.linalg.norm(predicted))


class RampGrip:
    """The grip controller of one study run (``optimal`` or ``optimal:pgr``) on its simulator.

    A fresh :class:`talon.grip.GripController` starts from the simulator's present set-point
    (the variant's, settled). Each :meth:`update` takes the sensed snapshot (with the study's
    ``wrench_scale``), the measures' y* (of a monitor sample of this step when given, else of
    its own monitor) and commands the new set-point, which applies from the next step on, as
    in ``talon run``. It reads the sensed grasp only. As the loop's controller, :meth:`update`
    takes the loop's :class:`~talon.loop.Step`.
    """

    def __init__(self, policy: str, sim: Simulator, wrench_scale: np.ndarray) -> None:
        from ...grip import GripController
        from ...monitor import Monitor

        self.sim, self.ws = sim, wrench_scale
        self.controller = GripController(policy, sim.grip_setpoint, setpoint_range=sim.setpoint_range)
        self.monitor = Monitor(sim.pad_names)
        self.lowest = self.highest = sim.grip_setpoint
        self.updates = 0
        self.limited: dict[str, int] = {}
        self.holds = 0

    def update(self, step: Step | None = None) -> GripStep:
        """One update, with the snapshot and the monitor sample of the loop's ``step`` if it was
        analysed; else the controller's own analysis of the simulator now."""
        sim = self.sim
        snapshot = None if step is None else step.snapshot
        sample = None if step is None else step.sample
        if sample is None:
            c = sim.sensed_contact_arrays()
            snapshot = sim.snapshot().replace(wrench_scale=self.ws) if len(c) else None
            if snapshot is not None:
                sample = self.monitor.analyse(snapshot, c.index, step=sim.steps, t=sim.time)
        pcr = None if sample is None else sample.pcr_result
        pgr = None if sample is None else sample.pgr_result
        model = None if sample is None else sample.model
        q = self.controller.update(snapshot, pcr, pgr, sim.time, model=model)
        self.controller.pop_events()
        last = self.controller.last
        self.updates += 1
        if last.status == "hold":
            self.holds += 1
        if last.limit is not None:
            self.limited[last.limit] = self.limited.get(last.limit, 0) + 1
        self.lowest, self.highest = min(self.lowest, q), max(self.highest, q)
        sim.set_grip(q)
        return last

    def hook(self, every: int) -> Hook:
        """A loop hook that updates after every ``every``-th physics step (the force-distribution check's)."""
        return _UpdateEvery(self, every)


class _UpdateEvery(Hook):
    def __init__(self, grip: RampGrip, every: int) -> None:
        self.grip, self.every = grip, every

    def after_step(self, step: Step) -> None:
        if (step.k + 1) % self.every == 0:
            self.grip.update()


def task_direction(task: Task, snapshot: GraspSnapshot) -> tuple[np.ndarray, Any]:
    """The task's unit direction and the snapshot's linear model (``None`` when not immobilised):
    a random task's own direction, or the adversarial one computed from the snapshot."""
    from robustness.linear import linear_grasp, singular_directions, worst_direction

    try:
        lin = linear_grasp(snapshot)
    except ValueError:
        lin = None
    if task.direction is not None:
        return np.asarray(task.direction, dtype=float), lin
    if task.direction_kind not in ADVERSARIAL:
        raise ValueError(f"direction_kind: got {task.direction_kind!r}; a task without a direction must be one of "
                         f"{', '.join(ADVERSARIAL)}")  # fmt: skip
    if lin is None:
        raise ValueError(f"{task.variant.name}: not immobilised, no adversarial direction {task.direction_kind!r}")
    if task.direction_kind == "min_s_lin":
        return worst_direction(lin)[0], lin
    return singular_directions(lin, 1)[ADVERSARIAL.index(task.direction_kind) - 1], lin


def run_task(task: Task, *, recorder_factory: Callable[[Simulator], Any] | None = None) -> dict[str, Any]:
    """Settle the grasp, take the measures and the linear model at ``s = 0``, check the force
    distribution, run the protocol (:func:`~.protocol.quasi_static_events`).

    Args:
        task: What to run.
        recorder_factory: ``f(sim) -> talon.outputs.Recorder`` to record the protocol's
            continuation (closed here).

    Returns:
        One row of the results table (plain numbers; ``None`` for a censored event).
    """
    import robustness as rb
    from robustness.classical import classical_metrics
    from robustness.linear import first_violation
    from robustness.runtime import single_threaded_blas

    from ...grip import GRIP_POLICIES
    from ...monitor import Monitor, period_steps

    single_threaded_blas()
    if task.grip_policy not in GRIP_POLICIES:
        raise ValueError(f"grip_policy: got {task.grip_policy!r}; must be one of {', '.join(GRIP_POLICIES)}")
    t_wall = time.perf_counter()
    settled = settle_task(task)
    sim, snap, pads, ws = settled.sim, settled.snapshot, settled.pads, settled.wrench_scale
    u, lin = task_direction(task, snap)
    wrench_per_s = ws * u
    analysis = rb.analyze(snap)
    anchored = rb.analyze(snap, anchor="measured")  # the preload kept (robustness.anchored)
    classical = classical_metrics(snap)
    violation = None if lin is None else first_violation(lin, u)
    row: dict[str, Any] = {
        "grasp": task.variant.name,
        "squeeze_deg": task.variant.squeeze,
        "friction": task.variant.friction,
        "contact_model": study_contact_model(sim, task.variant),
        "direction": task.direction_index,
        "direction_kind": task.direction_kind,
        **{f"u{i}": float(u[i]) for i in range(6)},
        "rate": task.rate,
        "cap": task.cap,
        "analysis_period": task.analysis_period,
        "refinement": float(task.refinement),
        "settled": int(settled.at_rest),
        "settle_time": settled.seconds,
        "length": float(ws[3]),
        "contacts": int(len(pads)),
        "cr": _num(analysis.cr.value),
        "pcr": _num(None if analysis.pcr is None else analysis.pcr.value),
        "pgr": _num(None if analysis.pgr is None else analysis.pgr.value),
        "pcr_anchored": _num(None if anchored.pcr is None else anchored.pcr.value),
        "pgr_anchored": _num(None if anchored.pgr is None else anchored.pgr.value),
        "epsilon_l1": classical.epsilon_l1,
        "sigma_min_g": classical.sigma_min_g,
        "isotropy_g": classical.isotropy_g,
        "s_lin": None if violation is None or not np.isfinite(violation.s[0]) else float(violation.s[0]),
        "lin_contact": None if violation is None or violation.contact[0] < 0 else int(pads[violation.contact[0]]),
        "lin_kind": None
        if violation is None or violation.kind[0] < 0
        else ("unilateral", "friction")[violation.kind[0]],
    }
    row["grip_policy"] = task.grip_policy
    every = period_steps(task.analysis_period, sim.dt)
    active = task.grip_policy != "fixed"
    fd_control = None
    if active:

        def fd_control() -> Hook:
            return RampGrip(task.grip_policy, sim, ws).hook(every)

    row["fd_rel_error"] = (
        force_distribution_check(sim, snap, pads, FD_MAGNITUDE * wrench_per_s, fd_control) if task.force_check else None
    )
    grip = RampGrip(task.grip_policy, sim, ws) if active else None
    recorder = None if recorder_factory is None else recorder_factory(sim)
    settings = ProtocolSettings(rate=task.rate, cap=task.cap).refined(task.refinement)
    try:
        ev = quasi_static_events(
            sim,
            wrench_per_s,
            settings,
            monitor=Monitor(sim.pad_names, analysis_every=every),
            snapshot=lambda: sim.snapshot().replace(wrench_scale=ws),
            controller=grip,
            control_every=every,
            control=fd_control,
            sinks=recorder,
        )
    finally:
        if recorder is not None:
            recorder.close()
    row.update(asdict(ev))
    row["total_steps"] = sim.steps  # since reset: the settling, the check, the continuation, the bisections
    q0 = float(task.variant.grip)
    row["setpoint_min"] = q0 if grip is None else grip.lowest
    row["setpoint_max"] = q0 if grip is None else grip.highest
    row["grip_updates"] = None if grip is None else grip.updates
    row["grip_f_max_limited"] = None if grip is None else grip.limited.get("f_max", 0)
    row["grip_holds"] = None if grip is None else grip.holds
    row["wall_time"] = time.perf_counter() - t_wall  # informative only; not compared between runs
    return row


def _num(v: Any) -> float | None:
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)
