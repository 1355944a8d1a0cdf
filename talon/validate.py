"""Do the measures predict the physics? A validation study of CR, PCR and PGR against MuJoCo.

For one settled grasp and one unit direction ``u`` of the scaled wrench space (the space whose
norm the measures' ``σ_max(G_K^R diag(wrench_scale))`` uses), the disturbance
``δw = s · diag(wrench_scale) · u`` at the block's centre of mass is ramped quasi-statically from
``s = 0`` (:func:`ramp_events`), and the magnitudes at which the simulator shows each event are
recorded:

* ``s_slip``: the first pad whose MuJoCo contact force reaches its friction cone,
  ``‖f_t‖ >= (1 − CONE_RTOL) μ f_n``; ``s_slide``: the first pad whose sliding speed (block
  against pad at the contact point) exceeds :data:`SLIDE_SPEED`;
* ``s_detach``: the first pad that loses contact;
* ``s_loss``: the block has moved more than :data:`LOSS_DISTANCE` or turned more than
  :data:`LOSS_ANGLE` relative to the palm;
* ``s_cr0``, ``s_pcr0``, ``s_pgr0``: where CR, PCR and PGR, evaluated online every
  :data:`ANALYSIS_PERIOD`, first reach zero (or stop being defined: not immobilised).

An event not seen before the ramp ends (at the block's loss or at the cap) is *censored*:
reported as missing (empty in the CSV, ``None`` in JSON), with ``s_end``, never as a number.

``wrench_scale`` of the study is ``(1, 1, 1, L, L, L)`` with ``L`` the grasp's characteristic
length (the largest contact distance from the block's centre, as for ε): a unit of ``s`` is 1 N
of force or ``L`` N·m of moment, the same scaling the classical ε uses.

At ``s = 0`` the grasp's CR, PCR, PGR, ε (L1) and σ_min(G) are taken, and the force-distribution
check (:func:`force_distribution_check`) compares the change of the pad forces under a small
``δw`` with the stiffness model's prediction ``δt = −G_K^R δw``.

The study (:func:`run_study`) runs every (grasp variant, direction) ramp as an independent,
seeded task, on Dask (``dask.distributed``) or in-process; :func:`summarise` turns the table into
the per-grasp and across-grasp findings, :func:`write_figures` into PNGs.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

__all__ = [
    "ANALYSIS_PERIOD",
    "CONE_RTOL",
    "FRICTIONS",
    "GRIP_SQUEEZES",
    "GraspVariant",
    "LOSS_ANGLE",
    "LOSS_DISTANCE",
    "QUASI_STATIC_RTOL",
    "RAMP_CAP",
    "RAMP_RATE",
    "RampEvents",
    "SLIDE_SPEED",
    "StudyConfig",
    "Task",
    "directions",
    "force_distribution_check",
    "grasp_variants",
    "ramp_events",
    "run_study",
    "run_task",
    "summarise",
    "write_figures",
]

# ---------------------------------------------------------------------- named constants
CONE_RTOL = 1e-3
"""A pad is at its friction cone when ``‖f_t‖ >= (1 − CONE_RTOL) μ f_n`` [-] (MuJoCo's elliptic
cone holds a sliding contact's force on the cone to solver precision)."""
SLIDE_SPEED = 2e-3
"""A pad slides when the block's tangential speed against it at the contact exceeds this [m/s]."""
LOSS_DISTANCE = 2e-3
"""The block is lost when it has moved this far relative to the palm [m]."""
LOSS_ANGLE = math.radians(2.0)
"""... or turned this much relative to the palm [rad]."""
RAMP_RATE = 10.0
"""Growth rate of ``s`` along a ramp [scaled units/s]: a ramp to the cap lasts 3 s."""
RAMP_CAP = 30.0
"""Largest ``s`` of a ramp [scaled units: N, or L N·m]; beyond it every unseen event is censored."""
ANALYSIS_PERIOD = 0.01
"""Time between two online evaluations of CR, PCR and PGR along a ramp [s]."""
SETTLE_TIME = 1.0
"""Time the grasp is held undisturbed before the ramp [s]."""
PROP1_ATOL = 1e-6
"""A direction violates Proposition 1 when ``s_slip < CR − PROP1_ATOL`` [scaled units]: below it
the shortfall is numerical (a pad on its cone at s = 0, where CR is 0 to rounding)."""
QUASI_STATIC_RTOL = 0.05
"""The ramp counts as quasi-static when halving its rate changes s_slip and s_loss by less [-]."""
FD_MAGNITUDE = 0.05
"""``s`` of the force-distribution check's small disturbance [scaled units]."""
FD_RISE = 0.05
"""Time over which that disturbance is applied (a smooth rise) [s]."""
FD_HOLD = 0.1
"""Time it is then held before the pad forces are compared [s]."""

CONTACT_DEGREES = 35.0
"""Thumb angle at which the pads first touch the block in the paper's scene [deg]."""
GRIP_SQUEEZES = (1.0, 2.5, 5.0)
"""Grip set-points of the study, degrees of squeeze beyond contact, light to firm [deg]."""
FRICTIONS = (0.5, 0.78, 1.0)
"""Friction coefficients of the study (pads and block; 0.78 is the paper's) [-]."""


@dataclass(frozen=True)
class GraspVariant:
    """One grasp of the study.

    Attributes:
        squeeze: Grip set-point beyond contact [deg].
        friction: Sliding friction coefficient of the pads and the block [-].
        contact_model: Contact model passed to the simulator factory, ``None`` for its default.
    """

    squeeze: float
    friction: float
    contact_model: str | None = None

    @property
    def name(self) -> str:
        model = "" if self.contact_model is None else f"-{self.contact_model}"
        return f"grip{self.squeeze:g}deg-mu{self.friction:g}{model}"

    @property
    def grip(self) -> float:
        """Thumb set-point [rad]."""
        return math.radians(CONTACT_DEGREES + self.squeeze)


def grasp_variants(
    squeezes: Sequence[float] = GRIP_SQUEEZES,
    frictions: Sequence[float] = FRICTIONS,
    contact_model: str | None = None,
) -> list[GraspVariant]:
    """Every (squeeze, friction) pair, light grip first."""
    return [GraspVariant(float(g), float(mu), contact_model) for g in squeezes for mu in frictions]


def directions(n: int, seed: int) -> np.ndarray:
    """``n`` unit directions of the scaled wrench space, uniform on the 5-sphere. Shape (n, 6).

    Direction ``k`` depends only on ``(seed, k)``, so a larger study extends a smaller one.
    """
    out = np.empty((n, 6))
    for k in range(n):
        v = np.random.default_rng([seed, k]).normal(size=6)
        out[k] = v / np.linalg.norm(v)
    return out


# ---------------------------------------------------------------------- the simulator
def make_sim(variant: GraspVariant, sim_factory: Callable[..., Any] | None = None) -> Any:
    """A simulator of the variant's grasp with its friction, reset (not yet settled).

    The one place the simulator is built: ``sim_factory(**kwargs)`` (default ``TalonSim``)
    receives ``contact_model`` only when the variant names one.
    """
    if sim_factory is None:
        from .sim import TalonSim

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


@dataclass(frozen=True)
class Task:
    """One ramp: a grasp variant, a direction, a rate, the grip policy (all it needs to run anywhere,
    picklable). ``grip_policy`` is one of :data:`talon.grip.GRIP_POLICIES`: ``fixed`` holds the
    variant's set-point; ``optimal`` and ``optimal:pgr`` run :class:`talon.grip.GripController`
    from the settled set-point during the force-distribution check and the ramp (see :func:`run_task`)."""

    variant: GraspVariant
    direction_index: int
    direction: tuple[float, ...]
    rate: float = RAMP_RATE
    cap: float = RAMP_CAP
    analysis_period: float = ANALYSIS_PERIOD
    force_check: bool = True
    sim_factory: Callable[..., Any] | None = None
    grip_policy: str = "fixed"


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
        from .grip import GripController
        from .monitor import Monitor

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
        recorder_factory: ``f(sim) -> talon.outputs.Recorder`` to record the ramp (closed here).

    Returns:
        One row of the results table (plain numbers; ``None`` for a censored event).
    """
    import robustness as rb
    from robustness.classical import classical_metrics
    from robustness.runtime import single_threaded_blas

    from .monitor import Monitor, period_steps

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
        from .grip import GRIP_POLICIES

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
        from .step_record import StepRecord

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


# ---------------------------------------------------------------------- the study
@dataclass(frozen=True)
class StudyConfig:
    """What a study runs.

    Attributes:
        variants: The grasps.
        n_directions: Directions per grasp (seeded, :func:`directions`).
        seed: Seed of the directions.
        rate, cap, analysis_period: Of every ramp (see :class:`Task`).
        quasi_static: Number of (grasp, direction) ramps re-run at half the rate.
        sim_factory: Simulator factory (default ``TalonSim``), see :func:`make_sim`.
        grip_policy: The grip controller of every ramp (see :class:`Task`).
    """

    variants: tuple[GraspVariant, ...] = field(default_factory=lambda: tuple(grasp_variants()))
    n_directions: int = 64
    seed: int = 0
    rate: float = RAMP_RATE
    cap: float = RAMP_CAP
    analysis_period: float = ANALYSIS_PERIOD
    quasi_static: int = 6
    sim_factory: Callable[..., Any] | None = None
    grip_policy: str = "fixed"

    @classmethod
    def quick(cls, **changes: Any) -> StudyConfig:
        """Three grasps (light / paper / firm, with rising friction), two directions each."""
        variants = (GraspVariant(1.0, 0.5), GraspVariant(2.5, 0.78), GraspVariant(5.0, 1.0))
        return cls(**{"variants": variants, "n_directions": 2, "quasi_static": 1, **changes})

    def on_contact_model(self, name: str | None) -> StudyConfig:
        """The same study with every grasp on contact model ``name`` (``None``: the simulator's default)."""
        return replace(self, variants=tuple(replace(v, contact_model=name) for v in self.variants))

    def tasks(self) -> list[Task]:
        """Every (grasp, direction) ramp, grasp-major."""
        dirs = directions(self.n_directions, self.seed)
        return [
            Task(
                v,
                k,
                tuple(float(x) for x in dirs[k]),
                self.rate,
                self.cap,
                self.analysis_period,
                True,
                self.sim_factory,
                self.grip_policy,
            )
            for v in self.variants
            for k in range(self.n_directions)
        ]

    def quasi_static_tasks(self) -> list[Task]:
        """The subset re-run at half the rate: grasp ``i`` with direction ``i`` (mod N), spread."""
        tasks = self.tasks()
        n_g = len(self.variants)
        picks = []
        for j in range(min(self.quasi_static, len(tasks))):
            g = j % n_g
            k = (j * 7 + j // n_g) % self.n_directions
            picks.append(g * self.n_directions + k)
        picks = list(dict.fromkeys(picks))
        return [replace(t, rate=t.rate / 2, force_check=False) for t in (tasks[i] for i in picks)]


def execute(
    tasks: Sequence[Task],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    label: str = "ramps",
) -> list[dict[str, Any]]:
    """Run the tasks and return their rows in task order.

    ``scheduler`` (an address) runs them on an existing Dask cluster; otherwise ``workers == 1``
    runs them in this process, one after the other, and any other number on a Dask
    ``LocalCluster`` of that many single-threaded worker processes (default: one per core).
    Every task is deterministic, so the rows do not depend on where or in what order they ran.
    """
    from tqdm import tqdm

    tasks = list(tasks)
    rows: list[dict[str, Any] | None] = [None] * len(tasks)
    bar = tqdm(total=len(tasks), desc=label, unit="ramp", disable=not progress, leave=False)
    if scheduler is None and workers == 1:
        for i, t in enumerate(tasks):
            rows[i] = run_task(t)
            bar.update()
        bar.close()
        return rows  # type: ignore[return-value]
    import os

    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=50
        )
    client = Client(scheduler if scheduler is not None else cluster)
    try:
        keys = [f"ramp-{i}-{t.variant.name}-u{t.direction_index}-r{t.rate:g}" for i, t in enumerate(tasks)]
        futures = client.map(run_task, tasks, key=keys)
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in as_completed(futures):
            rows[index[fut.key]] = fut.result()
            bar.update()
    finally:
        bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return rows  # type: ignore[return-value]


TABLE_COLUMNS = (
    "grasp", "squeeze_deg", "friction", "contact_model", "direction", "u0", "u1", "u2", "u3", "u4", "u5",
    "rate", "cap", "analysis_period", "length", "contacts", "cr", "pcr", "pgr", "epsilon_l1", "sigma_min_g",
    "isotropy_g",
    "fd_rel_error", "s_slip", "slip_pad", "s_slide", "slide_pad", "s_detach", "detach_pad", "s_loss",
    "loss_kind", "s_cr0", "s_pcr0", "s_pgr0", "s_end", "steps",
    "grip_policy", "setpoint_min", "setpoint_max", "grip_updates", "grip_f_max_limited", "grip_holds",
)  # fmt: skip
"""Columns of the results table (``wall_time`` is left out: it is not a result)."""


def write_table(rows: Sequence[dict[str, Any]], path: str | Path) -> None:
    """The results table as CSV; a censored event or an undefined value is an empty cell."""
    import csv

    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(TABLE_COLUMNS)
        for r in rows:
            w.writerow(
                ["" if r.get(c) is None else (repr(r[c]) if isinstance(r[c], float) else r[c]) for c in TABLE_COLUMNS]
            )


def read_table(path: str | Path) -> list[dict[str, Any]]:
    """Rows of a table written by :func:`write_table` (empty cells back to ``None``)."""
    import csv

    ints = {"direction", "contacts", "slip_pad", "slide_pad", "detach_pad", "steps", "grip_updates",
            "grip_f_max_limited", "grip_holds"}  # fmt: skip
    texts = {"grasp", "contact_model", "loss_kind", "grip_policy"}
    rows = []
    with open(path, newline="") as f:
        for raw in csv.DictReader(f):
            row: dict[str, Any] = {}
            for k, v in raw.items():
                if v == "":
                    row[k] = None
                elif k in texts:
                    row[k] = v
                elif k in ints:
                    row[k] = int(v)
                else:
                    row[k] = float(v)
            rows.append(row)
    return rows


def _ratio(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None or not b > 0 else a / b


def quasi_static_report(base: Sequence[dict], half: Sequence[dict]) -> dict[str, Any]:
    """Relative change of s_slip, s_detach and s_loss when the rate is halved, per checked ramp."""
    by_key = {(r["grasp"], r["direction"]): r for r in base}
    checks = []
    worst = 0.0
    ok = True
    for h in half:
        b = by_key[(h["grasp"], h["direction"])]
        entry: dict[str, Any] = {"grasp": h["grasp"], "direction": h["direction"]}
        for name in ("s_slip", "s_detach", "s_loss"):
            x, y = b[name], h[name]
            if x is None and y is None:
                entry[name] = None  # censored at both rates
            elif x == 0.0 and y == 0.0:
                entry[name] = 0.0  # present at s = 0 at both rates
            elif x == 0.0 or y == 0.0:
                entry[name] = "at s = 0 at one rate only"
                ok = False
            elif x is None or y is None:
                entry[name] = "censored at one rate only"
                ok = False
            else:
                change = abs(y - x) / x
                entry[name] = change
                worst = max(worst, change)
                ok = ok and change < QUASI_STATIC_RTOL
        checks.append(entry)
    return {"tolerance": QUASI_STATIC_RTOL, "quasi_static": ok, "max_relative_change": worst, "ramps": checks}


def summarise(rows: Sequence[dict[str, Any]], half: Sequence[dict[str, Any]] = ()) -> dict[str, Any]:
    """Per-grasp findings and the rank correlations across grasps (see the README)."""
    from scipy.stats import spearmanr

    grasps: dict[str, list[dict]] = {}
    for r in rows:
        grasps.setdefault(r["grasp"], []).append(r)
    per_grasp = []
    for name, rs in grasps.items():
        r0 = rs[0]
        slips = [r["s_slip"] for r in rs if r["s_slip"] is not None]
        losses = [r["s_loss"] for r in rs if r["s_loss"] is not None]
        # For ranks only: a censored ramp at its end (>= every value seen below its cap).
        slips_c = [r["s_end"] if r["s_slip"] is None else r["s_slip"] for r in rs]
        losses_c = [r["s_end"] if r["s_loss"] is None else r["s_loss"] for r in rs]
        cr, pgr = r0["cr"], r0["pgr"]
        violations = [
            {"direction": r["direction"], "s_slip": r["s_slip"], "cr": cr, "shortfall": cr - r["s_slip"],
             "ratio": r["s_slip"] / cr}
            for r in rs
            if r["s_slip"] is not None and cr is not None and r["s_slip"] < cr - PROP1_ATOL
        ]  # fmt: skip
        fd = [r["fd_rel_error"] for r in rs if r["fd_rel_error"] is not None and r["fd_rel_error"] == r["fd_rel_error"]]
        online = {
            name_: [r[a] / r[b] for r in rs if r[a] is not None and r[b] is not None and r[b] > 0]
            for name_, a, b in (("cr0_over_slip", "s_cr0", "s_slip"), ("pcr0_over_slip", "s_pcr0", "s_slip"),
                                ("pgr0_over_loss", "s_pgr0", "s_loss"))
        }  # fmt: skip
        per_grasp.append(
            {
                "grasp": name,
                "squeeze_deg": r0["squeeze_deg"],
                "friction": r0["friction"],
                "contacts": r0["contacts"],
                **{k: r0[k] for k in ("cr", "pcr", "pgr", "epsilon_l1", "sigma_min_g", "isotropy_g", "length")},
                "directions": len(rs),
                "slip_censored": len(rs) - len(slips),
                "loss_censored": len(rs) - len(losses),
                "prop1_violations": len(violations),
                "prop1_worst": min(violations, key=lambda v: v["ratio"]) if violations else None,
                "violations": violations,
                "min_slip_over_cr": _ratio(min(slips) if slips else None, cr),
                "min_s_slip": min(slips) if slips else None,
                "min_s_loss": min(losses) if losses else None,
                "mean_s_loss": float(np.mean(losses)) if losses else None,
                "mean_s_slip": float(np.mean(slips)) if slips else None,
                "min_loss_over_pgr": _ratio(min(losses) if losses else None, pgr),
                "min_loss_over_pcr": _ratio(min(losses) if losses else None, r0["pcr"]),
                "pgr_below_every_loss": None if pgr is None else bool(pgr <= min(losses_c)),
                "min_s_loss_capped": min(losses_c),
                "mean_s_loss_capped": float(np.mean(losses_c)),
                "min_s_slip_capped": min(slips_c),
                "mean_s_slip_capped": float(np.mean(slips_c)),
                "fd_rel_error_median": float(np.median(fd)) if fd else None,
                "fd_rel_error_max": float(np.max(fd)) if fd else None,
                **{f"{k}_median": (float(np.median(v)) if v else None) for k, v in online.items()},
            }
        )
    metrics = ("cr", "pcr", "pgr", "epsilon_l1", "sigma_min_g", "isotropy_g")
    targets = ("min_s_loss_capped", "mean_s_loss_capped", "min_s_slip_capped", "mean_s_slip_capped")
    corr: dict[str, dict[str, Any]] = {}
    for m in metrics:
        corr[m] = {}
        for t in targets:
            pairs = [(g[m], g[t]) for g in per_grasp if g[m] is not None and g[t] is not None]
            if len(pairs) < 3 or len({p[0] for p in pairs}) < 2 or len({p[1] for p in pairs}) < 2:
                corr[m][t] = {"rho": None, "p": None, "grasps": len(pairs)}
                continue
            res = spearmanr([p[0] for p in pairs], [p[1] for p in pairs])
            corr[m][t] = {"rho": float(res.statistic), "p": float(res.pvalue), "grasps": len(pairs)}
    total_dirs = sum(g["directions"] for g in per_grasp)
    n_viol = sum(g["prop1_violations"] for g in per_grasp)
    fd_all = [
        r["fd_rel_error"] for r in rows if r["fd_rel_error"] is not None and r["fd_rel_error"] == r["fd_rel_error"]
    ]
    return {
        "ramps": len(rows),
        "grasps": len(per_grasp),
        "contact_models": sorted({str(r.get("contact_model") or "default") for r in rows}),
        "grip_policies": sorted({str(r.get("grip_policy") or "fixed") for r in rows}),
        "constants": {
            "cone_rtol": CONE_RTOL,
            "slide_speed_m_s": SLIDE_SPEED,
            "loss_distance_m": LOSS_DISTANCE,
            "loss_angle_deg": math.degrees(LOSS_ANGLE),
            "analysis_period_s": rows[0]["analysis_period"],
            "rate_per_s": rows[0]["rate"],
            "prop1_atol": PROP1_ATOL,
            "cap": rows[0]["cap"],
            "settle_s": SETTLE_TIME,
            "fd_magnitude": FD_MAGNITUDE,
            "fd_rise_s": FD_RISE,
            "fd_hold_s": FD_HOLD,
        },
        "proposition_1": {
            "claim": "every disturbance with |dw| < CR keeps every contact inside its friction cone",
            "violations": n_viol,
            "directions": total_dirs,
            "holds": n_viol == 0,
        },
        "pgr_safe": {
            "claim": "PGR is a safe (conservative) estimate of the disturbance that loses the grasp",
            "grasps_with_pgr_below_every_loss": sum(1 for g in per_grasp if g["pgr_below_every_loss"]),
            "grasps": len(per_grasp),
        },
        "force_distribution": {
            "median_rel_error": float(np.median(fd_all)) if fd_all else None,
            "max_rel_error": float(np.max(fd_all)) if fd_all else None,
            "undefined": len(rows) - len(fd_all),
        },
        "per_grasp": per_grasp,
        "spearman": corr,
        "quasi_static": quasi_static_report(rows, half) if half else None,
    }


def worst_row(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The direction that strains the paper's claims most.

    The largest violation of Proposition 1 (``s_slip < CR − PROP1_ATOL``, smallest
    ``s_slip / CR``); without one, the smallest ``s_loss / PGR``; without any loss, the
    smallest ``s_slip / CR``.
    """

    def key(r: dict, a: str, b: str) -> float:
        x = _ratio(r[a], r[b])
        return math.inf if x is None else x

    violations = [
        r for r in rows if r["s_slip"] is not None and r["cr"] is not None and r["s_slip"] < r["cr"] - PROP1_ATOL
    ]
    if violations:
        return min(violations, key=lambda r: key(r, "s_slip", "cr"))
    loss = min(rows, key=lambda r: key(r, "s_loss", "pgr"))
    return loss if key(loss, "s_loss", "pgr") < math.inf else min(rows, key=lambda r: key(r, "s_slip", "cr"))


# ---------------------------------------------------------------------- figures and the study
def write_figures(rows: Sequence[dict[str, Any]], summary: dict[str, Any], out: str | Path) -> list[Path]:
    """``predicted_vs_actual.png`` and ``rank_correlation.png`` in ``out``; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    names = list(dict.fromkeys(r["grasp"] for r in rows))
    colours = {g: plt.get_cmap("viridis")(i / max(1, len(names) - 1)) for i, g in enumerate(names)}
    panels = (
        ("cr", "s_slip", "CR at s = 0", "s_slip (first pad at its cone)"),
        ("pcr", "s_slip", "PCR at s = 0", "s_slip"),
        ("pgr", "s_loss", "PGR at s = 0", "s_loss (block moved 2 mm / turned 2°)"),
        ("s_cr0", "s_slip", "s where online CR reached 0", "s_slip"),
        ("s_pcr0", "s_slip", "s where online PCR reached 0", "s_slip"),
        ("s_pgr0", "s_loss", "s where online PGR reached 0", "s_loss"),
    )
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    fig, axes = plt.subplots(2, 3, figsize=(15, 9.5))
    for ax, (x, y, xlabel, ylabel) in zip(axes.flat, panels, strict=True):
        lo, hi = math.inf, 0.0
        hidden = sum(1 for r in rows if r[x] is None or not r[x] > 0)
        for g in names:
            rs = [r for r in rows if r["grasp"] == g and r[x] is not None and r[x] > 0]
            seen = [(r[x], r[y]) for r in rs if r[y] is not None and r[y] > 0]
            cens = [(r[x], r["s_end"]) for r in rs if r[y] is None]
            if seen:
                ax.scatter(*zip(*seen, strict=True), s=14, color=colours[g], alpha=0.8, label=g)
            if cens:
                ax.scatter(*zip(*cens, strict=True), s=22, marker="^", facecolors="none", edgecolors=colours[g])
            for a, b in seen + cens:
                lo, hi = min(lo, a, b), max(hi, a, b)
        if hi > 0:
            ax.plot([lo / 1.5, hi * 1.5], [lo / 1.5, hi * 1.5], "k--", lw=1, label="y = x")
            ax.set_xscale("log")
            ax.set_yscale("log")
            for axis in (ax.xaxis, ax.yaxis):
                axis.set_major_locator(LogLocator(base=10, subs=(1.0,) if hi / lo > 300 else (1.0, 2.0, 5.0)))
                axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
                axis.set_minor_formatter(NullFormatter())
        if hidden:
            ax.text(0.02, 0.98, f"{hidden} directions with x <= 0 or undefined not shown", transform=ax.transAxes,
                    va="top", fontsize=8)  # fmt: skip
        ax.set_xlabel(xlabel + " [scaled units]")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.25)
    handles = [plt.Line2D([], [], marker="o", ls="", color=colours[g], label=g) for g in names]
    handles.append(plt.Line2D([], [], ls="--", color="k", label="y = x"))
    fig.legend(handles=handles, loc="lower center", ncol=min(6, len(handles)), fontsize=8)
    fig.suptitle(
        f"[contact model: {', '.join(summary.get('contact_models') or ['default'])}; "
        f"grip: {', '.join(summary.get('grip_policies') or ['fixed'])}]\n"
        "Predicted (x) vs simulated (y), one point per direction; above y = x the measure is conservative. "
        "Hollow triangles: censored (event not seen by the ramp's end, plotted at s_end).",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.06, 1, 0.95))
    p1 = out / "predicted_vs_actual.png"
    fig.savefig(p1, dpi=110)
    plt.close(fig)

    corr = summary["spearman"]
    targets = ("min_s_loss_capped", "mean_s_loss_capped", "min_s_slip_capped", "mean_s_slip_capped")
    cells = [
        [("—" if corr[m][t]["rho"] is None else f"{corr[m][t]['rho']:+.2f} (p={corr[m][t]['p']:.2g})") for t in targets]
        for m in corr
    ]
    fig, (ax_t, ax_s) = plt.subplots(1, 2, figsize=(15, 4.8), gridspec_kw={"width_ratios": [1.5, 1]})
    ax_t.axis("off")
    labels = [t.replace("_capped", "") for t in targets]
    table = ax_t.table(cellText=cells, rowLabels=list(corr), colLabels=labels, loc="center", cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(10)
    table.scale(1, 1.6)
    models = ", ".join(summary.get("contact_models") or ["default"])
    policies = ", ".join(summary.get("grip_policies") or ["fixed"])
    ax_t.set_title(
        f"[{models}; grip: {policies}] Spearman rank correlation across {summary['grasps']} grasps "
        "(censored ramps ranked at the cap)"
    )
    pg = summary["per_grasp"]
    for key, marker, label in (("pgr", "o", "PGR"), ("cr", "s", "CR"), ("epsilon_l1", "^", "ε (L1) × 10")):
        pts = [(g[key] * (10 if key == "epsilon_l1" else 1), g["min_s_loss_capped"]) for g in pg
               if g[key] is not None]  # fmt: skip
        if pts:
            ax_s.scatter(*zip(*pts, strict=True), marker=marker, label=label)
    ax_s.set_xlabel("metric of the grasp at s = 0")
    ax_s.set_ylabel("min over u of s_loss (censored: at the cap)")
    ax_s.set_title("one point per grasp")
    ax_s.grid(True, alpha=0.25)
    ax_s.legend(fontsize=8)
    fig.tight_layout()
    p2 = out / "rank_correlation.png"
    fig.savefig(p2, dpi=110)
    plt.close(fig)
    return [p1, p2]


def record_ramp(task: Task, path: str | Path) -> dict[str, Any]:
    """Run one ramp again in this process with a Rerun recording of it (``path``)."""
    from .outputs import Recorder

    def factory(sim: Any) -> Any:
        return Recorder(
            path,
            pad_names=sim.pad_names,
            geometry=sim.geometry(),
            recording_name=f"validate {task.variant.name} u{task.direction_index} grip {task.grip_policy}",
            properties={
                "grasp": task.variant.name,
                "direction": str(list(task.direction)),
                "rate": task.rate,
                "grip policy": task.grip_policy,
            },
            gravity=np.array(sim.model.opt.gravity, dtype=float),
        )

    return run_task(task, recorder_factory=factory)


def run_study(
    config: StudyConfig,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    record: bool = True,
) -> dict[str, Any]:
    """Run the study and write ``results.csv``, ``quasi_static.csv``, ``summary.json``, the PNGs
    and ``worst.rrd`` in ``out``; returns the summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    tasks = config.tasks()
    qs = config.quasi_static_tasks()
    rows = execute(tasks + qs, workers=workers, scheduler=scheduler, progress=progress)
    base, half = rows[: len(tasks)], rows[len(tasks) :]
    write_table(base, out / "results.csv")
    if half:
        write_table(half, out / "quasi_static.csv")
    summary = summarise(base, half)
    summary["compute_time_s"] = float(sum(r["wall_time"] for r in rows))
    summary["wall_time_s"] = time.perf_counter() - t0
    summary["directions_seed"] = config.seed
    worst = worst_row(base)
    summary["worst"] = {k: worst[k] for k in ("grasp", "direction", "cr", "pgr", "s_slip", "s_loss")}
    if record:
        task = next(t for t in tasks if t.variant.name == worst["grasp"] and t.direction_index == worst["direction"])
        record_ramp(task, out / "worst.rrd")
        summary["worst"]["recording"] = "worst.rrd"
    write_figures(base, summary, out)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary


def resummarise(out: str | Path, *, record: bool = False) -> dict[str, Any]:
    """Recompute ``summary.json`` and the figures of a finished study from its tables.

    No simulation, except with ``record``: the worst ramp is run again for ``worst.rrd``.
    """
    out = Path(out)
    base = read_table(out / "results.csv")
    half = read_table(out / "quasi_static.csv") if (out / "quasi_static.csv").is_file() else []
    old = json.loads((out / "summary.json").read_text()) if (out / "summary.json").is_file() else {}
    summary = summarise(base, half)
    for key in ("compute_time_s", "wall_time_s", "directions_seed"):
        if key in old:
            summary[key] = old[key]
    worst = worst_row(base)
    summary["worst"] = {k: worst[k] for k in ("grasp", "direction", "cr", "pgr", "s_slip", "s_loss")}
    if record:
        model = worst.get("contact_model")
        variant = GraspVariant(worst["squeeze_deg"], worst["friction"], None if model in (None, "default") else model)
        u = tuple(float(worst[f"u{i}"]) for i in range(6))
        task = Task(
            variant,
            worst["direction"],
            u,
            worst["rate"],
            worst["cap"],
            worst["analysis_period"],
            grip_policy=worst.get("grip_policy") or "fixed",
        )
        record_ramp(task, out / "worst.rrd")
        summary["worst"]["recording"] = "worst.rrd"
    write_figures(base, summary, out)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary


def format_report(summary: dict[str, Any]) -> str:
    """The findings in a few lines of text (the command's output)."""
    models = ", ".join(summary.get("contact_models") or ["default"])
    policies = ", ".join(summary.get("grip_policies") or ["fixed"])
    lines = [f"{summary['ramps']} ramps over {summary['grasps']} grasps, contact model: {models}, grip: {policies}"]
    p1 = summary["proposition_1"]
    lines.append(
        f"Proposition 1 (|dw| < CR keeps every pad in its cone): {p1['violations']} violations in "
        f"{p1['directions']} directions -> {'holds' if p1['holds'] else 'FAILS'}"
    )
    ps = summary["pgr_safe"]
    lines.append(f"PGR below every loss magnitude in {ps['grasps_with_pgr_below_every_loss']} of {ps['grasps']} grasps")
    fd = summary["force_distribution"]
    if fd["median_rel_error"] is not None:
        lines.append(
            f"Force distribution dt = -G_K^R dw: median relative error {fd['median_rel_error']:.3g}, "
            f"max {fd['max_rel_error']:.3g}"
        )
    qs = summary.get("quasi_static")
    if qs:
        lines.append(
            f"Quasi-static check ({len(qs['ramps'])} ramps at half the rate): largest change "
            f"{100 * qs['max_relative_change']:.1f} % -> "
            f"{'quasi-static' if qs['quasi_static'] else 'NOT quasi-static'} "
            f"(tolerance {100 * qs['tolerance']:.0f} %)"
        )
    lines.append("")
    hdr = (
        f"{'grasp':<26}{'CR':>8}{'PCR':>8}{'PGR':>8}{'eps':>8}{'viol':>6}{'min slip/CR':>12}{'min loss':>10}"
        f"{'loss/PGR':>10}{'cens':>6}"
    )
    lines.append(hdr)
    for g in summary["per_grasp"]:
        lines.append(
            f"{g['grasp']:<26}{_f(g['cr']):>8}{_f(g['pcr']):>8}{_f(g['pgr']):>8}{_f(g['epsilon_l1']):>8}"
            f"{g['prop1_violations']:>6}{_f(g['min_slip_over_cr']):>12}{_f(g['min_s_loss']):>10}"
            f"{_f(g['min_loss_over_pgr']):>10}{g['loss_censored']:>6}"
        )
    return "\n".join(lines)


def _f(x: float | None) -> str:
    return "—" if x is None else f"{x:.3g}"
