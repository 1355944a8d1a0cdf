"""The grasp made non-dimensional before the engine sees it, and the results made SI again.

The engine's rank tests (eq. 12, ``dim F_a``) compare singular values with a relative tolerance
and its inner solvers certify their gap with an absolute one (``INNER_ATOL``). Both mean what
they should only if the numbers they see are of order one. :func:`nondimensionalise` divides

* lengths by the grasp's size ``L`` (the largest distance of a contact from the contacts'
  centroid), and takes positions relative to a point of the grasp;
* forces (measured forces, force limits, the wrench) by ``F``, the largest force limit (or the
  largest measured force when there are no limits);
* contact stiffness by ``k0``, the largest contact stiffness, and the hand Jacobian by its own
  largest entry ``J0`` (with the servo stiffness by ``k0 J0^2``, which leaves eq. 5 unchanged);

each unit rounded to a power of two, so that the division is exact, and left at 1 when the
magnitude is within a factor :data:`UNIT_WINDOW` of 1 (then the tolerances are relative within
that factor, and a grasp of centimetres and newtons runs on its own numbers). CR, PCR and PGR are
ratios ``d / sigma`` of a force to a force per unit of scaled wrench: unchanged by the change of
units. Forces, distances and ``sigma`` of a result are multiplied back by ``F``
(:meth:`Scaling.to_si`).

**Where the moments are taken.** The measures weigh a disturbance wrench about the snapshot's
``reference_point`` ``o`` in the units of ``wrench_scale`` ``s``. Moving the reference point by
``d`` multiplies ``G`` by ``T = [[I, 0], [[d]x, I]]``, whose condition number grows as
``(|d|/L)^2``: with ``o`` 30 m from a 3 cm grasp, ``G K G^T`` about ``o`` has a condition number
above ``1e12`` and eq. 12 calls an immobilising grasp singular. Invertibility of ``G K G^T`` does
not depend on ``o`` (``T`` is invertible), only the weighting of the disturbances does. So when
``o`` is farther than :data:`RECENTRE_DISTANCE` grasp sizes from the centroid ``c``, the engine
takes moments about ``c`` and expresses the user's weighting as an exact change of wrench
coordinates: with ``H^-1 = D^-1 T^-1 diag(s)`` (``D`` the force and moment units) and its singular
value decomposition ``H^-1 = V diag(sv) U^T``, the engine's grasp matrix is ``V^T G_c`` (a rotation
of the well-conditioned ``G_c``) and its wrench scale ``sv``. Then ``G_K^R`` of the engine is
``G_c,K^R V`` and ``sigma_max(G_c,K^R V diag(sv)) = sigma_max(G_o,K^R diag(s))`` exactly (``U`` is
orthogonal), ``t0 = -G_K^R w`` and ``F_a`` are unchanged, and the rank tests see ``G_c``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .errors import SnapshotError
from .maps import skew
from .snapshot import GraspSnapshot

__all__ = ["LIMITS", "RECENTRE_DISTANCE", "Scaling", "nondimensionalise"]

RECENTRE_DISTANCE = 1.0
"""Reference points farther than this many grasp sizes from the centroid get the change of wrench
coordinates above; nearer ones cost at most a factor 7 in the condition number of ``G K G^T`` [-]."""

LIMITS = {
    "grasp_size": (1e-6, 1e3),  # [m] largest distance of a contact from the contacts' centroid
    "coordinate": 1e4,  # [m] largest |coordinate| of a contact or of the reference point
    "coordinate_per_size": 1e8,  # [-] largest |coordinate| / grasp size (digits left for the grasp)
    "reference_distance": 1e6,  # [-] largest |reference point - centroid| / grasp size
    "force": 1e6,  # [N] largest measured force, force limit and wrench force
    "min_max_force": 1e-6,  # [N] smallest force limit
    "moment": 1e10,  # [N·m] largest wrench moment
    "friction": 1e6,  # [-] largest friction coefficient
    "stiffness": (1e-3, 1e12),  # [N/m] contact stiffness k_t, k_n
    "stiffness_ratio": 1e4,  # [-] largest / smallest contact stiffness of the grasp (see the README)
    "joint_stiffness_ratio": 1e12,  # [-] R_q relative to k0 J0^2, both ways
    "wrench_scale": (1e-12, 1e12),  # [N or N·m] each component of wrench_scale
    "wrench_condition": 1e12,  # [-] condition number of the disturbance weighting H^-1
}
"""The documented input range (see the README's "Input limits" and :func:`nondimensionalise`)."""


class Scaling:
    """A snapshot in the engine's non-dimensional units, and the way back.

    Attributes:
        snapshot: The non-dimensional grasp (forces in units of ``force``, stiffness in units of
            ``stiffness``, the hand Jacobian in units of ``jacobian``; positions relative to its
            own ``reference_point``, which is the origin whenever a unit or the moment point
            changed). With every unit 1 and no change of moment point it is the given snapshot.
        length: Length unit ``L`` [m].
        force: Force unit ``F`` [N].
        stiffness: Contact stiffness unit ``k0`` [N/m].
        jacobian: Hand Jacobian unit ``J0`` [m/rad].
        basis: ``V`` (6, 6) of the change of wrench coordinates, or ``None`` when the engine takes
            moments about the user's reference point.
        wrench_scale: The engine's wrench scale (6,) [-].
    """

    __slots__ = ("snapshot", "length", "force", "stiffness", "jacobian", "basis", "wrench_scale")

    def __init__(self, snapshot, length, force, stiffness, jacobian, basis, wrench_scale) -> None:
        self.snapshot = snapshot
        self.length = length
        self.force = force
        self.stiffness = stiffness
        self.jacobian = jacobian
        self.basis = basis
        self.wrench_scale = wrench_scale

    def engine_wrench_space(self, G: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``G`` (6, 3n) and ``w`` (6,) of the non-dimensional snapshot in the engine's wrench
        coordinates (``V^T G``, ``V^T w`` when there is a change of coordinates)."""
        if self.basis is None:
            return G, w
        Vt = np.ascontiguousarray(self.basis.T)
        return np.ascontiguousarray(Vt @ G), np.ascontiguousarray(Vt @ w)

    def to_si(self, result):
        """A fresh result of the engine (CR, PCR, PGR) with forces, distances and sigma in SI, in place
        (it is not shared yet)."""
        F = self.force
        if F == 1.0:
            return result
        put = object.__setattr__
        for name in ("distances", "forces", "y_star", "forces_star_world"):
            a = getattr(result, name, None)
            if a is not None:
                put(result, name, a * F)
        if result.value is not None:
            put(result, "sigma_max", result.sigma_max * F)
            put(result, "d_min", result.d_min * F)
        if (b := result.binding) is not None:
            put(result, "binding", type(b)(b.contact, b.constraint, b.distance * F))
        return result


def nondimensionalise(snap: GraspSnapshot) -> Scaling:
    """The engine's non-dimensional version of ``snap`` (see the module docstring).

    Raises:
        SnapshotError: an input is outside the documented range (:data:`LIMITS`), naming it.
    """
    fmax, Rq, w = snap.max_force, snap.joint_stiffness, snap.wrench
    stats = _stats(
        (
            snap.positions,
            snap.reference_point,
            snap.forces,
            _EMPTY if fmax is None else fmax,
            snap.friction,
            snap.stiffness,
            snap.hand_jacobian,
            _EMPTY2 if Rq is None else Rq,
            _EMPTY if w is None else w,
            snap.wrench_scale,
        ),
        _RANGES,
    )
    if stats.failed_check >= 0:
        _raise_limit(snap, stats)
    L, F, k0, J0 = stats.length, stats.force, stats.stiffness, stats.jacobian
    recentre = stats.recentre
    if not recentre and stats.weighting_condition > LIMITS["wrench_condition"]:
        _raise_condition("wrench_scale", snap.wrench_scale.tolist(), stats.weighting_condition, F, L)
    if not recentre and L == 1.0 and F == 1.0 and k0 == 1.0 and J0 == 1.0 and Rq is None:
        return Scaling(snap, 1.0, 1.0, 1.0, 1.0, None, snap.wrench_scale)
    o, s, c = snap.reference_point, snap.wrench_scale, stats.centroid
    units_change = recentre or F != 1.0 or L != 1.0
    D = np.array([F, F, F, F * L, F * L, F * L]) if units_change else None  # the force and moment units
    if recentre:
        # H^-1 = D^-1 T^-1 diag(s): the user's scaled wrench -> the non-dimensional wrench about c
        # (moment about c = moment about o - (c - o) x f; the units are powers of two: exact).
        Hinv = np.diag(s / D)
        Hinv[3:, :3] = -skew((c - o) / L) @ Hinv[:3, :3]
        basis, scale, _ = np.linalg.svd(Hinv)
        scale = _frozen(np.ascontiguousarray(scale))
        cond = float(scale[0] / scale[-1])  # singular values, descending
        if cond > LIMITS["wrench_condition"]:
            _raise_condition("reference_point", o.tolist(), cond, F, L)
    else:
        basis = None
        scale = _frozen(s / D) if units_change else s
    Rq = None if Rq is None else Rq / (k0 * J0 * J0)  # always a new, writeable array (see below)
    # The arrays the compiled kernels take are read-only, as the snapshot's own (one compiled
    # specialisation); R_q goes to the kernels of several joints as a writeable array (as the
    # zeros of rigid joints).
    if recentre or L != 1.0:
        positions, reference = _frozen((snap.positions - (c if recentre else o)) / L), _ZERO3
    else:
        positions, reference = snap.positions, o
    wrench = w
    if w is not None and units_change:
        wrench = w / D
        if recentre:  # moment about c = moment about o - (c - o) x force
            wrench[3:] -= np.cross(c - o, w[:3]) / (F * L)
        _frozen(wrench)
    inner = GraspSnapshot.build(
        positions=positions,
        normals=snap.normals,
        forces=snap.forces if F == 1.0 else _frozen(snap.forces / F),
        friction=snap.friction,
        max_force=fmax if fmax is None or F == 1.0 else _frozen(fmax / F),
        stiffness=snap.stiffness if k0 == 1.0 else _frozen(snap.stiffness / k0),
        reference_point=reference,
        hand_jacobian=snap.hand_jacobian if J0 == 1.0 else _frozen(snap.hand_jacobian / J0),
        joint_stiffness=Rq,
        wrench=wrench,
        wrench_scale=_ONES6,
        friction_model=snap.friction_model,
        pyramid_sides=snap.pyramid_sides,
        characteristic_length=None if snap.characteristic_length is None else snap.characteristic_length / L,
        skip_checks=True,  # the validated snapshot's arrays, scaled: still valid
    )
    return Scaling(inner, L, F, k0, J0, basis, scale)


UNIT_WINDOW = 64.0
"""A magnitude within this factor of 1 (in SI) keeps the unit 1 (see the module docstring) [-]."""

_LIM = LIMITS
_INF = math.inf
_K_RANGE = "both [k_t, k_n] must be from {lim[stiffness][0]:g} to {lim[stiffness][1]:g} N/m"
_RQ_RANGE = (
    "its diagonal must be within a factor {hi:g} of k0 J0^2 = {unit:.4g} N·m/rad (k0 the largest "
    "contact stiffness, J0 the largest hand_jacobian entry); give null for rigid joints"
)
_S_RANGE = "every component must be from {lim[wrench_scale][0]:g} to {lim[wrench_scale][1]:g} (N, N·m)"
_CHECKS = (  # (lowest, highest, field, allowed), in the order checked, on the statistics of _stats
    (0.0, _LIM["coordinate"], "contacts[{i}].position", "must be within {hi:g} m of the origin"),
    (0.0, _LIM["coordinate"], "reference_point", "must be within {hi:g} m of the origin"),
    (*_LIM["grasp_size"], "contacts[*].position", "the grasp size must be from {lo:g} to {hi:g} m"),
    (
        0.0,
        _LIM["coordinate_per_size"],
        "contacts[*].position",
        "coordinates must be within {hi:g} grasp sizes of the origin (move the origin near the grasp)",
    ),
    (0.0, _LIM["reference_distance"], "reference_point", "must be within {hi:g} grasp sizes ({far:.4g} m) of it"),
    (0.0, _LIM["force"], "contacts[{i}].force", "must be at most {hi:g} N in magnitude"),
    (0.0, _LIM["force"], "contacts[{i}].max_force", "must be from {lim[min_max_force]:g} to {hi:g} N"),
    (_LIM["min_max_force"], _INF, "contacts[{i}].max_force", "must be from {lo:g} to {lim[force]:g} N"),
    (0.0, _LIM["friction"], "contacts[{i}].friction", "must be at most {hi:g}"),
    (0.0, _LIM["stiffness"][1], "contacts[{i}].stiffness", _K_RANGE),
    (_LIM["stiffness"][0], _INF, "contacts[{i}].stiffness", _K_RANGE),
    (
        0.0,
        _LIM["stiffness_ratio"],
        "contacts[{i}].stiffness",
        "may be at most {hi:g} times the softest contact stiffness ({klo:.4g} N/m)",
    ),
    (0.0, _LIM["joint_stiffness_ratio"], "joint_stiffness", _RQ_RANGE),  # largest R_q,ii / (k0 J0^2)
    (0.0, _LIM["joint_stiffness_ratio"], "joint_stiffness", _RQ_RANGE),  # k0 J0^2 / smallest R_q,ii
    (0.0, _LIM["force"], "wrench", "forces must be at most {hi:g} N"),
    (0.0, _LIM["moment"], "wrench", "moments must be at most {hi:g} N·m"),
    (0.0, _LIM["wrench_scale"][1], "wrench_scale", _S_RANGE),
    (_LIM["wrench_scale"][0], _INF, "wrench_scale", _S_RANGE),
)
"""The one statement of :data:`LIMITS` the engine checks (compiled, by :func:`_stats`)."""
_RANGES = np.array([check[:2] for check in _CHECKS])  # as _stats takes them

# The statistic each check of _CHECKS is stated on: its index in LimitStats.checked (the order of
# _CHECKS). Module-level integers, so the compiled _stats reads them as constants.
_X_COORDINATE = 0  # largest |coordinate| of a contact [m]
_X_REFERENCE = 1  # largest |coordinate| of the reference point [m]
_X_SIZE = 2  # grasp size: largest distance of a contact from the centroid [m]
_X_COORDINATE_PER_SIZE = 3  # largest |coordinate| (contacts, reference point) / grasp size [-]
_X_REFERENCE_DISTANCE = 4  # |reference point - centroid| / grasp size [-]
_X_FORCE = 5  # largest measured force [N]
_X_MAX_FORCE = 6  # largest force limit [N]
_X_MIN_MAX_FORCE = 7  # smallest force limit [N]
_X_FRICTION = 8  # largest friction coefficient [-]
_X_STIFFNESS = 9  # largest contact stiffness [N/m]
_X_MIN_STIFFNESS = 10  # smallest contact stiffness [N/m]
_X_STIFFNESS_RATIO = 11  # largest / smallest contact stiffness [-]
_X_JOINT_HIGH = 12  # largest R_q,ii / (k0 J0^2) [-]
_X_JOINT_LOW = 13  # k0 J0^2 / smallest R_q,ii [-]
_X_WRENCH_FORCE = 14  # largest |wrench force component| [N]
_X_WRENCH_MOMENT = 15  # largest |wrench moment component| [N·m]
_X_SCALE_MAX = 16  # largest wrench_scale component
_X_SCALE_MIN = 17  # smallest wrench_scale component
assert _X_SCALE_MIN == len(_CHECKS) - 1

_SHOWN = {  # the value a check on the grasp's geometry shows; the others show the field's value
    _X_SIZE: "a grasp of size {x:.4g} m (largest distance of a contact from the contacts' centroid)",
    _X_COORDINATE_PER_SIZE: "coordinates up to {coord:.4g} m for a grasp of size {size:.4g} m",
    _X_REFERENCE_DISTANCE: "{value}, {dist:.4g} m from the contacts' centroid",
}


class LimitStats(NamedTuple):
    """What :func:`_stats` finds in one pass over a snapshot: the first failing check, the units
    and the statistics the checks of :data:`_CHECKS` are stated on."""

    failed_check: int  # index in _CHECKS of the first check that fails; -1: none
    failed_contact: int  # the contact that check names; -1: none (or not a per-contact check)
    centroid: np.ndarray  # (3,) the contacts' centroid (the reference point without contacts) [m]
    length: float  # L [m]
    force: float  # F [N]
    stiffness: float  # k0 [N/m]
    jacobian: float  # J0 [m/rad]
    recentre: bool  # whether the engine takes moments about the centroid
    weighting_condition: float  # condition number of diag(s) / D, the weighting without recentring [-]
    checked: np.ndarray  # (len(_CHECKS),) the statistic of each check (indices _X_*); NaN: not applicable


_ATTRIBUTES = {"position": "positions", "force": "forces"}  # the snapshot's name of a file field


def _raise_limit(snap: GraspSnapshot, stats: LimitStats) -> None:
    """Raise the SnapshotError of the check of :data:`_CHECKS` that :func:`_stats` found failing."""
    j, i = stats.failed_check, stats.failed_contact
    lo, hi, field, allowed = _CHECKS[j]
    name = field.rsplit(".", 1)[-1]
    value = getattr(snap, _ATTRIBUTES.get(name, name))
    value = (value if i < 0 else value[i]).tolist()
    x = stats.checked.tolist()
    size = x[_X_SIZE]
    coord = max(x[_X_COORDINATE], x[_X_REFERENCE])
    ctx = dict(lim=LIMITS, lo=lo, hi=hi, x=x[j], value=value, size=size, coord=coord, klo=x[_X_MIN_STIFFNESS])
    ctx.update(dist=x[_X_REFERENCE_DISTANCE] * size, far=hi * size, unit=stats.stiffness * stats.jacobian**2)
    shown = _SHOWN[j].format(**ctx) if j in _SHOWN else value
    raise SnapshotError(field.format(i=i), shown, allowed.format(**ctx))


def _raise_condition(field: str, value, cond: float, F: float, L: float) -> None:
    raise SnapshotError(
        field,
        value,
        f"the disturbance weighting (wrench_scale about reference_point, in units of {F:g} N and "
        f"{F * L:.4g} N·m) has condition number {cond:.3g}; at most {LIMITS['wrench_condition']:g} is supported",
    )


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


_ZERO3, _EMPTY, _EMPTY2, _ONES6 = (_frozen(a) for a in (np.zeros(3), np.zeros(0), np.zeros((0, 0)), np.ones(6)))

_jit = njit(cache=True, nogil=True)


@_jit
def _stats(arrays, ranges):
    """The statistics the limits :data:`_CHECKS` (``ranges``) are stated on, in one pass, and
    the units. ``arrays``: the snapshot's positions, reference point, forces, force limits,
    friction, stiffness, hand Jacobian, joint stiffness, wrench and wrench scale (empty where not
    given). Returns a :class:`LimitStats`."""
    p, o, f, fmax, mu, k, J, Rq, w, s = arrays
    n = p.shape[0]
    x = np.full(ranges.shape[0], np.nan)
    at = np.full(ranges.shape[0], -1)  # the contact of a per-contact statistic
    c = np.zeros(3)
    for i in range(n):
        for j in range(3):
            c[j] += p[i, j]
    if n:
        c /= n
    else:
        c[:] = o
    size = 0.0
    for i in range(n):
        _most(x, at, _X_COORDINATE, i, max(abs(p[i, 0]), abs(p[i, 1]), abs(p[i, 2])))
        size = max(size, math.sqrt((p[i, 0] - c[0]) ** 2 + (p[i, 1] - c[1]) ** 2 + (p[i, 2] - c[2]) ** 2))
        _most(x, at, _X_FORCE, i, math.sqrt(f[i, 0] ** 2 + f[i, 1] ** 2 + f[i, 2] ** 2))
        if fmax.shape[0]:
            _most(x, at, _X_MAX_FORCE, i, fmax[i])
            _most(x, at, _X_MIN_MAX_FORCE, i, -fmax[i])
        _most(x, at, _X_FRICTION, i, mu[i])
        _most(x, at, _X_STIFFNESS, i, max(k[i, 0], k[i, 1]))
        _most(x, at, _X_MIN_STIFFNESS, i, -min(k[i, 0], k[i, 1]))
    x[_X_MIN_MAX_FORCE], x[_X_MIN_STIFFNESS] = -x[_X_MIN_MAX_FORCE], -x[_X_MIN_STIFFNESS]  # the smallest
    x[_X_REFERENCE] = max(abs(o[0]), abs(o[1]), abs(o[2]))
    dist = math.sqrt((o[0] - c[0]) ** 2 + (o[1] - c[1]) ** 2 + (o[2] - c[2]) ** 2)
    if n >= 2:
        x[_X_SIZE] = size
    if n >= 2 and size > 0.0:  # (a grasp of size 0 fails the check of x[_X_SIZE])
        x[_X_COORDINATE_PER_SIZE] = max(x[_X_COORDINATE], x[_X_REFERENCE]) / size
        x[_X_REFERENCE_DISTANCE] = dist / size
    x[_X_STIFFNESS_RATIO], at[_X_STIFFNESS_RATIO] = x[_X_STIFFNESS] / x[_X_MIN_STIFFNESS], at[_X_STIFFNESS]
    jtop = 0.0
    for i in range(J.shape[0]):
        for j in range(J.shape[1]):
            jtop = max(jtop, abs(J[i, j]))
    k0 = _unit(x[_X_STIFFNESS])
    J0 = _unit(jtop)
    for i in range(Rq.shape[0]):
        _most(x, at, _X_JOINT_HIGH, -1, Rq[i, i] / (k0 * J0 * J0))
        _most(x, at, _X_JOINT_LOW, -1, k0 * J0 * J0 / Rq[i, i])
    if w.shape[0]:
        x[_X_WRENCH_FORCE] = max(abs(w[0]), abs(w[1]), abs(w[2]))
        x[_X_WRENCH_MOMENT] = max(abs(w[3]), abs(w[4]), abs(w[5]))
    x[_X_SCALE_MAX], x[_X_SCALE_MIN] = s.max(), s.min()
    failed_check, failed_contact = -1, -1
    for j in range(x.shape[0]):
        if x[j] < ranges[j, 0] or x[j] > ranges[j, 1]:  # NaN passes
            failed_check, failed_contact = j, at[j]
            break
    L = _unit(size)
    F = _unit(x[_X_MAX_FORCE] if fmax.shape[0] else x[_X_FORCE])  # NaN (no contact): 1
    smax, smin = 0.0, np.inf
    for i in range(6):
        v = s[i] / (F if i < 3 else F * L)
        smax, smin = max(smax, v), min(smin, v)
    return LimitStats(failed_check, failed_contact, c, L, F, k0, J0, dist > RECENTRE_DISTANCE * size, smax / smin, x)


@_jit
def _most(x, at, j, i, v):
    """``x[j], at[j] = v, i`` when ``v`` is larger than ``x[j]`` or ``x[j]`` is NaN."""
    if not x[j] >= v:
        x[j], at[j] = v, i


@_jit
def _unit(x):
    """The unit of a magnitude ``x``: its nearest power of two in log scale, or 1 within
    :data:`UNIT_WINDOW` or for ``x = 0``."""
    if not x > 0.0:
        return 1.0
    u = math.ldexp(1.0, round(math.log2(x)))
    return 1.0 if 1.0 / UNIT_WINDOW <= u <= UNIT_WINDOW else u
