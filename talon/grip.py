"""The robustness-optimal grip: a controller that makes the internal force track PCR's (or PGR's) y*.

PCR's maximiser ``y*`` is the internal-force setting an "optimizing force policy" should
command (Prattichizzo, Salisbury & Bicchi). :class:`GripController` closes that loop on the
talon's one motor: at every analysed step it reads the *sensed* grasp (the
:class:`robustness.GraspSnapshot` the runner builds from the sensed contacts, never the
simulator's ground truth), the measures' ``y*``, and the internal force the hand applies now,
``y_now``, and moves the grip set-point so that ``y_now`` tracks ``y*``.

The set-point law
-----------------
Notation of the measures (README, :mod:`robustness.maps`): ``t`` (3n) the contact-frame forces of
the hand on the object, ``G`` (6 x 3n) the grasp matrix, ``J`` (3n x q) the contact-frame hand
Jacobian, ``K_s`` (3n x 3n) the contact stiffness, ``R_q`` (q x q) the servo stiffness, ``q`` the
joint angles, ``q_r`` the servo set-point, ``u`` the object's displacement (6). Near an equilibrium
a small change of the set-point ``dq_r`` with the external wrench held (``dw = 0``) changes:

1. the contact forces through the contact springs: ``dt = K_s (J dq - G^T du)``;
2. the joint torques, which balance the contact reactions: ``J^T dt = R_q (dq_r - dq)``
   (the servo's torque is ``R_q (q_r - q)``);
3. nothing of the object's balance: ``G dt = 0``.

From 1 and 2, with ``N = J^T K_s J + R_q``::

    dq = N^-1 (R_q dq_r + J^T K_s G^T du)
    dt = K_s J N^-1 R_q dq_r - (K_s - K_s J N^-1 J^T K_s) G^T du = K_s J N^-1 R_q dq_r - K G^T du

with ``K`` the composite stiffness of eq. 5. Then 3 gives ``G K G^T du = G K_s J N^-1 R_q dq_r``,
so ``du = (G K G^T)^-1 G K_s J N^-1 R_q dq_r`` and::

    dt = (I - G_K^R G) K_s J N^-1 R_q dq_r = (I - G_K^R G) K J dq_r =: A dq_r,

using ``K J = K_s J - K_s J N^-1 J^T K_s J = K_s J N^-1 (N - J^T K_s J) = K_s J N^-1 R_q``.
``A`` (3n x q) spans ``F_a`` (eq. 8): the set-point moves the forces only inside the
controllable internal forces, and in the engine's coordinates ``t = t0 + E y`` (``E``
orthonormal, ``t0 = -G_K^R w``) the change is ``dy = E^T A dq_r =: B dq_r`` (m x q). With rigid
joints (``R_q -> inf``) ``K = K_s`` and ``A = (I - G_K^R G) K_s J``. ``K_s`` and ``R_q`` are the
snapshot's, so the law follows whatever contact model the simulator reports.

The controller
--------------
``y_now = E^T (t_sensed - t0)`` (the least-squares coordinates of the sensed forces' internal
part) and ``y*`` are in the same basis (the engine's, of the all-stick state for ``optimal``, of
PGR's arg-max state for ``optimal:pgr``). Each update commands::

    dq_r = gain * B^+ (y* - y_now)

an integral action on the internal-force error (the set-point accumulates the corrections), then
limits it, in this order of priority: at most ``max_rate`` [rad/s] times the time since the last
update, and within the actuator's range; never so far closed that the linear prediction
``t + A dq_r`` puts a pad's force above ``f_max - force_margin``, approaching that limit by at most
the fraction ``gain`` of the predicted gap per update (a pad already above it, pushed there by a
disturbance or by MuJoCo's friction creep, makes the controller open the hand by the step the
prediction says brings it back, at most the rate: the controller never closes the hand while a
pad is beyond its limit, so it is never what pushes a pad past ``f_max``); and never so far open
that a touching pad's predicted normal force falls below ``contact_force_min`` (never opening the
hand past contact; a pad already below it forbids opening unless a pad is beyond ``f_max``, and
never makes the hand close).
When there is no contact, the grasp is not immobilised or ``y*`` is undefined the controller
holds its last set-point and reports it (:attr:`GripStep.status` ``"hold"`` and an event).

Several motors
--------------
The controller commands one scalar, the hand's grip synergy ``s`` (every motor's set-point moves
together, ``dq_r = c ds`` with ``c`` (q,) the synergy's joint-coordinate change per unit ``s``:
:attr:`talon.synergy.MotorSynergy.direction`), so the law above is applied to ``b = B c`` (m,)
and the limits to ``a = A c`` (3n,): the talon's one motor is ``c = (1)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "GRIP_POLICIES",
    "GripConfig",
    "GripController",
    "GripStep",
    "SetpointMap",
    "internal_force",
    "setpoint_map",
]

GRIP_POLICIES = ("fixed", "optimal", "optimal:pgr")
"""``fixed``: the scenario's own set-point profile; ``optimal``: track PCR's y*;
``optimal:pgr``: track the y* of PGR's arg-max contact state."""

