"""One function per group of entities, sending a batch of buffered steps with ``send_columns``.

Each takes the recording stream, the batch's time index (:func:`time_index`) and plain columns,
one row per step of the index (shapes below: ``n`` rows, ``nb`` bodies, ``P`` pads), and sends
every entity of its group in one ``send_columns`` call each. Rerun keeps references to the
arrays it is given (zero-copy) and encodes them later: the caller must not write to them again.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..monitor import STATE_NONE
from .layout import (
    DISPLACEMENT_SCALE,
    FORCE_ARROW_SCALE,
    MEASURE_ENTITIES,
    MOMENT_ARROW_SCALE,
    STATE_COLORS,
    STATE_LABELS,
    STATE_MIN,
    TIMELINE_STEP,
    TIMELINE_TIME,
    state_table,
)

__all__ = [
    "send_block",
    "send_body_poses",
    "send_contacts",
    "send_disturbance",
    "send_disturbance_arrows",
    "send_forces_star",
    "send_grip",
    "send_joints",
    "send_measures",
    "send_pads",
    "time_index",
]

_COLOR_TABLE = state_table(STATE_COLORS, np.uint8)
"""Arrow colour of each pad code, at row ``code - STATE_MIN`` (RGBA). Shape (codes, 4)."""
_LABEL_LENGTHS = state_table({code: len(label.encode()) for code, label in STATE_LABELS.items()}, np.int32)
"""UTF-8 length of each code's label, at row ``code - STATE_MIN``. Shape (codes,)."""
_LABEL_BYTES = np.zeros((_LABEL_LENGTHS.size, _LABEL_LENGTHS.max()), dtype=np.uint8)
"""The UTF-8 bytes of each code's label, zero-padded, at row ``code - STATE_MIN``. Shape (codes, longest)."""
for _code, _label in STATE_LABELS.items():
    _LABEL_BYTES[_code - STATE_MIN, : len(_label.encode())] = np.frombuffer(_label.encode(), dtype=np.uint8)
del _code, _label


def _ns(seconds: np.ndarray) -> np.ndarray:
    """Seconds as exact integer nanoseconds (a float duration would be truncated by Rerun)."""
    return np.round(seconds * 1e9).astype(np.int64).astype("timedelta64[ns]")


def time_index(rr: Any, t: np.ndarray, step: np.ndarray) -> list[Any]:
    """The ``sim_time`` and ``step`` index of a batch: simulated times (n,) [s] and steps (n,) int64."""
    return [rr.TimeColumn(TIMELINE_TIME, duration=_ns(t)), rr.TimeColumn(TIMELINE_STEP, sequence=step)]


def _labels(codes: np.ndarray) -> Any:
    """The label of each pad code (``STATE_LABELS``) as an Arrow string array, built from its
    offsets and bytes (faster than converting numpy strings, and without the start-up cost of
    Arrow's compute functions on their first call)."""
    import pyarrow as pa

    rows = codes - STATE_MIN
    n = _LABEL_LENGTHS[rows]
    offsets = np.zeros(codes.size + 1, dtype=np.int32)
    np.cumsum(n, out=offsets[1:])
    data = _LABEL_BYTES[rows][np.arange(_LABEL_BYTES.shape[1]) < n[:, None]]
    return pa.StringArray.from_buffers(codes.size, pa.py_buffer(offsets), pa.py_buffer(data))


def send_body_poses(
    rr: Any, rec: Any, index: list[Any], body_paths: Sequence[str], position: np.ndarray, quat_wxyz: np.ndarray
) -> None:
    """``/world/bodies/<body>``: each body's transform. ``position`` (n, nb, 3) [m], ``quat_wxyz`` (n, nb, 4)."""
    quat_xyzw = quat_wxyz[:, :, [1, 2, 3, 0]]
    for b, path in enumerate(body_paths):
        rec.send_columns(
            path,
            indexes=index,
            columns=rr.Transform3D.columns(
                translation=np.ascontiguousarray(position[:, b]), quaternion=np.ascontiguousarray(quat_xyzw[:, b])
            ),
        )


def send_contacts(
    rr: Any,
    rec: Any,
    index: list[Any],
    in_contact: np.ndarray,
    position: np.ndarray,
    force: np.ndarray,
    state: np.ndarray,
) -> None:
    """``/world/contacts`` and ``/world/forces``: the touching pads' contact points, and their
    forces on the block as arrows ending there, coloured and labelled by the state each shows.

    Args:
        in_contact: Whether each pad touches. Shape (n, P) bool.
        position: Contact points [m]. Shape (n, P, 3).
        force: Forces on the block [N]. Shape (n, P, 3).
        state: Code each pad shows (``STATE_*``). Shape (n, P) ``STATE_DTYPE``.
    """
    counts = in_contact.sum(axis=1)
    pos = position[in_contact]  # (total, 3)
    vec = force[in_contact] * FORCE_ARROW_SCALE
    codes = state[in_contact]
    rec.send_columns("/world/contacts", indexes=index, columns=rr.Points3D.columns(positions=pos).partition(counts))
    rec.send_columns(
        "/world/forces",
        indexes=index,
        columns=rr.Arrows3D.columns(
            origins=pos - vec, vectors=vec, colors=_COLOR_TABLE[codes - STATE_MIN], labels=_labels(codes)
        ).partition(counts),
    )


