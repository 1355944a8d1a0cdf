"""The design of the validation study: its grasps, its directions, its named constants and its tasks.

A study (:class:`StudyConfig`) is a set of grasp variants (:class:`GraspVariant`: a grip
set-point and a friction coefficient) and ``n`` seeded unit directions (:func:`directions`) of
the scaled wrench space; each (grasp, direction) pair is one :class:`Task`, a ramp run by
:func:`talon.studies.validation.task.run_task`. The constants below are the study's thresholds
and timings (the event definitions are in :mod:`talon.studies.validation`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ...simulator import Simulator

__all__ = [
    "ANALYSIS_PERIOD",
    "CONE_RTOL",
    "CONTACT_DEGREES",
    "FD_HOLD",
    "FD_MAGNITUDE",
    "FD_RISE",
    "FRICTIONS",
    "GRIP_SQUEEZES",
    "GraspVariant",
    "LOSS_ANGLE",
    "LOSS_DISTANCE",
    "PROP1_ATOL",
    "QUASI_STATIC_RTOL",
    "RAMP_CAP",
    "RAMP_RATE",
    "SETTLE_TIME",
    "SLIDE_SPEED",
    "StudyConfig",
    "Task",
    "directions",
    "grasp_variants",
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


# ---------------------------------------------------------------------- grasps and directions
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


# ---------------------------------------------------------------------- tasks and the study
@dataclass(frozen=True)
class Task:
    """One ramp: a grasp variant, a direction, a rate, the grip policy (all it needs to run anywhere,
    picklable). ``grip_policy`` is one of :data:`talon.grip.GRIP_POLICIES`: ``fixed`` holds the
    variant's set-point; ``optimal`` and ``optimal:pgr`` run :class:`talon.grip.GripController`
    from the settled set-point during the force-distribution check and the ramp (see
    :func:`talon.studies.validation.task.run_task`)."""

    variant: GraspVariant
    direction_index: int
    direction: tuple[float, ...]
    rate: float = RAMP_RATE
    cap: float = RAMP_CAP
    analysis_period: float = ANALYSIS_PERIOD
    force_check: bool = True
    sim_factory: Callable[..., Simulator] | None = None
    grip_policy: str = "fixed"

    @classmethod
    def of_row(cls, row: Mapping[str, Any]) -> Task:
        """The ramp of one row of the results table (its grasp, direction, rate, cap, analysis
        period and grip policy), on the default simulator; a contact model ``"default"`` or
        missing is the simulator's default."""
        model = row.get("contact_model")
        variant = GraspVariant(row["squeeze_deg"], row["friction"], None if model in (None, "default") else model)
        u = tuple(float(row[f"u{i}"]) for i in range(6))
        return cls(
            variant,
            row["direction"],
            u,
            row["rate"],
            row["cap"],
            row["analysis_period"],
            grip_policy=row.get("grip_policy") or "fixed",
        )


@dataclass(frozen=True)
class StudyConfig:
    """What a study runs.

    Attributes:
        variants: The grasps.
        n_directions: Directions per grasp (seeded, :func:`directions`).
        seed: Seed of the directions.
        rate, cap, analysis_period: Of every ramp (see :class:`Task`).
        quasi_static: Number of (grasp, direction) ramps re-run at half the rate.
        sim_factory: Simulator factory (default ``TalonSim``), see
            :func:`talon.studies.validation.task.make_sim`.
        grip_policy: The grip controller of every ramp (see :class:`Task`).
    """

    variants: tuple[GraspVariant, ...] = field(default_factory=lambda: tuple(grasp_variants()))
    n_directions: int = 64
    seed: int = 0
    rate: float = RAMP_RATE
    cap: float = RAMP_CAP
    analysis_period: float = ANALYSIS_PERIOD
    quasi_static: int = 6
    sim_factory: Callable[..., Simulator] | None = None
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