DEFAULT_GAIN = 0.05
"""Fraction of the predicted internal-force error corrected per update [-]: a time constant of
20 updates (20 ms when every 1 ms step is analysed). The plant is far faster: the internal force
follows a set-point step within one 1 ms step (99.7 % of the law's prediction), so the loop has
no overshoot (see README, "Robustness-optimal grip")."""

DEFAULT_MAX_RATE = 0.2
"""Fastest set-point change the controller commands [rad/s]. Squeezing faster makes the inner pads
slip for a moment (their force change per radian leans outside the friction cone, and MuJoCo's
creep has no time to relax it): in ``hold`` at 1 rad/s CR was zero on 63 steps, at 0.2 rad/s on
none."""

DEFAULT_FORCE_MARGIN = 1.0
"""The controller keeps each pad's predicted force this far below its ``f_max`` [N]: MuJoCo's
creeping contacts slip in small jumps at a steady set-point, and the largest jump of a pad's force
seen in ``paper-disturbances`` was 0.85 N."""

DEFAULT_CONTACT_FORCE_MIN = 0.5
"""The controller never opens the hand so far that a touching pad's predicted normal force falls
below this [N]."""

GAIN_MIN = 1e-9
"""A set-point gain ``|B|`` below this [N/rad] means the motor cannot move the internal force."""


@dataclass(frozen=True)
class GripConfig:
    """Tuning of :class:`GripController` (SI units).

    Attributes:
        gain: Fraction of the internal-force error corrected per update, in (0, 1] [-].
        max_rate: Largest set-point speed [rad/s] (> 0).
        force_margin: Predicted pad force kept below ``f_max`` by this much [N] (>= 0).
        contact_force_min: Smallest predicted normal force of a touching pad [N] (>= 0).
    """

    gain: float = DEFAULT_GAIN
    max_rate: float = DEFAULT_MAX_RATE
    force_margin: float = DEFAULT_FORCE_MARGIN
    contact_force_min: float = DEFAULT_CONTACT_FORCE_MIN

    def __post_init__(self) -> None:
        if not (math.isfinite(self.gain) and 0.0 < self.gain <= 1.0):
            raise ValueError(f"GripConfig.gain: got {self.gain!r}; must be in (0, 1]")
        if not (math.isfinite(self.max_rate) and self.max_rate > 0.0):
            raise ValueError(f"GripConfig.max_rate: got {self.max_rate!r}; must be > 0 rad/s")
        for name in ("force_margin", "contact_force_min"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"GripConfig.{name}: got {v!r}; must be >= 0 N")


@dataclass(frozen=True, eq=False)
class SetpointMap:
    """The linear maps of one grasp state that the law uses.

    Attributes:
        A: Contact-frame force change per unit set-point change, ``(I - G_K^R G) K J``.
            Shape (3n, q) [N/rad].
        E: The engine's orthonormal basis of ``F_a``. Shape (3n, m).
        t0: ``-G_K^R w`` in contact frames. Shape (3n,) [N].
        t: The sensed contact-frame forces. Shape (3n,) [N].
        frames: Contact frames (columns x, y, z = normal, world). Shape (n, 3, 3).
        B: ``E^T A``, internal-force change per unit set-point change. Shape (m, q) [N/rad].
    """

    A: np.ndarray
    E: np.ndarray
    t0: np.ndarray
    t: np.ndarray
    frames: np.ndarray
    B: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "B", self.E.T @ self.A)

    @property
    def m(self) -> int:
        """``dim F_a``."""
        return self.E.shape[1]


