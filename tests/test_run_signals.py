"""Every way a `talon run` can end leaves closed, readable files and a summary.

The signal matrix runs `talon run hold` in a subprocess and stops it with one or two Ctrl-C
(SIGINT), two SIGTERMs or a SIGHUP, during the start-up (while the modules load), just as the
run starts, and in the middle of it. A run stopped in the start-up exits 130 with one line and
leaves no file; a run stopped after it began exits 130 with the summary, a recording that Rerun
reads back with every series in it, and JSON lines that match the recording step for step. A
full disk under the recording ends the run with one line and exit status 1, the JSON lines
complete and closed.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from talon.outputs import MEASURE_ENTITIES, read_rrd

SUBPROCESS_TIMEOUT = 180.0
"""Longest a child run may take before the test gives up [s]."""
SECOND_SIGNAL_DELAY = 0.002
"""Time between the two signals of a pair [s] (a double Ctrl-C is a few milliseconds apart)."""
MID_RUN_LINES = 20
"""JSON lines written before a signal counts as mid-run (1 s simulated at the analysis period) [-]."""
ANALYSIS_PERIOD = "0.05"
"""Analysis period of the child runs [s]."""

STEP_SERIES = {
    "/world/contacts",
    "/world/forces",
    "/world/disturbance/force",
    "/world/disturbance/moment",
    "/disturbance/force",
    "/disturbance/moment",
    "/joints/angles",
    "/joints/setpoint",
    "/block/displacement",
}
"""Series with one row per control step."""
SAMPLE_SERIES = {
    *MEASURE_ENTITIES.values(),
    "/contacts/normal_force",
    "/contacts/distance",
    "/contacts/pgr_state",
    "/world/forces_star",
}
"""Series with one row per analysed step."""

SIGNALS = {
    "one SIGINT": (signal.SIGINT,),
    "two SIGINT": (signal.SIGINT, signal.SIGINT),
    "two SIGTERM": (signal.SIGTERM, signal.SIGTERM),
    "SIGHUP": (signal.SIGHUP,),
}


def _child(tmp_path: Path, *options: str, importtime: bool = False) -> tuple[subprocess.Popen, Path, Path]:
    rrd, jsonl = tmp_path / "run.rrd", tmp_path / "run.jsonl"
    cmd = [sys.executable, *(["-X", "importtime"] if importtime else []), "-m", "talon.cli", "run", "hold"]
    cmd += ["--duration", "600", "--analysis-period", ANALYSIS_PERIOD, "--rrd", str(rrd), "--jsonl", str(jsonl)]
    cmd += ["--no-progress", *options]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, rrd, jsonl


def _send(proc: subprocess.Popen, signals: tuple[int, ...]) -> None:
    for i, sig in enumerate(signals):
        if i:
            time.sleep(SECOND_SIGNAL_DELAY)
        proc.send_signal(sig)


def _wait_for(condition, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + SUBPROCESS_TIMEOUT
    while not condition():
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"the run ended before the signal (status {proc.returncode}): {err[-2000:]}")
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail("the run did not get there in time")
        time.sleep(0.02)


def _lines(path: Path) -> int:
    try:
        return path.read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def _summary_steps(out: str) -> tuple[int, int]:
    """(steps, analysed) from the summary's first line."""
    m = re.search(r"simulated in (\d+) steps \((\d+) analysed\)", out)
    assert m, f"no summary in: {out!r}"
    return int(m.group(1)), int(m.group(2))


