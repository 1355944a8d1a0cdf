"""The recorder's buffers: one preallocated array per recorded field, a row per buffered step.

:class:`StepColumns` holds the control steps, :class:`SampleColumns` the analysed steps and
:class:`GripColumns` the grip controller's updates. The recorder writes a row per step (plain
numpy, and two small compiled functions for the fields scattered onto bodies and pads) and hands
whole columns to :mod:`talon.outputs.send` at each flush. A row past the last is an
``IndexError``: the recorder flushes before that.

Every buffer is filled when it is made (``np.full``) rather than lazily zeroed by the system
(``np.zeros``), so that the first write to each page does not fault inside the run loop.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numba
import numpy as np

from ..monitor import STATE_DTYPE, STATE_NONE, STATE_UNKNOWN

if TYPE_CHECKING:
    from ..monitor import MonitorSample
    from ..step_record import StepRecord

__all__ = ["GripColumns", "SampleColumns", "StepColumns", "put_body_poses", "put_contacts", "shown_pad_states"]


def _filled(shape: int | tuple[int, ...], value: object = 0, dtype: object = float) -> np.ndarray:
    return np.full(shape, value, dtype=dtype)


@dataclass(frozen=True, slots=True)
class StepColumns:
    """Control steps, one row each (``rows`` rows; ``nb`` bodies, ``P`` pads).

    Attributes:
        step: Control step index. Shape (rows,) int64.
        t: Simulated time [s]. Shape (rows,).
        setpoint: Grip set-point commanded [rad]. Shape (rows,).
        displacement: Block's distance from its held pose [m]. Shape (rows,).
        block_position: Block's centre of mass [m]. Shape (rows, 3).
        disturbance: Applied wrench [N, N·m]. Shape (rows, 6).
        joint_angles: The hand's joints (the talon's thumb, finger A, finger B) [rad]. Shape (rows, joints).
        body_position: Each body's position (that of its reference geom) [m]. Shape (rows, nb, 3).
        body_quat_wxyz: Each body's orientation (w, x, y, z). Shape (rows, nb, 4).
        in_contact: Whether each pad touches. Shape (rows, P) bool.
        contact_position: Each touching pad's contact point [m] (stale where not touching).
            Shape (rows, P, 3).
        contact_force: Each touching pad's force on the block [N] (stale where not touching).
            Shape (rows, P, 3).
    """

    step: np.ndarray
    t: np.ndarray
    setpoint: np.ndarray
    displacement: np.ndarray
    block_position: np.ndarray
    disturbance: np.ndarray
    joint_angles: np.ndarray
    body_position: np.ndarray
    body_quat_wxyz: np.ndarray
    in_contact: np.ndarray
    contact_position: np.ndarray
    contact_force: np.ndarray

    @classmethod
    def allocate(cls, rows: int, bodies: int, pads: int, joints: int) -> StepColumns:
        """Empty columns for ``rows`` steps of a hand of ``bodies`` bodies, ``pads`` pads and ``joints`` joints."""
        return cls(
            step=_filled(rows, dtype=np.int64),
            t=_filled(rows),
            setpoint=_filled(rows),
            displacement=_filled(rows),
            block_position=_filled((rows, 3)),
            disturbance=_filled((rows, 6)),
            joint_angles=_filled((rows, joints)),
            body_position=_filled((rows, bodies, 3)),
            body_quat_wxyz=_filled((rows, bodies, 4)),
            in_contact=_filled((rows, pads), False, bool),
            contact_position=_filled((rows, pads, 3)),
            contact_force=_filled((rows, pads, 3)),
        )

    def put(self, row: int, r: StepRecord, body_geom: np.ndarray) -> None:
        """Write control step ``r`` into row ``row`` (``body_geom``: each body's reference geom, (nb,))."""
        self.step[row] = r.step
        self.t[row] = r.t
        self.setpoint[row] = r.grip_setpoint
        self.displacement[row] = r.displacement
        self.block_position[row] = r.block_position
        self.disturbance[row] = r.disturbance
        self.joint_angles[row] = r.joint_angles
        put_body_poses(row, r.geom_positions, r.geom_quats_wxyz, body_geom, self.body_position, self.body_quat_wxyz)
        put_contacts(
            row, r.contact_pads, r.contact_positions, r.contact_forces,
            self.in_contact, self.contact_position, self.contact_force,
        )  # fmt: skip


@dataclass(frozen=True, slots=True)
class SampleColumns:
    """Analysed steps (the monitor's samples), one row each (``rows`` rows, ``P`` pads).

    Attributes:
        row: The row in :class:`StepColumns` of the step the sample came with. Shape (rows,) int64.
        step: The sample's control step index. Shape (rows,) int64.
        t: The sample's simulated time [s]. Shape (rows,).
        cr, pcr, pgr: The measures, NaN where the grasp is not immobilised. Shape (rows,) each.
        normal_force: Sensed normal force of each pad, NaN where not touching [N]. Shape (rows, P).
        distance: Distance to the nearest violated constraint of each pad [N]. Shape (rows, P).
        pad_state: Code of each pad (``talon.monitor.STATE_*``). Shape (rows, P) ``STATE_DTYPE``.
        force_star: PGR's optimised force of each pad, NaN where none [N]. Shape (rows, P, 3).
    """

    row: np.ndarray
    step: np.ndarray
    t: np.ndarray
    cr: np.ndarray
    pcr: np.ndarray
    pgr: np.ndarray
    normal_force: np.ndarray
    distance: np.ndarray
    pad_state: np.ndarray
    force_star: np.ndarray

    @classmethod
    def allocate(cls, rows: int, pads: int) -> SampleColumns:
        """Empty columns for ``rows`` analysed steps of a hand of ``pads`` pads."""
        return cls(
            row=_filled(rows, dtype=np.int64),
            step=_filled(rows, dtype=np.int64),
            t=_filled(rows),
            cr=_filled(rows),
            pcr=_filled(rows),
            pgr=_filled(rows),
            normal_force=_filled((rows, pads)),
            distance=_filled((rows, pads)),
            pad_state=_filled((rows, pads), STATE_NONE, STATE_DTYPE),
            force_star=_filled((rows, pads, 3)),
        )

    def put(self, j: int, row: int, s: MonitorSample) -> None:
        """Write sample ``s``, which came with the step of row ``row``, into row ``j``."""
        self.row[j] = row
        self.step[j] = s.step
        self.t[j] = s.t
        self.cr[j] = s.cr
        self.pcr[j] = s.pcr
        self.pgr[j] = s.pgr
        self.normal_force[j] = s.pad_normal_force
        self.distance[j] = s.pad_distance
        self.pad_state[j] = s.pad_state
        self.force_star[j] = s.pad_force_star


@dataclass(frozen=True, slots=True)
class GripColumns:
    """The grip controller's updates (a subset of the analysed steps), one row each.

    Attributes:
        step: Control step index. Shape (rows,) int64.
        t: Simulated time [s]. Shape (rows,).
        setpoint: The set-point commanded from the next step on [rad]. Shape (rows,).
        y_now: The internal force applied now, NaN past its coordinates [N]. Shape (rows, m).
        y_star: The internal force tracked, NaN past its coordinates [N]. Shape (rows, m).
    """

    step: np.ndarray
    t: np.ndarray
    setpoint: np.ndarray
    y_now: np.ndarray
    y_star: np.ndarray

    @classmethod
    def allocate(cls, rows: int, coordinates: int) -> GripColumns:
        """Empty columns for ``rows`` updates of ``coordinates`` internal-force coordinates."""
        return cls(
            step=_filled(rows, dtype=np.int64),
            t=_filled(rows),
            setpoint=_filled(rows),
            y_now=_filled((rows, coordinates), np.nan),
            y_star=_filled((rows, coordinates), np.nan),
        )

    def put(self, j: int, r: StepRecord) -> None:
        """Write the grip update of step ``r`` (``r.grip``) into row ``j``; it must fit (:meth:`widened`)."""
        grip = r.grip
        self.step[j], self.t[j], self.setpoint[j] = r.step, r.t, grip.setpoint
        for column, y in ((self.y_now, grip.y_now), (self.y_star, grip.y_star)):
            column[j] = np.nan
            column[j, : y.size] = y

    def widened(self, coordinates: int) -> GripColumns:
        """The same rows with room for ``coordinates`` internal-force coordinates (NaN-padded)."""
        wide = GripColumns.allocate(self.step.shape[0], coordinates)
        m = self.y_now.shape[1]
        wide.step[:], wide.t[:], wide.setpoint[:] = self.step, self.t, self.setpoint
        wide.y_now[:, :m], wide.y_star[:, :m] = self.y_now, self.y_star
        return wide


@numba.njit(cache=True, nogil=True)
def put_body_poses(row, geom_positions, geom_quats_wxyz, body_geom, body_position, body_quat_wxyz):
    """Write each body's pose, that of its reference geom ``body_geom[b]``, into row ``row``.

    Args:
        row: The row to write.
        geom_positions: World position of each geom. Shape (g, 3) [m].
        geom_quats_wxyz: World orientation of each geom (w, x, y, z). Shape (g, 4).
        body_geom: The reference geom of each body. Shape (nb,) int64.
        body_position: :attr:`StepColumns.body_position`, written. Shape (rows, nb, 3).
        body_quat_wxyz: :attr:`StepColumns.body_quat_wxyz`, written. Shape (rows, nb, 4).
    """
    for b in range(body_geom.shape[0]):
        g = body_geom[b]
        body_position[row, b, :] = geom_positions[g, :]
        body_quat_wxyz[row, b, :] = geom_quats_wxyz[g, :]


@numba.njit(cache=True, nogil=True)
def put_contacts(row, pads, positions, forces, in_contact, contact_position, contact_force):
    """Write the sensed contacts of one step onto the pads in row ``row``; the pads not touching
    keep stale positions and forces, which ``in_contact`` masks.

    Args:
        row: The row to write.
        pads: Pad index of each contact. Shape (k,) int64.
        positions: Contact points [m]. Shape (k, 3).
        forces: Each pad's force on the block [N]. Shape (k, 3).
        in_contact: :attr:`StepColumns.in_contact`, written. Shape (rows, P).
        contact_position: :attr:`StepColumns.contact_position`, written. Shape (rows, P, 3).
        contact_force: :attr:`StepColumns.contact_force`, written. Shape (rows, P, 3).
    """
    in_contact[row, :] = False
    for k in range(pads.shape[0]):
        p = pads[k]
        in_contact[row, p] = True
        contact_position[row, p, :] = positions[k, :]
        contact_force[row, p, :] = forces[k, :]


def shown_pad_states(
    rows: np.ndarray, sample_rows: np.ndarray, sample_states: np.ndarray, before: np.ndarray
) -> np.ndarray:
    """The code each touching pad shows at each of ``rows``: its state at the last analysed step
    at or before it, and "in contact, no PGR state" (``STATE_UNKNOWN``) for a pad that was not
    in contact then (it has touched since).

    Args:
        rows: Step rows. Shape (n,) increasing.
        sample_rows: The step row of each analysed step. Shape (m,) increasing.
        sample_states: The pads' codes at each analysed step. Shape (m, P) ``STATE_DTYPE``.
        before: The pads' codes at the last analysed step before these rows. Shape (P,).

    Returns:
        Shape (n, P) ``STATE_DTYPE``.
    """
    last = np.searchsorted(sample_rows, rows, side="right")  # 0: before the first sample here
    codes = np.concatenate([before[None, :], sample_states])[last]
    codes[codes == STATE_NONE] = STATE_UNKNOWN
    return codes