def setpoint_map(snapshot: Any, states: Any = None) -> SetpointMap | None:
    """The set-point law's maps of ``snapshot``, with the basis of contact state ``states``.

    ``A`` is the plant's: every sensed contact touches and is taken as sticking (the sensors
    cannot tell a slipping contact), formed from the snapshot's ``K_s``, ``J`` and ``R_q``. ``E``
    and ``t0`` are the engine's own for ``states`` (default all stick, PCR's; PGR's arg-max
    state for ``optimal:pgr``), so that ``y`` coordinates are those of the measures' ``y_star``.
    ``None`` when either state does not immobilise the object (eq. 12).

    Args:
        snapshot: A :class:`robustness.GraspSnapshot` or :class:`robustness.GraspModel`.
        states: Contact states ("stick"/"slip"/"detach" or codes), one per contact.
    """
    from robustness import GraspModel
    from robustness.kernels import SINGULAR
    from robustness.maps import state_codes

    model = snapshot if isinstance(snapshot, GraspModel) else GraspModel(snapshot)
    if model.n == 0:
        return None
    codes = state_codes(states, model.n)
    if model.compiled:
        stick = model.stick_solution
        if stick[0] == SINGULAR:
            return None
        status, _, m, _, _, t0, E = model.solve_state(codes) if codes.any() else stick
        if status == SINGULAR:
            return None
    else:
        feasible, batch = model.evaluate(np.stack([np.zeros(model.n, dtype=np.int8), codes]))
        if not feasible.all():
            return None
        m = int(batch.m[-1])
        t0, E = batch.t0[-1], batch.E[-1][:, :m]
    # A = (I - G_K^R G) K J of the all-stick state, K = K_s - K_s J N^-1 J^T K_s (eq. 5).
    G, J = model.G, model.J
    ks = model.ks.reshape(-1)  # (3n,) stick stiffness (k_t, k_t, k_n) per contact
    KsJ = ks[:, None] * J  # (3n, q)
    GKs = G * ks[None, :]  # (6, 3n): G K_s
    Rq = model.snapshot.joint_stiffness
    if Rq is None or J.shape[1] == 0:
        KJ, M = KsJ, GKs @ G.T
        x = np.linalg.solve(M, G @ KJ)
        A = KJ - ks[:, None] * (G.T @ x)
    elif J.shape[1] == 1:  # one motor: N is a number, every update an outer product
        kj = KsJ[:, 0]
        N = float(J[:, 0] @ kj + Rq[0, 0])
        gk = G @ kj  # (6,): G K_s J
        M = GKs @ G.T - np.outer(gk, gk) / N  # G K G^T
        KJ = kj * (float(Rq[0, 0]) / N)  # K J = K_s J N^-1 R_q
        x = np.linalg.solve(M, G @ KJ)  # (G K G^T)^-1 G K J
        A = (KJ - (ks * (G.T @ x) - kj * (float(gk @ x) / N)))[:, None]  # KJ - K G^T x
    else:
        Ninv_JtKs = np.linalg.solve(J.T @ KsJ + Rq, KsJ.T)  # (q, 3n): N^-1 J^T K_s
        KJ = KsJ - KsJ @ (Ninv_JtKs @ J)
        KGt = GKs.T - KsJ @ (Ninv_JtKs @ G.T)
        A = KJ - KGt @ np.linalg.solve(G @ KGt, G @ KJ)
    # The engine's arrays are non-dimensional (robustness.scaling): forces in units F, K_s in k0,
    # J in J0. The projector (I - G_K^R G) does not depend on units or on the moment point, so
    # dt [N] = k0 J0 A_engine dq_r; t and t0 are F times the engine's; E (a unit basis) is unitless.
    sc = model.scaling
    return SetpointMap(
        A=A * (sc.stiffness * sc.jacobian),
        E=np.asarray(E, dtype=float)[:, :m],
        t0=np.asarray(t0, dtype=float) * sc.force,
        t=model.t * sc.force,
        frames=model.frames,
    )


