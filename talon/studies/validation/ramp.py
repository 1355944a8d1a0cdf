"""One ramp of the validation study on the run loop: the load rises, the events are detected.

For one settled grasp and one unit direction ``u`` of the scaled wrench space (the space whose
norm the measures' ``σ_max(G_K^R diag(wrench_scale))`` uses), the disturbance
``δw = s · diag(wrench_scale) · u`` at the block's centre of mass is ramped from ``s = 0``
(:func:`ramp_events`), and the magnitudes at which the simulator shows each event are recorded:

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

The ramp is a configuration of :class:`talon.loop.Loop`: :class:`RampLoad` sets the load before
each step, :class:`RampDetector` detects the events after it (and asks for the measures and the
grip controller every ``analysis_every`` steps); the state at ``s = 0`` is observed first
(:meth:`~talon.loop.Loop.observe_start`), so that an event already present there counts at 0.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ...loop import Controller, Hook, Loop, Step
from .design import CONE_RTOL, LOSS_ANGLE, LOSS_DISTANCE, RAMP_CAP, RAMP_RATE, SLIDE_SPEED

if TYPE_CHECKING:
    from robustness.snapshot import GraspSnapshot

    from ...outputs.sinks import Sink
    from ...simulator import Simulator

__all__ = ["PoseTracker", "RampDetector", "RampEvents", "RampLoad", "ramp_events"]


@dataclass
class RampEvents:
    """What one ramp found. Magnitudes are ``s`` [scaled units]; ``None`` means censored.

    Attributes:
        s_slip, slip_pad: First pad at its friction cone (MuJoCo's forces).
        s_slide, slide_pad: First pad sliding faster than :data:`~.design.SLIDE_SPEED`.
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
    """The block's displacement and rotation relative to the palm since construction.

    Args:
        pose: ``f() -> (position (3,) [m], quaternion wxyz (4,))`` of the block in the palm's
            frame (:meth:`talon.simulator.Simulator.object_pose_in_palm`).
    """

    def __init__(self, pose: Callable[[], tuple[np.ndarray, np.ndarray]]) -> None:
        self.pose = pose
        self.p0, self.q0 = pose()

    def displacement(self) -> tuple[float, float]:
        """Distance [m] and rotation angle [rad] from the pose at construction."""
        p, q = self.pose()
        dot = abs(float(np.dot(q, self.q0)))
        return float(np.linalg.norm(p - self.p0)), 2.0 * math.acos(min(1.0, dot))


class RampLoad(Hook):
    """Before physics step ``k``: the disturbance ``s · wrench_per_s`` with ``s = min(cap, rate (k + 1) dt)``.

    Attributes:
        s: The load of the last step set (0 before the first) [scaled units].
    """

    def __init__(self, sim: Simulator, wrench_per_s: np.ndarray, rate: float, cap: float) -> None:
        self.sim, self.wrench_per_s, self.rate, self.cap = sim, wrench_per_s, rate, cap
        self.dt = sim.dt
        self.s = 0.0

    def before_step(self, k: int) -> None:
        self.s = min(self.cap, self.rate * (k + 1) * self.dt)
        self.sim.set_disturbance(self.s * self.wrench_per_s)


class RampDetector(Hook):
    """The events of a ramp (see the module docstring), in ``events``.

    After each step it looks for the first detachment, slip and slide, and asks for the
    measures (until all three have reached zero) and the grip controller every
    ``analysis_every`` steps; once they are analysed it notes where each reached zero, then
    stops the loop when the block is lost. The pads touching when it is made are those whose
    loss counts as a detachment.
    """

    def __init__(self, sim: Simulator, load: RampLoad, *, analysis_every: int, analyse: bool, control: bool) -> None:
        self.sim, self.load, self.every = sim, load, analysis_every
        self.analyse, self.control = analyse, control
        self.tracker = PoseTracker(sim.object_pose_in_palm)
        self.touching = set(sim.sensed_contact_arrays().index.tolist())
        self.events = RampEvents()

    def after_step(self, step: Step) -> None:
        ev, c, s = self.events, step.contacts, self.load.s
        n = step.k + 1  # steps of the ramp so far (0: the state at s = 0)
        ev.steps = n
        idx = c.index
        if ev.s_detach is None:
            gone = self.touching.difference(idx.tolist())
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
                fast = np.flatnonzero(self.sim.sliding_speeds(c) > SLIDE_SPEED)
                if fast.size:
                    ev.s_slide, ev.slide_pad = s, int(idx[fast[0]])
        due = n % self.every == 0
        step.analyse = self.analyse and due and None in (ev.s_cr0, ev.s_pcr0, ev.s_pgr0)
        step.control = self.control and due

    def observe(self, step: Step) -> None:
        ev, s, sample = self.events, self.load.s, step.sample
        if sample is not None:
            for name, v in (("s_cr0", sample.cr), ("s_pcr0", sample.pcr), ("s_pgr0", sample.pgr)):
                if getattr(ev, name) is None and not v > 0.0:  # NaN (not immobilised) counts as zero
                    setattr(ev, name, s)
        dist, angle = self.tracker.displacement()
        if dist > LOSS_DISTANCE or angle > LOSS_ANGLE:
            ev.s_loss, ev.loss_kind = s, ("moved" if dist > LOSS_DISTANCE else "turned")
            step.stop = True


def ramp_events(
    sim: Simulator,
    wrench_per_s: np.ndarray,
    *,
    rate: float = RAMP_RATE,
    cap: float = RAMP_CAP,
    monitor: Any = None,
    snapshot: Callable[[], GraspSnapshot] | None = None,
    analysis_every: int = 1,
    controller: Controller | None = None,
    sinks: Sink | None = None,
) -> RampEvents:
    """Ramp ``s`` from 0 at ``rate`` per second and detect the events (see the module docstring).

    The applied wrench on the block at its centre of mass is ``s · wrench_per_s`` (world frame).

    Args:
        sim: The simulator, settled.
        wrench_per_s: Wrench per unit ``s``. Shape (6,) [N, N·m].
        rate: ``ds/dt`` [1/s]; cap: the largest ``s``.
        monitor: Evaluates CR, PCR and PGR every ``analysis_every`` steps until all three
            have reached zero (``None``: no measures).
        snapshot: ``f() -> GraspSnapshot`` the monitor analyses (default ``sim.snapshot``).
        controller: A grip controller updated every ``analysis_every`` steps (also once every
            measure has reached zero), whose set-point applies from the next step on.
        sinks: Record every step of the ramp (not the state at ``s = 0``).
    """
    wrench_per_s = np.asarray(wrench_per_s, dtype=float)
    load = RampLoad(sim, wrench_per_s, rate, cap)
    detector = RampDetector(
        sim, load, analysis_every=analysis_every, analyse=monitor is not None, control=controller is not None
    )
    loop = Loop(
        sim, (load, detector), monitor=monitor, controller=controller, sinks=sinks, position=sim.block_com,
        snapshot=snapshot,
    )  # fmt: skip
    if not loop.observe_start().stop:
        loop.run(int(math.ceil(cap / (rate * sim.dt))))
    detector.events.s_end = load.s
    return detector.events
