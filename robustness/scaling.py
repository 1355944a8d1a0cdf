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

Inputs outside the documented range (:data:`LIMITS`, the README's "Input limits") are rejected
with a :class:`~robustness.errors.SnapshotError` naming the field.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .errors import SnapshotError
from .snapshot import GraspSnapshot

__all__ = ["LIMITS", "RECENTRE_DISTANCE", "Scaling", "nondimensionalise"]

RECENTRE_DISTANCE = 1.0
"""Reference points farther than this many grasp sizes ``max_i |c_i - c|`` from the contacts'
centroid ``c`` are handled by the change of wrench coordinates above; nearer ones are used as
they are (``T`` then costs at most a factor 7 in the condition number of ``G K G^T``) [-]."""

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
        """A result of the engine (CR, PCR or PGR), fresh from it, with its forces, distances and
        sigma in SI (changed in place: the result is not shared yet)."""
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
        if result.binding is not None:
            b = result.binding
            put(result, "binding", type(b)(b.contact, b.constraint, b.distance * F))
        return result


def _pow2(x: float) -> float:
    """The power of two nearest to ``x > 0`` (in log scale): dividing by it is exact."""
    return math.ldexp(1.0, round(math.log2(x)))


def nondimensionalise(snap: GraspSnapshot) -> Scaling:
    """The engine's non-dimensional version of ``snap`` (see the module docstring).

    Raises:
        SnapshotError: an input is outside the documented range (:data:`LIMITS`), naming it.
    """
    fmax = snap.max_force
    Rq = snap.joint_stiffness
    w = snap.wrench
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
        _LIMITS,
    )
    v = stats.tolist()
    if not v[20]:
        _raise_out_of_range(snap)  # the readable statement of the same limits, with the message
    L, F, k0, J0 = v[21:25]
    recentre = v[25] > 0.0
    lim = LIMITS
    if not recentre and L == 1.0 and F == 1.0 and k0 == 1.0 and J0 == 1.0 and Rq is None:
        if v[26] > lim["wrench_condition"]:
            _raise_condition("wrench_scale", snap.wrench_scale.tolist(), v[26], F, L)
        return Scaling(snap, 1.0, 1.0, 1.0, 1.0, None, snap.wrench_scale)
    c = stats[17:20]
    o = snap.reference_point
    s = snap.wrench_scale
    if recentre:
        # H^-1 = D^-1 T^-1 diag(s): the user's scaled wrench -> the non-dimensional wrench about c.
        arm = (c - o) / L  # moment about c = moment about o - (c - o) x f
        Hinv = np.zeros((6, 6))
        Hinv[:3, :3] = np.diag(s[:3]) / F
        Hinv[3:, :3] = -_skew(arm) @ np.diag(s[:3]) / F
        Hinv[3:, 3:] = np.diag(s[3:]) / (F * L)
        basis, scale, _ = np.linalg.svd(Hinv)
        scale = _frozen(np.ascontiguousarray(scale))
        field = "reference_point"
        cond = float(scale[0] / scale[-1])  # singular values, descending
    else:
        basis = None
        scale = s if F == 1.0 and L == 1.0 else _frozen(s / np.array([F, F, F, F * L, F * L, F * L]))
        field = "wrench_scale"
        cond = v[26]  # computed by _stats for this case
    if cond > lim["wrench_condition"]:
        _raise_condition(field, o.tolist() if recentre else s.tolist(), cond, F, L)
    Rq = None if Rq is None else Rq / (k0 * J0 * J0)  # always a new, writeable array (see below)
    # The arrays the compiled kernels take are read-only, as the snapshot's own (one compiled
    # specialisation); R_q goes to the kernels of several joints as a writeable array (as the
    # zeros of rigid joints).
    if recentre or L != 1.0:
        positions, reference = _frozen((snap.positions - (c if recentre else o)) / L), _ZERO3
    else:
        positions, reference = snap.positions, o
    wrench = w
    if w is not None and (recentre or F != 1.0 or L != 1.0):
        wrench = w / np.array([F, F, F, F * L, F * L, F * L])
        if recentre:  # moment about c = moment about o - (c - o) x force
            wrench[3:] -= np.cross(c - o, w[:3]) / (F * L)
        _frozen(wrench)
    inner = GraspSnapshot._trusted(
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
    )
    return Scaling(inner, L, F, k0, J0, basis, scale)


