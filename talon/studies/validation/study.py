"""The validation study end to end: run its tasks, write its tables, summary, figures and the
recording of its worst ramp (:func:`run_study`), or recompute them from the tables of a finished
study (:func:`resummarise`)."""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .analysis import summarise, worst_row
from .design import StudyConfig, Task
from .figures import write_figures
from .schedule import execute
from .table import read_table, write_table
from .task import run_task

if TYPE_CHECKING:
    from ...simulator import Simulator

__all__ = ["WORST_FIELDS", "record_ramp", "resummarise", "run_study"]

WORST_FIELDS = ("grasp", "direction", "direction_kind", "cr", "pgr", "s_lin", "s_slip", "s_detach", "s_loss")
"""Columns of the worst ramp's row that ``summary.json`` quotes under ``"worst"``."""

TIMING_FIELDS = ("compute_time_s", "wall_time_s", "directions_seed")
"""Fields of ``summary.json`` that only a run of the study knows (kept by :func:`resummarise`)."""


def record_ramp(task: Task, path: str | Path) -> dict[str, Any]:
    """Run one task again in this process with a Rerun recording of its continuation (``path``)."""
    from ...outputs import Recorder

    def factory(sim: Simulator) -> Recorder:
        return Recorder(
            path,
            pad_names=sim.pad_names,
            geometry=sim.geometry(),
            recording_name=f"validate {task.variant.name} u{task.direction_index} grip {task.grip_policy}",
            properties={
                "grasp": task.variant.name,
                "direction": str(list(task.direction)),
                "rate": task.rate,
                "grip policy": task.grip_policy,
            },
            gravity=sim.gravity,
        )

    return run_task(task, recorder_factory=factory)


def run_study(
    config: StudyConfig,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    record: bool = True,
) -> dict[str, Any]:
    """Run the study and write ``results.csv``, ``quasi_static.csv``, ``summary.json``, the PNGs
    and ``worst.rrd`` in ``out``; returns the summary. The quasi-static check's subset is chosen
    from the study's own rows (every grasp's worst directions), so it runs after them."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    tasks = config.tasks()
    base = execute(tasks, workers=workers, scheduler=scheduler, progress=progress)
    qs = config.quasi_static_tasks(base)  # every grasp's worst directions, known from its runs
    half = execute(qs, workers=workers, scheduler=scheduler, progress=progress, label="quasi-static check")
    rows = base + half
    write_table(base, out / "results.csv")
    if half:
        write_table(half, out / "quasi_static.csv")
    summary = summarise(base, half)
    summary["compute_time_s"] = float(sum(r["wall_time"] for r in rows))
    summary["wall_time_s"] = time.perf_counter() - t0
    summary["directions_seed"] = config.seed

    def task_of(worst: dict[str, Any]) -> Task:  # the study's own task (its simulator factory included)
        from dataclasses import replace

        t = next(t for t in tasks if t.variant.name == worst["grasp"] and t.direction_index == worst["direction"])
        return replace(t, direction=tuple(float(worst[f"u{i}"]) for i in range(6)))

    return _finish(out, base, summary, task_of if record else None)


def resummarise(out: str | Path, *, record: bool = False) -> dict[str, Any]:
    """Recompute ``summary.json`` and the figures of a finished study from its tables.

    No simulation, except with ``record``: the worst ramp is run again for ``worst.rrd``.
    """
    out = Path(out)
    base = read_table(out / "results.csv")
    half = read_table(out / "quasi_static.csv") if (out / "quasi_static.csv").is_file() else []
    old = json.loads((out / "summary.json").read_text()) if (out / "summary.json").is_file() else {}
    summary = summarise(base, half)
    for key in TIMING_FIELDS:
        if key in old:
            summary[key] = old[key]
    return _finish(out, base, summary, Task.of_row if record else None)


def _finish(
    out: Path,
    base: Sequence[dict[str, Any]],
    summary: dict[str, Any],
    task_of: Callable[[dict[str, Any]], Task] | None,
) -> dict[str, Any]:
    """The worst ramp in the summary (recorded again to ``worst.rrd`` when ``task_of`` gives its
    task), the figures and ``summary.json``; returns the summary."""
    worst = worst_row(base)
    summary["worst"] = {k: worst.get(k) for k in WORST_FIELDS}
    if task_of is not None:
        record_ramp(task_of(worst), out / "worst.rrd")
        summary["worst"]["recording"] = "worst.rrd"
    write_figures(base, summary, out)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary
