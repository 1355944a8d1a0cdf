"""The grasp snapshot: everything the measures need about one grasp at one instant.

A :class:`GraspSnapshot` is built from numpy arrays (the simulator does this every step) or from
the JSON file format (users' own grasps). It is validated on construction: a bad value raises
:class:`~robustness.errors.SnapshotError` naming the field in the file format
(``contacts[2].friction``), the value and what is allowed. SI units and the world frame throughout.
:meth:`GraspSnapshot.build` with ``skip_checks=True`` is the documented fast path for producers
that have checked their arrays already.

The JSON text is parsed by :mod:`robustness.strict_json`; files are read by
:mod:`robustness.snapshot_file` (:func:`~robustness.snapshot_file.load_snapshot`).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import MISSING, SnapshotError, did_you_mean
from .strict_json import check_keys, describe, strict_numbers

__all__ = [
    "GraspSnapshot",
    "DEFAULT_PYRAMID_SIDES",
    "FRICTION_MODELS",
    "NORMAL_MIN_NORM",
    "PYRAMID_SIDES_RANGE",
    "SYMMETRY_RTOL",
]

FRICTION_MODELS = ("elliptic", "pyramidal")
"""Friction cone models: the exact cone, or MuJoCo-style inscribed pyramid (see README)."""

NORMAL_MIN_NORM = 1e-12
"""Smallest accepted norm of a given contact normal before normalisation [same unit as given]."""

SYMMETRY_RTOL = 1e-9
"""Relative tolerance for the symmetry of ``joint_stiffness`` [-]."""

DEFAULT_PYRAMID_SIDES = 4
"""Sides of the friction pyramid, as MuJoCo's ``cone="pyramidal"`` for condim 3 [-]."""

PYRAMID_SIDES_RANGE = (3, 256)
"""Accepted numbers of sides of the friction pyramid, inclusive [-]: 3 is the fewest that make a
cone; at 256 the inscribed pyramid is within 0.008 % of the elliptic cone (cos(pi/256)) and the
force-limit polytope already has about k^2/4 = 16,384 facets per contact, so more sides only
cost memory and time (10^7 sides would need gigabytes)."""

_CONTACT_FIELDS = {"position", "normal", "force", "friction", "max_force", "stiffness"}
_TOP_FIELDS = {
    "contacts",
    "reference_point",
    "hand_jacobian",
    "joint_stiffness",
    "wrench",
    "wrench_scale",
    "friction_model",
    "pyramid_sides",
    "characteristic_length",
}


