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
    "BISECTION_TOL",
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
    "NO_REST_TIME",
    "PROP1_ATOL",
    "QUASI_STATIC_REFINEMENT",
    "QUASI_STATIC_RTOL",
    "REST_ANGULAR_SPEED",
    "REST_FORCE_RATE",
    "REST_PAD_SPEED",
    "REST_SPEED",
    "REST_WINDOW",
    "RISE_TIME",
    "RAMP_CAP",
    "RAMP_RATE",
    "SETTLE_MAX",
    "SETTLE_MIN",
    "STEP_FLOOR",
    "STEP_RATIO",
    "SLIDE_SPEED",
    "StudyConfig",
    "Task",
    "ADVERSARIAL",
    "adversarial_index",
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
"""``s_moved``: the block has moved this far relative to the palm [m] (a secondary event, not a loss) ..."""
LOSS_ANGLE = math.radians(2.0)
"""... or turned this much relative to the palm [rad]."""
RAMP_RATE = 10.0
"""Largest rate of the load between two levels of the protocol [scaled units/s]: a step of
``Δs`` rises over at least ``(π/2) Δs / RAMP_RATE`` (a half cosine, see :data:`RISE_TIME`)."""
RAMP_CAP = 30.0
"""Largest ``s`` of the protocol [scaled units: N, or L N·m]; beyond it every unseen event is censored."""
ANALYSIS_PERIOD = 0.01
"""Time between two updates of a grip controller (policies other than ``fixed``) [s]; the
measures are evaluated at every rest state of the protocol."""
STEP_RATIO = 0.1
"""The protocol raises ``s`` by ``max(STEP_FLOOR, STEP_RATIO s)`` per level [-]."""
STEP_FLOOR = 0.02
"""... and by at least this [scaled units]."""
RISE_TIME = 0.02
"""Shortest time over which the load moves from one level to the next (a half cosine) [s]:
longer than the block's period on the pad springs (18 ms)."""
BISECTION_TOL = 0.002
"""Each event is located by bisection between two rest states to a bracket this wide; the
reported ``s`` is its midpoint (within half of it) [scaled units]."""
NO_REST_TIME = 2.0
"""After the load stopped moving, the object must come to rest within this time, else it has no
static equilibrium in the hand at that load: ``s_loss`` [s]. Well above the slowest settling of a
study grasp with no load (1.0 s for 1°/μ 0.78, 1.2 s with the quasi-static check's halved rest
tolerances; the ``settle_time`` column), so that a grasp that settles as slowly under load as it
did at ``s = 0`` is not called lost: at 0.5 s it was, with no slip, detachment or motion."""
REST_SPEED = 2e-5
"""At rest: the object's centre moves slower than this relative to the palm [m/s] ..."""
REST_ANGULAR_SPEED = 1e-3
"""... it turns slower than this relative to the palm [rad/s] ..."""
REST_PAD_SPEED = 2e-5
"""... every pad moves slower than this [m/s] ..."""
REST_FORCE_RATE = 0.05
"""... every touching pad's force changes slower than this [N/s] ..."""
REST_WINDOW = 0.02
"""... each rate measured as the change over this window divided by it [s]."""
SETTLE_MIN = 0.05
"""The grasp is held undisturbed at least this long before the protocol starts [s] ..."""
SETTLE_MAX = 3.0
"""... until it is at rest (the same criterion), or at most this long (then ``settled`` is false) [s]."""
QUASI_STATIC_REFINEMENT = 0.5
"""The quasi-static check re-runs a subset with the step and the rest tolerances times this [-]."""
PROP1_ATOL = 1e-6
"""A direction violates Proposition 1 when ``s_slip < CR − PROP1_ATOL`` [scaled units]: below it
the shortfall is numerical (a pad on its cone at s = 0, where CR is 0 to rounding)."""
QUASI_STATIC_RTOL = 0.02
"""The protocol counts as quasi-static when refining it (:data:`QUASI_STATIC_REFINEMENT`) changes
every event by less than ``max(QUASI_STATIC_RTOL s, 2 BISECTION_TOL)`` [-]."""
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


ADVERSARIAL = ("min_s_lin", "+sv1", "-sv1")
"""The adversarial directions of every grasp, computed from its settled snapshot: the minimiser of
the linear model's ``s_lin`` over the sphere (:func:`robustness.linear.worst_direction`) and ``±``
the leading right singular vector of ``G_K^R diag(wrench_scale)``
(:func:`robustness.linear.singular_directions`). Their direction indices are ``-1, -2, -3``."""


def adversarial_index(kind: str) -> int:
    """The direction index of an adversarial kind (``-1`` for the first of :data:`ADVERSARIAL`)."""
    return -1 - ADVERSARIAL.index(kind)


# ---------------------------------------------------------------------- tasks and the study
@dataclass(frozen=True)
class Task:
    """One run of the protocol: a grasp variant, a direction, the protocol's rate, cap and
    refinement, the grip policy (all it needs to run anywhere, picklable).

    ``direction_kind`` is ``"random"`` (``direction`` given) or one of :data:`ADVERSARIAL`
    (``direction`` computed from the settled grasp when ``None``). ``refinement`` multiplies the
    protocol's step and rest tolerances (1: the study's; :data:`QUASI_STATIC_REFINEMENT`: the
    quasi-static check's). ``grip_policy`` is one of :data:`talon.grip.GRIP_POLICIES`: ``fixed``
    holds the variant's set-point; ``optimal`` and ``optimal:pgr`` run
    :class:`talon.grip.GripController` from the settled set-point during the force-distribution
    check and the protocol (see :func:`talon.studies.validation.task.run_task`)."""

    variant: GraspVariant
    direction_index: int
    direction: tuple[float, ...] | None
    rate: float = RAMP_RATE
    cap: float = RAMP_CAP
    analysis_period: float = ANALYSIS_PERIOD
    force_check: bool = True
    sim_factory: Callable[..., Simulator] | None = None
    grip_policy: str = "fixed"
    direction_kind: str = "random"
    refinement: float = 1.0

    @classmethod
    def of_row(cls, row: Mapping[str, Any]) -> Task:
        """The run of one row of the results table (its grasp, direction, rate, cap, analysis
        period, refinement and grip policy), on the default simulator; a contact model
        ``"default"`` or missing is the simulator's default."""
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
            direction_kind=row.get("direction_kind") or "random",
            refinement=row.get("refinement") or 1.0,
        )


@dataclass(frozen=True)
class StudyConfig:
    """What a study runs.

    Attributes:
        variants: The grasps.
        n_directions: Random directions per grasp (seeded, :func:`directions`).
        seed: Seed of the directions.
        rate, cap, analysis_period: Of every run (see :class:`Task`).
        quasi_static: Random directions re-run refined, beside every grasp's worst ones
            (:meth:`quasi_static_tasks`).
        sim_factory: Simulator factory (default ``TalonSim``), see
            :func:`talon.studies.validation.task.make_sim`.
        grip_policy: The grip controller of every run (see :class:`Task`).
        adversarial: Add the :data:`ADVERSARIAL` directions to every grasp's random ones (what
            ``talon validate`` and :meth:`quick` do; off by default, so that a study of the API
            runs the directions it names and no others).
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
    adversarial: bool = False

    @classmethod
    def quick(cls, **changes: Any) -> StudyConfig:
        """Three grasps (light / paper / firm, with rising friction), two random directions each
        (and the adversarial ones); the quasi-static check on every grasp's worst directions."""
        variants = (GraspVariant(1.0, 0.5), GraspVariant(2.5, 0.78), GraspVariant(5.0, 1.0))
        return cls(**{"variants": variants, "n_directions": 2, "quasi_static": 0, "adversarial": True, **changes})

    def on_contact_model(self, name: str | None) -> StudyConfig:
        """The same study with every grasp on contact model ``name`` (``None``: the simulator's default)."""
        return replace(self, variants=tuple(replace(v, contact_model=name) for v in self.variants))

    def _task(self, v: GraspVariant, index: int, u: tuple[float, ...] | None, kind: str = "random") -> Task:
        return Task(v, index, u, self.rate, self.cap, self.analysis_period, True, self.sim_factory,
                    self.grip_policy, kind)  # fmt: skip

    def tasks(self) -> list[Task]:
        """Every (grasp, direction) run, grasp-major: the random directions, then the adversarial ones."""
        dirs = directions(self.n_directions, self.seed)
        kinds = ADVERSARIAL if self.adversarial else ()
        out = []
        for v in self.variants:
            out += [self._task(v, k, tuple(float(x) for x in dirs[k])) for k in range(self.n_directions)]
            out += [self._task(v, adversarial_index(kind), None, kind) for kind in kinds]
        return out

    def quasi_static_tasks(self, rows: Sequence[Mapping[str, Any]]) -> list[Task]:
        """The subset re-run with the step and the rest tolerances refined
        (:data:`QUASI_STATIC_REFINEMENT`), from the rows of :meth:`tasks`: on every grasp, its
        worst directions (the minimiser of ``s_lin``; the smallest ``min(s_slip, s_detach) / CR``;
        the smallest ``s_loss``), and :attr:`quasi_static` random directions spread over the grasps."""
        by_grasp: dict[str, list[Mapping[str, Any]]] = {}
        for r in rows:
            by_grasp.setdefault(r["grasp"], []).append(r)
        picks: list[Mapping[str, Any]] = []
        for rs in by_grasp.values():
            picks += [r for r in rs if r.get("direction_kind") == "min_s_lin"]
            for key in (_first_violation_over_cr, _loss):
                scored = [(key(r), i) for i, r in enumerate(rs) if key(r) is not None]
                if scored:
                    picks.append(rs[min(scored)[1]])
        names = list(by_grasp)
        for j in range(self.quasi_static):
            rs = by_grasp[names[j % len(names)]]
            randoms = [r for r in rs if (r.get("direction_kind") or "random") == "random"]
            if randoms:
                picks.append(randoms[(j * 7 + j // len(names)) % len(randoms)])
        unique = list({(r["grasp"], r["direction"]): r for r in picks}.values())
        tasks = {(t.variant.name, t.direction_index): t for t in self.tasks()}
        return [
            replace(tasks[(r["grasp"], r["direction"])], direction=tuple(float(r[f"u{i}"]) for i in range(6)),
                    force_check=False, refinement=QUASI_STATIC_REFINEMENT)
            for r in unique
        ]  # fmt: skip


def _first_violation_over_cr(r: Mapping[str, Any]) -> float | None:
    """``min(s_slip, s_detach) / CR`` of a row (``None`` when undefined or censored)."""
    s = [r[k] for k in ("s_slip", "s_detach") if r.get(k) is not None]
    return None if not s or r.get("cr") is None or not r["cr"] > 0 else min(s) / r["cr"]


def _loss(r: Mapping[str, Any]) -> float | None:
    return r.get("s_loss")