def assert_closed_and_complete(rrd: Path, jsonl: Path, out: str) -> None:
    """The recording reads back with every series; the per-step series have one row per step the
    summary counts, the per-sample series one per JSON line, at the same steps."""
    steps, analysed = _summary_steps(out)
    assert steps > 0 and analysed > 0
    temporal, static = read_rrd(rrd)
    missing = (STEP_SERIES | SAMPLE_SERIES) - set(temporal)
    assert not missing, f"series missing from the recording: {sorted(missing)}"
    bodies = [e for e in temporal if e.startswith("/world/bodies/")]
    assert bodies, "no body transforms"
    for entity in STEP_SERIES | set(bodies):
        assert temporal[entity]["step"] == list(range(steps)), entity
    rows = [json.loads(line) for line in jsonl.read_text().splitlines()]
    assert len(rows) == analysed
    for entity in SAMPLE_SERIES:
        assert temporal[entity]["step"] == [r["step"] for r in rows], entity
    assert rows[-1]["step"] == steps - 1  # the last step run was analysed
    assert "/run" in static


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SIGNALS))
def test_signal_during_start_up_exits_130_with_one_line(tmp_path, name):
    """While the modules load: status 130 at once, one line on stderr, no traceback, no file left."""
    proc, rrd, jsonl = _child(tmp_path, importtime=True)
    # -X importtime reports each import as it completes: numpy is in once the signal guard is
    # installed (talon.cli imports neither), and numba, MuJoCo and the engine are still to come.
    seen = []
    watchdog = threading.Timer(SUBPROCESS_TIMEOUT, proc.kill)  # the marker never came: do not wait 600 s
    watchdog.start()
    for line in proc.stderr:
        seen.append(line)
        if re.search(r"\|\s+numpy$", line.rstrip()):
            break
    else:
        pytest.fail(f"numpy never imported: {''.join(seen)[-2000:]}")
    _send(proc, SIGNALS[name])
    out, err = proc.communicate(timeout=SUBPROCESS_TIMEOUT)
    watchdog.cancel()
    lines = [x for x in err.splitlines() if not x.startswith("import time:")]
    assert proc.returncode == 130, err[-2000:]
    assert lines == ["talon: interrupted"]
    assert out == ""
    assert not rrd.exists() and not jsonl.exists()


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SIGNALS))
def test_signal_as_the_run_starts_leaves_a_complete_recording(tmp_path, name):
    """Signalled as soon as the outputs are open: the step in progress completes, the files close
    with every series, the summary is printed, status 130."""
    proc, rrd, jsonl = _child(tmp_path)
    _wait_for(rrd.exists, proc)
    _send(proc, SIGNALS[name])
    out, err = proc.communicate(timeout=SUBPROCESS_TIMEOUT)
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err and "interrupted" in err
    assert "[interrupted]" in out
    assert_closed_and_complete(rrd, jsonl, out)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SIGNALS))
def test_signal_mid_run_leaves_a_complete_recording(tmp_path, name):
    """Signalled in the middle of the run: closed, complete files and the summary, status 130."""
    proc, rrd, jsonl = _child(tmp_path)
    _wait_for(lambda: _lines(jsonl) >= MID_RUN_LINES, proc)
    _send(proc, SIGNALS[name])
    out, err = proc.communicate(timeout=SUBPROCESS_TIMEOUT)
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err and "interrupted" in err
    assert "[interrupted]" in out
    assert_closed_and_complete(rrd, jsonl, out)
    assert _summary_steps(out)[1] >= MID_RUN_LINES


@pytest.mark.slow
def test_three_signals_abandon_the_step_and_still_close(tmp_path):
    """A third signal stops at once rather than after the step; the files still close complete."""
    proc, rrd, jsonl = _child(tmp_path)
    _wait_for(lambda: _lines(jsonl) >= MID_RUN_LINES, proc)
    _send(proc, (signal.SIGINT, signal.SIGINT, signal.SIGINT))
    out, err = proc.communicate(timeout=SUBPROCESS_TIMEOUT)
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err
    temporal, _ = read_rrd(rrd)
    steps, analysed = _summary_steps(out)
    assert temporal["/world/forces"]["step"] == list(range(steps))
    assert len(jsonl.read_text().splitlines()) == analysed == len(temporal["/measures/pgr"]["step"])


FILE_SIZE_LIMIT = 400_000
"""Largest file the full-disk child may write [bytes]: the recording outgrows it within seconds,
the JSON lines do not."""

_FULL_DISK_CHILD = """
import resource, signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG, like ENOSPC
resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))
import talon.runner
talon.runner.RRD_FLUSH_PERIOD = 0.2  # send the recording often: the failure comes mid-run
from talon.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.slow
def test_full_disk_under_the_recording(tmp_path):
    """The recording's file cannot grow (as on a full disk): the run stops with one line naming
    --rrd and status 1, prints its summary, and the JSON lines hold every analysed step, closed."""
    rrd, jsonl = tmp_path / "full.rrd", tmp_path / "full.jsonl"
    code = _FULL_DISK_CHILD.format(limit=FILE_SIZE_LIMIT)
    cmd = [sys.executable, "-c", code, "run", "hold", "--duration", "30", "--analysis-period", ANALYSIS_PERIOD]
    cmd += ["--rrd", str(rrd), "--jsonl", str(jsonl), "--no-progress"]
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=SUBPROCESS_TIMEOUT)
    assert proc.returncode == 1, proc.stderr[-2000:]
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("talon run: error: --rrd:"), err
    assert "Traceback" not in proc.stderr
    steps, analysed = _summary_steps(proc.stdout)
    assert 0 < steps < 30_000  # stopped mid-run
    assert "[interrupted]" in proc.stdout
    rows = [json.loads(line) for line in jsonl.read_text().splitlines()]
    assert len(rows) == analysed and rows[-1]["step"] < steps
    assert os.path.getsize(rrd) <= FILE_SIZE_LIMIT