@dataclass(frozen=True, eq=False)
class GraspSnapshot:
    """One grasp at one instant, validated.

    Attributes:
        positions: Contact points ``c_i``. Shape (n, 3) [m].
        normals: Unit inward normals. Shape (n, 3) [-].
        forces: Force of the hand on the object at each contact, world frame. Shape (n, 3) [N].
        friction: Coulomb friction coefficients ``mu_i > 0``. Shape (n,) [-].
        max_force: Force limits ``f_i,max > 0``, or ``None`` (then PCR/PGR cannot be computed).
            Shape (n,) [N].
        stiffness: Contact stiffness ``(k_t, k_n)`` per contact, both > 0. Shape (n, 2) [N/m].
        reference_point: Point ``o`` about which moments are taken. Shape (3,) [m].
        hand_jacobian: World-frame hand Jacobian: rows ``3i..3i+2`` are the velocity [m/s] of
            the hand's material point at contact ``i`` per unit joint velocity [rad/s]; ``q``
            columns, possibly zero. Shape (3n, q) [m/rad].
        joint_stiffness: Servo stiffness ``R_q``, symmetric positive definite, or ``None`` for
            rigid joints. Shape (q, q) [N·m/rad].
        wrench: External wrench on the object about ``reference_point``, forces first, or
            ``None`` to estimate it from the contact forces, ``-G t``. Shape (6,) [N, N·m].
        wrench_scale: Nominal disturbance magnitudes ``s``; disturbances are measured as
            ``diag(s)^-1 dw``. Shape (6,) [N, N·m].
        friction_model: ``"elliptic"`` or ``"pyramidal"``.
        pyramid_sides: Number of sides of the friction pyramid (pyramidal model only), from 3
            to 256 (:data:`PYRAMID_SIDES_RANGE`).
        characteristic_length: Length dividing the moments in the classical metrics (ε, σ(G)),
            > 0, or ``None`` for their default, the largest contact distance from
            ``reference_point`` [m].

    Every array is a read-only copy: a validated snapshot cannot be changed afterwards
    (``snap.forces[0, 0] = nan`` raises ``ValueError``); :meth:`replace` makes a new one.
    """

    positions: np.ndarray
    normals: np.ndarray
    forces: np.ndarray
    friction: np.ndarray
    max_force: np.ndarray | None = None
    stiffness: np.ndarray | None = None
    reference_point: np.ndarray | None = None
    hand_jacobian: np.ndarray | None = None
    joint_stiffness: np.ndarray | None = None
    wrench: np.ndarray | None = None
    wrench_scale: np.ndarray | None = None
    friction_model: str = "elliptic"
    pyramid_sides: int = DEFAULT_PYRAMID_SIDES
    characteristic_length: float | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        positions = _array(self.positions, "position", per_contact=True)
        n = positions.shape[0] if positions.ndim == 2 else -1
        if positions.ndim != 2 or positions.shape[1] != 3:
            raise SnapshotError("contacts[*].position", _shape(positions), "shape must be (n, 3)")
        set_(self, "positions", positions)
        set_(self, "normals", _normals(self.normals, n))
        set_(self, "forces", _shaped(self.forces, "force", (n, 3), per_contact=True))
        set_(self, "friction", _positive_per_contact(self.friction, n, "friction"))
        if self.max_force is not None:
            set_(self, "max_force", _positive_per_contact(self.max_force, n, "max_force"))
        if self.stiffness is None:
            set_(self, "stiffness", np.ones((n, 2)))
        else:
            k = _shaped(self.stiffness, "stiffness", (n, 2), per_contact=True)
            for i in np.flatnonzero((k <= 0.0).any(axis=1)):
                raise SnapshotError(f"contacts[{i}].stiffness", k[i].tolist(), "both [k_t, k_n] must be > 0 N/m")
            set_(self, "stiffness", k)
        if self.reference_point is None:
            ref = positions.mean(axis=0) if n > 0 else np.zeros(3)
        else:
            ref = _shaped(self.reference_point, "reference_point", (3,))
        set_(self, "reference_point", ref)
        set_(self, "hand_jacobian", _jacobian(self.hand_jacobian, n))
        q = self.hand_jacobian.shape[1]
        set_(self, "joint_stiffness", _joint_stiffness(self.joint_stiffness, q))
        if self.wrench is not None:
            set_(self, "wrench", _shaped(self.wrench, "wrench", (6,), ": [fx, fy, fz, mx, my, mz]"))
        if self.wrench_scale is None:
            set_(self, "wrench_scale", np.ones(6))
        else:
            s = _array(self.wrench_scale, "wrench_scale")
            if s.shape != (6,) or (s <= 0.0).any():
                raise SnapshotError("wrench_scale", s.tolist(), "must be 6 numbers > 0")
            set_(self, "wrench_scale", s)
        if not isinstance(self.friction_model, str) or self.friction_model not in FRICTION_MODELS:
            raise SnapshotError("friction_model", describe(self.friction_model), _one_of(self.friction_model))
        sides = self.pyramid_sides
        lo, hi = PYRAMID_SIDES_RANGE
        if isinstance(sides, bool) or not isinstance(sides, (int, np.integer)) or not lo <= sides <= hi:
            raise SnapshotError("pyramid_sides", sides, f"must be an integer from {lo} to {hi}")
        set_(self, "pyramid_sides", int(sides))
        length = self.characteristic_length
        if length is not None:
            number = isinstance(length, (int, float, np.number)) and not isinstance(length, bool)
            if not number or not 0 < length < np.inf:
                shown = str(length) if number else describe(length)
                raise SnapshotError("characteristic_length", shown, "must be a finite number > 0 m, or left out")
            set_(self, "characteristic_length", float(length))
        for a in vars(self).values():  # immutable after validation
            if isinstance(a, np.ndarray):
                a.flags.writeable = False

    @classmethod
    def build(
        cls,
        *,
        positions: np.ndarray,
        normals: np.ndarray,
        forces: np.ndarray,
        friction: np.ndarray,
        max_force: np.ndarray | None,
        stiffness: np.ndarray,
        reference_point: np.ndarray,
        hand_jacobian: np.ndarray,
        joint_stiffness: np.ndarray | None,
        wrench: np.ndarray | None,
        wrench_scale: np.ndarray,
        friction_model: str,
        pyramid_sides: int,
        characteristic_length: float | None,
        skip_checks: bool = False,
    ) -> GraspSnapshot:
        """A snapshot of every field given explicitly, validated unless ``skip_checks``.

        For producers of whole grasps at a high rate (a simulator at every step, the engine's
        scaled copy of a grasp) that have checked their arrays already, as ``mujoco.rollout``'s
        ``skip_checks``. With ``skip_checks=False`` it is the constructor (every field checked,
        every array copied and made read-only).

        With ``skip_checks=True`` nothing is checked or copied: the fields are the snapshot's as
        given, and the caller promises that they are what validation would have made of them:

        * every array float64 of the documented shape (``n`` contacts, ``q`` joints): positions,
          normals, forces (n, 3), friction (n,), max_force (n,) or ``None``, stiffness (n, 2),
          reference_point (3,), hand_jacobian (3n, q), joint_stiffness (q, q) or ``None``,
          wrench (6,) or ``None``, wrench_scale (6,);
        * every value finite; normals of unit length; friction, max_force, stiffness and
          wrench_scale > 0; joint_stiffness symmetric positive definite;
        * friction_model one of :data:`FRICTION_MODELS`, pyramid_sides an ``int`` within
          :data:`PYRAMID_SIDES_RANGE`, characteristic_length a finite ``float`` > 0 or ``None``;
        * the arrays are not changed afterwards (make them read-only, as a validated
          snapshot's are: the snapshot shares them).

        A broken promise is not detected here; the measures then compute from wrong data.

        Raises:
            SnapshotError: ``skip_checks=False`` and a field is invalid.
        """
        fields = {
            "positions": positions,
            "normals": normals,
            "forces": forces,
            "friction": friction,
            "max_force": max_force,
            "stiffness": stiffness,
            "reference_point": reference_point,
            "hand_jacobian": hand_jacobian,
            "joint_stiffness": joint_stiffness,
            "wrench": wrench,
            "wrench_scale": wrench_scale,
            "friction_model": friction_model,
            "pyramid_sides": pyramid_sides,
            "characteristic_length": characteristic_length,
        }
        if not skip_checks:
            return cls(**fields)
        snap = object.__new__(cls)
        snap.__dict__.update(fields)
        return snap

    # ------------------------------------------------------------------ sizes
    @property
    def n_contacts(self) -> int:
        """Number of contacts ``n``."""
        return self.positions.shape[0]

    @property
    def n_joints(self) -> int:
        """Number of controllable (coupled) joint coordinates ``q``."""
        return self.hand_jacobian.shape[1]

    @property
    def rigid_joints(self) -> bool:
        """True when the joints are rigid (``R_q -> inf``)."""
        return self.joint_stiffness is None

    # ------------------------------------------------------------------ JSON
    @classmethod
    def from_dict(cls, data: Any) -> GraspSnapshot:
        """Build from the JSON file format (a parsed ``dict``); unknown fields are errors.

        Numbers must be JSON numbers (a string such as ``"0.78"`` or a boolean is an error, not
        a number), finite and within the float range; a key given twice in one object is an error
        (see :func:`robustness.snapshot_file.load_snapshot`, whose parser records them).
        """
        if not isinstance(data, dict):
            raise SnapshotError("(top level)", describe(data), "must be a JSON object")
        check_keys(data, _TOP_FIELDS, "")
        contacts = data.get("contacts")
        if not isinstance(contacts, list):
            raise SnapshotError("contacts", describe(contacts), "must be a list of contact objects")
        cols: dict[str, list] = {k: [] for k in _CONTACT_FIELDS}
        for i, c in enumerate(contacts):
            if not isinstance(c, dict):
                raise SnapshotError(f"contacts[{i}]", describe(c), "must be an object")
            check_keys(c, _CONTACT_FIELDS, f"contacts[{i}].")
            for key in ("position", "normal", "force", "friction"):
                if key not in c:
                    raise SnapshotError(
                        f"contacts[{i}].{key}", MISSING, f"required field is missing ({_REQUIRED[key]})"
                    )
                cols[key].append(_contact_value(c[key], f"contacts[{i}].{key}", 1 if key == "friction" else 3))
            stiff = c.get("stiffness", [1.0, 1.0])
            if stiff is None:
                raise SnapshotError(f"contacts[{i}].stiffness", "null", "must be [k_t, k_n] in N/m, or left out")
            cols["stiffness"].append(_contact_value(stiff, f"contacts[{i}].stiffness", 2))
            cols["max_force"].append(
                None if c.get("max_force") is None else _contact_value(c["max_force"], f"contacts[{i}].max_force", 1)
            )
        n = len(contacts)
        have_fmax = [m is not None for m in cols["max_force"]]
        if any(have_fmax) and not all(have_fmax):
            i = have_fmax.index(False)
            every = "give max_force for every contact or for none"
            if "max_force" in contacts[i]:
                raise SnapshotError(f"contacts[{i}].max_force", "null", every)
            raise SnapshotError(f"contacts[{i}].max_force", MISSING, f"missing; {every}")
        model = data.get("friction_model", "elliptic")
        if not isinstance(model, str):
            raise SnapshotError("friction_model", describe(model), _one_of(model))
        sides = data.get("pyramid_sides", DEFAULT_PYRAMID_SIDES)
        if not isinstance(sides, int) or isinstance(sides, bool):
            raise SnapshotError(
                "pyramid_sides", describe(sides), "must be an integer from {} to {}".format(*PYRAMID_SIDES_RANGE)
            )
        return cls(
            positions=np.reshape(np.asarray(cols["position"], dtype=float), (n, 3)),
            normals=np.reshape(np.asarray(cols["normal"], dtype=float), (n, 3)),
            forces=np.reshape(np.asarray(cols["force"], dtype=float), (n, 3)),
            friction=np.asarray(cols["friction"], dtype=float).reshape(n),
            max_force=np.asarray(cols["max_force"], dtype=float).reshape(n) if n and all(have_fmax) else None,
            stiffness=np.reshape(np.asarray(cols["stiffness"], dtype=float), (n, 2)),
            reference_point=_json_array(data.get("reference_point"), "reference_point"),
            hand_jacobian=_json_array(data.get("hand_jacobian"), "hand_jacobian"),  # absent or []: no joint
            joint_stiffness=_json_array(data.get("joint_stiffness"), "joint_stiffness"),
            wrench=_json_array(data.get("wrench"), "wrench"),
            wrench_scale=_json_array(data.get("wrench_scale"), "wrench_scale"),
            friction_model=model,
            pyramid_sides=sides,
            characteristic_length=data.get("characteristic_length"),
        )

    def to_dict(self) -> dict[str, Any]:
        """The JSON file format (plain Python lists and floats)."""
        contacts = []
        for i in range(self.n_contacts):
            c: dict[str, Any] = {
                "position": self.positions[i].tolist(),
                "normal": self.normals[i].tolist(),
                "force": self.forces[i].tolist(),
                "friction": float(self.friction[i]),
            }
            if self.max_force is not None:
                c["max_force"] = float(self.max_force[i])
            c["stiffness"] = self.stiffness[i].tolist()
            contacts.append(c)
        out: dict[str, Any] = {
            "contacts": contacts,
            "reference_point": self.reference_point.tolist(),
            "hand_jacobian": self.hand_jacobian.tolist(),
            "joint_stiffness": None if self.joint_stiffness is None else self.joint_stiffness.tolist(),
            "wrench": None if self.wrench is None else self.wrench.tolist(),
            "wrench_scale": self.wrench_scale.tolist(),
            "friction_model": self.friction_model,
        }
        if self.friction_model == "pyramidal":
            out["pyramid_sides"] = self.pyramid_sides
        if self.characteristic_length is not None:
            out["characteristic_length"] = self.characteristic_length
        return out

    def to_json(self, path: str | Path | None = None, indent: int = 1) -> str:
        """Serialise to the JSON file format; also write it to ``path`` when given."""
        text = json.dumps(self.to_dict(), indent=indent)
        if path is not None:
            Path(path).write_text(text + "\n")
        return text

    def replace(self, **changes: Any) -> GraspSnapshot:
        """A copy with some fields changed (validated again)."""
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}
        fields.update(changes)
        return GraspSnapshot(**fields)