def send_disturbance_arrows(
    rr: Any, rec: Any, index: list[Any], block_position: np.ndarray, wrench: np.ndarray
) -> None:
    """``/world/disturbance/{force,moment}``: the applied wrench (n, 6) [N, N·m] as arrows at the
    block's centre of mass (n, 3) [m], the force ending there, the moment starting there."""
    fvec = wrench[:, :3] * FORCE_ARROW_SCALE
    mvec = wrench[:, 3:] * MOMENT_ARROW_SCALE
    rec.send_columns(
        "/world/disturbance/force",
        indexes=index,
        columns=rr.Arrows3D.columns(origins=block_position - fvec, vectors=fvec),
    )
    rec.send_columns(
        "/world/disturbance/moment", indexes=index, columns=rr.Arrows3D.columns(origins=block_position, vectors=mvec)
    )


def send_disturbance(rr: Any, rec: Any, index: list[Any], wrench: np.ndarray) -> None:
    """``/disturbance/{force,moment}``: the magnitudes of the applied wrench (n, 6) [N, N·m]."""
    for path, part in (("/disturbance/force", wrench[:, :3]), ("/disturbance/moment", wrench[:, 3:])):
        rec.send_columns(path, indexes=index, columns=rr.Scalars.columns(scalars=np.linalg.norm(part, axis=1)))


def send_joints(rr: Any, rec: Any, index: list[Any], angles: np.ndarray, setpoint: np.ndarray) -> None:
    """``/joints/angles`` (n, 3) [rad] and ``/joints/setpoint``, the grip set-point (n,) [rad]."""
    rec.send_columns(
        "/joints/angles",
        indexes=index,
        columns=rr.Scalars.columns(scalars=angles).partition(np.full(angles.shape[0], angles.shape[1])),
    )
    rec.send_columns("/joints/setpoint", indexes=index, columns=rr.Scalars.columns(scalars=setpoint))


def send_block(rr: Any, rec: Any, index: list[Any], displacement: np.ndarray) -> None:
    """``/block/displacement``: the block's distance from its held pose (n,) [m], in millimetres."""
    rec.send_columns(
        "/block/displacement", indexes=index, columns=rr.Scalars.columns(scalars=displacement * DISPLACEMENT_SCALE)
    )


def send_measures(rr: Any, rec: Any, index: list[Any], measures: dict[str, np.ndarray]) -> None:
    """``/measures/{cr,pcr,pgr}``: measure name -> values (n,), NaN where not immobilised."""
    for name, path in MEASURE_ENTITIES.items():
        rec.send_columns(path, indexes=index, columns=rr.Scalars.columns(scalars=measures[name]))


def send_pads(
    rr: Any, rec: Any, index: list[Any], normal_force: np.ndarray, distance: np.ndarray, state: np.ndarray
) -> None:
    """``/contacts/{normal_force,distance,pgr_state}``: one series per pad.

    Args:
        normal_force: Sensed normal forces, NaN where not touching [N]. Shape (n, P).
        distance: Distances to the nearest violated constraint [N]. Shape (n, P).
        state: The pads' codes (``STATE_*``), drawn as numbers, none where not touching. Shape (n, P).
    """
    shown = np.where(state == STATE_NONE, np.nan, state.astype(float))
    per_pad = np.full(state.shape[0], state.shape[1])
    for path, values in (
        ("/contacts/normal_force", normal_force),
        ("/contacts/distance", distance),
        ("/contacts/pgr_state", shown),
    ):
        rec.send_columns(path, indexes=index, columns=rr.Scalars.columns(scalars=values.reshape(-1)).partition(per_pad))


def send_forces_star(rr: Any, rec: Any, index: list[Any], position: np.ndarray, force_star: np.ndarray) -> None:
    """``/world/forces_star``: PGR's optimised force of each pad (n, P, 3) [N], NaN where none, as
    arrows ending at the pad's contact point (n, P, 3) [m]; a row without any clears the arrows."""
    have = ~np.isnan(force_star[:, :, 0])  # (n, P)
    vec = force_star[have] * FORCE_ARROW_SCALE
    rec.send_columns(
        "/world/forces_star",
        indexes=index,
        columns=rr.Arrows3D.columns(origins=position[have] - vec, vectors=vec).partition(have.sum(axis=1)),
    )


def send_grip(rr: Any, rec: Any, index: list[Any], setpoint: np.ndarray, y_now: np.ndarray, y_star: np.ndarray) -> None:
    """``/grip/setpoint`` (n,) [rad] and ``/grip/internal_force/{y_now,y_star}[_c]``, one series per
    coordinate ``c`` of the internal force (no suffix when there is one) (n, m) [N]."""
    rec.send_columns("/grip/setpoint", indexes=index, columns=rr.Scalars.columns(scalars=setpoint))
    m = y_now.shape[1]
    for c in range(m):
        suffix = "" if m == 1 else f"_{c}"
        for name, y in (("y_now", y_now), ("y_star", y_star)):
            rec.send_columns(
                f"/grip/internal_force/{name}{suffix}",
                indexes=index,
                columns=rr.Scalars.columns(scalars=np.ascontiguousarray(y[:, c])),
            )
