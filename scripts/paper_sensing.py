"""The paper's experiment its own way: ``paper-disturbances`` with ground truth and with the paper's sensing.

Runs ``paper-disturbances`` (the measures see the true 3-D contact forces and the known wrench)
and ``paper-disturbances-sensed`` (in-plane forces with noise, averaged, the wrench estimated from
them: :meth:`talon.sensing.SensorModel.paper`), then writes:

* ``docs/data/paper-sensing.json``: per run, PCR and PGR averaged over the undisturbed grasp
  (before the first disturbance, after the averaging window has filled), PGR/PCR, and the least
  PGR while each disturbance acts; the paper's values beside them;
* ``docs/images/paper-sensing.png``: the PGR traces of both runs (needs matplotlib, the
  ``[study]`` extra).

The JSON lines and recordings of both runs go to ``--out`` (default ``runs/paper-sensing``).

    .venv/bin/python scripts/paper_sensing.py
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from scenarios import get_scenario
from scenarios.paper_disturbances import DISTURBANCES, GAP
from talon.runner import run_scenario
from talon.sensing import PAPER_FORCE_NOISE, PAPER_MOVING_AVERAGE

ROOT = Path(__file__).resolve().parents[1]
RUNS = {"ground truth": "paper-disturbances", "paper's sensing": "paper-disturbances-sensed"}
"""Label -> scenario name."""

PAPER = {"pcr": 0.002, "pgr": 0.1594, "pgr_over_pcr": 80.0}
"""Section 4 of the paper: the averaged PCR and PGR of the equilibrium grasp, and their ratio ("≈ 80")."""

REST_FROM = 0.1
"""Start of the undisturbed window the rest values average over [s]: after the sensor's averaging
window (50 ms) has filled; the window ends when the first disturbance starts (``GAP``)."""


def read_series(path: Path) -> dict[str, np.ndarray]:
    """``t``, ``pcr``, ``pgr`` of every analysed step of a JSON-lines file (NaN where not valued)."""
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return {k: np.array([np.nan if r[k] is None else r[k] for r in rows], dtype=float) for k in ("t", "pcr", "pgr")}


def summarise(series: dict[str, np.ndarray]) -> dict[str, object]:
    """Rest means of PCR and PGR, their ratio, and the least PGR under each disturbance."""
    t = series["t"]
    rest = (t >= REST_FROM) & (t < GAP)
    pcr, pgr = float(np.nanmean(series["pcr"][rest])), float(np.nanmean(series["pgr"][rest]))
    dips = {}
    for d in DISTURBANCES:
        p = d.profile
        acting = (t >= p.start) & (t <= p.start + p.rise + p.hold + p.fall)
        dips[d.label] = float(np.nanmin(series["pgr"][acting]))
    return {
        "pcr_rest": pcr,
        "pgr_rest": pgr,
        "pgr_over_pcr": pgr / pcr if pcr > 0 else None,
        "rest_window_s": [REST_FROM, GAP],
        "min_pgr_per_disturbance": dips,
    }


def figure(traces: dict[str, dict[str, np.ndarray]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.2), constrained_layout=True)
    for label, s in traces.items():
        ax.plot(s["t"], s["pgr"], label=label, lw=1.2)
    ax.axhline(PAPER["pgr"], color="0.5", ls=":", lw=1, label="paper's PGR at rest (0.1594)")
    for d in DISTURBANCES:
        ax.axvspan(d.profile.start, d.profile.start + d.profile.rise + d.profile.hold + d.profile.fall, color="0.93")
        ax.text(d.profile.start + 0.05, ax.get_ylim()[1], d.label, va="top", fontsize=8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("PGR [N]")
    ax.legend(fontsize=8, loc="lower left")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "runs" / "paper-sensing", help="where the runs' files go")
    parser.add_argument("--no-figure", action="store_true", help="skip the figure (no matplotlib needed)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    result: dict[str, object] = {
        "paper": PAPER,
        "sensing": {"force_noise_n": PAPER_FORCE_NOISE, "moving_average_steps": PAPER_MOVING_AVERAGE},
        "runs": {},
    }
    traces = {}
    for label, name in RUNS.items():
        jsonl = args.out / f"{name}.jsonl"
        run_scenario(get_scenario(name), rrd_path=args.out / f"{name}.rrd", jsonl_path=jsonl, progress=False)
        traces[label] = read_series(jsonl)
        result["runs"][label] = {"scenario": name, **summarise(traces[label])}
        print(f"{label:16} {json.dumps(result['runs'][label])}", file=sys.stderr)
    (ROOT / "docs" / "data").mkdir(parents=True, exist_ok=True)
    (ROOT / "docs" / "data" / "paper-sensing.json").write_text(json.dumps(result, indent=1) + "\n")
    if not args.no_figure:
        figure(traces, ROOT / "docs" / "images" / "paper-sensing.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