# ---------------------------------------------------------------------- helpers
_REQUIRED = {
    "position": "[x, y, z] in m",
    "normal": "[nx, ny, nz], pointing into the object",
    "force": "[fx, fy, fz] in N",
    "friction": "a number > 0",
}
"""What each required per-contact key holds, for the message when it is missing."""


def _one_of(model: Any) -> str:
    """What ``friction_model`` accepts, with the nearest model when ``model`` is a near miss."""
    hint = did_you_mean(model, FRICTION_MODELS)
    return f"must be one of: {', '.join(FRICTION_MODELS)}" + (f" ({hint})" if hint else "")


def _shape(a: np.ndarray) -> str:
    return f"shape {a.shape}"


def _array(value: Any, name: str, per_contact: bool = False) -> np.ndarray:
    label = f"contacts[*].{name}" if per_contact else name
    kind = value.dtype.kind if isinstance(value, np.ndarray) else None
    if kind is not None and kind not in "fiu":  # booleans, strings, objects are not numbers
        raise SnapshotError(label, f"an array of dtype {value.dtype}", "must be numbers (a float or integer array)")
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as exn:
        raise SnapshotError(label, value, "must be numbers") from exn
    if not np.isfinite(a).all():
        bad = np.argwhere(~np.isfinite(a))[0]
        where = f"contacts[{bad[0]}].{name}" if per_contact and a.ndim >= 1 else label
        raise SnapshotError(where, a[tuple(bad)].item(), "must be finite (no NaN or inf)")
    return a


