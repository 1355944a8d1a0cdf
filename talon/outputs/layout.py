"""The layout of a run's Rerun recording: its timelines, entity paths, scales and colours.

:data:`ENTITIES` lists every entity path a recording logs, with what it shows, its colour and
its units; the viewer's guide panel (``/guide``) and ``docs/viewer.md`` show that list
(:func:`entity_table_markdown`).

Timelines: ``sim_time`` (a duration, seconds; the viewer opens on it) and ``step`` (the control
step, a sequence).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..hand import load_hand
from ..monitor import STATE_DETACH, STATE_NONE, STATE_SLIP, STATE_STICK, STATE_UNKNOWN

__all__ = [
    "ARROW_RADIUS",
    "CONTACT_POINT_RADIUS",
    "DISPLACEMENT_SCALE",
    "ENTITIES",
    "EYE_POSITION",
    "EYE_TARGET",
    "FORCE_ARROW_SCALE",
    "GUIDE_ENTITY",
    "MEASURE_ENTITIES",
    "MOMENT_ARROW_SCALE",
    "PAD_COLOR",
    "PAD_SERIES_COLORS",
    "STATE_COLORS",
    "STATE_LABELS",
    "TIMELINE_STEP",
    "TIMELINE_TIME",
    "EntityDoc",
    "entity_list_markdown",
    "entity_name",
    "entity_table_markdown",
    "hex_color",
    "pad_series_colors",
    "state_table",
]

TIMELINE_TIME = "sim_time"
"""Timeline of simulated time (a duration) [s]; the viewer opens on it."""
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
STAR_RADIUS = ARROW_RADIUS * 0.5
"""Radius of PGR's optimised-force arrows, thinner than the measured ones [m]."""
EYE_POSITION = (0.0, 0.16, 0.20)
"""Where the 3D view's camera starts, in the hand frame of the talon's models [m]: beside the
finger plane (+z) and out of the claw (+y), the claws, pads and force arrows in sight."""
EYE_TARGET = (0.0, 0.065, 0.0)
"""The point the 3D view's camera looks at without a ``look_at``: between the talon's palm and
pads [m]. A run looks at its object's start position instead, from the same offset
(``EYE_POSITION - EYE_TARGET``), so that any hand's scene is in sight."""
DISPLACEMENT_SCALE = 1e3
"""``/block/displacement`` is in millimetres: metres times this [mm/m]."""

MEASURE_ENTITIES = {"cr": "/measures/cr", "pcr": "/measures/pcr", "pgr": "/measures/pgr"}
"""Measure name -> entity path of its time series."""
MEASURE_COLORS = {"cr": (230, 80, 60), "pcr": (60, 140, 230), "pgr": (40, 180, 90)}
"""Measure name -> colour of its series (RGB)."""
GUIDE_ENTITY = "/guide"
"""Entity path of the guide shown beside the 3D view (static Markdown)."""
RUN_ENTITY = "/run"
"""Entity path of the run's properties (static Markdown)."""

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

PAD_COLOR = (240, 232, 205, 255)
"""Colour of the pads' shapes in 3D: a neutral ivory, none of the states' colours (RGBA)."""
PAD_SERIES_COLORS = (
    (214, 39, 40),  # red
    (227, 119, 194),  # pink
    (148, 103, 189),  # purple
    (23, 190, 207),  # cyan
    (188, 189, 34),  # olive
    (166, 86, 40),  # sienna
)
"""Colour of each pad's series in the per-pad plots, in the pads' order (RGB): six distinct,
none close to a state's colour (Tableau's palette without its blue, orange, green and grey)."""
STAR_COLOR = (255, 255, 255, 110)
"""Colour of PGR's optimised contact forces: translucent white (RGBA)."""
CONTACT_COLOR = (250, 250, 60)
"""Colour of the contact points (RGB)."""
DISTURBANCE_COLOR = (230, 40, 200, 255)
"""Colour of the disturbance force, arrow and series (RGBA)."""
MOMENT_COLOR = (140, 40, 230, 255)
"""Colour of the disturbance moment, arrow and series (RGBA)."""
SETPOINT_COLOR = (235, 235, 235)
"""Colour of the grip set-point's series: near-white, seen on the viewer's dark plots (RGB)."""
JOINT_NAMES: tuple[str, ...] = load_hand(None).joint_labels or ()
"""Default names of the series of ``/joints/angles``, in the order of :attr:`StepRecord.joint_angles`:
the default hand's ``joint_labels`` (a recorder is given its hand's own, ``TalonSim.joint_names``)."""
JOINT_COLORS = ((255, 200, 90), (120, 200, 255), (200, 160, 255))
"""Colour of the first series of ``/joints/angles`` (RGB); more joints take the pads' palette."""
DISPLACEMENT_COLOR = (255, 200, 90)
"""Colour of ``/block/displacement`` (RGB)."""

