"""`talon run`'s outputs: checked before the run, written often enough, summarised on every exit.

The checks are compared with what the operating system itself allows (trying to write there);
the JSON lines' flushing is checked against the simulated time of the lines on disk.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from scenarios import get_scenario
from talon.cli import main
from talon.monitor import STATE_STICK, MonitorSample
from talon.outputs import JSONL_FLUSH_PERIOD, JsonlWriter, Sinks, output_problems
from talon.step_record import StepRecord

PADS = ("p0", "p1")


def _problem(path, option="--rrd") -> str | None:
    problems = output_problems({option: path})
    assert len(problems) <= 1
    return problems[0].message if problems else None


def test_writable_paths_pass_and_are_left_as_they_were(tmp_path):
    """A new file in a new folder and an existing file pass; the check neither creates the new
    file nor changes the existing one, and leaves no probe file behind."""
    new = tmp_path / "deep" / "er" / "run.rrd"
    old = tmp_path / "old.jsonl"
    old.write_text("kept\n")
    assert output_problems({"--rrd": new, "--jsonl": old}) == []
    assert not new.exists() and list(new.parent.iterdir()) == []
    assert old.read_text() == "kept\n"


def test_directory_and_file_in_the_way(tmp_path):
    """A directory, or a path through a regular file, is named in a one-line problem."""
    (tmp_path / "f").write_text("")
    assert "not a directory" in _problem(tmp_path)
    assert "not a directory" in _problem(tmp_path / "f" / "sub" / "x.rrd").lower()
    assert _problem(tmp_path / "f" / "x.rrd") is not None


@pytest.mark.parametrize("path", ["/sys/x.rrd", "/proc/no-such-dir/out.rrd"])
def test_system_folders_are_unwritable(path):
    """Where the kernel refuses a new file, the check says so (compared with trying it)."""
    try:
        with open(path, "xb"):
            pass
    except OSError:
        pass
    else:
        os.unlink(path)
        pytest.skip(f"{path} is writable here")
    message = _problem(path)
    assert message is not None and message.startswith(f"--rrd: got {path!r}; must be a writable file")


@pytest.mark.slow
def test_immutable_file(tmp_path):
    """A file the kernel will not open for writing (chattr +i, even for root) is refused."""
    target = tmp_path / "frozen.rrd"
    target.write_text("")
    chattr = shutil.which("chattr")
    if chattr is None or subprocess.run([chattr, "+i", str(target)], capture_output=True).returncode != 0:
        pytest.skip("chattr +i is not available here")
    try:
        with pytest.raises(PermissionError):
            open(target, "ab").close()
        assert "must be a writable file" in _problem(target)
    finally:
        subprocess.run([chattr, "-i", str(target)], check=True)


def test_devices_and_fifos(tmp_path):
    """/dev/full (a disk that is always full) and a FIFO are refused, without blocking on the
    FIFO; /dev/null (write nothing) is accepted, even for both outputs."""
    assert "regular file" in _problem("/dev/full")
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    assert "regular file" in _problem(fifo)
    assert output_problems({"--rrd": os.devnull, "--jsonl": os.devnull}) == []


def test_the_same_file_twice(tmp_path):
    """Both outputs naming one file — spelled alike, through '..', a symlink or a hard link — is refused."""
    f = tmp_path / "out.rrd"
    (tmp_path / "sub").mkdir()
    assert output_problems({"--rrd": f, "--jsonl": f})[0].message.endswith("must not be the same file as --rrd")
    assert output_problems({"--rrd": f, "--jsonl": tmp_path / "sub" / ".." / "out.rrd"})
    f.write_text("")
    (tmp_path / "link").symlink_to(f)
    os.link(f, tmp_path / "hard")
    assert output_problems({"--rrd": f, "--jsonl": tmp_path / "link"})
    assert output_problems({"--rrd": f, "--jsonl": tmp_path / "hard"})
    assert output_problems({"--rrd": f, "--jsonl": tmp_path / "other.jsonl"}) == []


@pytest.mark.slow
@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--rrd", "SAME", "--jsonl", "SAME"], "--jsonl: got"),
        (["--rrd", "/dev/full"], "--rrd: got '/dev/full'"),
        (["--jsonl", "/dev/full"], "--jsonl: got '/dev/full'"),
        (["--rrd", "DIR"], "not a directory"),
    ],
)
def test_cli_refuses_bad_outputs_before_anything(argv, needle, tmp_path, capsys):
    """`talon run` with a bad output: one line, exit status 2, no file written."""
    argv = [str(tmp_path / "x") if a == "SAME" else str(tmp_path) if a == "DIR" else a for a in argv]
    before = set(tmp_path.iterdir())
    assert main(["run", "hold", "--duration", "0.01", "--no-progress", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err and "Traceback" not in err
    assert set(tmp_path.iterdir()) == before


def _sample(step: int) -> MonitorSample:
    pads = np.array([0, 1])
    state = np.full(2, STATE_STICK, dtype=np.int8)
    return MonitorSample(
        step, 0.0, 0.1, 0.2, 0.3, pads, ("stick", "stick"), state, np.ones(2), np.ones(2), np.ones((2, 3)), np.zeros(1)
    )


def _record(step: int, t: float, analysed: bool) -> StepRecord:
    return StepRecord(
        step=step,
        t=t,
        grip_setpoint=0.6,
        disturbance=np.zeros(6),
        block_position=np.zeros(3),
        displacement=0.0,
        joint_angles=np.zeros(3),
        geom_positions=np.zeros((1, 3)),
        geom_quats_wxyz=np.array([[1.0, 0, 0, 0]]),
        contact_pads=np.array([0, 1]),
        contact_positions=np.zeros((2, 3)),
        contact_normals=np.tile([0.0, 1.0, 0.0], (2, 1)),
        contact_forces=np.ones((2, 3)),
        sample=_sample(step) if analysed else None,
    )


@pytest.mark.parametrize("every", [1, 7])
def test_jsonl_on_disk_lags_by_less_than_the_flush_period(tmp_path, every):
    """After every step, the lines already in the file cover all analysed steps but those of the
    last JSONL_FLUSH_PERIOD of simulated time: a SIGKILL then loses less than that."""
    dt = 1e-3
    path = tmp_path / "x.jsonl"
    w = JsonlWriter(path, pad_names=PADS)
    analysed_t = []
    for k in range(1000):
        t = (k + 1) * dt
        w.write(_record(k, t, analysed=k % every == 0))
        if k % every == 0:
            analysed_t.append(t)
        on_disk = [json.loads(line)["t"] for line in path.read_text().splitlines()]
        assert on_disk == analysed_t[: len(on_disk)]  # whole lines, in order
        unwritten = analysed_t[len(on_disk) :]
        if unwritten:
            assert t - unwritten[0] < JSONL_FLUSH_PERIOD - dt / 2
    w.close()
    assert len(path.read_text().splitlines()) == len(analysed_t)


def test_jsonl_writes_grip_controller_fields_when_given(tmp_path):
    """y_now and y_star of the record reach the line (as y_now, y_target) only when a controller set them."""
    path = tmp_path / "g.jsonl"
    with Sinks([JsonlWriter(path, pad_names=PADS)]) as sinks:
        sinks.write(_record(0, 1e-3, analysed=True))
        r = _record(1, 2e-3, analysed=True)
        sinks.write(
            StepRecord(
                **{f: getattr(r, f) for f in r.__slots__} | {"y_now": np.array([1.5]), "y_star": np.array([2.5])}
            )
        )
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    assert "y_now" not in rows[0] and "y_target" not in rows[0]
    assert rows[1]["y_now"] == [1.5] and rows[1]["y_target"] == [2.5]


class _Failing:
    """A sink whose writes fail (as a full disk would) from a given step on."""

    def __init__(self, from_step: int) -> None:
        self.from_step = from_step
        self.closed = False

    def write(self, record: StepRecord) -> None:
        if record.step >= self.from_step:
            raise OSError(28, "No space left on device")

    def close(self) -> None:
        self.closed = True


@pytest.mark.slow
def test_a_failing_sink_stops_the_run_and_the_others_close_complete(tmp_path):
    """An output failing at step 40: the error propagates, the JSON lines hold every analysed step
    up to it, the recording reads back, and the summary is reported with those steps."""
    from talon.outputs import read_rrd
    from talon.runner import run_scenario

    reports = []
    failing = _Failing(40)
    with pytest.raises(OSError, match="No space"):
        run_scenario(
            get_scenario("hold"),
            rrd_path=tmp_path / "r.rrd",
            jsonl_path=tmp_path / "r.jsonl",
            duration=0.2,
            analysis_period=0.01,
            progress=False,
            sinks=[failing],
            report=reports.append,
        )
    assert failing.closed
    (summary,) = reports
    assert summary.steps == 41 and summary.interrupted
    rows = [json.loads(line) for line in (tmp_path / "r.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == [0, 10, 20, 30, 40]
    temporal, _ = read_rrd(tmp_path / "r.rrd")
    assert temporal["/world/forces"]["step"] == list(range(41))


@pytest.mark.slow
def test_report_gets_the_summary_of_a_normal_run(tmp_path):
    """`report` is called once, with the summary the function returns."""
    from talon.runner import run_scenario

    reports = []
    s = run_scenario(
        get_scenario("hold"),
        rrd_path=tmp_path / "n.rrd",
        duration=0.02,
        analysis_period=0.01,
        progress=False,
        report=reports.append,
    )
    assert reports == [s] and s.steps == 20 and not s.interrupted
    assert math.isfinite(s.measures["pgr"].final)


@pytest.mark.slow
def test_runner_takes_a_scenario_not_a_name(tmp_path):
    """A name is the command line's business: the runner says so in one line."""
    from talon.errors import ConfigError
    from talon.runner import run_scenario

    with pytest.raises(ConfigError, match="scenarios.get_scenario"):
        run_scenario("hold", rrd_path=tmp_path / "x.rrd")


def test_outputs_check_is_light():
    """talon.outputs.paths, and the package on its way, need only the standard library (the CLI
    checks before its slow imports)."""
    package = Path(__file__).resolve().parents[1] / "talon" / "outputs"
    for name, allowed in (
        ("paths.py", {"__future__", "contextlib", "os", "stat", "tempfile", "collections", "pathlib"}),
        ("__init__.py", {"__future__", "importlib", "typing", ".paths"}),
    ):
        lines = (package / name).read_text().splitlines()
        modules = {line.split()[1] for line in lines if line.startswith(("import ", "from "))}
        modules = {m if m.startswith(".") else m.split(".")[0] for m in modules}
        assert modules <= allowed, (name, modules)
