"""Rerun recording of a run: the talon and block in 3D, contact forces, and the measure traces.

Both writers read one :class:`~talon.step_record.StepRecord` per control step. Everything that
changes over time is buffered in preallocated numpy arrays and sent with ``send_columns`` in
batches (every ``batch`` steps and at close), so recording costs a few microseconds per step;
shapes are logged once, static. :class:`Sinks` opens the outputs of a run together and closes them
together, whatever happens. Entity layout:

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
  ``/block/displacement``.

Timelines: ``sim_time`` (a duration, seconds) and ``step`` (the control step, a sequence).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, NamedTuple, Protocol

import numba
import numpy as np

from .errors import OutputError
from .monitor import (
    STATE_DETACH,
    STATE_NONE,
    STATE_SLIP,
    STATE_STICK,
    STATE_UNKNOWN,
)
from .step_record import StepRecord

__all__ = [
    "DEFAULT_BATCH",
    "FORCE_ARROW_SCALE",
    "JSONL_FLUSH_PERIOD",
    "JsonlWriter",
    "MEASURE_ENTITIES",
    "Recorder",
    "Sink",
    "Sinks",
    "TIMELINE_STEP",
    "TIMELINE_TIME",
    "build_blueprint",
    "read_rrd",
]

TIMELINE_TIME = "sim_time"
"""Timeline of simulated time (a duration) [s]."""
TIMELINE_STEP = "step"
"""Timeline of control steps (a sequence) [-]."""

DEFAULT_BATCH = 10_000
"""Steps buffered between two ``send_columns`` flushes [-] (10 s simulated at 1 ms). Each flush adds
one chunk per entity, and the file's footer keeps an index entry per chunk in memory until the
recording is closed: fewer, larger chunks keep a long run's memory flat."""

JSONL_FLUSH_PERIOD = 0.1
"""Simulated time between two writes of the buffered JSON lines to the file [s]: a run killed
outright (SIGKILL) loses less than this much of them."""

RERUN_LOG_FILTER = "warn,re_log_encoding::rrd=off,re_sdk::recording_stream=off"
"""``RUST_LOG`` for the Rerun SDK unless the user set one: its file writer's own multi-line error
reports are silenced, since :class:`Recorder` reports a failed write itself, in one line."""

FORCE_ARROW_SCALE = 0.004
"""Length of a contact-force arrow per newton [m/N] (the block's weight, 9.8 N, is 4 cm)."""
MOMENT_ARROW_SCALE = 0.2
"""Length of the disturbance-moment arrow per newton-metre [m/(N·m)]."""
CONTACT_POINT_RADIUS = 0.002
"""Radius of the contact points [m]."""
ARROW_RADIUS = 0.0012
"""Radius of the force arrows [m]."""

MEASURE_ENTITIES = {"cr": "/measures/cr", "pcr": "/measures/pcr", "pgr": "/measures/pgr"}
"""Measure name -> entity path of its time series."""

_MEASURE_COLORS = {"cr": (230, 80, 60), "pcr": (60, 140, 230), "pgr": (40, 180, 90)}

_STATE_COLORS = np.zeros((STATE_UNKNOWN + 2, 4), dtype=np.uint8)  # indexed by code + 1
_STATE_COLORS[STATE_NONE + 1] = (120, 120, 120, 255)
_STATE_COLORS[STATE_STICK + 1] = (40, 190, 80, 255)
_STATE_COLORS[STATE_SLIP + 1] = (250, 150, 20, 255)
_STATE_COLORS[STATE_DETACH + 1] = (150, 150, 150, 255)
_STATE_COLORS[STATE_UNKNOWN + 1] = (90, 140, 250, 255)
_STATE_LABELS = np.array(["", "stick", "slip", "detach", "?"])  # indexed by code + 1
_STAR_COLOR = (200, 200, 255, 120)
_DISTURBANCE_COLOR = (230, 40, 200, 255)
_MOMENT_COLOR = (140, 40, 230, 255)