STATE_MIN = min(STATE_COLORS)
"""The smallest pad code: row ``code - STATE_MIN`` of a :func:`state_table` is that code's."""


def state_table(values: dict[int, object], dtype: object = None) -> np.ndarray:
    """A per-code mapping (``STATE_COLORS``, ...) as an array indexed by ``code - STATE_MIN``."""
    return np.array([values[code] for code in range(STATE_MIN, max(values) + 1)], dtype=dtype)


def entity_name(text: str) -> str:
    """``text`` as one entity-path part: letters, digits, ``_`` and ``-`` (anything else ``_``)."""
    return "".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in str(text)) or "unnamed"


def pad_series_colors(n: int) -> list[tuple[int, int, int]]:
    """The series colour of each of ``n`` pads (:data:`PAD_SERIES_COLORS`, repeated past six)."""
    return [PAD_SERIES_COLORS[i % len(PAD_SERIES_COLORS)] for i in range(n)]


def joint_series_colors(n: int) -> list[tuple[int, int, int]]:
    """The series colour of each of ``n`` joints (:data:`JOINT_COLORS`, then the pads' palette)."""
    palette = PAD_SERIES_COLORS
    return [JOINT_COLORS[i] if i < len(JOINT_COLORS) else palette[i % len(palette)] for i in range(n)]


def hex_color(rgb: tuple[int, ...]) -> str:
    """``#rrggbb`` of an RGB or RGBA colour (alpha dropped)."""
    return "#" + "".join(f"{int(c):02x}" for c in rgb[:3])


@dataclass(frozen=True, slots=True)
class EntityDoc:
    """One entity path of a recording, described.

    Attributes:
        path: The entity path; ``<body>``, ``<geom>`` stand for one name each, ``[_c]`` for an
            optional ``_0``, ``_1``, ... suffix (one series per internal-force coordinate).
        shows: What it shows, one sentence.
        colour: Its colour(s) in the viewer.
        units: Its units.
    """

    path: str
    shows: str
    colour: str
    units: str

    def matches(self, entity_path: str) -> bool:
        """Whether ``entity_path`` (as Rerun writes it, leading ``/``) is this entry's."""
        parts = re.split(r"(<[a-z]+>|\[_c\])", self.path)
        pattern = "".join(
            "[^/]+" if p.startswith("<") else r"(_[0-9]+)?" if p == "[_c]" else re.escape(p) for p in parts
        )
        return re.fullmatch(pattern, entity_path) is not None


def _state_colours() -> str:
    names = {STATE_STICK: "green", STATE_SLIP: "orange", STATE_DETACH: "grey", STATE_UNKNOWN: "blue"}
    return ", ".join(f'{names[c]} `{hex_color(STATE_COLORS[c])}` "{STATE_LABELS[c]}"' for c in names)


def _pad_colours() -> str:
    names = ("red", "pink", "purple", "cyan", "olive", "sienna")
    return "one per pad: " + ", ".join(f"{n} `{hex_color(c)}`" for n, c in zip(names, PAD_SERIES_COLORS, strict=True))


ENTITIES = (
    EntityDoc("/world", 'The 3D scene; its "up" is opposite gravity.', "-", "m"),
    EntityDoc(
        "/world/bodies/<body>",
        "The pose of one rigid body at each 3D frame: palm, thumb, finger_a, finger_b, block (and, in the "
        "lumped model, each pad, a body on its springs).",
        "-",
        "m",
    ),
    EntityDoc(
        "/world/bodies/<body>/<geom>",
        "The shape of one geom and its constant pose in its body: the palm, links, claws and knuckles (grey), "
        "the pads (ivory), the block and its contact patches (blue).",
        f"model's colours; pads `{hex_color(PAD_COLOR)}`",
        "m",
    ),
    EntityDoc(
        "/world/contacts",
        "The contact point of each touching pad.",
        f"yellow `{hex_color(CONTACT_COLOR)}`",
        "m",
    ),
    EntityDoc(
        "/world/forces",
        "Each touching pad's force on the block: an arrow ending at its contact point, coloured and labelled by "
        "the state PGR's best assignment gives the pad (blue: in contact, no PGR state yet or not immobilised).",
        _state_colours(),
        f"{FORCE_ARROW_SCALE * 1000:g} mm per N",
    ),
    EntityDoc(
        "/world/forces_star",
        "PGR's optimised contact forces, t(y*): the force each pad would apply with the internal force y* that "
        "maximises PGR (thin arrows ending at the contact points; hidden by default).",
        f"translucent white `{hex_color(STAR_COLOR)}`",
        f"{FORCE_ARROW_SCALE * 1000:g} mm per N",
    ),
    EntityDoc(
        "/world/disturbance/force",
        "The disturbance force applied to the block, an arrow ending at its centre of mass.",
        f"magenta `{hex_color(DISTURBANCE_COLOR)}`",
        f"{FORCE_ARROW_SCALE * 1000:g} mm per N",
    ),
    EntityDoc(
        "/world/disturbance/moment",
        "The disturbance moment, an arrow starting at the block's centre of mass (right-hand rule).",
        f"violet `{hex_color(MOMENT_COLOR)}`",
        f"{MOMENT_ARROW_SCALE * 1000:g} mm per N·m",
    ),
    EntityDoc(
        "/measures/cr",
        "CR, contact robustness: the largest disturbance the grasp takes with its measured forces before a "
        "contact slips or lets go. NaN (a gap) where the grasp is not immobilised.",
        f"red `{hex_color(MEASURE_COLORS['cr'])}`",
        "N (wrench norm)",
    ),
    EntityDoc(
        "/measures/pcr",
        "PCR, potential contact robustness: the same with the best squeeze y* the hand's motors could apply.",
        f"blue `{hex_color(MEASURE_COLORS['pcr'])}`",
        "N (wrench norm)",
    ),
    EntityDoc(
        "/measures/pgr",
        "PGR, potential grasp robustness: the same when contacts may also slip or let go as long as the block "
        "stays held (always ≥ PCR); below zero the grasp may be lost.",
        f"green `{hex_color(MEASURE_COLORS['pgr'])}`",
        "N (wrench norm)",
    ),
    EntityDoc("/contacts/normal_force", "Each pad's sensed normal force (a gap: not touching).", _pad_colours(), "N"),
    EntityDoc(
        "/contacts/distance",
        "Each pad's distance to its nearest violated constraint (friction cone, unilateral, force limit).",
        _pad_colours(),
        "N",
    ),
    EntityDoc(
        "/contacts/pgr_state",
        "Each pad's state in PGR's best assignment: 0 stick, 1 slip, 2 detach, 3 in contact without a PGR state.",
        _pad_colours(),
        "-",
    ),
    EntityDoc(
        "/disturbance/force", "Magnitude of the disturbance force.", f"magenta `{hex_color(DISTURBANCE_COLOR)}`", "N"
    ),
    EntityDoc(
        "/disturbance/moment", "Magnitude of the disturbance moment.", f"violet `{hex_color(MOMENT_COLOR)}`", "N·m"
    ),
    EntityDoc(
        "/joints/angles",
        "The thumb's and the two fingers' joint angles.",
        ", ".join(f"{n} `{hex_color(c)}`" for n, c in zip(JOINT_NAMES, JOINT_COLORS, strict=True)),
        "rad",
    ),
    EntityDoc(
        "/joints/setpoint",
        "The grip set-point commanded (the thumb's angle).",
        f"white `{hex_color(SETPOINT_COLOR)}`",
        "rad",
    ),
    EntityDoc(
        "/block/displacement",
        "The block's distance from its held pose.",
        f"amber `{hex_color(DISPLACEMENT_COLOR)}`",
        "mm",
    ),
    EntityDoc(
        "/grip/internal_force/y_now[_c]",
        "The internal force the grip applies, at each grip-controller update (with `--grip-policy optimal` "
        "or `optimal:pgr`; under the fixed grip, once, at the start).",
        "viewer's default",
        "N",
    ),
    EntityDoc(
        "/grip/internal_force/y_star[_c]",
        "The internal force y* an optimal grip tracks (PCR's, or PGR's with `optimal:pgr`), at the same updates.",
        "viewer's default",
        "N",
    ),
    EntityDoc(
        "/grip/setpoint",
        "The grip set-point at each grip-controller update (what an optimal grip commands next).",
        "viewer's default",
        "rad",
    ),
    EntityDoc(RUN_ENTITY, "The run's properties: scenario, duration, seed, analysis period, grip policy.", "-", "-"),
    EntityDoc(GUIDE_ENTITY, "This guide.", "-", "-"),
)
"""Every entity path a recording logs (Rerun's own ``/__properties`` aside), in the viewer's order."""


def entity_table_markdown() -> str:
    """:data:`ENTITIES` as a Markdown table (entity, what it shows, colour, units)."""
    rows = ["| entity | what it shows | colour | units |", "|---|---|---|---|"]
    rows += [f"| `{e.path}` | {e.shows} | {e.colour} | {e.units} |" for e in ENTITIES]
    return "\n".join(rows) + "\n"


def entity_list_markdown() -> str:
    """:data:`ENTITIES` as a Markdown list, one item per entity (narrow enough for a side panel)."""
    lines = []
    for e in ENTITIES:
        extra = [f"{name}: {value}." for name, value in (("Colour", e.colour), ("Units", e.units)) if value != "-"]
        lines.append(" ".join([f"- `{e.path}`: {e.shows}", *extra]) + "\n")
    return "".join(lines)