def _shaped(value: Any, name: str, shape: tuple, what: str = "", per_contact: bool = False) -> np.ndarray:
    """``value`` as a float array of shape ``shape`` (``what``: the components, for the message)."""
    a = _array(value, name, per_contact)
    if a.shape != shape:
        raise SnapshotError(f"contacts[*].{name}" if per_contact else name, _shape(a), f"shape must be {shape}{what}")
    return a


def _normals(value: Any, n: int) -> np.ndarray:
    a = _shaped(value, "normal", (n, 3), per_contact=True)
    # Divide by the largest component first: the squares of a normal given as 1e155 * u
    # would overflow (and of 1e-170 * u underflow) before the square root.
    big = np.abs(a).max(axis=1, initial=0.0)
    u = a / np.maximum(big, _TINY)[:, None]  # a zero normal stays zero
    length = np.sqrt((u * u).sum(axis=1))
    for i in np.flatnonzero(length * big < NORMAL_MIN_NORM):
        raise SnapshotError(f"contacts[{i}].normal", a[i].tolist(), "must be a non-zero vector")
    return u / length[:, None]


_TINY = float(np.finfo(float).tiny)


def _positive_per_contact(value: Any, n: int, name: str) -> np.ndarray:
    a = _array(value, name, per_contact=True).reshape(-1)
    if a.shape != (n,):
        raise SnapshotError(f"contacts[*].{name}", _shape(a), f"must have one value per contact ({n})")
    for i in np.flatnonzero(a <= 0.0):
        raise SnapshotError(f"contacts[{i}].{name}", float(a[i]), "must be > 0")
    return a


