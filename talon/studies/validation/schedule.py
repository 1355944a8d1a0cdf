"""Where the tasks of the validation study run: in this process, one after the other, or on Dask
(a ``LocalCluster`` of single-threaded worker processes, or an existing cluster). Dask is
imported only when it is used (the ``study`` extra installs it)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .design import Task
from .task import run_task

__all__ = ["execute"]


def execute(
    tasks: Sequence[Task],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    label: str = "runs",
) -> list[dict[str, Any]]:
    """Run the tasks and return their rows in task order.

    ``scheduler`` (an address) runs them on an existing Dask cluster; otherwise ``workers == 1``
    runs them in this process, one after the other, and any other number on a Dask
    ``LocalCluster`` of that many single-threaded worker processes (default: one per core).
    Every task is deterministic, so the rows do not depend on where or in what order they ran.
    """
    from tqdm import tqdm

    tasks = list(tasks)
    if not tasks:
        return []
    rows: list[dict[str, Any] | None] = [None] * len(tasks)
    bar = tqdm(total=len(tasks), desc=label, unit="run", disable=not progress, leave=False)
    if scheduler is None and workers == 1:
        for i, t in enumerate(tasks):
            rows[i] = run_task(t)
            bar.update()
        bar.close()
        return rows  # type: ignore[return-value]
    import os

    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=50
        )
    client = Client(scheduler if scheduler is not None else cluster)
    try:
        keys = [f"run-{i}-{t.variant.name}-u{t.direction_index}-x{t.refinement:g}" for i, t in enumerate(tasks)]
        futures = client.map(run_task, tasks, key=keys)
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in as_completed(futures):
            rows[index[fut.key]] = fut.result()
            bar.update()
    finally:
        bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return rows  # type: ignore[return-value]
