"""Plot the PGR trace of a run (with CR and PCR beside it) from its JSON lines, to a PNG file.

Shows how to read a run's JSON lines (``talon run NAME --jsonl FILE``, or
``examples/run_scenario_from_python.py``) and plot the measures against simulated time with
matplotlib (installed with the ``study`` extra: ``pip install -e ".[study]"``). Steps where a
measure has no value (``null``: the grasp is not immobilised) are left as gaps.

Usage::

    python examples/plot_pgr_trace.py RUN.jsonl OUT.png

It prints the number of points plotted and PGR's minimum.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402


def read_measures(path: Path) -> dict[str, list[float]]:
    """``t`` [s] and ``cr``, ``pcr``, ``pgr`` per analysed step (NaN where ``null``)."""
    out: dict[str, list[float]] = {"t": [], "cr": [], "pcr": [], "pgr": []}
    with open(path, encoding="utf-8") as f:
        for line in f:
            row = json.loads(line)
            for key in out:
                out[key].append(math.nan if row[key] is None else float(row[key]))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("jsonl", type=Path, help="a run's JSON lines file")
    parser.add_argument("png", type=Path, help="the PNG file to write")
    args = parser.parse_args(argv)

    m = read_measures(args.jsonl)
    fig, ax = plt.subplots(figsize=(8, 4), dpi=100)
    ax.plot(m["t"], m["pgr"], color="tab:green", lw=2, label="PGR")
    ax.plot(m["t"], m["pcr"], color="tab:blue", lw=1, ls="--", label="PCR")
    ax.plot(m["t"], m["cr"], color="tab:red", lw=1, ls=":", label="CR")
    ax.set_xlabel("simulated time [s]")
    ax.set_ylabel("robustness [scaled wrench units]")
    ax.set_title(f"{args.jsonl.name}: PGR, PCR and CR")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    args.png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.png)
    plt.close(fig)

    valued = [v for v in m["pgr"] if not math.isnan(v)]
    low = f"{min(valued):.6g}" if valued else "none"
    print(f"wrote {args.png}: {len(m['t'])} points, PGR minimum {low}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
