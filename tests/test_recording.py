"""Tests of talon.outputs and the runner's files: what is in the .rrd and the JSON lines.

The recordings are read back with Rerun's own reader and compared with the values the monitor
produced (captured independently, by wrapping the engine's functions), and with the inputs.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import robustness as rb
from scenarios import get_scenario
from talon.monitor import STATE_NONE, STATE_STICK, MonitorSample
from talon.outputs import (
    FORCE_ARROW_SCALE,
    MEASURE_ENTITIES,
    JsonlWriter,
    Recorder,
    read_rrd,
)
from talon.step_record import StepRecord

ROOT = Path(__file__).resolve().parents[1]
PADS = ("p0", "p1", "p2", "p3", "p4", "p5")
GEOMS = [
    {"body": "block", "name": "block", "type": "box", "size": [0.05, 0.01, 0.06], "rgba": [0.3, 0.5, 0.8, 1]},
    {"body": "thumb", "name": "link", "type": "capsule", "size": [0.005, 0.03, 0], "rgba": [0.5, 0.5, 0.5, 1]},
]

FLOAT32_RTOL = 1e-6
"""Relative agreement of values Rerun stores as float32 (positions, vectors) [-]."""
SUBPROCESS_TIMEOUT = 120.0
"""Longest a child run may take before the test gives up [s]."""


def _sample(step: int, pads: np.ndarray, value: float) -> MonitorSample:
    state = np.full(6, STATE_NONE, dtype=np.int8)
    state[pads] = STATE_STICK
    fn = np.full(6, np.nan)
    fn[pads] = value
    star = np.full((6, 3), np.nan)
    if not math.isnan(value):
        star[pads] = 1.0  # PGR's optimised forces exist only with a PGR value
    return MonitorSample(
        step,
        step * 1e-3,
        value,
        2 * value,
        3 * value,
        pads,
        ("stick",) * len(pads),
        state,
        fn,
        fn / 2,
        star,
        np.zeros(1),
    )


def _record(step: int, t: float, **fields) -> StepRecord:
    """A step record: no contact, nothing moving, unless ``fields`` says otherwise."""
    defaults = dict(
        grip_setpoint=0.6,
        disturbance=np.zeros(6),
        block_position=np.zeros(3),
        displacement=0.0,
        joint_angles=np.zeros(3),
        geom_positions=np.zeros((len(GEOMS), 3)),
        geom_quats_wxyz=np.tile([1.0, 0, 0, 0], (len(GEOMS), 1)),
        contact_pads=np.zeros(0, dtype=np.int64),
        contact_positions=np.zeros((0, 3)),
        contact_normals=np.zeros((0, 3)),
        contact_forces=np.zeros((0, 3)),
    )
    return StepRecord(step=step, t=t, **(defaults | fields))


def _synthetic(path: Path, n_steps: int, every: int, batch: int) -> list[MonitorSample]:
    """Record n_steps synthetic steps; contacts on odd steps only; a sample every `every` steps."""
    samples = []
    with Recorder(path, pad_names=PADS, geometry=GEOMS, batch=batch) as rec:
        for k in range(n_steps):
            pads = np.array([0, 2, 5]) if k % 2 else np.zeros(0, dtype=np.int64)
            s = None
            if k % every == 0:
                s = _sample(k, np.array([0, 1, 2]), 0.01 * k - 0.5 if k != 6 else math.nan)
                samples.append(s)
            rec.write(
                _record(
                    k,
                    (k + 1) * 1e-3,
                    geom_positions=np.full((2, 3), 0.001 * k),
                    geom_quats_wxyz=np.tile([1.0, 0, 0, 0], (2, 1)),
                    block_position=np.array([0.0, 0.08, 0.0]),
                    disturbance=np.array([k, 0, 0, 0, 0, 0.01 * k]),
                    joint_angles=np.full(3, 0.6),
                    grip_setpoint=0.65,
                    displacement=1e-6 * k,
                    contact_pads=pads,
                    contact_positions=np.full((len(pads), 3), 0.01 * k),
                    contact_normals=np.tile([1.0, 0, 0], (len(pads), 1)),
                    contact_forces=np.tile([1.0, 2.0, 3.0], (len(pads), 1)),
                    sample=s,
                )
            )
    return samples


def test_synthetic_recording_reads_back(tmp_path):
    """Measures: one row per sample with the sample's values (NaN kept); arrows: every contact step."""
    path = tmp_path / "syn.rrd"
    n, every = 2345, 3  # several flushes, a partial last batch
    samples = _synthetic(path, n, every, batch=500)
    temporal, static = read_rrd(path)
    for name, entity in MEASURE_ENTITIES.items():
        cols = temporal[entity]
        assert cols["step"] == [s.step for s in samples]
        got = np.array([v[0] for v in cols["Scalars:scalars"]])
        want = np.array([getattr(s, name) for s in samples])
        np.testing.assert_array_equal(got, want)  # float64, exact; NaN where not immobilised
        assert name.upper() in str(static[entity])
    arrows = temporal["/world/forces"]
    assert arrows["step"] == list(range(n))
    counts = [len(v) for v in arrows["Arrows3D:vectors"]]
    assert counts == [3 if k % 2 else 0 for k in range(n)]
    k = 7
    vec = np.array(arrows["Arrows3D:vectors"][k])
    org = np.array(arrows["Arrows3D:origins"][k])
    np.testing.assert_allclose(vec, np.tile([1.0, 2.0, 3.0], (3, 1)) * FORCE_ARROW_SCALE, rtol=FLOAT32_RTOL)
    np.testing.assert_allclose(org + vec, np.full((3, 3), 0.01 * k), rtol=FLOAT32_RTOL)  # ends at the contact
    pads = temporal["/contacts/normal_force"]["Scalars:scalars"]
    assert len(pads) == len(samples) and all(len(row) == 6 for row in pads)
    assert temporal["/disturbance/force"]["Scalars:scalars"][10] == [10.0]
    star = temporal["/world/forces_star"]["Arrows3D:vectors"]
    assert [len(v) for v in star] == [0 if math.isnan(s.pgr) else 3 for s in samples]  # cleared if none
    assert len(temporal["/world/bodies/block"]["step"]) == n
    assert "/world/bodies/block/block" in static and "/world/bodies/thumb/link" in static
    assert set(temporal["/measures/pgr"]) >= {"sim_time", "step"}