UNIT_WINDOW = 64.0
"""A magnitude within this factor of 1 (in SI) keeps the unit 1: the tolerances are then
relative within that factor, and the common grasps (centimetres, newtons) run on their own
numbers, with no array to divide. Beyond it the unit is the magnitude's nearest power of two [-]."""


def _raise_condition(field: str, value, cond: float, F: float, L: float) -> None:
    raise SnapshotError(
        field,
        value,
        f"the disturbance weighting (wrench_scale about reference_point, in units of {F:g} N and "
        f"{F * L:.4g} N·m) has condition number {cond:.3g}; at most {LIMITS['wrench_condition']:g} is supported",
    )


def _unit(x: float) -> float:
    """The unit of a magnitude ``x`` (see :data:`UNIT_WINDOW`); 1 for ``x = 0``."""
    if not x > 0.0:
        return 1.0
    u = _pow2(x)
    return 1.0 if 1.0 / UNIT_WINDOW <= u <= UNIT_WINDOW else u


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


_LIMITS = np.array(
    [
        LIMITS["coordinate"],
        *LIMITS["grasp_size"],
        LIMITS["coordinate_per_size"],
        LIMITS["reference_distance"],
        LIMITS["force"],
        LIMITS["min_max_force"],
        LIMITS["moment"],
        LIMITS["friction"],
        *LIMITS["stiffness"],
        LIMITS["stiffness_ratio"],
        LIMITS["joint_stiffness_ratio"],
        *LIMITS["wrench_scale"],
    ]
)
"""LIMITS as :func:`_stats` takes them."""

_ZERO3 = np.zeros(3)
_ZERO3.flags.writeable = False
_EMPTY = np.zeros(0)
_EMPTY2 = np.zeros((0, 0))
_EMPTY.flags.writeable = _EMPTY2.flags.writeable = False
_ONES6 = np.ones(6)
_ONES6.flags.writeable = False

_jit = njit(cache=True, nogil=True)