def build_blueprint() -> Any:
    """The default layout: the 3D view beside the time series (measures on top)."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="/world", name="Talon and block"),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="/measures", name="CR, PCR, PGR"),
                rrb.TimeSeriesView(origin="/contacts/normal_force", name="Normal force per pad [N]"),
                rrb.TimeSeriesView(origin="/contacts/distance", name="Distance to violation per pad [N]"),
                rrb.Tabs(
                    rrb.TimeSeriesView(origin="/disturbance", name="Disturbance [N, N·m]"),
                    rrb.TimeSeriesView(
                        origin="/contacts/pgr_state", name="PGR state (0 stick, 1 slip, 2 detach, 3 no PGR state)"
                    ),
                    rrb.TimeSeriesView(origin="/joints", name="Joint angles [rad]"),
                    rrb.TimeSeriesView(origin="/block", name="Block displacement [mm]"),
                    rrb.TimeSeriesView(origin="/grip/internal_force", name="Grip: y_now vs y* [N]"),
                    rrb.TimeSeriesView(origin="/grip/setpoint", name="Grip set-point commanded [rad]"),
                ),
                row_shares=[3, 2, 2, 2],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def _view_coordinates(rr: Any, gravity: Sequence[float] | None) -> Any:
    """Right-handed view coordinates whose "down" is the world axis closest to gravity."""
    if gravity is None or not np.any(np.asarray(gravity, dtype=float)):
        return rr.ViewCoordinates.RIGHT_HAND_Z_UP
    g = np.asarray(gravity, dtype=float)
    axis = int(np.argmax(np.abs(g)))
    name = "XYZ"[axis]
    return getattr(rr.ViewCoordinates, f"RIGHT_HAND_{name}_{'DOWN' if g[axis] > 0 else 'UP'}")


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


def _spawn_viewer(rr: Any, recording: Any) -> None:
    """Start a Rerun viewer, preferring the one installed beside this Python (the venv's)."""
    beside = Path(sys.executable).with_name("rerun")
    if beside.is_file():
        rr.spawn(connect=False, executable_path=str(beside), recording=recording)
    else:
        rr.spawn(connect=False, recording=recording)


def _ns(seconds: np.ndarray) -> np.ndarray:
    """Seconds as exact integer nanoseconds (a float duration would be truncated by Rerun)."""
    return np.round(seconds * 1e9).astype(np.int64).astype("timedelta64[ns]")


def _geom_archetype(rr: Any, geom: dict[str, Any]) -> Any | None:
    """The static shape of one MuJoCo geom in its own frame, or ``None`` if not drawable."""
    kind = str(geom.get("type", "")).lower()
    size = np.asarray(geom.get("size", (0, 0, 0)), dtype=float)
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
    return None


_LABEL_LENGTHS = np.array([len(label.encode()) for label in _STATE_LABELS.tolist()], dtype=np.int32)
_LABEL_BYTES = np.zeros((_STATE_LABELS.size, _LABEL_LENGTHS.max()), dtype=np.uint8)
"""The UTF-8 bytes of each state label, one zero-padded row per label (for :func:`_labels`)."""
for _k, _label in enumerate(_STATE_LABELS.tolist()):
    _LABEL_BYTES[_k, : _LABEL_LENGTHS[_k]] = np.frombuffer(_label.encode(), dtype=np.uint8)
del _k, _label


def _labels(codes: np.ndarray) -> Any:
    """The state label of each code + 1 (``_STATE_LABELS``), as an Arrow string array built from
    its offsets and bytes: ~5x faster than converting the numpy strings, and without the ~0.1 s
    that Arrow's compute functions (a dictionary cast, ``take``) cost on their first call."""
    import pyarrow as pa

    table, lengths = _LABEL_BYTES, _LABEL_LENGTHS
    n = lengths[codes]
    offsets = np.zeros(codes.size + 1, dtype=np.int32)
    np.cumsum(n, out=offsets[1:])
    data = table[codes][np.arange(table.shape[1]) < n[:, None]]
    return pa.StringArray.from_buffers(codes.size, pa.py_buffer(offsets), pa.py_buffer(data))


def _entity_name(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in str(text)) or "unnamed"


class _Blocks:
    """Fields of ``rows`` buffered rows, each a C-contiguous block of a flat float64 buffer, from
    element ``start`` on.

    ``fields`` is name -> shape per row; :meth:`view` gives a field's block as a (rows, *shape)
    array. A recorder buffers its steps and its analysed steps in one such buffer, so that a step
    is one compiled call with few arguments (numba converts each argument of a call, and an array
    per field cost more than the copying itself), while every field stays contiguous for the
    flush. Integers (steps, state codes) and flags are stored as floats (exact below 2**53) and
    converted back at flush.
    """

    def __init__(self, fields: dict[str, tuple[int, ...]], rows: int, start: int = 0) -> None:
        self.rows = rows
        self.shape = dict(fields)
        self.offset: dict[str, int] = {}  # first element of each block
        end = start
        for name, shape in self.shape.items():
            self.offset[name] = end
            end += rows * math.prod(shape)
        self.end = end  # the element after the last block

    def view(self, buffer: np.ndarray, name: str) -> np.ndarray:
        """The block of field ``name`` in ``buffer``. Shape (rows, *shape of the field)."""
        o, shape = self.offset[name], self.shape[name]
        return buffer[o : o + self.rows * math.prod(shape)].reshape(self.rows, *shape)


_STEP_FIELDS = ("step", "t", "frame", "setpoint", "disp", "body_pos", "body_quat", "block", "wrench", "joints",
                "in_contact", "cpos", "cforce", "state")  # fmt: skip
"""Fields of a buffered step (see :meth:`Recorder._layout` for their shapes)."""
_SAMPLE_FIELDS = ("step", "t", "meas", "fn", "d", "state", "star")
"""Fields of a buffered analysed step."""
# Entries of a recorder's int64 ``_aux`` array: the steps and analysed steps buffered, the rows of
# the buffer, constants, the offset of each field's block in the buffer, then ``body_ref`` (the geom
# giving each body's pose, nb), the pads' codes at the last analysed step (P) and the code of each
# pad when it touches (P).
_A_N, _A_M, _A_ROWS, _A_FRAME_EVERY, _A_BODIES, _A_PADS, _A_NONE, _A_UNKNOWN = range(8)
_A_STEP_FIELD = 8  # + index in _STEP_FIELDS
_A_SAMPLE_FIELD = _A_STEP_FIELD + len(_STEP_FIELDS)  # + index in _SAMPLE_FIELDS
_A_HEADER = _A_SAMPLE_FIELD + len(_SAMPLE_FIELDS)
(
    _A_STEP, _A_T, _A_FRAME, _A_SETPOINT, _A_DISP, _A_BODY_POS, _A_BODY_QUAT, _A_BLOCK, _A_WRENCH, _A_JOINTS,
    _A_IN_CONTACT, _A_CPOS, _A_CFORCE, _A_STATE,
) = range(_A_STEP_FIELD, _A_SAMPLE_FIELD)  # fmt: skip
_A_S_STEP, _A_S_T, _A_S_MEAS, _A_S_FN, _A_S_D, _A_S_STATE, _A_S_STAR = range(_A_SAMPLE_FIELD, _A_HEADER)


class StepData(NamedTuple):
    """One control step as the compiled writers take it: what the recorder buffers of a
    :class:`~talon.step_record.StepRecord`.

    Passed from Python as a plain tuple in this order (numba takes a named tuple of arrays from
    Python through a slow path) and named again inside the compiled code; so are
    :class:`SampleData` and :class:`Buffers`.
    """

    step: int  # control step [-]
    t: float  # simulated time [s]
    setpoint: float  # grip set-point commanded for the step [rad]
    disp: float  # block's distance from its held pose [m]
    gpos: np.ndarray  # (g, 3): world position of each drawn geom [m]
    gquat: np.ndarray  # (g, 4): world orientation of each drawn geom (w, x, y, z) [-]
    block: np.ndarray  # (3,): block's centre of mass [m]
    wrench: np.ndarray  # (6,): disturbance at the block's centre of mass [N, N m]
    joints: np.ndarray  # (3,): thumb, finger A, finger B [rad]
    pads: np.ndarray  # (k,) int64: pad index of each sensed contact, increasing
    cpos: np.ndarray  # (k, 3): sensed contact points [m]
    cforce: np.ndarray  # (k, 3): sensed force of each pad on the block [N]


class SampleData(NamedTuple):
    """One analysed step as the compiled writers take it: what the recorder buffers of a
    :class:`~talon.monitor.MonitorSample` (P pads, in the monitor's order)."""

    step: int  # control step [-]
    t: float  # simulated time [s]
    cr: float  # CR, NaN when the grasp is not immobilised [scaled wrench units]
    pcr: float  # PCR, likewise
    pgr: float  # PGR, likewise
    fn: np.ndarray  # (P,): sensed normal force of each pad, NaN when not in contact [N]
    dist: np.ndarray  # (P,): distance to the nearest violated constraint, NaN when not in contact [N]
    state: np.ndarray  # (P,) int8: code of each pad (STATE_*)
    star: np.ndarray  # (P, 3): PGR's optimised force of each pad, NaN where none [N]


class Buffers(NamedTuple):
    """A recorder's buffers (the compiled writers fill them, :meth:`Recorder.flush` sends them)."""

    buf: np.ndarray  # flat float64: a block per field of the buffered steps, then of the analysed steps (_Blocks)
    aux: np.ndarray  # (_A_HEADER + nb + 2 P,) int64: counts, constants, offsets of the blocks, pad codes (_A_*)


@numba.njit(cache=True, nogil=True)
def _put_step(step, buffers):
    """Write one control step (a :class:`StepData`) into the next step row of the
    :class:`Buffers`; returns the steps buffered (see :meth:`Recorder.write`).

    The pads that touch get their code when touching (their state at the last analysed step, "in
    contact, no PGR state" if they had none), the others their last code; the contact fields of
    pads not in contact keep old values that the in-contact flags mask.
    """
    s, into = StepData(*step), Buffers(*buffers)
    buf, aux = into.buf, into.aux
    i = aux[_A_N]
    if i >= aux[_A_ROWS]:
        raise IndexError("Recorder: the buffer is full (its flush failed)")
    nb, P = aux[_A_BODIES], aux[_A_PADS]
    ref, last, touching = _A_HEADER, _A_HEADER + nb, _A_HEADER + nb + P
    buf[aux[_A_STEP] + i] = s.step
    buf[aux[_A_T] + i] = s.t
    buf[aux[_A_FRAME] + i] = 1.0 if s.step % aux[_A_FRAME_EVERY] == 0 else 0.0
    buf[aux[_A_SETPOINT] + i] = s.setpoint
    buf[aux[_A_DISP] + i] = s.disp
    o, q = aux[_A_BODY_POS] + 3 * nb * i, aux[_A_BODY_QUAT] + 4 * nb * i
    for b in range(nb):
        g = aux[ref + b]
        for j in range(3):
            buf[o + 3 * b + j] = s.gpos[g, j]
        for j in range(4):
            buf[q + 4 * b + j] = s.gquat[g, j]
    o, q, w = aux[_A_BLOCK] + 3 * i, aux[_A_JOINTS] + 3 * i, aux[_A_WRENCH] + 6 * i
    for j in range(3):
        buf[o + j] = s.block[j]
        buf[q + j] = s.joints[j]
    for j in range(6):
        buf[w + j] = s.wrench[j]
    inc, st = aux[_A_IN_CONTACT] + P * i, aux[_A_STATE] + P * i
    cp, cf = aux[_A_CPOS] + 3 * P * i, aux[_A_CFORCE] + 3 * P * i
    for p in range(P):
        buf[inc + p] = 0.0
        buf[st + p] = aux[last + p]
    for r in range(s.pads.shape[0]):
        p = s.pads[r]
        buf[inc + p] = 1.0
        buf[st + p] = aux[touching + p]
        for j in range(3):
            buf[cp + 3 * p + j] = s.cpos[r, j]
            buf[cf + 3 * p + j] = s.cforce[r, j]
    aux[_A_N] = i + 1
    return i + 1


@numba.njit(cache=True, nogil=True)
def _put_sample(sample, buffers):
    """Write one analysed step (a :class:`SampleData`) into the next sample row of the
    :class:`Buffers`; the pads' last codes become its states, and their codes when touching too
    (``unknown`` for a pad not in contact now)."""
    s, into = SampleData(*sample), Buffers(*buffers)
    buf, aux = into.buf, into.aux
    nb, P = aux[_A_BODIES], aux[_A_PADS]
    none, unknown = aux[_A_NONE], aux[_A_UNKNOWN]
    last, touching = _A_HEADER + nb, _A_HEADER + nb + P
    j = aux[_A_M]
    aux[_A_M] = j + 1
    buf[aux[_A_S_STEP] + j] = s.step
    buf[aux[_A_S_T] + j] = s.t
    o = aux[_A_S_MEAS] + 3 * j
    buf[o] = s.cr
    buf[o + 1] = s.pcr
    buf[o + 2] = s.pgr
    fo, do, so, xo = aux[_A_S_FN] + P * j, aux[_A_S_D] + P * j, aux[_A_S_STATE] + P * j, aux[_A_S_STAR] + 3 * P * j
    for p in range(P):
        code = s.state[p]
        buf[fo + p] = s.fn[p]
        buf[do + p] = s.dist[p]
        buf[so + p] = np.nan if code == none else code
        aux[last + p] = code
        aux[touching + p] = unknown if code == none else code
        for c in range(3):
            buf[xo + 3 * p + c] = s.star[p, c]


@numba.njit(cache=True, nogil=True)
def _put_analysed_step(step, sample, buffers):
    """:func:`_put_sample` then :func:`_put_step` (the step's pads take this analysis's states),
    in one call; returns the steps buffered."""
    aux = Buffers(*buffers).aux
    if aux[_A_N] >= aux[_A_ROWS]:  # (as many analysed steps as steps at most)
        raise IndexError("Recorder: the buffer is full (its flush failed)")
    _put_sample(sample, buffers)
    return _put_step(step, buffers)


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
        frame_every: int = 1,
    ) -> None:
        os.environ.setdefault("RUST_LOG", RERUN_LOG_FILTER)
        import rerun as rr

        self._rr = rr
        self.path = Path(rrd_path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.pad_names = tuple(pad_names)
        self.geometry = list(geometry)
        # Geoms move with their body: one per-step transform per body (that of its first geom),
        # and each geom's constant pose relative to it, logged once (static) at the first step.
        bodies = [str(g.get("body", "world")) for g in self.geometry]
        self._bodies = list(dict.fromkeys(bodies))
        self._body_ref = np.array([bodies.index(b) for b in self._bodies], dtype=np.int64)  # (nb,) geom
        self._geom_body = np.array([self._bodies.index(b) for b in bodies], dtype=np.int64)  # (g,)
        self._relative_logged = False
        self.batch = int(batch)
        if self.batch < 1:
            raise ValueError(f"batch: got {batch!r}; must be >= 1")
        self.frame_every = int(frame_every)
        if self.frame_every < 1:
            raise ValueError(f"frame_every: got {frame_every!r}; must be >= 1")
        self.rec = rr.RecordingStream(application_id)
        if recording_name:
            self.rec.send_recording_name(recording_name)
        blueprint = build_blueprint()
        self.spawned = False
        if spawn:
            try:
                _spawn_viewer(rr, self.rec)
                self.rec.set_sinks(rr.FileSink(str(self.path)), rr.GrpcSink(), default_blueprint=blueprint)
                self.spawned = True
            except Exception as exn:  # no viewer binary, no display: keep the file
                first = str(exn).strip().splitlines()[0] if str(exn).strip() else type(exn).__name__
                print(
                    f"warning: could not open the Rerun viewer ({first}); recording to {self.path} only",
                    file=sys.stderr,
                )
        if not self.spawned:
            try:
                self.rec.save(str(self.path), default_blueprint=blueprint)
            except RuntimeError as exn:  # Rerun's file sink could not write the header
                raise OSError(_first_line(exn)) from exn
        self._closed = False
        self.failed: OutputError | None = None
        self._steps_sent = 0  # steps and analysed steps of the batches sent so far
        self._samples_sent = 0
        self._grip_m = 1  # internal-force coordinates buffered per grip update (widened as needed)
        self._first_poses: tuple[np.ndarray, np.ndarray] | None = None  # see write
        self._layout()
        self._alloc()
        self._warm_up()
        self._log_static(properties or {}, gravity)

    @property
    def steps_recorded(self) -> int:
        """Control steps written so far (sent or buffered)."""
        return self._steps_sent + self._n

    @property
    def samples_recorded(self) -> int:
        """Analysed steps written so far (sent or buffered)."""
        return self._samples_sent + self._m

    @property
    def _n(self) -> int:
        """Steps buffered (counted by the compiled writers)."""
        return int(self._aux[_A_N])

    @property
    def _m(self) -> int:
        """Analysed steps buffered."""
        return int(self._aux[_A_M])

    # ----------------------------------------------------------------- buffers
    def _layout(self) -> None:
        """The fields of the steps and of the analysed steps in the buffer, and ``_aux`` (see ``_A_*``)."""
        nb, P, B = len(self._bodies), len(self.pad_names), self.batch
        shapes = {"body_pos": (nb, 3), "body_quat": (nb, 4), "block": (3,), "wrench": (6,), "joints": (3,),
                  "in_contact": (P,), "cpos": (P, 3), "cforce": (P, 3), "state": (P,)}  # fmt: skip
        self._steps = _Blocks({name: shapes.get(name, ()) for name in _STEP_FIELDS}, B)
        shapes = {"meas": (3,), "fn": (P,), "d": (P,), "state": (P,), "star": (P, 3)}
        self._samples = _Blocks({name: shapes.get(name, ()) for name in _SAMPLE_FIELDS}, B, self._steps.end)
        aux = np.zeros(_A_HEADER + nb + 2 * P, dtype=np.int64)
        aux[:_A_STEP_FIELD] = (0, 0, B, self.frame_every, nb, P, STATE_NONE, STATE_UNKNOWN)
        aux[_A_STEP_FIELD:_A_SAMPLE_FIELD] = [self._steps.offset[name] for name in _STEP_FIELDS]
        aux[_A_SAMPLE_FIELD:_A_HEADER] = [self._samples.offset[name] for name in _SAMPLE_FIELDS]
        aux[_A_HEADER : _A_HEADER + nb] = self._body_ref
        self._aux = aux
        # The pads' codes at the last analysed step and when touching (views of _aux).
        self._last_state = aux[_A_HEADER + nb : _A_HEADER + nb + P]
        self._touching_state = aux[_A_HEADER + nb + P :]
        self._set_last_state(np.full(P, STATE_UNKNOWN, dtype=np.int8))

    def _alloc(self) -> None:
        """New, empty buffers (those sent are Rerun's until it has encoded them)."""
        B = self.batch
        # Filled now rather than lazily zeroed by the system (np.zeros): a first write to each page
        # would otherwise fault inside the timed loop (~0.3 us per step here).
        self._buf = np.full(self._samples.end, 0.0)
        self._buffers = (self._buf, self._aux)  # a Buffers
        self._aux[[_A_N, _A_M]] = 0
        # grip controller updates (a subset of the analysed steps): y_now, y* and the commanded set-point
        self._g = 0
        self._g_step = np.zeros(B, dtype=np.int64)
        self._g_t = np.zeros(B)
        self._g_y = np.full((B, 2, self._grip_m), np.nan)
        self._g_sp = np.zeros(B)

    def _warm_up(self) -> None:
        """Load the compiled buffer writers from numba's cache before the first step (the first
        call in a process takes tens of milliseconds, which a timed loop should not pay): one call
        each on a dummy step of the types the run loop gives, written to row 0 (overwritten by the
        first step) with the pads' states and the counts restored after."""
        P, g = len(self.pad_names), max(len(self.geometry), 1)

        def readonly(a: np.ndarray) -> np.ndarray:
            a.flags.writeable = False
            return a

        pads = readonly(np.arange(P, dtype=np.int64))
        cpos = readonly(np.zeros((P, 3)))
        state = readonly(np.full(P, STATE_UNKNOWN, dtype=np.int8))
        last = self._last_state.copy()
        # A StepData and a SampleData, as plain tuples.
        step = (0, 0.0, 0.0, 0.0, np.zeros((g, 3)), np.zeros((g, 4)), np.zeros(3), np.zeros(6), np.zeros(3),
                pads, cpos, cpos)  # fmt: skip
        sample = (0, 0.0, 0.0, 0.0, 0.0, np.zeros(P), np.zeros(P), state, np.zeros((P, 3)))
        _put_step(step, self._buffers)
        self._aux[[_A_N, _A_M]] = 0
        _put_analysed_step(step, sample, self._buffers)
        self._aux[[_A_N, _A_M]] = 0
        self._set_last_state(last)

    def _set_last_state(self, state: np.ndarray) -> None:
        """The pads' codes at the last analysed step, kept until the next one. Shape (P,).

        Between analysed steps a pad keeps its last state; one that has touched since is
        "in contact, no PGR state" (blue), not "not in contact" (grey): ``_touching_state`` is
        the code of each pad when it touches, worked out once per analysed step.
        """
        self._last_state[:] = state
        self._touching_state[:] = state
        self._touching_state[self._last_state == STATE_NONE] = STATE_UNKNOWN

    def _log_static(self, properties: dict[str, Any], gravity: Sequence[float] | None) -> None:
        rr, rec = self._rr, self.rec
        rec.log("/world", _view_coordinates(rr, gravity), static=True)
        for i, g in enumerate(self.geometry):
            arch = _geom_archetype(rr, g)
            if arch is not None:
                rec.log(self._geom_path(i), arch, static=True)
        rec.log("/world/forces", rr.Arrows3D.from_fields(radii=ARROW_RADIUS, show_labels=False), static=True)
        rec.log(
            "/world/forces_star", rr.Arrows3D.from_fields(radii=ARROW_RADIUS * 0.6, colors=[_STAR_COLOR]), static=True
        )
        rec.log(
            "/world/contacts", rr.Points3D.from_fields(radii=CONTACT_POINT_RADIUS, colors=[(250, 250, 60)]), static=True
        )
        rec.log(
            "/world/disturbance/force",
            rr.Arrows3D.from_fields(radii=ARROW_RADIUS * 2, colors=[_DISTURBANCE_COLOR]),
            static=True,
        )
        rec.log(
            "/world/disturbance/moment",
            rr.Arrows3D.from_fields(radii=ARROW_RADIUS * 2, colors=[_MOMENT_COLOR]),
            static=True,
        )
        for name, path in MEASURE_ENTITIES.items():
            rec.log(path, rr.SeriesLines(names=name.upper(), colors=[_MEASURE_COLORS[name]], widths=2), static=True)
        pads = list(self.pad_names)
        rec.log("/contacts/normal_force", rr.SeriesLines(names=pads), static=True)
        rec.log("/contacts/distance", rr.SeriesLines(names=pads), static=True)
        rec.log("/contacts/pgr_state", rr.SeriesPoints(names=pads, marker_sizes=[2.0] * len(pads)), static=True)
        rec.log("/disturbance/force", rr.SeriesLines(names="|force| [N]", colors=[_DISTURBANCE_COLOR]), static=True)
        rec.log("/disturbance/moment", rr.SeriesLines(names="|moment| [N·m]", colors=[_MOMENT_COLOR]), static=True)
        rec.log("/joints/angles", rr.SeriesLines(names=["thumb", "finger A", "finger B"]), static=True)
        rec.log("/joints/setpoint", rr.SeriesLines(names="grip set-point", colors=[(0, 0, 0)]), static=True)
        rec.log("/block/displacement", rr.SeriesLines(names="displacement [mm]"), static=True)
        if properties:
            text = "\n".join(f"- **{k}**: {v}" for k, v in properties.items())
            rec.log("/run", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)

    def _body_path(self, b: int) -> str:
        return f"/world/bodies/{_entity_name(self._bodies[b])}"

    def _geom_path(self, i: int) -> str:
        name = _entity_name(self.geometry[i].get("name") or f"geom{i}")
        return f"{self._body_path(int(self._geom_body[i]))}/{name}"

    def _log_relative_poses(self, positions: np.ndarray, quats_wxyz: np.ndarray) -> None:
        """Each geom's pose in its body's reference frame (constant for a rigid body), static."""
        rr = self._rr
        for i in range(len(self.geometry)):
            ref = int(self._body_ref[self._geom_body[i]])
            R_ref = _quat_matrix(quats_wxyz[ref])
            offset = R_ref.T @ (positions[i] - positions[ref])  # (3,) in the reference frame
            q = _quat_mul(_quat_conj(quats_wxyz[ref]), quats_wxyz[i])  # wxyz
            self.rec.log(
                self._geom_path(i),
                rr.Transform3D(translation=offset, quaternion=[q[1], q[2], q[3], q[0]]),
                static=True,
            )
        self._relative_logged = True

    # ------------------------------------------------------------------ logging
    def write(self, r: StepRecord) -> None:
        """Buffer one control step (sent with the next flush): one compiled call.

        Raises:
            OutputError: the file could not be written (e.g. the disk is full).
        """
        if self._closed:
            raise RuntimeError("Recorder is closed")
        if self._first_poses is None:  # the geoms' poses in their bodies, logged with the first batch
            self._first_poses = (np.array(r.geom_positions, dtype=float), np.array(r.geom_quats_wxyz, dtype=float))
        s = r.sample
        # A StepData (and a SampleData), as plain tuples.
        step = (r.step, r.t, r.grip_setpoint, r.displacement, r.geom_positions, r.geom_quats_wxyz, r.block_position,
                r.disturbance, r.joint_angles, r.contact_pads, r.contact_positions, r.contact_forces)  # fmt: skip
        if s is None:
            n = _put_step(step, self._buffers)
        else:  # the step's pads take the states of this analysis (which they keep until the next)
            sample = (s.step, s.t, s.cr, s.pcr, s.pgr, s.pad_normal_force, s.pad_distance, s.pad_state,
                      s.pad_force_star)  # fmt: skip
            n = _put_analysed_step(step, sample, self._buffers)
            if r.grip is not None:
                self._add_grip(r)
        if n == self.batch:
            self.flush()

    def _add_grip(self, r: StepRecord) -> None:
        """Buffer a grip controller update: ``/grip/internal_force`` (``y_now`` and ``y_star``, one
        series per coordinate) [N] and ``/grip/setpoint`` (commanded from the next step on) [rad]."""
        grip = r.grip
        m = max(grip.y_now.size, grip.y_star.size)
        if m > self._grip_m:  # more coordinates than buffered so far: widen (rare; hands of q > 1)
            wide = np.full((self.batch, 2, m), np.nan)
            wide[:, :, : self._grip_m] = self._g_y
            self._g_y, self._grip_m = wide, m
        j = self._g
        self._g_step[j], self._g_t[j], self._g_sp[j] = r.step, r.t, grip.setpoint
        row = self._g_y[j]
        row[:] = np.nan
        row[0, : grip.y_now.size] = grip.y_now
        row[1, : grip.y_star.size] = grip.y_star
        self._g = j + 1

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

    def _send(self) -> None:
        """Send the buffered steps; the buffers are Rerun's from then on (see :meth:`_alloc`)."""
        rr, rec = self._rr, self.rec
        n, m = self._n, self._m
        if not self._relative_logged and self._first_poses is not None:
            self._log_relative_poses(*self._first_poses)
        if n:

            def steps(name: str) -> np.ndarray:
                return self._steps.view(self._buf, name)[:n]

            t = steps("t")
            step = steps("step").astype(np.int64)
            idx = [rr.TimeColumn(TIMELINE_TIME, duration=_ns(t)), rr.TimeColumn(TIMELINE_STEP, sequence=step)]
            # 3D frames: every step, or one in `frame_every` (and the last one sent at close).
            f = slice(n) if self.frame_every == 1 else np.flatnonzero(steps("frame"))
            fidx = (
                idx
                if self.frame_every == 1
                else [
                    rr.TimeColumn(TIMELINE_TIME, duration=_ns(t[f])),
                    rr.TimeColumn(TIMELINE_STEP, sequence=step[f]),
                ]
            )

            def frames(name: str) -> np.ndarray:
                return steps(name)[f]

            body_pos = frames("body_pos")  # (nf, nb, 3)
            body_quat = frames("body_quat")[:, :, [1, 2, 3, 0]]  # (nf, nb, 4) xyzw
            for b in range(len(self._bodies)):
                rec.send_columns(
                    self._body_path(b),
                    indexes=fidx,
                    columns=rr.Transform3D.columns(
                        translation=np.ascontiguousarray(body_pos[:, b]),
                        quaternion=np.ascontiguousarray(body_quat[:, b]),
                    ),
                )
            inc = frames("in_contact") != 0
            counts = inc.sum(axis=1)
            pos = frames("cpos")[inc]  # (total, 3)
            force = frames("cforce")[inc]
            vec = force * FORCE_ARROW_SCALE
            codes = frames("state")[inc].astype(np.int64) + 1
            colors = _STATE_COLORS[codes]
            rec.send_columns(
                "/world/contacts", indexes=fidx, columns=rr.Points3D.columns(positions=pos).partition(counts)
            )
            rec.send_columns(
                "/world/forces",
                indexes=fidx,
                columns=rr.Arrows3D.columns(
                    origins=pos - vec, vectors=vec, colors=colors, labels=_labels(codes)
                ).partition(counts),
            )
            w = steps("wrench")
            block = frames("block")
            wf = frames("wrench")
            fvec = wf[:, :3] * FORCE_ARROW_SCALE
            mvec = wf[:, 3:] * MOMENT_ARROW_SCALE
            rec.send_columns(
                "/world/disturbance/force",
                indexes=fidx,
                columns=rr.Arrows3D.columns(origins=block - fvec, vectors=fvec),
            )
            rec.send_columns(
                "/world/disturbance/moment", indexes=fidx, columns=rr.Arrows3D.columns(origins=block, vectors=mvec)
            )
            rec.send_columns(
                "/disturbance/force", indexes=idx, columns=rr.Scalars.columns(scalars=np.linalg.norm(w[:, :3], axis=1))
            )
            rec.send_columns(
                "/disturbance/moment", indexes=idx, columns=rr.Scalars.columns(scalars=np.linalg.norm(w[:, 3:], axis=1))
            )
            rec.send_columns(
                "/joints/angles",
                indexes=idx,
                columns=rr.Scalars.columns(scalars=steps("joints")).partition(np.full(n, 3)),
            )
            rec.send_columns("/joints/setpoint", indexes=idx, columns=rr.Scalars.columns(scalars=steps("setpoint")))
            rec.send_columns(
                "/block/displacement", indexes=idx, columns=rr.Scalars.columns(scalars=steps("disp") * 1e3)
            )
        if m:
            P = len(self.pad_names)

            def samples(name: str) -> np.ndarray:
                return self._samples.view(self._buf, name)[:m]

            s_step = samples("step").astype(np.int64)
            sidx = [
                rr.TimeColumn(TIMELINE_TIME, duration=_ns(samples("t"))),
                rr.TimeColumn(TIMELINE_STEP, sequence=s_step),
            ]
            meas = samples("meas")
            for k, path in enumerate(MEASURE_ENTITIES.values()):
                rec.send_columns(path, indexes=sidx, columns=rr.Scalars.columns(scalars=meas[:, k]))
            per_pad = np.full(m, P)
            for path, name in (
                ("/contacts/normal_force", "fn"),
                ("/contacts/distance", "d"),
                ("/contacts/pgr_state", "state"),
            ):
                rec.send_columns(
                    path,
                    indexes=sidx,
                    columns=rr.Scalars.columns(scalars=samples(name).reshape(-1)).partition(per_pad),
                )
            star = samples("star")
            have = ~np.isnan(star[:, :, 0])  # (m, P); a row without any clears the arrows
            cpos = self._contact_positions_for_samples(s_step)
            vec = star[have] * FORCE_ARROW_SCALE
            rec.send_columns(
                "/world/forces_star",
                indexes=sidx,
                columns=rr.Arrows3D.columns(origins=cpos[have] - vec, vectors=vec).partition(have.sum(axis=1)),
            )
        g = self._g
        if g:
            gidx = [
                rr.TimeColumn(TIMELINE_TIME, duration=_ns(self._g_t[:g])),
                rr.TimeColumn(TIMELINE_STEP, sequence=self._g_step[:g]),
            ]
            rec.send_columns("/grip/setpoint", indexes=gidx, columns=rr.Scalars.columns(scalars=self._g_sp[:g]))
            for c in range(self._grip_m):
                suffix = "" if self._grip_m == 1 else f"_{c}"
                for k, name in enumerate(("y_now", "y_star")):
                    rec.send_columns(
                        f"/grip/internal_force/{name}{suffix}",
                        indexes=gidx,
                        columns=rr.Scalars.columns(scalars=np.ascontiguousarray(self._g_y[:g, k, c])),
                    )
        # Rerun keeps references to the arrays it was given (zero-copy) and encodes them later:
        # hand them over, and write the next steps to new buffers (flush) rather than to these.
        self._steps_sent += n
        self._samples_sent += m
        self._aux[[_A_N, _A_M]] = 0
        self._g = 0

    def _contact_positions_for_samples(self, s_step: np.ndarray) -> np.ndarray:
        """Contact positions at each buffered analysed step (``s_step``: their steps). Shape (m, P, 3) [m]."""
        n = self._n
        row = np.clip(np.searchsorted(self._steps.view(self._buf, "step")[:n], s_step), 0, max(n - 1, 0))
        return self._steps.view(self._buf, "cpos")[row]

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
        if self._n:
            self._steps.view(self._buf, "frame")[self._n - 1] = 1.0  # the final state is always drawn
        try:
            if self.failed is None:
                self._send()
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


def read_rrd(path: str | Path) -> tuple[dict[str, dict[str, list]], dict[str, dict[str, list]]]:
    """Read a closed recording back: ``(temporal, static)``, entity -> column name -> values.

    Temporal rows are sorted by the ``step`` timeline; column names are Rerun's
    (``Scalars:scalars``, ``Arrows3D:vectors``, ``step``, ``sim_time``, ...). Durations
    (``sim_time``) are returned as float seconds.
    """
    import pyarrow as pa
    from rerun.chunk import RrdReader

    temporal: dict[str, dict[str, list]] = {}
    static: dict[str, dict[str, list]] = {}
    for chunk in RrdReader(str(path)).stream().to_chunks():
        rb = chunk.to_record_batch()
        target = static if chunk.is_static else temporal
        cols = target.setdefault(chunk.entity_path, {})
        for name in rb.schema.names:
            if name == "rerun.controls.RowId":
                continue
            col = rb.column(name)
            if pa.types.is_duration(col.type):
                unit = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}[col.type.unit]
                values = (np.asarray(col.cast(pa.int64()).to_numpy(zero_copy_only=False)) * unit).tolist()
            else:
                values = col.to_pylist()
            cols.setdefault(name, []).extend(values)
    for cols in temporal.values():
        steps = cols.get(TIMELINE_STEP)
        if steps is not None:
            order = np.argsort(np.asarray(steps), kind="stable")
            for name, values in cols.items():
                if len(values) == len(order):
                    cols[name] = [values[i] for i in order]
    return temporal, static