def internal_force(smap: SetpointMap, t: np.ndarray | None = None) -> np.ndarray:
    """``E^T (t - t0)``: the internal-force coordinates of contact-frame forces ``t`` (default the
    sensed ones). Shape (m,) [N]."""
    t = smap.t if t is None else np.asarray(t, dtype=float)
    return smap.E.T @ (t - smap.t0)


@dataclass(frozen=True)
class GripStep:
    """What the controller did at one update.

    Attributes:
        t: Simulated time [s].
        setpoint: Commanded set-point after the update [rad].
        status: ``"fixed"`` (policy fixed), ``"track"`` (moved towards y*), ``"limited"`` (moved,
            but a rate, force, contact or range limit cut the step), ``"hold"`` (kept the last
            set-point: see ``reason``).
        y_now: Internal force now, engine coordinates. Shape (m,) [N] (empty when undefined).
        y_star: The target. Shape (m,) [N] (empty when undefined).
        limit: The limit that cut the step (``"rate"``, ``"f_max"``, ``"contact"``, ``"range"``),
            or ``None``.
        reason: Why the controller holds, or ``None``.
        policy: The controller's policy (:data:`GRIP_POLICIES`).
    """

    t: float
    setpoint: float
    status: str
    y_now: np.ndarray
    y_star: np.ndarray
    limit: str | None = None
    reason: str | None = None
    policy: str = "fixed"


_EMPTY = np.zeros(0)


