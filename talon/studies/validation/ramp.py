"""The simulation of one task of the validation study: settle the grasp, check the force
distribution, ramp the disturbance and detect the events.

For one settled grasp and one unit direction ``u`` of the scaled wrench space (the space whose
norm the measures' ``σ_max(G_K^R diag(wrench_scale))`` uses), the disturbance
``δw = s · diag(wrench_scale) · u`` at the block's centre of mass is ramped quasi-statically from
``s = 0`` (:func:`ramp_events`), and the magnitudes at which the simulator shows each event are
recorded:

* ``s_slip``: the first pad whose MuJoCo contact force reaches its friction cone,
  ``‖f_t‖ >= (1 − CONE_RTOL) μ f_n``; ``s_slide``: the first pad whose sliding speed (block
  against pad at the contact point) exceeds :data:`~.design.SLIDE_SPEED`;
* ``s_detach``: the first pad that loses contact;
* ``s_loss``: the block has moved more than :data:`~.design.LOSS_DISTANCE` or turned more than
  :data:`~.design.LOSS_ANGLE` relative to the palm;
* ``s_cr0``, ``s_pcr0``, ``s_pgr0``: where CR, PCR and PGR, evaluated online every
  :data:`~.design.ANALYSIS_PERIOD`, first reach zero (or stop being defined: not immobilised).

An event not seen before the ramp ends (at the block's loss or at the cap) is *censored*:
reported as missing (empty in the CSV, ``None`` in JSON), with ``s_end``, never as a number.

``wrench_scale`` of the study is ``(1, 1, 1, L, L, L)`` with ``L`` the grasp's characteristic
length (the largest contact distance from the block's centre, as for ε): a unit of ``s`` is 1 N
of force or ``L`` N·m of moment, the same scaling the classical ε uses.

At ``s = 0`` the grasp's CR, PCR, PGR, ε (L1) and σ_min(G) are taken, and the force-distribution
check (:func:`force_distribution_check`) compares the change of the pad forces under a small
``δw`` with the stiffness model's prediction ``δt = −G_K^R δw``. :func:`run_task` does all of it
for one :class:`~.design.Task` and returns one row of the results table.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import mujoco
import numpy as np

from .design import (
    CONE_RTOL,
    FD_HOLD,
    FD_MAGNITUDE,
    FD_RISE,
    LOSS_ANGLE,
    LOSS_DISTANCE,
    RAMP_CAP,
    RAMP_RATE,
    SETTLE_TIME,
    SLIDE_SPEED,
    GraspVariant,
    Task,
)

__all__ = [
    "PoseTracker",
    "RampEvents",
    "RampGrip",
    "force_distribution_check",
    "make_sim",
    "ramp_events",
    "run_task",
    "settle",
    "sliding_speeds",
    "study_contact_model",
    "study_wrench_scale",
]


# ---------------------------------------------------------------------- the simulator
def make_sim(variant: GraspVariant, sim_factory: Callable[..., Any] | None = None) -> Any:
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
    geoms = list(sim.ids.pads) + list(sim.ids.block_geoms)
    sim.model.geom_friction[geoms, 0] = variant.friction
    sim.reset()
    sim.set_grip(variant.grip)
    return sim


def study_contact_model(sim: Any, variant: GraspVariant) -> str:
    """The contact model a ramp ran on: the simulator's name for it (``TalonSim.contact_model``),
    else the variant's, else ``"default"`` (a factory that does not say)."""
    name = getattr(sim, "contact_model", None) or variant.contact_model
    return str(name) if name else "default"


def study_wrench_scale(snapshot: Any) -> np.ndarray:
    """``(1, 1, 1, L, L, L)`` with ``L`` the largest contact distance from the reference [N, N·m]."""
    from robustness.classical import default_characteristic_length

    L = default_characteristic_length(snapshot.positions, snapshot.reference_point)
    return np.array([1.0, 1.0, 1.0, L, L, L])


# ---------------------------------------------------------------------- event detection
@dataclass
class RampEvents:
    """What one ramp found. Magnitudes are ``s`` [scaled units]; ``None`` means censored.

    Attributes:
        s_slip, slip_pad: First pad at its friction cone (MuJoCo's forces).
        s_slide, slide_pad: First pad sliding faster than :data:`SLIDE_SPEED`.
        s_detach, detach_pad: First pad to lose contact.
        s_loss, loss_kind: The block lost (``"moved"`` or ``"turned"``).
        s_cr0, s_pcr0, s_pgr0: Where each measure, evaluated online, first reached zero.
        s_end: Last ``s`` of the ramp (at the loss, or the cap).
        steps: Simulation steps of the ramp.
    """

    s_slip: float | None = None
    slip_pad: int | None = None
    s_slide: float | None = None
    slide_pad: int | None = None
    s_detach: float | None = None
    detach_pad: int | None = None
    s_loss: float | None = None
    loss_kind: str | None = None
    s_cr0: float | None = None
    s_pcr0: float | None = None
    s_pgr0: float | None = None
    s_end: float = 0.0
    steps: int = 0