class JsonlWriter:
    """Writes one JSON object per analysed step; the lines reach the file every
    ``flush_period`` of simulated time (and at close).

    Each line has ``step``, ``t`` [s], ``cr``, ``pcr``, ``pgr`` (``null`` when not immobilised),
    ``reason``, ``pgr_states`` (per contact), ``y_star`` (PGR's maximiser), ``contacts`` (pad,
    position [m], normal, force [N], world frame), ``block_position`` [m], ``block_displacement``
    [m], ``disturbance`` (6 numbers [N, N·m]), ``joint_angles`` [rad], ``grip_setpoint`` [rad];
    when a grip controller fills them, ``y_now`` and ``y_target`` (the record's ``y_now`` and
    ``y_star``: the internal force applied now and the one tracked [N]) and ``grip`` (the
    controller's update: ``policy``, ``status``, ``y_now`` and ``y_star`` [N] in the engine's
    coordinates, the ``setpoint`` [rad] it commands from the next step on, the ``limit`` that cut
    it, the ``reason`` it holds); and, when something happened at that step, ``events`` (e.g. a
    measure first reaching zero, the grip controller holding).

    Args:
        path: Output file; its directory is created.
        pad_names: The hand's pads, in the monitor's order.
        flush_period: Simulated time between two writes to the file [s].
    """

    def __init__(self, path: str | Path, *, pad_names: Sequence[str], flush_period: float = JSONL_FLUSH_PERIOD) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.pad_names = tuple(pad_names)
        self._file = open(self.path, "wb", buffering=0)  # noqa: SIM115 - closed by close()
        self._lines: list[str] = []
        self.flush_period = float(flush_period)
        self._flushed_t = -math.inf
        self.lines_written = 0
        self.failed: OutputError | None = None
        self._pad_json = [json.dumps(name) for name in self.pad_names]

    def write(self, r: StepRecord) -> None:
        """Buffer the line of an analysed step (other steps have none).

        Raises:
            OutputError: the file could not be written (e.g. the disk is full).
        """
        sample = r.sample
        if sample is None:
            return
        # Formatted by hand: repr() of finite floats and of lists of them is valid JSON, and this
        # costs a fraction of json.dumps on the nested dict.
        names = self._pad_json
        pos, nor, frc = (_jrows(a) for a in (r.contact_positions, r.contact_normals, r.contact_forces))
        contacts = ",".join(
            f'{{"pad":{names[p]},"position":{pos[k]},"normal":{nor[k]},"force":{frc[k]}}}'
            for k, p in enumerate(r.contact_pads.tolist())
        )
        reason = "null" if sample.reason is None else json.dumps(sample.reason)
        states = json.dumps(list(sample.pgr_states))
        line = (
            f'{{"step":{int(r.step)},"t":{float(r.t)!r},"cr":{_jnum(sample.cr)},'
            f'"pcr":{_jnum(sample.pcr)},"pgr":{_jnum(sample.pgr)},"reason":{reason},'
            f'"pgr_states":{states},"y_star":{_jlist(sample.y_star)},"contacts":[{contacts}],'
            f'"block_position":{_jlist(r.block_position)},"block_displacement":{_jnum(r.displacement)},'
            f'"disturbance":{_jlist(r.disturbance)},"joint_angles":{_jlist(r.joint_angles)},'
            f'"grip_setpoint":{_jnum(r.grip_setpoint)}'
        )
        if r.y_now is not None:
            line += ',"y_now":' + _jlist(r.y_now)
        if r.y_star is not None:
            line += ',"y_target":' + _jlist(r.y_star)
        grip = r.grip
        if grip is not None:
            line += (
                f',"grip":{{"policy":{json.dumps(grip.policy)},"status":{json.dumps(grip.status)},'
                f'"y_now":{_jlist(grip.y_now)},"y_star":{_jlist(grip.y_star)},"setpoint":{_jnum(grip.setpoint)},'
                f'"limit":{json.dumps(grip.limit)},"reason":{json.dumps(grip.reason)}}}'
            )
        if r.events:
            line += ',"events":' + json.dumps(list(r.events), allow_nan=False)
        self._lines.append(line + "}")
        if r.t - self._flushed_t >= self.flush_period:
            self._flushed_t = r.t
            self.flush()

    def flush(self) -> None:
        """Write the buffered lines to the file.

        Raises:
            OutputError: the file could not be written; the lines stay buffered.
        """
        if self.failed is not None:
            raise self.failed
        if not self._lines:
            return
        data = memoryview(("\n".join(self._lines) + "\n").encode("utf-8"))
        try:
            while data:  # an unbuffered write may be partial
                data = data[self._file.write(data) :]
        except OSError as exn:
            self.failed = OutputError("--jsonl", str(self.path), f"could not be written ({exn.strerror or exn})")
            raise self.failed from exn
        self.lines_written += len(self._lines)
        self._lines.clear()

    def close(self) -> None:
        """Write what is buffered and close the file (closed even when writing fails).

        Raises:
            OutputError: the file could not be written.
        """
        if self._file.closed:
            return
        try:
            if self.failed is None:
                self.flush()
        finally:
            self._file.close()


