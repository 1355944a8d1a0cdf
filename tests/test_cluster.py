"""The validation study on a real Dask cluster: a scheduler and two worker processes started as
``dask scheduler`` / ``dask worker`` would be, on localhost, and the study sent to it through
``talon validate --scheduler``. Its table must be the table of the same study run in one process
(``--workers 1``): every ramp is deterministic, wherever it runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

pytest.importorskip("distributed")

from talon.studies.validation import read_table  # noqa: E402

pytestmark = pytest.mark.slow

WORKERS = 2
"""Worker processes of the cluster (each ``--nworkers 1 --nthreads 1``)."""
REGISTER_TIMEOUT = 120.0
"""Longest wait for the scheduler file and for both workers to register [s] (the machine is shared)."""
STUDY_TIMEOUT = 600.0
"""Longest one tiny study may take before the test gives up [s]."""
POLL_PERIOD = 0.2
"""Between two looks for the scheduler file [s]."""
STOP_TIMEOUT = 20.0
"""Wait after SIGTERM before a process group is killed [s]."""
TIMING_COLUMNS = frozenset({"wall_time", "wall_time_s", "compute_time_s"})
"""Columns that measure where and how fast a ramp ran, not what it found (left out of the comparison)."""
TINY_STUDY = (
    "--quick", "--directions", "1", "--no-adversarial", "--quasi-static", "0", "--no-recording", "--no-progress",
)  # fmt: skip
"""The smallest study the CLI runs: three grasps, one random direction each, no quasi-static re-runs."""


def _start(args: list[str], log: Path) -> subprocess.Popen:
    """A process in its own session (its process group is torn down whole: the nanny and its worker)."""
    with open(log, "w") as f:
        return subprocess.Popen(args, stdout=f, stderr=subprocess.STDOUT, start_new_session=True, env=os.environ.copy())


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=STOP_TIMEOUT)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=STOP_TIMEOUT)
    except ProcessLookupError:
        pass


def _scheduler_address(path: Path, scheduler: subprocess.Popen, log: Path) -> str:
    """The address in the scheduler file, once the scheduler has written it (the workers wait for
    the same file); fails with the scheduler's log if it exits or the wait times out."""
    deadline = time.monotonic() + REGISTER_TIMEOUT
    while time.monotonic() < deadline:
        if scheduler.poll() is not None:
            pytest.fail(f"the scheduler exited with status {scheduler.returncode}:\n{log.read_text()}")
        try:
            return json.loads(path.read_text())["address"]
        except (FileNotFoundError, ValueError, KeyError):  # not written yet, or not whole yet
            time.sleep(POLL_PERIOD)
    pytest.fail(f"no scheduler file after {REGISTER_TIMEOUT} s:\n{log.read_text()}")


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[str]:
    """A scheduler on a free localhost port (the OS picks it: ``--port 0``) and two worker
    processes, found through a scheduler file; yields the scheduler's address, always torn down."""
    from distributed import Client

    scheduler_file = tmp_path / "scheduler.json"
    cli = [sys.executable, "-m"]
    procs = [
        _start(
            cli + ["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                   "--scheduler-file", str(scheduler_file)],
            tmp_path / "scheduler.log",
        )
    ]  # fmt: skip
    try:
        for k in range(WORKERS):
            procs.append(
                _start(
                    cli + ["distributed.cli.dask_worker", "--scheduler-file", str(scheduler_file), "--nworkers", "1",
                           "--nthreads", "1", "--no-dashboard", "--name", f"w{k}",
                           "--local-directory", str(tmp_path / f"w{k}"), "--death-timeout", str(REGISTER_TIMEOUT)],
                    tmp_path / f"worker{k}.log",
                )
            )  # fmt: skip
        address = _scheduler_address(scheduler_file, procs[0], tmp_path / "scheduler.log")
        with Client(address, timeout=REGISTER_TIMEOUT) as client:
            client.wait_for_workers(WORKERS, timeout=REGISTER_TIMEOUT)
        yield address
    finally:
        for p in reversed(procs):
            _stop(p)


def _validate(out: Path, *where: str) -> list[dict]:
    """``talon validate`` on the tiny study, in a child process (a hung cluster cannot hang the suite)."""
    argv = [sys.executable, "-m", "talon", "validate", *TINY_STUDY, "--out", str(out), *where]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=STUDY_TIMEOUT, check=False)
    assert proc.returncode == 0, f"{' '.join(argv)} failed:\n{proc.stdout}\n{proc.stderr}"
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in read_table(out / "results.csv")]


def _executed(address: str) -> dict[str, int]:
    """Tasks each worker of the cluster has run."""
    from distributed import Client

    with Client(address, timeout=REGISTER_TIMEOUT) as client:
        return client.run(lambda dask_worker: dask_worker.state.executed_count)


def test_a_study_on_a_two_worker_cluster_gives_the_table_of_one_process(cluster, tmp_path):
    """The study sent through --scheduler to two separate worker processes writes the same
    results table, row for row and column for column, as with --workers 1; the cluster ran it."""
    before = _executed(cluster)
    assert len(before) == WORKERS
    on_cluster = _validate(tmp_path / "cluster", "--scheduler", cluster)
    ran = {w: n - before[w] for w, n in _executed(cluster).items()}
    in_process = _validate(tmp_path / "local", "--workers", "1")
    assert len(in_process) == 3  # three grasps x one direction
    assert sum(ran.values()) >= len(on_cluster)  # every ramp (and each grasp's settle) ran on the workers
    assert on_cluster == in_process