class PoseTracker:
    """The block's displacement and rotation relative to a reference body since construction."""

    def __init__(self, data: mujoco.MjData, body: int, reference_body: int) -> None:
        self.data, self.body, self.ref = data, body, reference_body
        self.p0, self.q0 = self._relative()

    def _relative(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        R = d.xmat[self.ref].reshape(3, 3)
        p = R.T @ (d.xipos[self.body] - d.xpos[self.ref])
        qref_inv = np.empty(4)
        mujoco.mju_negQuat(qref_inv, d.xquat[self.ref])
        q = np.empty(4)
        mujoco.mju_mulQuat(q, qref_inv, d.xquat[self.body])
        return p, q

    def displacement(self) -> tuple[float, float]:
        """Distance [m] and rotation angle [rad] from the pose at construction."""
        p, q = self._relative()
        dot = abs(float(np.dot(q, self.q0)))
        return float(np.linalg.norm(p - self.p0)), 2.0 * math.acos(min(1.0, dot))


def sliding_speeds(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    body: int,
    pad_bodies: np.ndarray,
    points: np.ndarray,
    normals: np.ndarray,
) -> np.ndarray:
    """Tangential speed of the block against each pad at its contact point [m/s]. Shape (k,).

    From MuJoCo's ``cvel`` (each body's angular and linear velocity, world orientation, the
    linear one at its tree's centre of mass ``subtree_com[body_rootid]``), so the speeds belong
    to the same forward pass as the step's contact forces.
    """

    def point_velocity(bodies: np.ndarray) -> np.ndarray:
        v = data.cvel[bodies]  # (k, 6): rot, lin
        com = data.subtree_com[model.body_rootid[bodies]]
        return v[:, 3:] + np.cross(v[:, :3], points - com)

    rel = point_velocity(np.full(points.shape[0], body)) - point_velocity(pad_bodies)
    rel -= (rel * normals).sum(axis=1)[:, None] * normals
    return np.sqrt((rel * rel).sum(axis=1))


def ramp_events(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    reader: Any,
    *,
    body: int,
    reference_body: int,
    pad_bodies: Sequence[int],
    wrench_per_s: np.ndarray,
    rate: float = RAMP_RATE,
    cap: float = RAMP_CAP,
    step: Callable[[], None] | None = None,
    analyse: Callable[[float], tuple[float, float, float]] | None = None,
    analysis_every: int = 1,
    on_step: Callable[[float, Any], None] | None = None,
    read: Callable[[], Any] | None = None,
    control: Callable[[float], None] | None = None,
) -> RampEvents:
    """Ramp ``s`` from 0 at ``rate`` per second and detect the events (see the module docstring).

    The applied wrench on ``body`` at its centre of mass is ``s · wrench_per_s`` (world frame),
    replacing ``data.xfrc_applied[body]``; the pads in contact at the start are those whose
    loss counts as a detachment.

    Args:
        model, data: The MuJoCo scene, settled.
        reader: A :class:`talon.contacts.PadContactReader` of the pads and the object.
        body: The object's body id; reference_body: the body its pose is measured against.
        pad_bodies: Body id of each pad, in the reader's pad order.
        wrench_per_s: Wrench per unit ``s``. Shape (6,) [N, N·m].
        rate: ``ds/dt`` [1/s]; cap: the largest ``s``.
        step: Advances one step (default ``mj_step``); e.g. a simulator's own ``step``.
        analyse: ``f(s) -> (cr, pcr, pgr)`` evaluated every ``analysis_every`` steps (NaN =
            not immobilised, counted as zero).
        on_step: ``f(s, contact_arrays)`` after each step (recording).
        read: Returns the contacts now (default ``reader.read_arrays(data)``); e.g. a
            simulator's cached ``sensed_contact_arrays``.
        control: ``f(s)`` every ``analysis_every`` steps, after ``analyse`` (also once every
            measure has reached zero): a grip controller's update, whose set-point applies from
            the next step on.
    """
    if step is None:

        def step() -> None:
            mujoco.mj_step(model, data)

    if read is None:

        def read() -> Any:
            return reader.read_arrays(data)

    wrench_per_s = np.asarray(wrench_per_s, dtype=float)
    pad_bodies = np.asarray(pad_bodies, dtype=np.int64)
    dt = float(model.opt.timestep)
    tracker = PoseTracker(data, body, reference_body)
    start = read()
    touching = set(start.index.tolist())
    ev = RampEvents()
    n_max = int(math.ceil(cap / (rate * dt)))
    s = 0.0
    c = start
    for k in range(0, n_max + 1):
        if k > 0:  # k = 0: the events already present at s = 0 (a pad at its cone, a measure at 0)
            s = min(cap, rate * k * dt)
            data.xfrc_applied[body] = s * wrench_per_s
            step()
            c = read()
        ev.steps = k
        idx = c.index
        if ev.s_detach is None:
            gone = touching.difference(idx.tolist())
            if gone:
                ev.s_detach, ev.detach_pad = s, int(min(gone))
        if len(idx):
            fn = (c.force * c.normal).sum(axis=1)
            ft = np.linalg.norm(c.force - fn[:, None] * c.normal, axis=1)
            if ev.s_slip is None:
                at_cone = np.flatnonzero(ft >= (1.0 - CONE_RTOL) * c.friction * fn)
                if at_cone.size:
                    ev.s_slip, ev.slip_pad = s, int(idx[at_cone[0]])
            if ev.s_slide is None:
                speed = sliding_speeds(model, data, body, pad_bodies[idx], c.position, c.normal)
                fast = np.flatnonzero(speed > SLIDE_SPEED)
                if fast.size:
                    ev.s_slide, ev.slide_pad = s, int(idx[fast[0]])
        if analyse is not None and k % analysis_every == 0 and None in (ev.s_cr0, ev.s_pcr0, ev.s_pgr0):
            values = analyse(s)
            for name, v in zip(("s_cr0", "s_pcr0", "s_pgr0"), values, strict=True):
                if getattr(ev, name) is None and not v > 0.0:  # NaN (not immobilised) counts as zero
                    setattr(ev, name, s)
        if control is not None and k % analysis_every == 0:
            control(s)
        if on_step is not None and k > 0:
            on_step(s, c)
        dist, angle = tracker.displacement()
        if dist > LOSS_DISTANCE or angle > LOSS_ANGLE:
            ev.s_loss, ev.loss_kind = s, ("moved" if dist > LOSS_DISTANCE else "turned")
            break
    ev.s_end = s
    return ev


# ---------------------------------------------------------------------- one task
def _get_state(sim: Any) -> np.ndarray:
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(sim.model, spec))
    mujoco.mj_getState(sim.model, sim.data, state, spec)
    return state


