"""Grasped objects: the object description (TOML), the shipped objects (``*.toml`` in this
package), and placing one in a scene (:func:`insert_object`). See ``docs/objects.md``."""

from .description import (
    DEFAULT_OBJECT,
    OBJECTS_DIR,
    SCHEMA_VERSION,
    SHAPES,
    SIZE_LENGTHS,
    ObjectDescription,
    load_object,
    parse_object,
    resolve_path,
    shipped_objects,
)
from .insert import ROLLING_FRICTION, TORSIONAL_FRICTION, insert_object

__all__ = [
    "DEFAULT_OBJECT",
    "OBJECTS_DIR",
    "SCHEMA_VERSION",
    "SHAPES",
    "SIZE_LENGTHS",
    "ObjectDescription",
    "load_object",
    "parse_object",
    "resolve_path",
    "shipped_objects",
    "insert_object",
    "TORSIONAL_FRICTION",
    "ROLLING_FRICTION",
]
