#!/usr/bin/env python3
"""Benchmark of the robustness engine and of the online talon run, in physics steps (issues 5, 11).

The benchmark is the package :mod:`talon.bench` (its docstring says what it measures); this script
runs its command line. The table goes to stdout, progress to stderr, JSON to ``--json PATH``.

Usage::

    .venv/bin/python scripts/bench.py --json bench.json
    .venv/bin/python scripts/bench.py --quick            # < 1 min, for development
    .venv/bin/python scripts/bench.py --profile pgr      # where the time of one measure goes
    .venv/bin/python scripts/bench.py --compare-tree ../base   # the monitored step of two trees, interleaved
"""

from talon.bench.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