class GripController:
    """Commands the grip set-point so that the internal force tracks y* (see the module's doc).

    Args:
        policy: One of :data:`GRIP_POLICIES`.
        initial_setpoint: The set-point the grasp was settled with [rad].
        setpoint_range: The actuator's range ``(low, high)`` [rad], or ``None``.
        config: Tuning (:class:`GripConfig`).
        synergy: ``c``: each motor's joint-coordinate change per unit set-point, shape (q,)
            (default ``(1,)``: one motor, the set-point is its own).

    Attributes:
        setpoint: The current command [rad].
        last: The last :class:`GripStep` (``None`` before the first update).
        events: Changes of regime not yet taken by :meth:`pop_events`: dicts with ``name``
            (``grip_hold`` / ``grip_resume``), ``t`` and ``reason``.
    """

    def __init__(
        self,
        policy: str,
        initial_setpoint: float,
        *,
        setpoint_range: tuple[float, float] | None = None,
        config: GripConfig | None = None,
        synergy: Any = None,
    ) -> None:
        if policy not in GRIP_POLICIES:
            raise ValueError(f"grip policy: got {policy!r}; must be one of {', '.join(GRIP_POLICIES)}")
        if not math.isfinite(initial_setpoint):
            raise ValueError(f"initial_setpoint: got {initial_setpoint!r}; must be a finite angle [rad]")
        self.policy = policy
        self.config = config or GripConfig()
        self.setpoint = float(initial_setpoint)
        self.range = None if setpoint_range is None else (float(setpoint_range[0]), float(setpoint_range[1]))
        self.synergy = None if synergy is None else np.asarray(synergy, dtype=float).reshape(-1)
        if self.synergy is not None and not (np.isfinite(self.synergy).all() and np.any(self.synergy)):
            raise ValueError(f"synergy: got {synergy!r}; must be finite numbers, not all zero")
        self.last: GripStep | None = None
        self.events: list[dict[str, Any]] = []
        self._t_last: float | None = None
        self._holding = False

    @property
    def active(self) -> bool:
        """Whether the controller decides the set-point (the policy is not ``fixed``)."""
        return self.policy != "fixed"

    def pop_events(self) -> list[dict[str, Any]]:
        """The events since the last call (and forget them)."""
        out, self.events = self.events, []
        return out

    def _hold(self, t: float, reason: str) -> float:
        if not self._holding:
            self.events.append({"name": "grip_hold", "t": float(t), "reason": reason})
            self._holding = True
        self.last = GripStep(float(t), self.setpoint, "hold", _EMPTY, _EMPTY, reason=reason, policy=self.policy)
        self._t_last = float(t)
        return self.setpoint

    def update(
        self,
        snapshot: Any,
        pcr_result: Any,
        pgr_result: Any,
        t: float,
        *,
        model: Any = None,
        observe: bool = False,
    ) -> float:
        """One control update: the set-point to command from now on [rad].

        Args:
            snapshot: The sensed :class:`robustness.GraspSnapshot` (``None`` when no pad touches).
            pcr_result, pgr_result: The measures of that snapshot (PCR's for ``optimal`` and
                ``fixed``, PGR's for ``optimal:pgr``; the other may be ``None``).
            t: Simulated time [s].
            model: The :class:`robustness.GraspModel` of ``snapshot`` the measures used, if at
                hand (saves preparing it again).
            observe: Only work out ``y_now`` and ``y*`` (always so with the ``fixed`` policy).
        """
        observe = observe or not self.active
        target = self._target(snapshot, pcr_result, pgr_result, model)
        if isinstance(target, str):
            if observe:
                self.last = GripStep(
                    float(t), self.setpoint, "fixed", _EMPTY, _EMPTY, reason=target, policy=self.policy
                )
                return self.setpoint
            return self._hold(t, target)
        smap, y_star, b = target
        y_now = internal_force(smap)
        if observe:
            self.last = GripStep(float(t), self.setpoint, "fixed", y_now, y_star, policy=self.policy)
            return self.setpoint
        if self._holding:
            self.events.append({"name": "grip_resume", "t": float(t), "reason": None})
            self._holding = False
        step = self.config.gain * float(b @ (y_star - y_now)) / float(b @ b)  # B^+ (y* - y_now), q = 1
        dt = 0.0 if self._t_last is None else max(0.0, float(t) - self._t_last)
        self._t_last = float(t)
        lo, hi, limit_lo, limit_hi = self._interval(snapshot, smap, dt)
        limit = None
        if step >= hi:
            step, limit = hi, limit_hi
        elif step <= lo:
            step, limit = lo, limit_lo
        self.setpoint += step
        self.last = GripStep(
            float(t), self.setpoint, "limited" if limit else "track", y_now, y_star, limit, policy=self.policy
        )
        return self.setpoint

    def _target(self, snapshot: Any, pcr_result: Any, pgr_result: Any, model: Any) -> tuple | str:
        """``(SetpointMap, y*, b = E^T A (m,))``, or why there is none."""
        pgr = self.policy == "optimal:pgr"
        result = pgr_result if pgr else pcr_result
        if snapshot is None or snapshot.n_contacts == 0:
            return "no contact"
        if result is None or getattr(result, "value", None) is None or getattr(result, "y_star", None) is None:
            why = getattr(result, "reason", None) or "y* undefined"
            return f"{'PGR' if pgr else 'PCR'} has no y* ({why})"
        motors = 1 if self.synergy is None else self.synergy.size
        if snapshot.n_joints != motors:
            return (
                f"the controller drives {motors} motor(s) through the synergy; the grasp has {snapshot.n_joints} joints"
            )
        states = tuple(getattr(result, "states", ()) or ()) if pgr else ()
        source = model if model is not None and getattr(model, "snapshot", None) is snapshot else snapshot
        smap = setpoint_map(source, states or None)
        if smap is None:
            return "not immobilised"
        y_star = np.asarray(result.y_star, dtype=float).reshape(-1)
        if smap.m == 0 or y_star.shape != (smap.m,):
            return f"no controllable internal force (dim F_a = {smap.m})"
        b = self._along_synergy(smap.B)  # (m,) [N/rad]
        if not math.sqrt(float(b @ b)) > GAIN_MIN:
            return "the motor cannot move the internal force (E^T A = 0)"
        return smap, y_star, b

    def _along_synergy(self, M: np.ndarray) -> np.ndarray:
        """``M c``: a map per motor (k, q) along the synergy (k,); the one motor's column when q = 1."""
        return M[:, 0] if self.synergy is None else M @ self.synergy

    def _interval(self, snapshot: Any, smap: SetpointMap, dt: float) -> tuple[float, float, str, str]:
        """The allowed set-point step ``[lo, hi]`` [rad] and the limit giving each end.

        The limits narrow the interval in order of priority: the rate and the actuator's range;
        then every pad's ``f_max``; then every touching pad's contact floor. A limit that cannot be
        met within what is left moves the step as far towards it as allowed (:func:`_narrow`): a
        pad already beyond ``f_max`` (pushed there by a disturbance or by creep) makes the
        controller open the hand, even if another pad then falls below its floor (the hand's force
        limits come first; the pads the measures need are the loaded ones); a pad below its floor
        forbids opening further but never makes the hand close.
        """
        cfg = self.config
        rate = cfg.max_rate * dt
        iv = [-rate, rate, "rate", "rate"]
        if self.range is not None:
            _narrow(iv, self.range[0] - self.setpoint, self.range[1] - self.setpoint, "range")
        n = snapshot.n_contacts
        t = smap.t.reshape(n, 3)
        a = self._along_synergy(smap.A).reshape(n, 3)  # force change per rad of set-point, contact frames
        if snapshot.max_force is not None:
            for i in range(n):
                s_lo, s_hi = _ball_interval(t[i], a[i], float(snapshot.max_force[i]) - cfg.force_margin)
                # Towards the limit, at most the fraction ``gain`` of the predicted gap per update:
                # part of a pad's response comes tens of milliseconds late (the forces outside F_a
                # settle and creep), and a full step to the predicted limit would overshoot it.
                _narrow(
                    iv,
                    min(s_lo * cfg.gain, 0.0) if s_lo < 0.0 else s_lo,
                    s_hi * cfg.gain if s_hi > 0.0 else s_hi,
                    "f_max",
                )
        floor = cfg.contact_force_min
        for fz, az in zip(t[:, 2].tolist(), a[:, 2].tolist(), strict=True):
            # The normal force t_z + a_z s stays >= the floor; a pad already below it (a disturbance
            # pulls the block off it) forbids opening further, but does not make the hand close.
            # Towards the floor, like towards f_max, at most the fraction ``gain`` of the predicted
            # gap per update: with the lumped contacts the pads ride on sprung slides and their
            # force follows the set-point some 10 ms late, so a pad reaching the floor at the rate
            # limit would still be losing force (it let go at 0.55 N sensed, 0.2 rad/s).
            if az > 0.0:
                s_floor = (floor - fz) / az
                _narrow(iv, min(s_floor * cfg.gain, 0.0), math.inf, "contact")
            elif az < 0.0:
                s_floor = (floor - fz) / az
                _narrow(iv, -math.inf, max(s_floor * cfg.gain, 0.0), "contact")
        return iv[0], iv[1], iv[2], iv[3]


