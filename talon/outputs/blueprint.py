"""What a recording logs once (static): its default layout, its guide, the shapes and the entities' styles.

The per-step data are sent by :mod:`talon.outputs.columns`; everything here is logged with
``static=True`` (or, for the blueprint, given to the file sink) when the recording opens, except
the geoms' poses in their bodies, which are known at the first step.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..monitor import STATE_DETACH, STATE_SLIP, STATE_STICK, STATE_UNKNOWN
from .layout import (
    ARROW_RADIUS,
    CONTACT_COLOR,
    CONTACT_POINT_RADIUS,
    DISPLACEMENT_COLOR,
    DISTURBANCE_COLOR,
    EYE_POSITION,
    EYE_TARGET,
    FORCE_ARROW_SCALE,
    GUIDE_ENTITY,
    JOINT_NAMES,
    MEASURE_COLORS,
    MEASURE_ENTITIES,
    MOMENT_COLOR,
    PAD_COLOR,
    RUN_ENTITY,
    SETPOINT_COLOR,
    STAR_COLOR,
    STAR_RADIUS,
    STATE_COLORS,
    TIMELINE_TIME,
    entity_list_markdown,
    hex_color,
    joint_series_colors,
    pad_series_colors,
)

__all__ = [
    "GUIDE_TEXT",
    "build_blueprint",
    "log_geom_poses",
    "log_guide",
    "log_run_properties",
    "log_shapes",
    "log_styles",
]

STAR_ENTITY = "/world/forces_star"
"""PGR's optimised forces: hidden in the default layout (shown from the blueprint panel)."""


def _swatch(name: str, rgb: tuple[int, ...]) -> str:
    return f"**{name}** (`{hex_color(rgb)}`)"


GUIDE_TEXT = f"""# Reading this recording

**3D view.** The hand (grey links, ivory pads; the talon's claws in the paper's scene) holds the
object (the block). Each touching pad's force on the object is an arrow ending at its contact
point (yellow dot), {FORCE_ARROW_SCALE * 1e3:g} mm per newton,
coloured by the state
PGR's best assignment gives that pad: {_swatch("green", STATE_COLORS[STATE_STICK])} stick,
{_swatch("orange", STATE_COLORS[STATE_SLIP])} slip, {_swatch("grey", STATE_COLORS[STATE_DETACH])} detach,
{_swatch("blue", STATE_COLORS[STATE_UNKNOWN])} in contact with no PGR state (not analysed yet, or the block not
immobilised). The {_swatch("magenta", DISTURBANCE_COLOR)} arrow is the disturbance force at the
block's centre, the {_swatch("violet", MOMENT_COLOR)} one its moment. PGR's optimised forces
t(y*) (`{STAR_ENTITY}`, thin translucent white arrows) are hidden: to show them, open the
blueprint panel (the first of the panel buttons at the top right), unfold *Hand and object*
and click the eye beside `forces_star`.

**The measures** (right, top) are sizes of a disturbance wrench on the block, in newtons (the
norm of force and moment together, 1 N·m counting as 1 N); a gap means the block is not
immobilised:

- **CR**, contact robustness: every disturbance smaller than CR leaves every contact inside its
  friction cone, with the contact forces as they are.
- **PCR**, potential contact robustness: CR at the best squeeze y* the hand's motors could add
  (the force limits included).
- **PGR**, potential grasp robustness: the best over every way the contacts may stick, slip or let
  go while the block stays held, so PGR ≥ PCR; below zero the grasp may be lost. The force
  arrows' colours are this best assignment.

**The plots** run against `sim_time` over the whole run: each pad's normal force and distance to
violation (one colour per pad, the same in every per-pad plot), each pad's PGR state, the
disturbance, the joint angles, the block's displacement and, with an optimal grip policy, the
grip controller. Drag the time cursor to see the 3D view at another moment.

## Every entity

{entity_list_markdown()}"""
"""The Markdown of the guide panel (``/guide``): what the colours, arrows and measures are."""


def _whole_run() -> dict[str, Any]:
    """Time-series view options: the x axis over the whole run (not following the cursor)."""
    import rerun.blueprint as rrb

    whole = rrb.TimeRange(start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite())
    return {"axis_x": rrb.TimeAxis(view_range=whole), "time_ranges": rrb.VisibleTimeRange(TIMELINE_TIME, whole)}


def _series_view(origin: str, name: str, legend: str = "RightTop") -> Any:
    """A time-series view of ``origin``'s series over the whole run, its legend in the corner ``legend``."""
    import rerun.blueprint as rrb

    return rrb.TimeSeriesView(origin=origin, name=name, **_whole_run(), plot_legend=rrb.PlotLegend(corner=legend))


