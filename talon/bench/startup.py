"""Start-up of a run: :data:`STARTUP_ARGS` in a subprocess with an empty numba cache (cold: numba
compiles every kernel, as the first run after installation does) and again with the cache it
filled (warm), each timed to its first simulated step.

The time to the first step is the process's wall time minus its loop's own (the ``wall time``
line of the run's summary): imports, the scene, settling, the kernels' compile or load, the
outputs' opening, and the outputs' closing and the interpreter's exit after the loop (a few
tenths of a second, counted too: the figure errs long). The CPU time (user + system) and the
peak resident set size are those of the process and of every process it waited for
(``os.wait4``; the peak is the largest single process's, the warm-up's forked child included),
and the stderr lines are timed as they arrive: ``first_output_s`` and ``max_silence_s``, the
longest gap without a line before the loop starts, say whether the run said what it prepares.
CPU time is what to compare on a loaded machine: wall time there depends on the other work.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from .config import REPO, progress

STARTUP_ARGS = ("run", "hold", "--duration", "0.05", "--no-progress")
"""The command timed (``talon ...``): the shortest run that reaches the loop with every measure on."""

STARTUP_TIMEOUT_S = 1800.0
"""A start-up run is stopped after this long (something is badly wrong) [s]."""

_MAIN = "import sys; from talon.cli import main; sys.exit(main(sys.argv[1:]))"
_LOOP_WALL = re.compile(r"^wall time\s+([0-9.]+) s", re.MULTILINE)


def loop_wall_s(stdout: str) -> float | None:
    """The loop's wall time from a run's summary [s] (``None`` if the summary has none)."""
    m = _LOOP_WALL.search(stdout)
    return float(m.group(1)) if m else None


def startup_figures(*, process_wall: float, loop_wall: float, user: float, system: float, maxrss_kb: float):
    """The figures of one start-up run (times [s], RSS [MiB]; ``maxrss_kb`` as Linux's ``ru_maxrss``)."""
    return {
        "start_s": process_wall - loop_wall,
        "process_wall_s": process_wall,
        "loop_wall_s": loop_wall,
        "cpu_s": user + system,
        "peak_rss_mb": maxrss_kb / 1024,
    }


def run_startup(cache_dir: Path, workdir: Path, args: tuple[str, ...] = STARTUP_ARGS) -> dict[str, Any]:
    """One start-up run of ``talon args`` with ``NUMBA_CACHE_DIR=cache_dir``, recording into ``workdir``."""
    cmd = [sys.executable, "-c", _MAIN, *args, "--rrd", str(workdir / "startup.rrd")]
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    lines: list[tuple[float, str]] = []
    with open(workdir / "stdout.txt", "w+", encoding="utf-8") as out:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, cwd=REPO, env=env, stdout=out, stderr=subprocess.PIPE, text=True)

        def read() -> None:
            for line in proc.stderr:
                lines.append((time.perf_counter() - t0, line.rstrip("\n")))

        reader = threading.Thread(target=read, daemon=True)
        reader.start()
        timer = threading.Timer(STARTUP_TIMEOUT_S, proc.kill)
        timer.start()
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        finally:
            timer.cancel()
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        reader.join()
        out.seek(0)
        stdout = out.read()
    loop = loop_wall_s(stdout)
    if proc.returncode != 0 or loop is None:
        return {"error": f"exit status {proc.returncode}", "stderr": [text for _, text in lines][-5:]}
    res = startup_figures(
        process_wall=wall, loop_wall=loop, user=usage.ru_utime, system=usage.ru_stime, maxrss_kb=usage.ru_maxrss
    )
    start = res["start_s"]
    marks = [0.0, *(t for t, _ in lines if t < start), start]
    res["first_output_s"] = lines[0][0] if lines else None
    res["max_silence_s"] = max(b - a for a, b in zip(marks, marks[1:], strict=False))
    res["stderr"] = [f"{t:7.2f} s  {text}" for t, text in lines]
    return res


def bench_startup() -> dict[str, Any]:
    """Cold, then warm start-up in subprocesses, with one fresh cache directory (the warm run
    loads what the cold one compiled)."""
    out: dict[str, Any] = {"command": "talon " + " ".join(STARTUP_ARGS)}
    with tempfile.TemporaryDirectory(prefix="bench_start_") as tmp:
        cache = Path(tmp) / "numba-cache"
        cache.mkdir()
        progress(f"start-up, cold: {out['command']} with an empty numba cache (compiles every kernel)")
        out["cold"] = run_startup(cache, Path(tmp))
        progress(f"start-up, warm: {out['command']}")
        out["warm"] = run_startup(cache, Path(tmp))
    return out