def _jacobian(value: Any, n: int) -> np.ndarray:
    a = np.zeros((3 * n, 0)) if value is None else _array(value, "hand_jacobian")
    if a.ndim == 1 and a.size == 0:  # []: no joint
        a = a.reshape(3 * n, 0)
    if a.ndim != 2 or a.shape[0] != 3 * n:
        raise SnapshotError("hand_jacobian", _shape(a), f"must have 3n = {3 * n} rows of q numbers each")
    return a


def _joint_stiffness(value: Any, q: int) -> np.ndarray | None:
    if value is None:
        return None
    a = _array(value, "joint_stiffness")
    if q == 0 and a.size == 0:  # no controllable joint: [] and [[]] both spell the 0x0 matrix
        return a.reshape(0, 0)
    if a.shape != (q, q):
        raise SnapshotError("joint_stiffness", _shape(a), f"must be a {q}x{q} matrix (q = hand_jacobian columns)")
    if q > 1 and np.abs(a - a.T).max() > SYMMETRY_RTOL * max(np.abs(a).max(), _TINY):
        raise SnapshotError("joint_stiffness", a.tolist(), "must be symmetric")
    smallest = a[0, 0] if q == 1 else np.linalg.eigvalsh(a)[0]  # one joint (the usual case): no LAPACK
    if not smallest > 0.0:
        raise SnapshotError(
            "joint_stiffness", a.tolist(), f"must be positive definite (smallest eigenvalue {smallest:.3g})"
        )
    return a


def _contact_value(value: Any, name: str, size: int) -> Any:
    """Check one per-contact JSON value has the right size and is numeric, finite."""
    a = _array(strict_numbers(value, name), name)
    if a.size != size or a.ndim != (0 if size == 1 else 1):
        want = "a number" if size == 1 else f"a list of {size} numbers"
        raise SnapshotError(name, value, f"must be {want}")
    return a.item() if size == 1 else a.tolist()


def _json_array(value: Any, name: str) -> Any:
    return None if value is None else _array(strict_numbers(value, name), name)
