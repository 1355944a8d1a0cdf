"""The object description: its dataclass, the TOML parser, the shipped objects.

The format (``docs/objects.md``; the JSON Schema ``talon/data/object.schema.json``)::

    schema = 1
    name = "block-1kg"
    shape = "box"                 # box | cylinder | sphere | ellipsoid | capsule | mesh
    size = [0.052, 0.0085, 0.06]  # MuJoCo's size convention (half-sizes; radius, half-length) [m]
    mass = 1.0                    # [kg], or density = ... [kg/m^3] (exactly one)
    friction = 0.78               # Coulomb mu with the pads [-]

``shape = "mesh"`` takes ``mesh = "file.obj"`` (relative to the description file, or
``package:<dist>/<path>``) or ``vertices = [[x, y, z], ...]`` [m] instead of ``size``; MuJoCo
collides with its convex hull and computes mass and inertia from it. Mass and inertia always come
from the geometry and the mass or density (MuJoCo computes them; no hand-set inertia).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..hand import resolve_path as hand_path

__all__ = [
    "OBJECTS_DIR",
    "SCHEMA_VERSION",
    "SHAPES",
    "SIZE_LENGTHS",
    "DEFAULT_OBJECT",
    "ObjectDescription",
    "parse_object",
    "load_object",
    "shipped_objects",
    "resolve_path",
]

OBJECTS_DIR = Path(__file__).resolve().parent
"""The shipped object descriptions (package ``talon.objects``)."""

SCHEMA_VERSION = 1
"""The object format's version (the ``schema`` key)."""

SIZE_LENGTHS = {"box": 3, "cylinder": 2, "sphere": 1, "ellipsoid": 3, "capsule": 2}
"""Number of ``size`` entries per primitive shape (MuJoCo's convention)."""

SHAPES = (*SIZE_LENGTHS, "mesh")
"""The allowed ``shape`` values."""

DEFAULT_OBJECT = "block-1kg"
"""The talon's 1 kg block."""

_KEYS = {"schema", "name", "summary", "shape", "size", "mesh", "vertices", "mass", "density", "friction"}


@dataclass(frozen=True)
class ObjectDescription:
    """One grasped object (see the module docstring for the format).

    Attributes:
        name: Its name (``--object NAME`` for a shipped one).
        shape: One of :data:`SHAPES`.
        size: MuJoCo's size of the shape [m] (empty for a mesh).
        friction: Coulomb friction coefficient with the pads [-].
        mass: [kg], or ``None`` when ``density`` is given.
        density: [kg/m^3], or ``None`` when ``mass`` is given.
        mesh: The mesh file (``shape = "mesh"`` with a file), else ``None``.
        vertices: Mesh vertices [m], shape (k, 3) as nested tuples (``shape = "mesh"`` without a
            file), else ``None``.
        summary: One line for listings.
        source: The description file, or ``None`` when built in code.
    """

    name: str
    shape: str
    size: tuple[float, ...]
    friction: float
    mass: float | None = None
    density: float | None = None
    mesh: Path | None = None
    vertices: tuple[tuple[float, float, float], ...] | None = None
    summary: str = ""
    source: Path | None = None


def _fail(source: str, key: str, value: Any, allowed: str) -> ConfigError:
    return ConfigError(f"{source}: {key}", value, allowed)


