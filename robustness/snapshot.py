"""The grasp snapshot: everything the measures need about one grasp at one instant.

A :class:`GraspSnapshot` is built from numpy arrays (the simulator does this every step) or from
the JSON file format (users' own grasps). It is validated on construction: a bad value raises
:class:`~robustness.errors.SnapshotError` naming the field in the file format
(``contacts[2].friction``), the value and what is allowed. SI units and the world frame throughout.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import SnapshotError, _short

__all__ = [
    "GraspSnapshot",
    "load_snapshot",
    "FRICTION_MODELS",
    "MAX_FILE_BYTES",
    "PYRAMID_SIDES_RANGE",
    "paper_grasp_path",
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

MAX_FILE_BYTES = 64 * 1024 * 1024
"""Largest snapshot file :func:`load_snapshot` reads [bytes] (64 MiB: a 14-contact grasp takes
a few kB; the cap keeps a wrong path, a device or a runaway file from filling the memory)."""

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
            raise SnapshotError("friction_model", self.friction_model, f"must be one of {FRICTION_MODELS}")
        sides = self.pyramid_sides
        lo, hi = PYRAMID_SIDES_RANGE
        if isinstance(sides, bool) or not isinstance(sides, (int, np.integer)) or not lo <= sides <= hi:
            raise SnapshotError("pyramid_sides", sides, f"must be an integer from {lo} to {hi}")
        set_(self, "pyramid_sides", int(sides))
        length = self.characteristic_length
        if length is not None:
            if isinstance(length, bool) or not isinstance(length, (int, float, np.number)) or not 0 < length < np.inf:
                raise SnapshotError("characteristic_length", length, "must be a finite number > 0 m, or absent")
            set_(self, "characteristic_length", float(length))
        for a in vars(self).values():  # immutable after validation
            if isinstance(a, np.ndarray):
                a.flags.writeable = False

    @classmethod
    def _trusted(cls, **fields: Any) -> GraspSnapshot:
        """A snapshot of validated arrays, unchecked (the engine's derived grasps); give every field."""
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
        (see :func:`load_snapshot`, whose parser records them).
        """
        if not isinstance(data, dict):
            raise SnapshotError("(top level)", type(data).__name__, "must be a JSON object")
        _check_keys(data, _TOP_FIELDS, "")
        contacts = data.get("contacts")
        if not isinstance(contacts, list):
            raise SnapshotError("contacts", _describe(contacts), "must be a list of contact objects")
        cols: dict[str, list] = {k: [] for k in _CONTACT_FIELDS}
        for i, c in enumerate(contacts):
            if not isinstance(c, dict):
                raise SnapshotError(f"contacts[{i}]", _describe(c), "must be an object")
            _check_keys(c, _CONTACT_FIELDS, f"contacts[{i}].")
            for key in ("position", "normal", "force", "friction"):
                if key not in c:
                    raise SnapshotError(f"contacts[{i}].{key}", None, "required field is missing")
                cols[key].append(_contact_value(c[key], f"contacts[{i}].{key}", 1 if key == "friction" else 3))
            stiff = c.get("stiffness", [1.0, 1.0])
            if stiff is None:
                raise SnapshotError(f"contacts[{i}].stiffness", None, "must be [k_t, k_n] in N/m, or left out")
            cols["stiffness"].append(_contact_value(stiff, f"contacts[{i}].stiffness", 2))
            cols["max_force"].append(
                None if c.get("max_force") is None else _contact_value(c["max_force"], f"contacts[{i}].max_force", 1)
            )
        n = len(contacts)
        have_fmax = [m is not None for m in cols["max_force"]]
        if any(have_fmax) and not all(have_fmax):
            i = have_fmax.index(False)
            raise SnapshotError(f"contacts[{i}].max_force", None, "give max_force for every contact or for none")
        model = data.get("friction_model", "elliptic")
        if not isinstance(model, str):
            raise SnapshotError("friction_model", _describe(model), f"must be one of {FRICTION_MODELS}")
        sides = data.get("pyramid_sides", DEFAULT_PYRAMID_SIDES)
        if not isinstance(sides, int) or isinstance(sides, bool):
            raise SnapshotError(
                "pyramid_sides", _describe(sides), "must be an integer from {} to {}".format(*PYRAMID_SIDES_RANGE)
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


def load_snapshot(path: str | Path) -> GraspSnapshot:
    """Read a grasp snapshot JSON file.

    Only a regular file of at most :data:`MAX_FILE_BYTES` is read: the path is checked with
    ``stat`` before it is opened (a FIFO or a device is never opened, so ``/dev/zero`` or a pipe
    with no writer cannot block or fill the memory), opened non-blocking and checked again on
    the open descriptor. The JSON parser rejects ``NaN``/``Infinity``, numbers beyond the float
    range (``1e400``, a 400-digit integer) and keys given twice in one object, naming the field.

    Raises:
        SnapshotError: the file is missing, is not a regular file, is too large, is not JSON, or
            a field is invalid.
    """
    return GraspSnapshot.from_dict(parse_snapshot_text(_read_bounded(Path(path)), str(path)))


def parse_snapshot_text(text: str, name: str = "(text)") -> Any:
    """Parse snapshot JSON text strictly (see :func:`load_snapshot`) into plain Python values."""
    try:
        return json.loads(
            text,
            object_pairs_hook=_JsonObject.from_pairs,
            parse_int=_parse_int,
            parse_constant=_parse_constant,
            parse_float=_parse_float,
        )
    except json.JSONDecodeError as exn:
        raise SnapshotError("(file)", name, f"must be valid JSON (line {exn.lineno}: {exn.msg})") from exn
    except RecursionError as exn:
        raise SnapshotError("(file)", name, "must be JSON nested less deeply") from exn


_FILE_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO, a named pipe"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _check_regular(st: os.stat_result, path: Path) -> None:
    if not stat.S_ISREG(st.st_mode):
        kind = next((name for test, name in _FILE_KINDS if test(st.st_mode)), "not a regular file")
        raise SnapshotError("(file)", str(path), f"must be a regular file (it is {kind})")


def _read_bounded(path: Path) -> str:
    """The text of a regular file of at most MAX_FILE_BYTES, never opening anything else."""
    cap = f"{MAX_FILE_BYTES // (1024 * 1024)} MB"
    try:
        st = os.stat(path)
    except (OSError, ValueError) as exn:
        reason = exn.strerror if isinstance(exn, OSError) else str(exn)
        raise SnapshotError("(file)", str(path), f"must be a readable file ({reason})") from exn
    _check_regular(st, path)
    if st.st_size > MAX_FILE_BYTES:
        raise SnapshotError("(file)", str(path), f"must be at most {cap} (it has {st.st_size} bytes)")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except OSError as exn:
        raise SnapshotError("(file)", str(path), f"must be a readable file ({exn.strerror})") from exn
    try:
        _check_regular(os.fstat(fd), path)  # the path may have been replaced between stat and open
        chunks, size = [], 0
        while size <= MAX_FILE_BYTES:
            chunk = os.read(fd, min(1 << 20, MAX_FILE_BYTES + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exn:
        raise SnapshotError("(file)", str(path), f"must be a readable file ({exn.strerror})") from exn
    finally:
        os.close(fd)
    if size > MAX_FILE_BYTES:
        raise SnapshotError("(file)", str(path), f"must be at most {cap} (it grew while being read)")
    data = b"".join(chunks)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exn:
        raise SnapshotError("(file)", str(path), f"must be UTF-8 JSON text (byte {exn.start} is not)") from exn


class _JsonObject(dict):
    """A parsed JSON object that remembers the keys given more than once (``duplicates``)."""

    duplicates: list

    @classmethod
    def from_pairs(cls, pairs: list) -> _JsonObject:
        obj = cls()
        obj.duplicates = []
        for key, value in pairs:
            if key in obj:
                obj.duplicates.append((key, obj[key], value))
            obj[key] = value
        return obj


class _Unrepresentable:
    """A JSON number (or NaN/Infinity) that is not a finite float, kept as text so that validation
    names its field."""

    def __init__(self, text: str, why: str) -> None:
        self.text = text if len(text) <= 40 else f"{text[:20]}...({len(text)} characters)"
        self.why = why

    def __repr__(self) -> str:
        return f"{self.text} ({self.why})"


_INT_DIGITS = 400
"""Longest integer literal converted exactly; longer ones exceed the float range anyway."""


def _parse_int(text: str) -> int | _Unrepresentable:
    digits = len(text) - (text[0] == "-")
    if digits > _INT_DIGITS or abs(value := int(text)) > _FLOAT_MAX:
        return _Unrepresentable(text, "beyond the float range")
    return value


def _parse_float(text: str) -> float | _Unrepresentable:
    value = float(text)
    if not math.isfinite(value):
        return _Unrepresentable(text, "beyond the float range")
    return value


def _parse_constant(text: str) -> _Unrepresentable:
    return _Unrepresentable(text, "not a finite number")


_FLOAT_MAX = float(np.finfo(float).max)


def _check_keys(obj: dict, allowed: set, prefix: str) -> None:
    """No key of a JSON object (at path ``prefix``) given twice (see :class:`_JsonObject`) or unknown."""
    for key, first, second in getattr(obj, "duplicates", ()):
        raise SnapshotError(
            f"{prefix}{key}", f"{_describe(first)} and then {_describe(second)}", "each key may appear only once"
        )
    unknown = sorted(set(obj) - allowed)
    if unknown:
        raise SnapshotError(f"{prefix}{unknown[0]}", obj[unknown[0]], f"unknown field; allowed: {sorted(allowed)}")


def _describe(value: Any) -> str:
    """A JSON value as the message shows it: its kind for the values that are not numbers."""
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, str):
        return f"a string ({json.dumps(value)[:60]})"
    if value is None:
        return "null"
    if isinstance(value, dict):
        return "an object"
    return repr(value) if not isinstance(value, list) else f"a list {_short(value, 60)}"


_MAX_DEPTH = 3
"""Deepest nesting of lists accepted in a numeric field (a matrix has two levels) [-]."""


def _strict_numbers(value: Any, name: str, where: str = "") -> Any:
    """``value`` (a JSON number or nested lists of them) as floats, or SnapshotError naming ``name``
    for anything else: a string, a boolean, null, an object, NaN/Infinity, beyond the float range."""
    if isinstance(value, list):
        if where.count("[") >= _MAX_DEPTH:  # a matrix is two levels deep: no deep recursion
            raise SnapshotError(name, f"lists nested deeper than {_MAX_DEPTH} at {where}", "must be numbers")
        return [_strict_numbers(v, name, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        at = f" at {where}" if where else ""
        if isinstance(value, np.ndarray):
            return _strict_numbers(value.tolist(), name, where)
        if isinstance(value, _Unrepresentable):
            raise SnapshotError(name, f"{value!r}{at}", "must be a finite number")
        raise SnapshotError(name, f"{_describe(value)}{at}", "must be a number (a JSON number, not in quotes)")
    x = float(value)
    if not math.isfinite(x):
        raise SnapshotError(name, f"{x!r}{f' at {where}' if where else ''}", "must be finite (no NaN or inf)")
    return x


def paper_grasp_path() -> Path:
    """Path of the paper's reconstructed Instrumented Talon grasp shipped with the package."""
    return Path(__file__).parent / "data" / "paper_talon_grasp.json"


# ---------------------------------------------------------------------- helpers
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
    a = _array(_strict_numbers(value, name), name)
    if a.size != size or a.ndim != (0 if size == 1 else 1):
        want = "a number" if size == 1 else f"a list of {size} numbers"
        raise SnapshotError(name, value, f"must be {want}")
    return a.item() if size == 1 else a.tolist()


def _json_array(value: Any, name: str) -> Any:
    return None if value is None else _array(_strict_numbers(value, name), name)