def build_blueprint(gravity: Sequence[float] | None = None, look_at: Sequence[float] | None = None) -> Any:
    """The default layout: the 3D view over the guide (left), the measures and plots (right), on
    the ``sim_time`` timeline, every plot over the whole run; PGR's optimised forces hidden.

    Args:
        gravity: The world's gravity vector (3,) [m/s²]: the camera's "up" is opposite it (+z if
            ``None`` or zero).
        look_at: Where the camera looks (3,) [m], the object's position at the start; it starts
            :data:`EYE_POSITION` - :data:`EYE_TARGET` away from it. ``None``: at
            :data:`EYE_TARGET` from :data:`EYE_POSITION` (the talon's scene).
    """
    import rerun.blueprint as rrb

    g = np.zeros(3) if gravity is None else np.asarray(gravity, dtype=float)
    up = -g / np.linalg.norm(g) if np.any(g) else np.array([0.0, 0.0, 1.0])
    target = np.asarray(EYE_TARGET if look_at is None else look_at, dtype=float)
    position = target + np.subtract(EYE_POSITION, EYE_TARGET)
    eye = rrb.EyeControls3D(position=position, look_target=target, eye_up=up)
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(
                    origin="/world",
                    name="Hand and object",
                    eye_controls=eye,
                    overrides={STAR_ENTITY: rrb.EntityBehavior(visible=False)},
                ),
                rrb.Tabs(
                    rrb.TextDocumentView(origin=GUIDE_ENTITY, name="Guide"),
                    rrb.TextDocumentView(origin=RUN_ENTITY, name="Run"),
                ),
                row_shares=[3, 2],
            ),
            rrb.Vertical(
                _series_view("/measures", "CR, PCR, PGR [N]", legend="LeftBottom"),
                rrb.Tabs(
                    _series_view("/contacts/normal_force", "Normal force per pad [N]"),
                    _series_view("/contacts/distance", "Distance to violation per pad [N]"),
                    _series_view("/contacts/pgr_state", "PGR state (0 stick, 1 slip, 2 detach, 3 none)"),
                ),
                rrb.Tabs(
                    _series_view("/disturbance", "Disturbance [N, N·m]"),
                    _series_view("/joints", "Joint angles [rad]"),
                    _series_view("/block", "Block displacement [mm]"),
                    _series_view("/grip/internal_force", "Grip: y_now vs y* [N]"),
                    _series_view("/grip/setpoint", "Grip set-point commanded [rad]"),
                ),
                row_shares=[3, 3, 2],
            ),
            column_shares=[1, 1],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=TIMELINE_TIME),
    )


def log_guide(rr: Any, rec: Any) -> None:
    """The guide (:data:`GUIDE_TEXT`) under ``/guide``, static Markdown."""
    rec.log(GUIDE_ENTITY, rr.TextDocument(GUIDE_TEXT, media_type=rr.MediaType.MARKDOWN), static=True)


def _view_coordinates(rr: Any, gravity: Sequence[float] | None) -> Any:
    """Right-handed view coordinates whose "down" is the world axis closest to gravity."""
    if gravity is None or not np.any(np.asarray(gravity, dtype=float)):
        return rr.ViewCoordinates.RIGHT_HAND_Z_UP
    g = np.asarray(gravity, dtype=float)
    axis = int(np.argmax(np.abs(g)))
    name = "XYZ"[axis]
    return getattr(rr.ViewCoordinates, f"RIGHT_HAND_{name}_{'DOWN' if g[axis] > 0 else 'UP'}")


def _geom_archetype(rr: Any, geom: dict[str, Any]) -> Any | None:
    """The static shape of one MuJoCo geom in its own frame, or ``None`` if not drawable. A pad
    (``geom["pad"]`` not ``None``) is drawn in :data:`PAD_COLOR`, whatever the model's colour."""
    kind = str(geom.get("type", "")).lower()
    size = np.asarray(geom.get("size", (0, 0, 0)), dtype=float)
    if geom.get("pad") is not None:
        color = np.asarray(PAD_COLOR, dtype=np.uint8)
    else:
        rgba = np.asarray(geom.get("rgba", (0.7, 0.7, 0.7, 1.0)), dtype=float)
        color = np.clip(np.round(rgba * 255.0), 0, 255).astype(np.uint8)
    if kind == "box":
        return rr.Boxes3D(half_sizes=[size[:3]], colors=[color], fill_mode="solid")
    if kind == "capsule":
        r, h = size[0], size[1]
        return rr.Capsules3D(lengths=[2 * h], radii=[r], translations=[[0, 0, -h]], colors=[color])
    if kind == "cylinder":
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=[color], fill_mode="solid")
    if kind == "sphere":
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color], fill_mode="solid")
    if kind == "ellipsoid":
        return rr.Ellipsoids3D(half_sizes=[size[:3]], colors=[color], fill_mode="solid")
    if kind == "mesh" and geom.get("vertices") is not None:
        return rr.Mesh3D(vertex_positions=geom["vertices"], triangle_indices=geom["faces"], albedo_factor=color)
    return None