def test_force_arrows_show_the_state_of_the_last_analysis(tmp_path):
    """Each touching pad's arrow is labelled with its state at the last analysed step; a pad that
    touches but was not in contact then is "?" (in contact, no PGR state); the per-pad state
    series is the code itself, NaN for a pad not in contact."""
    path = tmp_path / "states.rrd"
    samples = _synthetic(path, 40, every=3, batch=7)  # analysed: pads 0, 1, 2 stick; touching: 0, 2, 5 on odd steps
    temporal, _ = read_rrd(path)
    labels = temporal["/world/forces"]["Arrows3D:labels"]
    assert all(labels[k] == (["stick", "stick", "?"] if k % 2 else []) for k in range(40))
    states = temporal["/contacts/pgr_state"]["Scalars:scalars"]
    assert len(states) == len(samples)
    assert all(row[:3] == [STATE_STICK] * 3 and all(math.isnan(v) for v in row[3:]) for row in states)


def test_package_names_are_the_modules_names():
    """talon.outputs re-exports its modules' public names (imported on first use), and no others."""
    import talon.outputs as outputs
    from talon.outputs import recorder, sinks

    assert outputs.Recorder is recorder.Recorder and outputs.Sinks is sinks.Sinks
    assert all(hasattr(outputs, name) for name in outputs.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        outputs.nothing  # noqa: B018


def _rotation(q_xyzw) -> np.ndarray:
    x, y, z, w = np.asarray(q_xyzw, dtype=float) / np.linalg.norm(q_xyzw)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _quat_wxyz(R: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return np.array([w, x, y, z])


def test_body_transforms_compose_to_the_geom_poses(tmp_path):
    """Per-body transform times each geom's static relative pose gives back every geom's world pose."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(0)
    geoms = [dict(g, body="finger") for g in GEOMS] + [dict(GEOMS[0], body="block", name="b")]
    local_p = rng.normal(size=(3, 3)) * 0.05
    local_R = Rotation.random(3, random_state=1).as_matrix()
    steps = 7
    truth = []
    path = tmp_path / "bodies.rrd"
    with Recorder(path, pad_names=PADS, geometry=geoms, batch=3) as rec:
        for k in range(steps):
            body_R = Rotation.random(2, random_state=10 + k).as_matrix()
            body_p = rng.normal(size=(2, 3))
            which = [0, 0, 1]
            R = [body_R[b] @ local_R[i] for i, b in enumerate(which)]
            p = np.array([body_p[b] + body_R[b] @ local_p[i] for i, b in enumerate(which)])
            q = np.array([_quat_wxyz(r) for r in R])
            truth.append((p, R))
            rec.write(_record(k, (k + 1) * 1e-3, geom_positions=p, geom_quats_wxyz=q))
    temporal, static = read_rrd(path)
    for i, (body, name) in enumerate([("finger", "block"), ("finger", "link"), ("block", "b")]):
        rel = static[f"/world/bodies/{body}/{name}"]
        rel_p = np.ravel(rel["Transform3D:translation"][0])
        rel_R = _rotation(np.ravel(rel["Transform3D:quaternion"][0]))
        cols = temporal[f"/world/bodies/{body}"]
        for k in range(steps):
            bp = np.ravel(cols["Transform3D:translation"][k])
            bR = _rotation(np.ravel(cols["Transform3D:quaternion"][k]))
            p_world, R_world = bp + bR @ rel_p, bR @ rel_R
            np.testing.assert_allclose(p_world, truth[k][0][i], atol=1e-5)
            np.testing.assert_allclose(R_world, truth[k][1][i], atol=1e-5)


def test_jsonl_lines_are_json_with_nulls(tmp_path):
    """Each line parses; non-finite measures and vector entries become null; events are kept."""
    path = tmp_path / "x.jsonl"
    w = JsonlWriter(path, pad_names=PADS)
    for k in range(5):
        s = _sample(k, np.array([1, 4]), math.nan if k == 3 else 0.1 * k)
        w.write(
            _record(
                k,
                k * 1e-3,
                sample=s,
                contact_pads=np.array([1, 4]),
                contact_normals=np.tile([1.0, 0, 0], (2, 1)),
                contact_positions=np.array([[0.1, 0.2, 0.3], [1e-9, 2.0, -3.5]]),
                contact_forces=np.array([[1.0, np.inf, 0.0], [2.0, 0.0, 0.0]]),
                disturbance=np.arange(6.0),
                events=({"name": "pgr_zero", "force": 1.5},) if k == 4 else (),
            )
        )
        w.write(_record(k, k * 1e-3 + 5e-4))  # a step that was not analysed: no line
    w.close()
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    assert [r["step"] for r in rows] == list(range(5))
    assert rows[3]["pgr"] is None and rows[2]["pgr"] == pytest.approx(0.6)
    assert rows[0]["contacts"][0] == {
        "pad": "p1",
        "position": [0.1, 0.2, 0.3],
        "normal": [1, 0, 0],
        "force": [1, None, 0],
    }
    assert rows[0]["contacts"][1]["position"] == [1e-9, 2.0, -3.5]
    assert rows[4]["events"] == [{"name": "pgr_zero", "force": 1.5}] and "events" not in rows[0]
    assert rows[1]["disturbance"] == [0, 1, 2, 3, 4, 5]


class _Capture:
    """The engine's measure functions, recording every value they return."""

    def __init__(self):
        self.values: dict[str, list] = {"cr": [], "pcr": [], "pgr": []}

    def measures(self):
        def wrap(name, fn):
            def call(snap, **kw):
                result = fn(snap, **kw)
                self.values[name].append(math.nan if result.value is None else result.value)
                return result

            return call

        return (
            wrap("cr", rb.contact_robustness),
            wrap("pcr", rb.potential_contact_robustness),
            wrap("pgr", rb.potential_grasp_robustness),
        )


@pytest.mark.slow
def test_hold_run_records_every_step(tmp_path):
    """A short hold analysed every 1 ms step: the .rrd measures equal the engine's returned values."""
    from talon.runner import run_scenario

    cap = _Capture()
    rrd, jsonl = tmp_path / "hold.rrd", tmp_path / "hold.jsonl"
    summary = run_scenario(
        get_scenario("hold"),
        rrd_path=rrd,
        jsonl_path=jsonl,
        duration=0.12,
        progress=False,
        measures=cap.measures(),
        batch=50,
    )
    assert summary.steps == summary.analysed == 120
    temporal, _ = read_rrd(rrd)
    for name, entity in MEASURE_ENTITIES.items():
        got = [v[0] for v in temporal[entity]["Scalars:scalars"]]
        np.testing.assert_array_equal(got, cap.values[name])
        assert temporal[entity]["step"] == list(range(120))
    sim_time = temporal["/measures/pgr"]["sim_time"]
    assert sim_time[0] == pytest.approx(0.001) and sim_time[-1] == pytest.approx(0.12)
    arrows = temporal["/world/forces"]["Arrows3D:vectors"]
    assert len(arrows) == 120 and all(len(a) == 6 for a in arrows)  # the six pads hold the block
    rows = [json.loads(line) for line in jsonl.read_text().splitlines()]
    assert [r["pgr"] for r in rows] == pytest.approx(cap.values["pgr"])
    assert all(len(r["contacts"]) == 6 and len(r["pgr_states"]) == 6 for r in rows)
    assert {"t", "cr", "pcr", "pgr", "pgr_states", "contacts", "block_position", "disturbance"} <= set(rows[0])


class _InjectedError(RuntimeError):
    pass


@pytest.mark.slow
def test_error_mid_run_leaves_readable_files(tmp_path):
    """An exception at step 150 propagates, and the .rrd and JSON lines hold the 150 steps before it."""
    from talon.runner import run_scenario
    from talon.sim import TalonSim

    class Failing(TalonSim):
        def step(self, n=1):
            if self.steps >= 150 + int(round(0.5 / self.dt)):  # after the 0.5 s settle
                raise _InjectedError("injected")
            super().step(n)

    rrd, jsonl = tmp_path / "e.rrd", tmp_path / "e.jsonl"
    with pytest.raises(_InjectedError):
        run_scenario(
            get_scenario("paper-disturbances"),
            rrd_path=rrd,
            jsonl_path=jsonl,
            progress=False,
            analysis_period=0.01,
            sim_factory=Failing,
        )
    temporal, _ = read_rrd(rrd)
    assert len(temporal["/world/forces"]["step"]) == 150
    assert len(temporal["/measures/pgr"]["step"]) == 15
    assert len(jsonl.read_text().splitlines()) == 15


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_leaves_readable_files(tmp_path, sig):
    """SIGINT (Ctrl-C) or SIGTERM to `python scenarios/hold.py` exits 130 with a readable .rrd
    matching the JSON lines."""
    rrd, jsonl = tmp_path / "int.rrd", tmp_path / "int.jsonl"
    cmd = [
        sys.executable,
        str(ROOT / "scenarios" / "hold.py"),
        "--duration",
        "600",
        "--rrd",
        str(rrd),
        "--jsonl",
        str(jsonl),
        "--analysis-period",
        "0.05",
    ]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + SUBPROCESS_TIMEOUT
    # The progress bar on stderr shows the loop is running; let it run a little past that.
    while not rrd.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.1)
    time.sleep(2.5)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=SUBPROCESS_TIMEOUT)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
    assert "[interrupted]" in out
    temporal, _ = read_rrd(rrd)
    steps = temporal["/world/forces"]["step"]
    assert len(steps) > 100
    lines = jsonl.read_text().splitlines()
    assert len(lines) == len(temporal["/measures/pgr"]["step"]) > 0
    assert [json.loads(x)["step"] for x in lines] == temporal["/measures/pgr"]["step"]


