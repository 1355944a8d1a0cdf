"""Whether two runs wrote the same outputs: the JSON lines byte for byte, every recorded series by value.

    python scripts/compare_recordings.py A.rrd B.rrd [A.jsonl B.jsonl]

Every store of the two ``.rrd`` files (the recording and its blueprint) is read with Rerun's own
reader; for each entity path, static or temporal, each component column's rows are compared,
keyed by their time points (``step``, ``sim_time``), in time order. NaN equals NaN. What differs
from one run to the next by construction (row ids, wall-clock timelines, the recording's start
time, the blueprint's random view and container ids) is left out. Prints one line per difference
and exits 1 if there is any, else prints a summary and exits 0.
"""

from __future__ import annotations

import filecmp
import math
import re
import sys
from collections import defaultdict
from pathlib import Path

import pyarrow as pa
from rerun.chunk import RrdReader

TIMELINES = ("sim_time", "step")
"""The timelines whose time points key the rows (compared as integers: nanoseconds, steps)."""
IGNORED_COLUMNS = ("rerun.controls.RowId", "log_time", "log_tick")
"""Columns that differ between two runs by construction (row ids, wall-clock timelines)."""
IGNORED_PROPERTIES = ("RecordingInfo:start_time", "RecordInfo:start_time")
"""Property columns (under ``/__properties``) that differ between two runs by construction."""


_UUID = re.compile(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}")


def _is_id(value) -> bool:
    """A blueprint's random id: 16 bytes as a list of ints."""
    return isinstance(value, list) and len(value) == 16 and all(isinstance(v, int) and 0 <= v < 256 for v in value)


def _normal(value, ids: bool = False):
    """A value with NaN replaced by a marker that compares equal to itself (and, with ``ids``,
    the blueprint's random ids by a marker too)."""
    if isinstance(value, float) and math.isnan(value):
        return "NaN"
    if ids and (_is_id(value) or isinstance(value, str) and _UUID.search(value)):
        return "<id>" if _is_id(value) else _UUID.sub("<id>", value)
    if isinstance(value, list | tuple):
        return [_normal(v, ids) for v in value]
    if isinstance(value, dict):
        return {k: _normal(v, ids) for k, v in value.items()}
    return value


def _series(path: Path, store, blueprint: bool = False) -> dict[tuple[str, bool], dict[str, list]]:
    """(entity, static) -> column -> rows ``(time point, value)`` in time order (log order if
    static). A blueprint's ids are random: its entities and values are compared with every id
    replaced by a marker, its rows as a sorted multiset."""
    out: dict[tuple[str, bool], dict[str, list]] = defaultdict(dict)
    for chunk in RrdReader(str(path)).stream(store=store).to_chunks():
        rb = chunk.to_record_batch()
        names = [n for n in rb.schema.names if n not in IGNORED_COLUMNS]
        timelines = [t for t in TIMELINES if t in names]
        times = [rb.column(t).cast(pa.int64()).to_pylist() for t in timelines]
        times = list(zip(*times, strict=True)) if timelines else None
        entity = _UUID.sub("<id>", chunk.entity_path) if blueprint else chunk.entity_path
        cols = out[(entity, chunk.is_static)]
        for name in names:
            if name in timelines or name in chunk.timeline_names:
                continue
            if chunk.entity_path == "/__properties" and name in IGNORED_PROPERTIES:
                continue
            values = _normal(rb.column(name).to_pylist(), ids=blueprint)
            rows = list(zip(times, values, strict=True)) if times is not None else [(None, v) for v in values]
            cols.setdefault(name, []).extend(rows)
    for cols in out.values():
        for name, rows in cols.items():
            if blueprint:
                cols[name] = sorted(rows, key=repr)
            elif rows and rows[0][0] is not None:
                cols[name] = sorted(rows, key=lambda row: row[0])
    return out


def _stores(path: Path) -> list[tuple[object, bool]]:
    """The file's stores, each with whether it is a blueprint."""
    reader = RrdReader(str(path))
    return [(s, False) for s in reader.recordings()] + [(s, True) for s in reader.blueprints()]


def compare_rrd(a: Path, b: Path) -> list[str]:
    """The differences between the recorded series of two files (empty when value-identical)."""
    problems = []
    stores_a, stores_b = _stores(a), _stores(b)
    if len(stores_a) != len(stores_b):
        return [f"stores: {len(stores_a)} vs {len(stores_b)}"]
    n_series = n_rows = 0
    for (sa, blueprint), (sb, _) in zip(stores_a, stores_b, strict=True):
        xa, xb = _series(a, sa, blueprint), _series(b, sb, blueprint)
        for key in sorted(set(xa) | set(xb)):
            if key not in xa or key not in xb:
                problems.append(f"{key}: only in {'B' if key not in xa else 'A'}")
                continue
            ca, cb = xa[key], xb[key]
            for name in sorted(set(ca) | set(cb)):
                n_series += 1
                ra, rb = ca.get(name), cb.get(name)
                if ra is None or rb is None:
                    problems.append(f"{key} {name}: only in {'B' if ra is None else 'A'}")
                elif ra != rb:
                    first = next(
                        (i for i, (u, v) in enumerate(zip(ra, rb, strict=False)) if u != v), min(len(ra), len(rb))
                    )
                    problems.append(
                        f"{key} {name}: {len(ra)} vs {len(rb)} rows, first difference at row {first}: "
                        f"{ra[first] if first < len(ra) else '-'!r:.200} vs "
                        f"{rb[first] if first < len(rb) else '-'!r:.200}"
                    )
                else:
                    n_rows += len(ra)
    if not problems:
        print(f"rrd: {n_series} series ({n_rows} rows) value-identical in {len(stores_a)} stores")
    return problems


def main(argv: list[str]) -> int:
    if len(argv) not in (2, 4):
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    problems = compare_rrd(Path(argv[0]), Path(argv[1]))
    if len(argv) == 4:
        if filecmp.cmp(argv[2], argv[3], shallow=False):
            print("jsonl: byte-identical")
        else:
            problems.append("jsonl: the files differ")
    for line in problems:
        print(line)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