def _jnum(x: float) -> str:
    """A float as JSON: ``null`` when not finite (a measure without a value)."""
    return repr(float(x)) if math.isfinite(x) else "null"


JSON_DIGITS = 9
"""Significant digits of vectors in the JSON lines (positions to 1 nm, forces to 1 µN) [-];
the measures themselves are written exactly (shortest round-trip repr)."""

_VEC_FMT: dict[int, str] = {}


def _vec_fmt(n: int) -> str:
    fmt = _VEC_FMT.get(n)
    if fmt is None:
        fmt = _VEC_FMT[n] = "[" + ",".join([f"%.{JSON_DIGITS}g"] * n) + "]"
    return fmt


def _jlist(a: Any) -> str:
    """A float array as a JSON list (NaN/inf become ``null``)."""
    values = np.asarray(a, dtype=float).reshape(-1).tolist()
    text = _vec_fmt(len(values)) % tuple(values)
    if "n" not in text:  # "nan" and "inf" are the only outputs of %g with an "n"
        return text
    return "[" + ",".join(_jnum(v) for v in values) + "]"


def _jrows(a: np.ndarray) -> list[str]:
    """Each row of a (k, 3) array as a JSON list."""
    fmt = _vec_fmt(3)
    values = np.asarray(a, dtype=float).tolist()
    rows = [fmt % tuple(row) for row in values]
    return [_jlist(v) if "n" in r else r for r, v in zip(rows, values, strict=True)]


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