@_jit
def _stats(arrays, lim):
    """The magnitudes the limits are stated on, in one pass (see :func:`_raise_out_of_range`
    for their meaning), the centroid (3,) and whether every limit ``lim`` (:data:`_LIMITS`)
    holds (1.0) or not (0.0): shape (21,). ``arrays``: the snapshot's positions, reference
    point, forces, force limits, friction, stiffness, hand Jacobian, joint stiffness, wrench
    and wrench scale (empty where not given)."""
    p, o, f, fmax, mu, k, J, Rq, w, s = arrays
    n = p.shape[0]
    out = np.zeros(27)
    coord = 0.0
    c = np.zeros(3)
    for i in range(n):
        for j in range(3):
            coord = max(coord, abs(p[i, j]))
            c[j] += p[i, j]
    ocoord = max(abs(o[0]), abs(o[1]), abs(o[2]))
    if n:
        c /= n
    else:
        c[:] = o
    size = 0.0
    for i in range(n):
        size = max(size, math.sqrt((p[i, 0] - c[0]) ** 2 + (p[i, 1] - c[1]) ** 2 + (p[i, 2] - c[2]) ** 2))
    dist = math.sqrt((o[0] - c[0]) ** 2 + (o[1] - c[1]) ** 2 + (o[2] - c[2]) ** 2)
    fnorm = 0.0
    for i in range(n):
        fnorm = max(fnorm, math.sqrt(f[i, 0] ** 2 + f[i, 1] ** 2 + f[i, 2] ** 2))
    fhi, flo = 0.0, np.inf
    for i in range(fmax.shape[0]):
        fhi, flo = max(fhi, fmax[i]), min(flo, fmax[i])
    muhi = 0.0
    for i in range(mu.shape[0]):
        muhi = max(muhi, mu[i])
    khi, klo = 0.0, np.inf
    for i in range(k.shape[0]):
        for j in range(2):
            khi, klo = max(khi, k[i, j]), min(klo, k[i, j])
    jtop = 0.0
    for i in range(J.shape[0]):
        for j in range(J.shape[1]):
            jtop = max(jtop, abs(J[i, j]))
    rhi, rlo = 0.0, np.inf
    for i in range(Rq.shape[0]):
        rhi, rlo = max(rhi, Rq[i, i]), min(rlo, Rq[i, i])
    wf = wm = 0.0
    if w.shape[0] == 6:
        wf = max(abs(w[0]), abs(w[1]), abs(w[2]))
        wm = max(abs(w[3]), abs(w[4]), abs(w[5]))
    shi, slo = 0.0, np.inf
    for i in range(6):
        shi, slo = max(shi, s[i]), min(slo, s[i])
    vals = (coord, ocoord, size, dist, fnorm, fhi, flo, muhi, khi, klo, jtop, rhi, rlo, wf, wm, shi, slo)
    for i in range(17):
        out[i] = vals[i]
    out[17:20] = c
    coord = max(coord, ocoord)
    sized = n >= 2
    k0 = _unit_jit(khi) if n else 1.0
    J0 = _unit_jit(jtop)
    rq_unit = k0 * J0 * J0
    ok = (
        coord <= lim[0]
        and (not sized or (lim[1] <= size and size <= lim[2]))
        and (not sized or coord <= lim[3] * size)
        and (not sized or dist <= lim[4] * size)
        and fnorm <= lim[5]
        and (fmax.shape[0] == 0 or (fhi <= lim[5] and flo >= lim[6]))
        and muhi <= lim[8]
        and (n == 0 or (lim[9] <= klo and khi <= lim[10] and khi <= lim[11] * klo))
        and (Rq.shape[0] == 0 or (rhi <= lim[12] * rq_unit and rlo * lim[12] >= rq_unit))
        and (w.shape[0] == 0 or (wf <= lim[5] and wm <= lim[7]))
        and lim[13] <= slo
        and shi <= lim[14]
    )
    out[20] = 1.0 if ok else 0.0
    L = _unit_jit(size)
    F = _unit_jit(fhi if fmax.shape[0] and n else fnorm)
    out[21], out[22], out[23], out[24] = L, F, k0, J0
    out[25] = 1.0 if dist > RECENTRE_DISTANCE * size else 0.0
    smax, smin = 0.0, np.inf  # condition number of diag(s) / D, the weighting without recentring
    for i in range(6):
        v = s[i] / (F if i < 3 else F * L)
        smax, smin = max(smax, v), min(smin, v)
    out[26] = smax / smin
    return out


@_jit
def _unit_jit(x):
    if not x > 0.0:
        return 1.0
    u = math.ldexp(1.0, round(math.log2(x)))
    return 1.0 if 1.0 / UNIT_WINDOW <= u <= UNIT_WINDOW else u


