"""The Rerun recording of a run: the talon and block in 3D, contact forces, and the measure traces.

:class:`Recorder` reads one :class:`~talon.step_record.StepRecord` per control step. Everything
that changes over time is buffered in preallocated columns (:mod:`talon.outputs.columns`) and
sent with ``send_columns`` in batches (every ``batch`` steps and at close) by one function per
group of entities (:mod:`talon.outputs.send`); shapes and styles are logged once, static
(:mod:`talon.outputs.blueprint`). The entities are listed in :mod:`talon.outputs.layout`.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import OutputError
from ..monitor import STATE_DTYPE, STATE_UNKNOWN
from ..step_record import StepRecord
from . import send
from .blueprint import build_blueprint, log_geom_poses, log_guide, log_run_properties, log_shapes, log_styles
from .columns import GripColumns, SampleColumns, StepColumns, put_body_poses, put_contacts, shown_pad_states
from .layout import JOINT_NAMES, entity_name

__all__ = ["DEFAULT_BATCH", "RERUN_LOG_FILTER", "Recorder"]

DEFAULT_BATCH = 10_000
"""Steps buffered between two ``send_columns`` flushes [-] (10 s simulated at 1 ms). Each flush adds
one chunk per entity, and the file's footer keeps an index entry per chunk in memory until the
recording is closed: fewer, larger chunks keep a long run's memory flat."""

RERUN_LOG_FILTER = "warn,re_log_encoding::rrd=off,re_sdk::recording_stream=off"
"""``RUST_LOG`` for the Rerun SDK unless the user set one: its file writer's own multi-line error
reports are silenced, since :class:`Recorder` reports a failed write itself, in one line."""


def _spawn_viewer(rr: Any, recording: Any) -> None:
    """Start a Rerun viewer, preferring the one installed beside this Python (the venv's)."""
    beside = Path(sys.executable).with_name("rerun")
    if beside.is_file():
        rr.spawn(connect=False, executable_path=str(beside), recording=recording)
    else:
        rr.spawn(connect=False, recording=recording)


def _first_line(exn: BaseException) -> str:
    text = str(exn).strip()
    return text.splitlines()[0] if text else type(exn).__name__


def _write_failure(path: Path, exn: BaseException) -> str:
    """Why Rerun's file writer stopped, in words: it reports only that its thread has ended."""
    try:
        full = os.statvfs(path.parent).f_bavail == 0
    except OSError:
        full = False
    why = "no space left on the device" if full else f"the file writer stopped: {_first_line(exn)}"
    return f"could not be written ({why})"