class Sink(Protocol):
    """An output of a run: takes each :class:`StepRecord`, then is closed once."""

    def write(self, record: StepRecord) -> None: ...

    def close(self) -> None: ...


class Sinks:
    """The outputs of a run, written together and closed together.

    :meth:`close` closes every sink even when some fail (a full disk under the recording still
    leaves the JSON lines complete), then raises the first failure.
    """

    def __init__(self, sinks: Iterable[Sink] = ()) -> None:
        self.sinks: list[Sink] = list(sinks)
        self._closed = False

    def add(self, sink: Sink) -> None:
        """One more output, closed with the others."""
        self.sinks.append(sink)

    def write(self, record: StepRecord) -> None:
        """Give the step to every sink, even when one fails (its error is raised after)."""
        first: BaseException | None = None
        for sink in self.sinks:
            try:
                sink.write(record)
            except Exception as exn:
                first = first or exn
        if first is not None:
            raise first

    def close(self) -> None:
        """Close every sink (each once); re-raise the first error after all are closed."""
        if self._closed:
            return
        self._closed = True
        first: BaseException | None = None
        for sink in self.sinks:
            try:
                sink.close()
            except Exception as exn:
                first = first or exn
        if first is not None:
            raise first

    def __enter__(self) -> Sinks:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