def _raise_out_of_range(snap: GraspSnapshot) -> None:
    """Raise the SnapshotError of the first input outside :data:`LIMITS`, naming its field (the
    readable statement of the limits that :func:`nondimensionalise` checks on its statistics)."""
    n = snap.n_contacts
    p = snap.positions
    o = snap.reference_point
    lim = LIMITS
    for i in range(n):
        if np.abs(p[i]).max() > lim["coordinate"]:
            raise SnapshotError(
                f"contacts[{i}].position", p[i].tolist(), f"must be within {lim['coordinate']:g} m of the origin"
            )
    if np.abs(o).max() > lim["coordinate"]:
        raise SnapshotError("reference_point", o.tolist(), f"must be within {lim['coordinate']:g} m of the origin")
    c = p.mean(axis=0) if n else o
    size = float(np.sqrt(((p - c) ** 2).sum(axis=1)).max(initial=0.0))
    coord = max(float(np.abs(p).max(initial=0.0)), float(np.abs(o).max()))
    if n >= 2:
        lo, hi = lim["grasp_size"]
        if not lo <= size <= hi:
            raise SnapshotError(
                "contacts[*].position",
                f"a grasp of size {size:.4g} m (largest distance of a contact from the contacts' centroid)",
                f"the grasp size must be from {lo:g} to {hi:g} m",
            )
        if coord > lim["coordinate_per_size"] * size:
            raise SnapshotError(
                "contacts[*].position",
                f"coordinates up to {coord:.4g} m for a grasp of size {size:.4g} m",
                f"coordinates must be within {lim['coordinate_per_size']:g} grasp sizes of the origin "
                "(move the origin near the grasp)",
            )
        dist = float(np.sqrt(((o - c) ** 2).sum()))
        if dist > lim["reference_distance"] * size:
            raise SnapshotError(
                "reference_point",
                f"{o.tolist()}, {dist:.4g} m from the contacts' centroid",
                f"must be within {lim['reference_distance']:g} grasp sizes "
                f"({lim['reference_distance'] * size:.4g} m) of it",
            )
    for i in range(n):
        big = float(np.abs(snap.forces[i]).max())  # the norm without overflow
        norm = big * float(np.sqrt(((snap.forces[i] / big) ** 2).sum())) if big > 0.0 else 0.0
        if norm > lim["force"]:
            raise SnapshotError(
                f"contacts[{i}].force", f"|f| = {norm:.4g} N", f"must be at most {lim['force']:g} N in magnitude"
            )
    fmax = snap.max_force
    for i in range(n if fmax is not None else 0):
        if not lim["min_max_force"] <= fmax[i] <= lim["force"]:
            raise SnapshotError(
                f"contacts[{i}].max_force",
                float(fmax[i]),
                f"must be from {lim['min_max_force']:g} to {lim['force']:g} N",
            )
    for i in range(n):
        if snap.friction[i] > lim["friction"]:
            raise SnapshotError(
                f"contacts[{i}].friction", float(snap.friction[i]), f"must be at most {lim['friction']:g}"
            )
    k = snap.stiffness
    lo, hi = lim["stiffness"]
    for i in range(n):
        if not (lo <= k[i].min() and k[i].max() <= hi):
            raise SnapshotError(
                f"contacts[{i}].stiffness", k[i].tolist(), f"both [k_t, k_n] must be from {lo:g} to {hi:g} N/m"
            )
    if n and k.max() > lim["stiffness_ratio"] * k.min():
        i = _argmax_row(k)
        raise SnapshotError(
            f"contacts[{i}].stiffness",
            k[i].tolist(),
            f"may be at most {lim['stiffness_ratio']:g} times the softest contact stiffness ({k.min():.4g} N/m)",
        )
    Rq = snap.joint_stiffness
    if Rq is not None and Rq.size:
        J = snap.hand_jacobian
        jtop = float(np.abs(J).max(initial=0.0))
        unit = (_unit(float(k.max())) if n else 1.0) * _unit(jtop) ** 2
        ratio = lim["joint_stiffness_ratio"]
        d = np.diag(Rq)
        if not (d.max() <= ratio * unit and d.min() * ratio >= unit):
            raise SnapshotError(
                "joint_stiffness",
                Rq.tolist() if Rq.size <= 9 else f"a {Rq.shape[0]}x{Rq.shape[0]} matrix",
                f"its diagonal must be within a factor {ratio:g} of k0 J0^2 = {unit:.4g} N·m/rad (k0 the largest "
                "contact stiffness, J0 the largest hand_jacobian entry); give null for rigid joints",
            )
    w = snap.wrench
    if w is not None:
        if float(np.abs(w[:3]).max()) > lim["force"]:
            raise SnapshotError("wrench", w.tolist(), f"forces must be at most {lim['force']:g} N")
        if float(np.abs(w[3:]).max()) > lim["moment"]:
            raise SnapshotError("wrench", w.tolist(), f"moments must be at most {lim['moment']:g} N·m")
    s = snap.wrench_scale
    lo, hi = lim["wrench_scale"]
    if float(s.min()) < lo or float(s.max()) > hi:
        raise SnapshotError("wrench_scale", s.tolist(), f"every component must be from {lo:g} to {hi:g} (N, N·m)")
    raise AssertionError("nondimensionalise: statistics out of range but no field is")  # pragma: no cover


def _argmax_row(a: np.ndarray) -> int:
    return int(np.unravel_index(np.argmax(a), a.shape)[0])


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