def _number(source: str, key: str, value: Any, *, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
        raise _fail(source, key, value, "must be a number")
    if positive and not value > 0:
        raise _fail(source, key, value, "must be > 0")
    return float(value)


def resolve_path(text: str, base: Path | None, source: str, key: str) -> Path:
    """A path of a description: ``package:<dist>/<path>`` (a file inside an installed package),
    absolute, or relative to the folder ``base`` of the description (:func:`talon.hand.resolve_path`,
    the hands' and the objects' one rule).

    Raises:
        ConfigError: the package is not installed or the file does not exist.
    """
    return hand_path(text, base, f"{source}: {key}")


def parse_object(table: dict[str, Any], source: str = "<object>", base: Path | None = None) -> ObjectDescription:
    """An :class:`ObjectDescription` from a parsed TOML table.

    Args:
        table: The TOML document as a dict.
        source: The file's name, for errors.
        base: The folder relative paths start from (the file's).

    Raises:
        ConfigError: one line naming the file, the key and what is allowed.
    """
    unknown = sorted(set(table) - _KEYS)
    if unknown:
        raise _fail(source, unknown[0], table[unknown[0]], f"unknown key; allowed: {', '.join(sorted(_KEYS))}")
    if table.get("schema") != SCHEMA_VERSION:
        raise _fail(source, "schema", table.get("schema"), f"must be {SCHEMA_VERSION}")
    name = table.get("name")
    if not isinstance(name, str) or not name:
        raise _fail(source, "name", name, "must be a non-empty string")
    summary = table.get("summary", "")
    if not isinstance(summary, str):
        raise _fail(source, "summary", summary, "must be a string")
    shape = table.get("shape")
    if shape not in SHAPES:
        raise _fail(source, "shape", shape, f"must be one of: {', '.join(SHAPES)}")
    if ("mass" in table) == ("density" in table):
        raise _fail(source, "mass", table.get("mass"), "give exactly one of mass [kg] or density [kg/m^3]")
    mass = _number(source, "mass", table["mass"]) if "mass" in table else None
    density = _number(source, "density", table["density"]) if "density" in table else None
    if "friction" not in table:
        raise _fail(source, "friction", None, "is required (Coulomb mu with the pads, > 0)")
    friction = _number(source, "friction", table["friction"])
    size: tuple[float, ...] = ()
    mesh = vertices = None
    if shape == "mesh":
        if "size" in table:
            raise _fail(source, "size", table["size"], "not allowed with shape = 'mesh' (give mesh or vertices)")
        if ("mesh" in table) == ("vertices" in table):
            raise _fail(source, "mesh", table.get("mesh"), "shape = 'mesh' needs exactly one of mesh or vertices")
        if "mesh" in table:
            if not isinstance(table["mesh"], str):
                raise _fail(source, "mesh", table["mesh"], "must be a path string")
            mesh = resolve_path(table["mesh"], base, source, "mesh")
        else:
            rows = table["vertices"]
            if not isinstance(rows, list) or len(rows) < 4:
                raise _fail(source, "vertices", rows, "must be a list of at least 4 [x, y, z] points [m]")
            out = []
            for i, row in enumerate(rows):
                if not isinstance(row, list) or len(row) != 3:
                    raise _fail(source, f"vertices[{i}]", row, "must be [x, y, z] [m]")
                out.append(tuple(_number(source, f"vertices[{i}][{j}]", v, positive=False) for j, v in enumerate(row)))
            vertices = tuple(out)
    else:
        for key in ("mesh", "vertices"):
            if key in table:
                raise _fail(source, key, table[key], "allowed only with shape = 'mesh'")
        raw = table.get("size")
        n = SIZE_LENGTHS[shape]
        if not isinstance(raw, list) or len(raw) != n:
            raise _fail(source, "size", raw, f"shape '{shape}' needs a list of {n} sizes > 0 [m]")
        size = tuple(_number(source, f"size[{i}]", v) for i, v in enumerate(raw))
    return ObjectDescription(
        name=name,
        shape=shape,
        size=size,
        friction=friction,
        mass=mass,
        density=density,
        mesh=mesh,
        vertices=vertices,
        summary=summary,
        source=None if source == "<object>" else Path(source),
    )


def shipped_objects() -> dict[str, Path]:
    """The shipped object descriptions by name (files ``talon/objects/*.toml``), sorted."""
    return {p.stem: p for p in sorted(OBJECTS_DIR.glob("*.toml"))}


def load_object(name_or_path: str | Path) -> ObjectDescription:
    """A shipped object by name, or a description file (a path ending in ``.toml``).

    Raises:
        ConfigError: an unknown name (lists the shipped ones), a missing or invalid file.
    """
    text = str(name_or_path)
    if text.endswith(".toml"):
        path = Path(text)
        if not path.is_file():
            raise ConfigError("--object", text, "must be an existing .toml file or a shipped object name")
    else:
        shipped = shipped_objects()
        if text not in shipped:
            raise ConfigError("--object", text, f"must be a .toml file or one of: {', '.join(shipped)}")
        path = shipped[text]
    try:
        table = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), str(exc).splitlines()[0], "must be valid TOML") from exc
    return parse_object(table, str(path), path.parent)
