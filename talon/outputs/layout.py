"""The layout of a run's Rerun recording: its timelines, entity paths, scales and colours.

Entities:

* ``/world/bodies/<body>`` — one per-step transform per rigid body; ``/world/bodies/<body>/<geom>``
  — each geom's shape and its constant pose in the body (static);
* ``/world/contacts`` — contact points; ``/world/forces`` — the force each pad applies on the
  block, as an arrow ending at the contact point and coloured by PGR's arg-max state of that
  contact (green stick, orange slip, grey detach, blue not analysed / not immobilised);
* ``/world/forces_star`` — PGR's optimised contact forces (the maximiser's force distribution);
* ``/world/disturbance/force`` and ``/world/disturbance/moment`` — the applied wrench at the
  block's centre of mass;
* ``/measures/{cr,pcr,pgr}`` — the measures (NaN gaps where the grasp is not immobilised);
* ``/contacts/normal_force``, ``/contacts/distance``, ``/contacts/pgr_state`` — one series per pad;
* ``/disturbance/{force,moment}`` — magnitudes; ``/joints/{angles,setpoint}``;
  ``/block/displacement``; ``/grip/internal_force/*`` and ``/grip/setpoint`` — the grip
  controller's updates; ``/run`` — the run's properties (static text).

Timelines: ``sim_time`` (a duration, seconds) and ``step`` (the control step, a sequence).
"""

from __future__ import annotations

import numpy as np

from ..monitor import STATE_DETACH, STATE_NONE, STATE_SLIP, STATE_STICK, STATE_UNKNOWN

__all__ = [
    "ARROW_RADIUS",
    "CONTACT_POINT_RADIUS",
    "DISPLACEMENT_SCALE",
    "FORCE_ARROW_SCALE",
    "MEASURE_ENTITIES",
    "MOMENT_ARROW_SCALE",
    "STATE_COLORS",
    "STATE_LABELS",
    "TIMELINE_STEP",
    "TIMELINE_TIME",
    "entity_name",
    "state_table",
]

TIMELINE_TIME = "sim_time"
"""Timeline of simulated time (a duration) [s]."""
TIMELINE_STEP = "step"
"""Timeline of control steps (a sequence) [-]."""

FORCE_ARROW_SCALE = 0.004
"""Length of a contact-force arrow per newton [m/N] (the block's weight, 9.8 N, is 4 cm)."""
MOMENT_ARROW_SCALE = 0.2
"""Length of the disturbance-moment arrow per newton-metre [m/(N·m)]."""
CONTACT_POINT_RADIUS = 0.002
"""Radius of the contact points [m]."""
ARROW_RADIUS = 0.0012
"""Radius of the force arrows [m]."""
DISPLACEMENT_SCALE = 1e3
"""``/block/displacement`` is in millimetres: metres times this [mm/m]."""

MEASURE_ENTITIES = {"cr": "/measures/cr", "pcr": "/measures/pcr", "pgr": "/measures/pgr"}
"""Measure name -> entity path of its time series."""
MEASURE_COLORS = {"cr": (230, 80, 60), "pcr": (60, 140, 230), "pgr": (40, 180, 90)}
"""Measure name -> colour of its series (RGB)."""

STATE_COLORS = {
    STATE_NONE: (120, 120, 120, 255),
    STATE_STICK: (40, 190, 80, 255),
    STATE_SLIP: (250, 150, 20, 255),
    STATE_DETACH: (150, 150, 150, 255),
    STATE_UNKNOWN: (90, 140, 250, 255),
}
"""Pad code (``talon.monitor.STATE_*``) -> colour of its force arrow (RGBA)."""
STATE_LABELS = {STATE_NONE: "", STATE_STICK: "stick", STATE_SLIP: "slip", STATE_DETACH: "detach", STATE_UNKNOWN: "?"}
"""Pad code -> label of its force arrow."""

STAR_COLOR = (200, 200, 255, 120)
"""Colour of PGR's optimised contact forces (RGBA)."""
CONTACT_COLOR = (250, 250, 60)
"""Colour of the contact points (RGB)."""
DISTURBANCE_COLOR = (230, 40, 200, 255)
"""Colour of the disturbance force, arrow and series (RGBA)."""
MOMENT_COLOR = (140, 40, 230, 255)
"""Colour of the disturbance moment, arrow and series (RGBA)."""
SETPOINT_COLOR = (0, 0, 0)
"""Colour of the grip set-point's series (RGB)."""
JOINT_NAMES = ("thumb", "finger A", "finger B")
"""Names of the series of ``/joints/angles``, in the order of :attr:`StepRecord.joint_angles`."""

STATE_MIN = min(STATE_COLORS)
"""The smallest pad code: row ``code - STATE_MIN`` of a :func:`state_table` is that code's."""


def state_table(values: dict[int, object], dtype: object = None) -> np.ndarray:
    """A per-code mapping (``STATE_COLORS``, ...) as an array indexed by ``code - STATE_MIN``."""
    return np.array([values[code] for code in range(STATE_MIN, max(values) + 1)], dtype=dtype)


def entity_name(text: str) -> str:
    """``text`` as one entity-path part: letters, digits, ``_`` and ``-`` (anything else ``_``)."""
    return "".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in str(text)) or "unnamed"
