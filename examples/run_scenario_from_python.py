"""Run a scenario from Python, then read its JSON lines and its Rerun recording back.

Shows :func:`talon.runner.run_scenario` with a short duration and both outputs, the JSON lines
(one object per analysed step, read with :mod:`json`) and the recording (read with Rerun's own
chunk-processing API, :class:`rerun.chunk.RrdReader`, filtered to the ``/measures/pgr`` series),
and checks that the two hold the same PGR series.

Usage::

    python examples/run_scenario_from_python.py [--scenario hold] [--duration 0.5] [--out runs/example]

It writes ``OUT/SCENARIO.rrd`` and ``OUT/SCENARIO.jsonl`` and prints the PGR series' length and
minimum from each, then ``agree: yes`` (exit status 0) or ``agree: no`` (exit status 1).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
from rerun.chunk import RrdReader

from scenarios import get_scenario
from talon.runner import run_scenario

PGR_ENTITY = "/measures/pgr"
"""The recording's PGR series (one scalar per analysed step, NaN where not immobilised)."""

AGREE_RTOL = 1e-12
"""Relative agreement of the two copies of the series [-] (both hold the same float64 values)."""


def pgr_from_jsonl(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(steps, pgr)`` of a run's JSON lines; PGR is ``null`` (here NaN) where not immobilised."""
    steps, values = [], []
    with open(path, encoding="utf-8") as f:
        for line in f:
            row = json.loads(line)
            steps.append(row["step"])
            values.append(math.nan if row["pgr"] is None else row["pgr"])
    return np.asarray(steps), np.asarray(values, dtype=float)


def pgr_from_rrd(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(steps, pgr)`` of a recording, through Rerun's chunk API: the temporal chunks of the
    PGR entity, as Arrow record batches with a ``step`` column (the timeline) and a
    ``Scalars:scalars`` column (one list of one value per row)."""
    chunks = RrdReader(path).stream().filter(content=PGR_ENTITY, is_static=False, components="Scalars:scalars")
    steps, values = [], []
    for chunk in chunks.to_chunks():
        batch = chunk.to_record_batch()
        steps += batch.column("step").to_pylist()
        values += [math.nan if v is None else v[0] for v in batch.column("Scalars:scalars").to_pylist()]
    order = np.argsort(steps, kind="stable")
    return np.asarray(steps)[order], np.asarray(values, dtype=float)[order]


def describe(values: np.ndarray) -> str:
    valued = values[~np.isnan(values)]
    low = f"{valued.min():.6g}" if valued.size else "none"
    return f"{values.size} values, {valued.size} with a value, minimum {low}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="hold", help="scenario name (`talon run --list` lists them)")
    parser.add_argument("--duration", type=float, default=0.5, help="simulated time [s]")
    parser.add_argument("--out", type=Path, default=Path("runs/example"), help="folder for the two files")
    args = parser.parse_args(argv)

    rrd, jsonl = args.out / f"{args.scenario}.rrd", args.out / f"{args.scenario}.jsonl"
    summary = run_scenario(
        get_scenario(args.scenario), duration=args.duration, rrd_path=rrd, jsonl_path=jsonl, progress=False
    )
    print(f"ran {summary.scenario}: {summary.steps} steps, {summary.analysed} analysed; wrote {rrd} and {jsonl}")

    json_steps, json_pgr = pgr_from_jsonl(jsonl)
    rrd_steps, rrd_pgr = pgr_from_rrd(rrd)
    print(f"PGR from the JSON lines: {describe(json_pgr)}")
    print(f"PGR from the recording:  {describe(rrd_pgr)}")
    agree = (
        np.array_equal(json_steps, rrd_steps)
        and np.array_equal(np.isnan(json_pgr), np.isnan(rrd_pgr))
        and np.allclose(json_pgr, rrd_pgr, rtol=AGREE_RTOL, atol=0.0, equal_nan=True)
    )
    print(f"agree: {'yes' if agree else 'no'}")
    return 0 if agree else 1


if __name__ == "__main__":
    sys.exit(main())