def _set_state(sim: Any, state: np.ndarray) -> None:
    mujoco.mj_setState(sim.model, sim.data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(sim.model, sim.data)


def _pad_forces(sim: Any) -> dict[int, np.ndarray]:
    c = sim.pad_contacts()
    return {int(p.index): np.array(p.force) for p in c}


def force_distribution_check(
    sim: Any,
    snapshot: Any,
    pads: Sequence[int],
    dw: np.ndarray,
    control: Callable[[], Callable[[int], None] | None] | None = None,
) -> float:
    """Relative error of the stiffness model's force distribution under a small disturbance.

    From the simulator's present state (restored afterwards), ``dw`` is applied with a smooth
    rise over :data:`FD_RISE` and held for :data:`FD_HOLD`; the measured change of the pad forces
    is their difference from an undisturbed run of the same length (which removes the grasp's
    own drift). The prediction is ``δt = −G_K^R δw`` of ``snapshot`` (all contacts sticking,
    ``K`` composite with the servo stiffness, eq. 5), turned into world forces.

    With ``control`` (a factory called at the start of each of the two runs, returning
    ``f(k)`` called after step ``k`` or ``None``), a grip controller acts in both runs the same
    way, from the same state: the error then also holds what the controller's response to the
    disturbance adds to the stiffness model's (the model holds the set-point fixed).

    Args:
        sim: A settled simulator (``TalonSim``-like).
        snapshot: Its grasp snapshot now; ``pads``: the pad of each snapshot contact.
        dw: The disturbance wrench at the block's centre of mass. Shape (6,) [N, N·m].
        control: See above (default: the set-point held).

    Returns:
        ``‖Δf_measured − Δf_predicted‖ / ‖Δf_predicted‖`` over the stacked pad forces [-];
        NaN when a pad came or went during the check.
    """
    import robustness as rb

    n_rise = int(round(FD_RISE / sim.dt))
    n_hold = int(round(FD_HOLD / sim.dt))
    state = _get_state(sim)
    runs = []
    for scale in (0.0, 1.0):
        _set_state(sim, state)  # the set-point (MuJoCo's ctrl) included
        after_step = None if control is None else control()
        for k in range(1, n_rise + n_hold + 1):
            a = min(1.0, k / n_rise)
            sim.set_disturbance(scale * (0.5 - 0.5 * math.cos(math.pi * a)) * dw)
            sim.step(1)
            if after_step is not None:
                after_step(k)
        runs.append(_pad_forces(sim))
    _set_state(sim, state)
    sim.set_disturbance(np.zeros(6))
    pads = [int(p) for p in pads]
    if any(sorted(r) != sorted(pads) for r in runs):
        return float("nan")
    measured = np.array([runs[1][p] - runs[0][p] for p in pads])  # (n, 3) world [N]
    frames = rb.contact_frames(snapshot.normals)
    G = rb.grasp_matrix(snapshot.positions, frames, snapshot.reference_point)
    J = rb.contact_jacobian(snapshot.hand_jacobian, frames)
    K = rb.composite_stiffness(rb.contact_stiffness(snapshot.stiffness), J, snapshot.joint_stiffness)
    dt = -rb.weighted_right_inverse(G, K) @ np.asarray(dw, dtype=float)  # (3n,) contact frames
    predicted = np.einsum("nij,nj->ni", frames, dt.reshape(-1, 3))
    return float(np.linalg.norm(measured - predicted) / np.linalg.norm(predicted))


def settle(task: Task) -> tuple[Any, Any, np.ndarray, np.ndarray]:
    """The task's simulator, settled: ``(sim, snapshot, pads, wrench_scale)``."""
    sim = make_sim(task.variant, task.sim_factory)
    sim.set_disturbance(np.zeros(6))
    sim.settle(SETTLE_TIME)
    pads = np.array([c.index for c in sim.pad_contacts()], dtype=np.int64)
    snap = sim.snapshot()
    ws = study_wrench_scale(snap)
    return sim, snap.replace(wrench_scale=ws), pads, ws


class RampGrip:
    """The grip controller of one study run (``optimal`` or ``optimal:pgr``) on its simulator.

    A fresh :class:`talon.grip.GripController` starts from the simulator's present set-point
    (the variant's, settled). Each :meth:`update` takes the sensed snapshot (with the study's
    ``wrench_scale``), the measures' y* (of a monitor sample of this step when given, else of
    its own monitor) and commands the new set-point, which applies from the next step on, as
    in ``talon run``. It reads the sensed grasp only.
    """

    def __init__(self, policy: str, sim: Any, wrench_scale: np.ndarray) -> None:
        from ...grip import GripController
        from ...monitor import Monitor

        self.sim, self.ws = sim, wrench_scale
        self.controller = GripController(policy, sim.grip_setpoint, setpoint_range=getattr(sim, "_ctrl_range", None))
        self.monitor = Monitor(sim.pad_names)
        self.lowest = self.highest = sim.grip_setpoint
        self.updates = 0
        self.limited: dict[str, int] = {}
        self.holds = 0

    def update(self, snapshot: Any = None, sample: Any = None) -> None:
        """One update; ``snapshot`` and its monitor ``sample`` of this step, if taken already."""
        sim = self.sim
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
        step = self.controller.last
        self.updates += 1
        if step.status == "hold":
            self.holds += 1
        if step.limit is not None:
            self.limited[step.limit] = self.limited.get(step.limit, 0) + 1
        self.lowest, self.highest = min(self.lowest, q), max(self.highest, q)
        sim.set_grip(q)

    def after_step(self, every: int) -> Callable[[int], None]:
        """``f(k)``: an update after every ``every``-th step (the force-distribution check's)."""

        def f(k: int) -> None:
            if k % every == 0:
                self.update()

        return f


def run_task(task: Task, *, recorder_factory: Callable[[Any], Any] | None = None) -> dict[str, Any]:
    """Settle the grasp, take the measures at ``s = 0``, check the force distribution, ramp.

    Args:
        task: What to run.
        recorder_factory: ``f(sim) -> talon.recording.Recorder`` to record the ramp (closed here).

    Returns:
        One row of the results table (plain numbers; ``None`` for a censored event).
    """
    import robustness as rb
    from robustness.classical import classical_metrics
    from robustness.runtime import single_threaded_blas

    from ...monitor import Monitor, period_steps

    single_threaded_blas()
    t_wall = time.perf_counter()
    sim, snap, pads, ws = settle(task)
    u = np.asarray(task.direction, dtype=float)
    wrench_per_s = ws * u
    analysis = rb.analyze(snap)
    classical = classical_metrics(snap)
    row: dict[str, Any] = {
        "grasp": task.variant.name,
        "squeeze_deg": task.variant.squeeze,
        "friction": task.variant.friction,
        "contact_model": study_contact_model(sim, task.variant),
        "direction": task.direction_index,
        **{f"u{i}": float(u[i]) for i in range(6)},
        "rate": task.rate,
        "cap": task.cap,
        "analysis_period": task.analysis_period,
        "length": float(ws[3]),
        "contacts": int(len(pads)),
        "cr": _num(analysis.cr.value),
        "pcr": _num(None if analysis.pcr is None else analysis.pcr.value),
        "pgr": _num(None if analysis.pgr is None else analysis.pgr.value),
        "epsilon_l1": classical.epsilon_l1,
        "sigma_min_g": classical.sigma_min_g,
        "isotropy_g": classical.isotropy_g,
    }
    row["grip_policy"] = task.grip_policy
    every = period_steps(task.analysis_period, sim.dt)
    active = task.grip_policy != "fixed"
    if active:
        from ...grip import GRIP_POLICIES

        if task.grip_policy not in GRIP_POLICIES:
            raise ValueError(f"grip_policy: got {task.grip_policy!r}; must be one of {', '.join(GRIP_POLICIES)}")
    fd_control = None
    if active:

        def fd_control() -> Callable[[int], None]:
            return RampGrip(task.grip_policy, sim, ws).after_step(every)

    row["fd_rel_error"] = (
        force_distribution_check(sim, snap, pads, FD_MAGNITUDE * wrench_per_s, fd_control) if task.force_check else None
    )
    monitor = Monitor(sim.pad_names, analysis_every=every)
    grip = RampGrip(task.grip_policy, sim, ws) if active else None
    last: dict[str, Any] = {}

    def analyse(s: float) -> tuple[float, float, float]:
        c = sim.sensed_contact_arrays()
        if len(c) == 0:
            return (math.nan,) * 3
        now = sim.snapshot().replace(wrench_scale=ws)
        sample = monitor.analyse(now, c.index, step=sim.steps, t=sim.time)
        last["sample"] = sample
        last["at"] = (sim.steps, now)
        return sample.cr, sample.pcr, sample.pgr

    control = None
    if grip is not None:

        def control(s: float) -> None:
            at = last.get("at")
            if at is not None and at[0] == sim.steps:  # this step's analysis: its snapshot and y*
                grip.update(at[1], last.get("sample"))
            else:  # every measure has reached zero already: the controller's own analysis
                grip.update()

    on_step = None
    recorder = None if recorder_factory is None else recorder_factory(sim)
    if recorder is not None:
        from ...step_record import StepRecord

        t0 = sim.time
        held = sim.block_com()

        def on_step(s: float, c: Any) -> None:
            gp, gq = sim.geom_poses()
            block = sim.block_com()
            recorder.write(
                StepRecord(
                    step=sim.steps,  # the monitor's samples carry the same absolute step
                    t=sim.time - t0,
                    grip_setpoint=sim.grip_setpoint,
                    disturbance=sim.disturbance,
                    block_position=block,
                    displacement=float(np.linalg.norm(block - held)),
                    joint_angles=sim.joint_angles(),
                    geom_positions=gp,
                    geom_quats_wxyz=gq,
                    contact_pads=c.index,
                    contact_positions=c.position,
                    contact_normals=c.normal,
                    contact_forces=c.force,
                    sample=last.pop("sample", None),
                )
            )

    ev = ramp_events(
        sim.model,
        sim.data,
        sim._reader,
        body=sim.ids.block_body,
        reference_body=sim.ids.palm_body,
        pad_bodies=sim.ids.pad_bodies,
        wrench_per_s=wrench_per_s,
        rate=task.rate,
        cap=task.cap,
        step=lambda: sim.step(1),
        read=sim.sensed_contact_arrays,
        analyse=analyse,
        analysis_every=monitor.analysis_every,
        on_step=on_step,
        control=control,
    )
    if recorder is not None:
        recorder.close()
    row.update(asdict(ev))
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
