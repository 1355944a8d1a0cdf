"""Reading a closed recording back (tests, scripts): every entity's columns as Python lists."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .layout import TIMELINE_STEP

__all__ = ["read_rrd"]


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