def log_shapes(
    rr: Any, rec: Any, geometry: Sequence[dict[str, Any]], geom_paths: Sequence[str], gravity: Sequence[float] | None
) -> None:
    """The world's view coordinates ("up" opposite ``gravity``) and each drawable geom's shape."""
    rec.log("/world", _view_coordinates(rr, gravity), static=True)
    for geom, path in zip(geometry, geom_paths, strict=True):
        arch = _geom_archetype(rr, geom)
        if arch is not None:
            rec.log(path, arch, static=True)


def log_styles(rr: Any, rec: Any, pad_names: Sequence[str], joint_names: Sequence[str] = JOINT_NAMES) -> None:
    """The radii, colours and series names of the per-step entities (see :mod:`talon.outputs.layout`)."""
    rec.log("/world/forces", rr.Arrows3D.from_fields(radii=ARROW_RADIUS, show_labels=False), static=True)
    rec.log(STAR_ENTITY, rr.Arrows3D.from_fields(radii=STAR_RADIUS, colors=[STAR_COLOR]), static=True)
    rec.log("/world/contacts", rr.Points3D.from_fields(radii=CONTACT_POINT_RADIUS, colors=[CONTACT_COLOR]), static=True)
    rec.log(
        "/world/disturbance/force",
        rr.Arrows3D.from_fields(radii=ARROW_RADIUS * 2, colors=[DISTURBANCE_COLOR]),
        static=True,
    )
    rec.log(
        "/world/disturbance/moment", rr.Arrows3D.from_fields(radii=ARROW_RADIUS * 2, colors=[MOMENT_COLOR]), static=True
    )
    for name, path in MEASURE_ENTITIES.items():
        rec.log(path, rr.SeriesLines(names=name.upper(), colors=[MEASURE_COLORS[name]], widths=2), static=True)
    pads = list(pad_names)
    colors = pad_series_colors(len(pads))
    rec.log("/contacts/normal_force", rr.SeriesLines(names=pads, colors=colors), static=True)
    rec.log("/contacts/distance", rr.SeriesLines(names=pads, colors=colors), static=True)
    rec.log(
        "/contacts/pgr_state", rr.SeriesPoints(names=pads, colors=colors, marker_sizes=[2.0] * len(pads)), static=True
    )
    rec.log("/disturbance/force", rr.SeriesLines(names="|force| [N]", colors=[DISTURBANCE_COLOR]), static=True)
    rec.log("/disturbance/moment", rr.SeriesLines(names="|moment| [N·m]", colors=[MOMENT_COLOR]), static=True)
    joints = list(joint_names)
    rec.log("/joints/angles", rr.SeriesLines(names=joints, colors=joint_series_colors(len(joints))), static=True)
    rec.log("/joints/setpoint", rr.SeriesLines(names="grip set-point", colors=[SETPOINT_COLOR]), static=True)
    rec.log("/block/displacement", rr.SeriesLines(names="displacement [mm]", colors=[DISPLACEMENT_COLOR]), static=True)


def log_run_properties(rr: Any, rec: Any, properties: dict[str, Any]) -> None:
    """The run's properties (scenario description, options) as a Markdown list under ``/run``."""
    if properties:
        text = "\n".join(f"- **{k}**: {v}" for k, v in properties.items())
        rec.log("/run", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)


def _quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate of a unit quaternion (w, x, y, z)."""
    return np.array([q[0], -q[1], -q[2], -q[3]])


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a b`` of quaternions (w, x, y, z)."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z). Shape (3, 3)."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def log_geom_poses(
    rr: Any,
    rec: Any,
    geom_paths: Sequence[str],
    reference: np.ndarray,
    positions: np.ndarray,
    quats_wxyz: np.ndarray,
) -> None:
    """Each geom's pose in its body's frame (constant for a rigid body), static.

    Args:
        geom_paths: Entity path of each geom (under its body's).
        reference: The geom whose pose is its body's, for each geom. Shape (g,).
        positions: World position of each geom at one step. Shape (g, 3) [m].
        quats_wxyz: World orientation of each geom at that step (w, x, y, z). Shape (g, 4).
    """
    for i, path in enumerate(geom_paths):
        ref = int(reference[i])
        R_ref = _quat_matrix(quats_wxyz[ref])
        offset = R_ref.T @ (positions[i] - positions[ref])  # (3,) in the reference frame
        q = _quat_mul(_quat_conj(quats_wxyz[ref]), quats_wxyz[i])  # wxyz
        rec.log(path, rr.Transform3D(translation=offset, quaternion=[q[1], q[2], q[3], q[0]]), static=True)