class Recorder:
    """Buffers a run's state step by step and writes it to an ``.rrd`` file (and a viewer).

    Args:
        rrd_path: Output file; its directory is created.
        pad_names: The hand's pads in the fixed order the monitor uses.
        geometry: One dict per drawn geom (``body``, ``name``, ``type``, ``size``, ``rgba``), in
            the order of the per-step geom poses.
        spawn: Also open a Rerun viewer and stream to it.
        batch: Steps buffered between flushes.
        application_id: Rerun application id.
        recording_name: Shown in the viewer (e.g. the scenario's name).
        properties: Extra static text shown under ``/run`` (scenario description, options).
        gravity: The world's gravity vector; the 3D view's "up" is the world axis closest to
            its opposite (default: +z up).
        look_at: Where the 3D view's camera looks at the start (the object's position) [m].
        frame_every: Record the 3D state (body poses, contact points, force and disturbance
            arrows) at one step in this many, and at the last step; the time series keep every
            step. The 3D state is most of a recording's size.
    """

    def __init__(
        self,
        rrd_path: str | Path,
        *,
        pad_names: Sequence[str],
        geometry: Sequence[dict[str, Any]],
        spawn: bool = False,
        batch: int = DEFAULT_BATCH,
        application_id: str = "talon_robustness",
        recording_name: str | None = None,
        properties: dict[str, Any] | None = None,
        gravity: Sequence[float] | None = None,
        look_at: Sequence[float] | None = None,
        frame_every: int = 1,
        joint_names: Sequence[str] | None = None,
    ) -> None:
        os.environ.setdefault("RUST_LOG", RERUN_LOG_FILTER)
        import rerun as rr

        self._rr = rr
        self.path = Path(rrd_path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.pad_names = tuple(pad_names)
        self.joint_names = tuple(JOINT_NAMES if joint_names is None else joint_names)
        self.geometry = list(geometry)
        # Geoms move with their body: one per-step transform per body (that of its first geom),
        # and each geom's constant pose relative to it, logged once (static) at the first step.
        bodies = [str(g.get("body", "world")) for g in self.geometry]
        unique = list(dict.fromkeys(bodies))
        self._body_geom = np.array([bodies.index(b) for b in unique], dtype=np.int64)  # (nb,) reference geom
        self._geom_reference = self._body_geom[[unique.index(b) for b in bodies]]  # (g,) its body's reference geom
        self.body_paths = [f"/world/bodies/{entity_name(b)}" for b in unique]
        """Entity path of each body's transform."""
        self.geom_paths = [
            f"/world/bodies/{entity_name(b)}/{entity_name(g.get('name') or f'geom{i}')}"
            for i, (b, g) in enumerate(zip(bodies, self.geometry, strict=True))
        ]
        """Entity path of each geom's shape and pose in its body."""
        self.batch = int(batch)
        if self.batch < 1:
            raise ValueError(f"batch: got {batch!r}; must be >= 1")
        self.frame_every = int(frame_every)
        if self.frame_every < 1:
            raise ValueError(f"frame_every: got {frame_every!r}; must be >= 1")
        self.rec = rr.RecordingStream(application_id)
        if recording_name:
            self.rec.send_recording_name(recording_name)
        blueprint = build_blueprint(gravity, look_at)
        self.spawned = False
        if spawn:
            try:
                _spawn_viewer(rr, self.rec)
                self.rec.set_sinks(rr.FileSink(str(self.path)), rr.GrpcSink(), default_blueprint=blueprint)
                self.spawned = True
            except Exception as exn:  # no viewer binary, no display: keep the file
                print(
                    f"warning: could not open the Rerun viewer ({_first_line(exn)}); recording to {self.path} only",
                    file=sys.stderr,
                )
        if not self.spawned:
            try:
                self.rec.save(str(self.path), default_blueprint=blueprint)
            except RuntimeError as exn:  # Rerun's file sink could not write the header
                raise OSError(_first_line(exn)) from exn
        self._closed = False
        self.failed: OutputError | None = None
        self._n = self._m = self._g = 0  # steps, analysed steps and grip updates buffered
        self._steps_sent = 0  # steps and analysed steps of the batches sent so far
        self._samples_sent = 0
        self._grip_coordinates = 1  # internal-force coordinates buffered per grip update (widened as needed)
        self._state_before = np.full(len(self.pad_names), STATE_UNKNOWN, dtype=STATE_DTYPE)
        """The pads' codes at the last analysed step sent (none yet: in contact, no PGR state)."""
        self._first_poses: tuple[np.ndarray, np.ndarray] | None = None  # see write
        self._relative_logged = False
        self._alloc()
        self._warm_up()
        log_shapes(rr, self.rec, self.geometry, self.geom_paths, gravity)
        log_styles(rr, self.rec, self.pad_names, self.joint_names)
        log_run_properties(rr, self.rec, properties or {})
        log_guide(rr, self.rec)

    @property
    def steps_recorded(self) -> int:
        """Control steps written so far (sent or buffered)."""
        return self._steps_sent + self._n

    @property
    def samples_recorded(self) -> int:
        """Analysed steps written so far (sent or buffered)."""
        return self._samples_sent + self._m

    def _alloc(self) -> None:
        """New, empty buffers (those sent are Rerun's until it has encoded them)."""
        B = self.batch
        self._steps = StepColumns.allocate(B, len(self.body_paths), len(self.pad_names), len(self.joint_names))
        self._samples = SampleColumns.allocate(B, len(self.pad_names))
        self._grip = GripColumns.allocate(B, self._grip_coordinates)
        self._n = self._m = self._g = 0

    def _warm_up(self) -> None:
        """Load the compiled writers from numba's cache before the first step (the first call in a
        process is slow, which a timed loop should not pay): one call each on a dummy step of the
        types the run loop gives, written to row 0 (overwritten by the first step)."""
        P, g = len(self.pad_names), max(len(self.geometry), 1)

        def readonly(a: np.ndarray) -> np.ndarray:
            a.flags.writeable = False
            return a

        s = self._steps
        put_body_poses(0, np.zeros((g, 3)), np.zeros((g, 4)), self._body_geom, s.body_position, s.body_quat_wxyz)
        cpos = readonly(np.zeros((P, 3)))
        pads = readonly(np.arange(P, dtype=np.int64))
        put_contacts(0, pads, cpos, cpos, s.in_contact, s.contact_position, s.contact_force)

    # ------------------------------------------------------------------ logging
    def write(self, r: StepRecord) -> None:
        """Buffer one control step (sent with the next flush).

        Raises:
            OutputError: the file could not be written (e.g. the disk is full).
            IndexError: the buffer is full because its flush failed.
        """
        if self._closed:
            raise RuntimeError("Recorder is closed")
        if self._first_poses is None:  # the geoms' poses in their bodies, logged with the first batch
            self._first_poses = (np.array(r.geom_positions, dtype=float), np.array(r.geom_quats_wxyz, dtype=float))
        row = self._n
        if row >= self.batch:
            raise IndexError("Recorder: the buffer is full (its flush failed)")
        self._steps.put(row, r, self._body_geom)
        self._n = row + 1
        if r.sample is not None:
            self._samples.put(self._m, row, r.sample)
            self._m += 1
            if r.grip is not None:
                self._add_grip(r)
        if self._n == self.batch:
            self.flush()

    def _add_grip(self, r: StepRecord) -> None:
        """Buffer a grip controller update: ``/grip/internal_force`` (``y_now`` and ``y_star``, one
        series per coordinate) [N] and ``/grip/setpoint`` (commanded from the next step on) [rad]."""
        m = max(r.grip.y_now.size, r.grip.y_star.size)
        if m > self._grip_coordinates:  # more coordinates than buffered so far: widen (rare; hands of q > 1)
            self._grip, self._grip_coordinates = self._grip.widened(m), m
        self._grip.put(self._g, r)
        self._g += 1

    # ------------------------------------------------------------------- flush
    def flush(self) -> None:
        """Send the buffered steps with ``send_columns`` and empty the buffers.

        Raises:
            OutputError: the file could not be written (the previous batch or this one).
        """
        if self.failed is not None:
            raise self.failed
        if not self.spawned:
            # Wait for the previous batch to be on disk (it had a whole batch to get there: this
            # normally returns at once); Rerun's file writer reports a failed write only here.
            self._wait_for_writer()
        self._send()
        self._alloc()

    def _frames(self, closing: bool) -> slice | np.ndarray:
        """The buffered rows whose 3D state is recorded: one step in ``frame_every``, and the last
        step of the run (``closing``)."""
        n = self._n
        if self.frame_every == 1:
            return slice(n)
        is_frame = self._steps.step[:n] % self.frame_every == 0
        if closing:
            is_frame[n - 1] = True
        return np.flatnonzero(is_frame)

    def _send(self, closing: bool = False) -> None:
        """Send the buffered steps; the buffers are Rerun's from then on (see :meth:`_alloc`)."""
        rr, rec = self._rr, self.rec
        n, m, g = self._n, self._m, self._g
        if not self._relative_logged and self._first_poses is not None:
            log_geom_poses(rr, rec, self.geom_paths, self._geom_reference, *self._first_poses)
            self._relative_logged = True
        s, a = self._steps, self._samples
        if n:
            index = send.time_index(rr, s.t[:n], s.step[:n])
            f = self._frames(closing)
            frames = index if isinstance(f, slice) else send.time_index(rr, s.t[f], s.step[f])
            send.send_body_poses(rr, rec, frames, self.body_paths, s.body_position[f], s.body_quat_wxyz[f])
            shown = shown_pad_states(np.arange(n)[f], a.row[:m], a.pad_state[:m], self._state_before)
            send.send_contacts(rr, rec, frames, s.in_contact[f], s.contact_position[f], s.contact_force[f], shown)
            send.send_disturbance_arrows(rr, rec, frames, s.block_position[f], s.disturbance[f])
            send.send_disturbance(rr, rec, index, s.disturbance[:n])
            send.send_joints(rr, rec, index, s.joint_angles[:n], s.setpoint[:n])
            send.send_block(rr, rec, index, s.displacement[:n])
        if m:
            index = send.time_index(rr, a.t[:m], a.step[:m])
            send.send_measures(rr, rec, index, {"cr": a.cr[:m], "pcr": a.pcr[:m], "pgr": a.pgr[:m]})
            send.send_pads(rr, rec, index, a.normal_force[:m], a.distance[:m], a.pad_state[:m])
            send.send_forces_star(rr, rec, index, s.contact_position[a.row[:m]], a.force_star[:m])
            self._state_before = a.pad_state[m - 1].copy()
        if g:
            p = self._grip
            index = send.time_index(rr, p.t[:g], p.step[:g])
            send.send_grip(rr, rec, index, p.setpoint[:g], p.y_now[:g], p.y_star[:g])
        self._steps_sent += n
        self._samples_sent += m
        self._n = self._m = self._g = 0

    def _wait_for_writer(self) -> None:
        """Wait until what was sent is written; a failed write becomes :attr:`failed`, raised."""
        try:
            self.rec.flush()
        except RuntimeError as exn:
            self.failed = OutputError("--rrd", str(self.path), _write_failure(self.path, exn))
            raise self.failed from exn

    def close(self) -> None:
        """Send what is buffered and close the file (its footer is written: it is readable).

        The file is closed even when writing fails, with what could be written.

        Raises:
            OutputError: the file could not be written (e.g. the disk is full).
        """
        if self._closed:
            return
        self._closed = True
        try:
            if self.failed is None:
                self._send(closing=True)
                if self.spawned:
                    try:
                        self.rec.flush()
                    except RuntimeError as exn:  # a viewer that went away must not lose the file
                        print(f"warning: Rerun viewer: {_first_line(exn)}", file=sys.stderr)
                else:
                    self._wait_for_writer()
        finally:
            with contextlib.suppress(RuntimeError):
                self.rec.disconnect()

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
