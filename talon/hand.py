"""Hand descriptions: which parts of an MJCF model are the contacts, motors, palm and object.

A hand description is a small TOML file (format: ``talon/data/hand.schema.json``, JSON Schema
draft 2020-12; a worked example in ``docs/hands.md``) parsed with :mod:`tomllib` into a frozen
:class:`HandDescription`. Every name of a hand's parts lives in its description: the code reads
the ids from it (:func:`talon.model.find_ids`). Shipped hands are ``talon/hands/<name>.toml``
(:func:`shipped_hands`); :func:`load_hand` takes a shipped name or a ``.toml`` file.

Paths inside a description are relative to its file, or ``package:<package>/<path>`` for a file
inside an installed Python package (resolved with :mod:`importlib.resources`).

Every mistake in a file is one :class:`~talon.errors.ConfigError` line naming the file, the key
path (``contacts.geoms[2]``) and what is allowed.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from robustness.errors import MISSING

from .errors import ConfigError

__all__ = [
    "SCHEMA_VERSION",
    "DEFAULT_HAND",
    "HANDS_PACKAGE",
    "Contacts",
    "Motor",
    "Synergy",
    "ObjectPlacement",
    "GraspAcquisition",
    "Attachment",
    "HandDescription",
    "parse_hand",
    "load_hand",
    "shipped_hands",
    "shipped_hand_path",
    "resolve_path",
]

SCHEMA_VERSION = 1
"""The description format this parser reads (the file's ``schema`` key)."""

DEFAULT_HAND = "talon"
"""The hand used when none is named: the paper's Instrumented Talon."""

HANDS_PACKAGE = "talon.hands"
"""The package whose ``*.toml`` files are the shipped hands."""

PACKAGE_PREFIX = "package:"
"""A description path ``package:<package>/<path>`` names a file inside an installed package."""

# Defaults of the closing procedure (the design's; the talon's description sets its own).
DEFAULT_CLOSE_SPEED = 0.5  # [synergy units / s]
DEFAULT_SQUEEZE = 0.05  # [synergy units]
DEFAULT_MAX_CLOSE = 1.5  # [synergy units]
DEFAULT_SETTLE_TIME = 1.0  # [s]


@dataclass(frozen=True)
class Contacts:
    """The contacts to measure: exactly one of ``geoms`` (in contact order) or ``bodies`` (every
    collision geom of each body, bodies in order, geoms in model order)."""

    geoms: tuple[str, ...] | None = None
    bodies: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Motor:
    """One independent coordinate of the hand (one column of ``J``): a position actuator."""

    actuator: str


@dataclass(frozen=True)
class Synergy:
    """The grip synergy: ``ctrl_i = open_i + close_i s`` for the one scalar ``s`` that the
    scenarios and the fixed grip command (ctrl units per synergy unit; one entry per motor)."""

    close: tuple[float, ...]
    open: tuple[float, ...]

    def ctrl(self, s: float) -> tuple[float, ...]:
        """The motors' set-points at synergy value ``s`` (ctrl units)."""
        return tuple(o + c * s for o, c in zip(self.open, self.close, strict=True))


@dataclass(frozen=True)
class ObjectPlacement:
    """The object: the model's own body, where an object from ``--object`` goes, and the
    shipped object used when the model has none.

    Attributes:
        body: The object body in the model (one free joint), or ``None``.
        pose: Where an inserted object's centre of mass goes in the palm frame,
            ``(x, y, z, qw, qx, qy, qz)`` [m, -], or ``None``.
        default_object: A shipped object's name, or ``None``.
    """

    body: str | None = None
    pose: tuple[float, ...] | None = None
    default_object: str | None = None


@dataclass(frozen=True)
class GraspAcquisition:
    """How the grasp is acquired: the model's keyframe (with its own object), or the closing
    procedure (close the synergy at ``close_speed`` from ``open`` until the object is held,
    ``squeeze`` further, settle for at most ``settle_time``; never beyond ``max_close``)."""

    keyframe: str | None = None
    close_speed: float = DEFAULT_CLOSE_SPEED  # [synergy units / s]
    squeeze: float = DEFAULT_SQUEEZE  # [synergy units]
    max_close: float = DEFAULT_MAX_CLOSE  # [synergy units]
    settle_time: float = DEFAULT_SETTLE_TIME  # [s]
    gravity_on_after_close: bool = True


@dataclass(frozen=True)
class Attachment:
    """A hand model shipped without a world (no options, object or actuators: dm_control's Jaco)
    runs attached to a scene file that has them (:func:`talon.attach.attach_hand`).

    Attributes:
        file: The scene MJCF, resolved.
        frame: The scene's frame the hand's top-level bodies are attached to.
        prefix: Prefixed to every name of the hand (the description names the prefixed ones).
    """

    file: Path
    frame: str
    prefix: str


@dataclass(frozen=True)
class HandDescription:
    """One hand (see the module docstring; the fields mirror the TOML keys).

    Attributes:
        name, summary: Shown by ``talon hands``.
        model: The MJCF scene (soft contacts), resolved.
        lumped_model: A hand-written lumped scene, resolved, or ``None`` (then generated).
        palm: The body whose frame is the hand frame.
        contacts, motors, synergy, object, grasp: See their classes.
        joint_labels: Display names of the hand's joints in recordings (motor joints then the
            joints coupled to them), or ``None`` (the model's joint names).
        scene: The scene :attr:`model` is attached to, or ``None`` (:attr:`model` is the scene).
        source: The description file, or ``None`` (made in code).
    """

    name: str
    summary: str
    model: Path
    palm: str
    contacts: Contacts
    motors: tuple[Motor, ...]
    synergy: Synergy
    object: ObjectPlacement = ObjectPlacement()
    grasp: GraspAcquisition = GraspAcquisition()
    lumped_model: Path | None = None
    joint_labels: tuple[str, ...] | None = None
    scene: Attachment | None = None
    source: Path | None = None

    def scene_path(self, contact_model: str) -> Path | None:
        """The hand-written scene file of ``contact_model`` (``"soft"``: :attr:`model`,
        ``"lumped"``: :attr:`lumped_model`), or ``None`` when it must be made (generated, or
        :attr:`model` attached to its :attr:`scene`)."""
        if contact_model == "soft":
            return self.model if self.scene is None else None
        return self.lumped_model


# ---------------------------------------------------------------------- paths
def resolve_path(text: str, base: Path | None, where: str) -> Path:
    """A description's path: relative to the folder ``base``, absolute, or
    ``package:<package>/<path>`` inside an installed package.

    Raises:
        ConfigError: the package is not installed, or the file does not exist (``where`` names
            the file and key).
    """
    if text.startswith(PACKAGE_PREFIX):
        package, _, inner = text[len(PACKAGE_PREFIX) :].partition("/")
        if not package or not inner:
            raise ConfigError(where, text, f"must be {PACKAGE_PREFIX}<package>/<path inside it>")
        path = _package_folder(package, where, text) / inner
    else:
        path = Path(text)
        if not path.is_absolute() and base is not None:
            path = base / path
    if not path.is_file():
        raise ConfigError(where, text, f"must name an existing file (looked for {path})")
    return path


def _package_folder(package: str, where: str, text: str) -> Path:
    """The folder of an installed package; ``talon.models`` also in a checkout used without
    installing (the repository's ``models/``, as :data:`talon.model.MODELS_DIR`)."""
    try:
        folder = Path(str(resources.files(package)))
    except (ModuleNotFoundError, TypeError):
        folder = None
    if package == "talon.models" and (folder is None or not folder.is_dir()):
        folder = Path(__file__).resolve().parents[1] / "models"
    if folder is None:
        raise ConfigError(where, text, f"names package {package!r}, which is not installed")
    return folder


# ---------------------------------------------------------------------- the parser
class _Reader:
    """Typed access to one TOML table with errors naming the file and the key path."""

    def __init__(self, source: str, table: Mapping[str, Any], path: str, allowed: tuple[str, ...]) -> None:
        self.source, self.table, self.path = source, table, path
        unknown = [k for k in table if k not in allowed]
        if unknown:
            key = unknown[0]
            close = difflib.get_close_matches(key, allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(self.where(key), MISSING, f"unknown key{hint}; allowed here: {', '.join(allowed)}")

    def where(self, key: str | int) -> str:
        if isinstance(key, int):
            return f"{self.source}: {self.path}[{key}]"
        return f"{self.source}: {self.path + '.' if self.path else ''}{key}"

    def has(self, key: str) -> bool:
        return key in self.table

    def get(self, key: str, check: Callable[[Any, str], Any], default: Any = MISSING) -> Any:
        if key not in self.table:
            if default is MISSING:
                raise ConfigError(self.where(key), MISSING, "is required")
            return default
        return check(self.table[key], self.where(key))

    def sub(self, key: str, allowed: tuple[str, ...], required: bool = True) -> _Reader | None:
        if key not in self.table:
            if required:
                raise ConfigError(self.where(key), MISSING, f"is required (a table with keys {', '.join(allowed)})")
            return None
        value = self.table[key]
        if not isinstance(value, dict):
            raise ConfigError(self.where(key), value, f"must be a table (keys {', '.join(allowed)})")
        return _Reader(self.source, value, f"{self.path + '.' if self.path else ''}{key}", allowed)


def _string(value: Any, where: str) -> str:
    if not isinstance(value, str) or not value:
        raise ConfigError(where, value, "must be a non-empty string")
    return value


def _number(low: float, strict: bool) -> Callable[[Any, str], float]:
    def check(value: Any, where: str) -> float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if not ok or (value <= low if strict else value < low):
            raise ConfigError(where, value, f"must be a finite number {'>' if strict else '>='} {low:g}")
        return float(value)

    return check


def _finite(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(where, value, "must be a finite number")
    return float(value)


def _bool(value: Any, where: str) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(where, value, "must be true or false")
    return value


def _list(item: Callable[[Any, str], Any], what: str, length: int | None = None, unique: bool = False):
    def check(value: Any, where: str) -> tuple:
        if not isinstance(value, list) or not value or (length is not None and len(value) != length):
            size = f"of {length}" if length is not None else "non-empty"
            raise ConfigError(where, value, f"must be a {size} list of {what}")
        out = tuple(item(v, f"{where}[{i}]") for i, v in enumerate(value))
        if unique:
            for i, v in enumerate(out):
                if v in out[:i]:
                    raise ConfigError(f"{where}[{i}]", v, f"must not repeat an earlier entry (each of {what} once)")
        return out

    return check


_TOP = ("schema", "name", "summary", "model", "lumped_model", "palm", "joint_labels", "scene",
        "contacts", "motors", "synergy", "object", "grasp")  # fmt: skip
_GRASP = ("keyframe", "close_speed", "squeeze", "max_close", "settle_time", "gravity_on_after_close")


def parse_hand(data: Mapping[str, Any], source: str | Path = "<hand>", base: Path | None = None) -> HandDescription:
    """A :class:`HandDescription` from a parsed TOML document.

    Args:
        data: The document (``tomllib.load``'s dict).
        source: What the errors call the file.
        base: The folder that relative paths start from (``None``: the current one).

    Raises:
        ConfigError: an unknown key, a wrong type or value, a missing required key, a missing
            file (the message names ``source``, the key path and what is allowed).
    """
    src = str(source)
    top = _Reader(src, data, "", _TOP)
    version = top.get("schema", lambda v, w: v)
    if isinstance(version, bool) or version != SCHEMA_VERSION:
        raise ConfigError(top.where("schema"), version, f"must be {SCHEMA_VERSION} (the format this talon reads)")
    path = lambda v, w: resolve_path(_string(v, w), base, w)  # noqa: E731

    contacts = top.sub("contacts", ("geoms", "bodies"))
    geoms = contacts.get("geoms", _list(_string, "geom names", unique=True), None)
    bodies = contacts.get("bodies", _list(_string, "body names", unique=True), None)
    if (geoms is None) == (bodies is None):
        raise ConfigError(top.where("contacts"), MISSING, "must have exactly one of geoms, bodies")

    motors_raw = top.get("motors", lambda v, w: v)
    if not isinstance(motors_raw, list) or not motors_raw or not all(isinstance(m, dict) for m in motors_raw):
        raise ConfigError(top.where("motors"), motors_raw, "must be one or more [[motors]] tables")
    motors = tuple(
        Motor(_Reader(src, m, f"motors[{i}]", ("actuator",)).get("actuator", _string)) for i, m in enumerate(motors_raw)
    )
    names = [m.actuator for m in motors]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise ConfigError(top.where("motors") + f"[{i}].actuator", name, "must not repeat an earlier motor")

    syn = top.sub("synergy", ("close", "open"))
    q = len(motors)
    synergy = Synergy(
        close=syn.get("close", _list(_finite, f"{q} numbers, one per motor", q)),
        open=syn.get("open", _list(_finite, f"{q} numbers, one per motor", q), (0.0,) * q),
    )
    if not any(synergy.close):
        raise ConfigError(syn.where("close"), list(synergy.close), "must move at least one motor (a non-zero entry)")

    obj = top.sub("object", ("body", "pose", "default_object"), required=False)
    placement = ObjectPlacement()
    if obj is not None:
        placement = ObjectPlacement(
            body=obj.get("body", _string, None),
            pose=obj.get("pose", _list(_finite, "7 numbers [x, y, z, qw, qx, qy, qz]", 7), None),
            default_object=obj.get("default_object", _string, None),
        )
        if placement.pose is not None and not math.hypot(*placement.pose[3:]) > 0:
            raise ConfigError(obj.where("pose"), list(placement.pose), "must have a non-zero quaternion (qw qx qy qz)")

    grasp = top.sub("grasp", _GRASP, required=False)
    acquisition = GraspAcquisition()
    if grasp is not None:
        acquisition = GraspAcquisition(
            keyframe=grasp.get("keyframe", _string, None),
            close_speed=grasp.get("close_speed", _number(0.0, True), DEFAULT_CLOSE_SPEED),
            squeeze=grasp.get("squeeze", _number(0.0, False), DEFAULT_SQUEEZE),
            max_close=grasp.get("max_close", _number(0.0, True), DEFAULT_MAX_CLOSE),
            settle_time=grasp.get("settle_time", _number(0.0, False), DEFAULT_SETTLE_TIME),
            gravity_on_after_close=grasp.get("gravity_on_after_close", _bool, True),
        )
    scene = top.sub("scene", ("file", "frame", "prefix"), required=False)
    attachment = None
    if scene is not None:
        attachment = Attachment(
            file=scene.get("file", path), frame=scene.get("frame", _string), prefix=scene.get("prefix", _string)
        )
    return HandDescription(
        name=top.get("name", _string),
        summary=top.get("summary", _string, ""),
        model=top.get("model", path),
        lumped_model=top.get("lumped_model", path, None),
        palm=top.get("palm", _string),
        contacts=Contacts(geoms=geoms, bodies=bodies),
        motors=motors,
        synergy=synergy,
        object=placement,
        grasp=acquisition,
        joint_labels=top.get("joint_labels", _list(_string, "joint labels"), None),
        scene=attachment,
        source=None if isinstance(source, str) and source.startswith("<") else Path(source),
    )


def read_hand_file(path: str | Path) -> HandDescription:
    """Parse the description file ``path`` (paths in it are relative to its folder).

    Raises:
        ConfigError: the file is missing, is not TOML, or is not a valid description.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError("hand", str(path), "must be an existing hand description (.toml) file")
    try:
        with path.open("rb") as f:
            data = tomllib.load(f)
    except tomllib.TOMLDecodeError as exn:
        raise ConfigError(str(path), "invalid TOML", f"must be a TOML file ({exn})") from exn
    except OSError as exn:
        raise ConfigError("hand", str(path), f"must be a readable file ({exn.strerror})") from exn
    return parse_hand(data, path, path.parent)


# ---------------------------------------------------------------------- shipped hands
def _hands_folder() -> Path:
    return Path(str(resources.files(HANDS_PACKAGE)))


def shipped_hands() -> tuple[str, ...]:
    """Names of the shipped hands (``talon/hands/*.toml``), the default first, then sorted."""
    names = sorted(p.stem for p in _hands_folder().glob("*.toml"))
    return tuple(sorted(names, key=lambda n: n != DEFAULT_HAND))


def shipped_hand_path(name: str) -> Path:
    """The description file of shipped hand ``name``.

    Raises:
        ConfigError: no shipped hand has that name (lists them).
    """
    path = _hands_folder() / f"{name}.toml"
    if not path.is_file():
        known = shipped_hands()
        close = difflib.get_close_matches(name, known, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError("hand", name, f"must be a shipped hand ({', '.join(known)}) or a .toml file{hint}")
    return path


_CACHE: dict[str, HandDescription] = {}


def load_hand(name_or_path: str | Path | HandDescription | None = None) -> HandDescription:
    """A hand by shipped name (``"talon"``), by description file (a path ending in ``.toml``),
    or as given; ``None`` is the default hand, :data:`DEFAULT_HAND`.

    Shipped hands are parsed once per process (descriptions are immutable).

    Raises:
        ConfigError: an unknown name, a missing or invalid file.
    """
    if isinstance(name_or_path, HandDescription):
        return name_or_path
    text = DEFAULT_HAND if name_or_path is None else str(name_or_path)
    if isinstance(name_or_path, Path) or text.endswith(".toml"):
        return read_hand_file(text)
    if text not in _CACHE:
        _CACHE[text] = read_hand_file(shipped_hand_path(text))
    return _CACHE[text]