@pytest.mark.slow
def test_cli_run_writes_default_paths(tmp_path):
    """`talon run hold` writes runs/hold.rrd by default and prints the summary table."""
    from talon.cli import main

    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        code = main(["run", "hold", "--duration", "0.05", "--analysis-period", "0.01", "--no-progress"])
    finally:
        os.chdir(cwd)
    assert code == 0
    assert (tmp_path / "runs" / "hold.rrd").is_file()
    temporal, _ = read_rrd(tmp_path / "runs" / "hold.rrd")
    assert temporal["/measures/pgr"]["step"] == [0, 10, 20, 30, 40, 49]  # every 10 steps, and the last


def test_frame_every_decimates_the_3d_state_only(tmp_path):
    """With frame_every=4 the 3D entities hold one step in four and the last one, with that step's
    values; the time series and the measures keep every step; the file is smaller."""
    n, every = 1003, 4
    paths = {}
    for fe in (1, every):
        paths[fe] = tmp_path / f"f{fe}.rrd"
        with Recorder(paths[fe], pad_names=PADS, geometry=GEOMS, batch=300, frame_every=fe) as rec:
            for k in range(n):
                pads = np.array([0, 3])
                rec.write(
                    _record(
                        k,
                        (k + 1) * 1e-3,
                        grip_setpoint=0.6 + 1e-4 * k,
                        geom_positions=np.full((2, 3), 0.001 * k),
                        contact_pads=pads,
                        contact_positions=np.full((2, 3), 0.01 * k),
                        contact_normals=np.tile([1.0, 0, 0], (2, 1)),
                        contact_forces=np.tile([1.0, 2.0, 3.0 + k], (2, 1)),
                        sample=_sample(k, pads, 0.1) if k % 10 == 0 else None,
                    )
                )
    temporal, _ = read_rrd(paths[every])
    frames = [*range(0, n, every), n - 1]
    for entity in ("/world/forces", "/world/contacts", "/world/bodies/block", "/world/disturbance/force"):
        assert temporal[entity]["step"] == frames, entity
    k = frames[5]
    vec = np.array(temporal["/world/forces"]["Arrows3D:vectors"][5])
    np.testing.assert_allclose(vec, np.tile([1.0, 2.0, 3.0 + k], (2, 1)) * FORCE_ARROW_SCALE, rtol=FLOAT32_RTOL)
    np.testing.assert_allclose(temporal["/world/contacts"]["Points3D:positions"][5], np.full((2, 3), 0.01 * k))
    assert temporal["/joints/setpoint"]["step"] == list(range(n))
    assert temporal["/measures/pgr"]["step"] == list(range(0, n, 10))
    assert paths[every].stat().st_size < paths[1].stat().st_size


def test_writes_after_a_failed_flush_raise(tmp_path):
    """Once a flush has failed, the full buffer takes no more steps: every further write raises
    (nothing is written past the buffer), and the recorder still closes."""
    from talon.errors import OutputError

    path = tmp_path / "failed.rrd"
    rec = Recorder(path, pad_names=PADS, geometry=GEOMS, batch=3)
    rec.failed = OutputError("--rrd", str(path), "could not be written (simulated)")
    for k in range(2):
        rec.write(_record(k, (k + 1) * 1e-3, sample=_sample(k, np.array([0]), 0.1)))
    with pytest.raises(OutputError):
        rec.write(_record(2, 3e-3))  # the batch is full: its flush raises the failure
    for k in (3, 4):
        with pytest.raises(IndexError, match="buffer is full"):
            rec.write(_record(k, (k + 1) * 1e-3, sample=_sample(k, np.array([0]), 0.1)))
    assert (rec.steps_recorded, rec.samples_recorded) == (3, 2)
    rec.close()