def _narrow(iv: list, lo: float, hi: float, name: str) -> None:
    """Intersect ``iv = [lo, hi, name_lo, name_hi]`` with ``[lo, hi]``; if they do not meet, shrink
    ``iv`` to its end nearest to ``[lo, hi]`` (in place)."""
    if hi < iv[0]:  # the limit wants a smaller step than allowed: take the smallest
        iv[1], iv[3] = iv[0], name
    elif lo > iv[1]:
        iv[0], iv[2] = iv[1], name
    else:
        if lo > iv[0]:
            iv[0], iv[2] = lo, name
        if hi < iv[1]:
            iv[1], iv[3] = hi, name


def _ball_interval(p: np.ndarray, a: np.ndarray, r: float) -> tuple[float, float]:
    """The steps ``s`` with ``||p + a s|| <= r`` (an interval); when there are none, the step
    closest to it (the one minimising ``||p + a s||``)."""
    aa = float(a @ a)
    pa = float(p @ a)
    pp = float(p @ p)
    if aa == 0.0:
        return -math.inf, math.inf
    disc = pa * pa - aa * (pp - r * r)
    if disc < 0.0:
        s = -pa / aa
        return s, s
    root = math.sqrt(disc)
    return (-pa - root) / aa, (-pa + root) / aa
