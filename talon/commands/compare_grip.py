"""``talon compare-grip NAME``: the same scenario with the fixed and the robustness-optimal grip."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from ..cli import EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, error_message, one_line_errors

HELP = "run a scenario with the fixed and the optimal grip (same seed) and compare them side by side"

EXAMPLES = (
    "talon compare-grip paper-disturbances",
    "talon compare-grip squeeze --optimal optimal:pgr --duration 2 --json runs/squeeze.json",
)
"""Shown at the end of ``talon compare-grip --help``."""


def configure(parser: argparse.ArgumentParser) -> None:
    """The options of ``talon compare-grip``."""
    one_line_errors(parser)
    parser.add_argument("name", metavar="NAME", help="scenario to run (see talon run --list)")
    parser.add_argument(
        "--optimal",
        choices=("optimal", "optimal:pgr"),
        default="optimal",
        help="the optimal policy to compare with the fixed grip (default: optimal, PCR's y*)",
    )
    parser.add_argument(
        "--rrd-dir", metavar="DIR", default="runs", help="directory of the two recordings NAME-<policy>.rrd"
    )
    parser.add_argument("--json", metavar="PATH", default=None, help="also write both run summaries as JSON")
    from .run import add_hand_options, add_scenario_options

    add_scenario_options(parser, analysis="the measures and grip updates")
    add_hand_options(parser)


def _num(v: float | None, spec: str) -> str:
    return "—" if v is None or not math.isfinite(v) else format(v, spec)


def comparison_rows(summaries: list[Any]) -> list[tuple[str, list[str]]]:
    """The table's rows: label and one cell per run summary."""

    def measure(name: str, which: str) -> list[str]:
        return [_num(getattr(s.measures[name], which), ".4g") for s in summaries]

    def event_force(s: Any, name: str) -> str:
        ev = s.events.get(name)
        if ev is None:
            return "—"
        # a pure moment (the twist) has no force: give the moment then
        return f"{ev.force:.2f}" if ev.force > 0.0 or ev.moment == 0.0 else f"{ev.moment:.3f} N·m"

    rows: list[tuple[str, list[str]]] = []
    for m in ("cr", "pcr", "pgr"):
        rows.append((f"min {m.upper()}", measure(m, "minimum")))
        rows.append((f"final {m.upper()}", measure(m, "final")))
    rows.append(
        (
            "analysed steps with CR <= 0",
            [f"{s.measures['cr'].zero_steps} / {s.analysed}" for s in summaries],
        )
    )
    rows.append(
        (
            "peak pad force [N]",
            [
                f"{s.peak_pad_force:.2f} / {_num(s.max_force, 'g')}"
                + (" EXCEEDED" if s.max_force is not None and s.peak_pad_force > s.max_force else "")
                for s in summaries
            ],
        )
    )
    rows.append(("max block displacement [mm]", [f"{s.max_displacement * 1e3:.3f}" for s in summaries]))
    rows.append(("final block displacement [mm]", [f"{s.final_displacement * 1e3:.3f}" for s in summaries]))
    rows.append(("CR zero at force [N] (or moment)", [event_force(s, "cr_zero") for s in summaries]))
    rows.append(("block moved 2 mm at force [N] (or moment)", [event_force(s, "block_moved") for s in summaries]))
    if any(s.stopped_early or s.lost_force is not None for s in summaries):
        rows.append(("block lost at force [N]", [_num(s.lost_force, ".2f") for s in summaries]))
    rows.append(("peak disturbance [N]", [f"{s.peak_force:.2f}" for s in summaries]))
    rows.append(
        (
            "grip set-point [rad] (min..max)",
            [f"{s.grip.setpoint_min:.4f}..{s.grip.setpoint_max:.4f}" if s.grip else "—" for s in summaries],
        )
    )
    rows.append(
        (
            "final y_now / y* [N]",
            [
                "—"
                if not s.grip or s.grip.y_star is None
                else f"{', '.join(f'{v:.2f}' for v in s.grip.y_now)} / {', '.join(f'{v:.2f}' for v in s.grip.y_star)}"
                for s in summaries
            ],
        )
    )
    rows.append(("grip holds (y* undefined)", [str(s.grip.held) if s.grip else "—" for s in summaries]))
    return rows


def format_comparison(scenario: str, summaries: list[Any]) -> str:
    """One table, a column per run."""
    rows = comparison_rows(summaries)
    heads = [s.grip_policy for s in summaries]
    w0 = max(len(r[0]) for r in rows)
    w = [max(len(heads[i]), *(len(r[1][i]) for r in rows)) for i in range(len(summaries))]
    lines = [
        f"scenario {scenario}: grip policies side by side (same seed)",
        "",
        f"{'':<{w0}}  " + "  ".join(f"{h:>{w[i]}}" for i, h in enumerate(heads)),
    ]
    for label, cells in rows:
        lines.append(f"{label:<{w0}}  " + "  ".join(f"{c:>{w[i]}}" for i, c in enumerate(cells)))
    lines.append("")
    lines.append("recordings: " + "   ".join(str(s.rrd_path) for s in summaries))
    return "\n".join(lines)


def _finite(x: Any) -> Any:
    """``x`` with every non-finite float replaced by ``None`` (valid JSON)."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x


def run(args: argparse.Namespace) -> int:
    """Run the scenario with both policies and print the comparison; 0 on success, 2 on bad input."""
    from ..outputs import output_problems
    from .run import FIELD_OPTIONS, UsageError, contact_model_factory, positive_seconds, seed_option

    prog = "talon compare-grip"
    try:
        from scenarios import get_scenario

        scenario = get_scenario(args.name)
        duration = positive_seconds(args.duration, "--duration")
        period = positive_seconds(args.analysis_period, "--analysis-period")
        seed = seed_option(args.seed)
        problems = output_problems({"--json": args.json})
        if problems:
            raise UsageError(problems[0].message)
        json_path = None if args.json is None else Path(args.json)
        rrd_dir = Path(args.rrd_dir)
        if rrd_dir.exists() and not rrd_dir.is_dir():
            raise UsageError(f"--rrd-dir: got {args.rrd_dir!r}; must be a directory")
        overrides = {
            k: v for k, v in (("duration", duration), ("seed", seed), ("analysis_period", period)) if v is not None
        }
        scenario = scenario.with_options(**overrides) if overrides else scenario
        sim_factory = contact_model_factory(args.contact_model, args.hand, args.object)
    except (UsageError, ValueError) as exn:
        print(f"{prog}: error: {error_message(exn, FIELD_OPTIONS)}", file=sys.stderr)
        return EXIT_USAGE

    from ..cli import project_errors
    from ..runner import RunInterrupted, run_scenario

    summaries = []
    for policy in ("fixed", args.optimal):
        rrd = rrd_dir / f"{scenario.name}-{policy.replace(':', '-')}.rrd"
        try:
            summaries.append(
                run_scenario(
                    scenario, rrd_path=rrd, progress=not args.no_progress, grip_policy=policy, sim_factory=sim_factory
                )
            )
        except RunInterrupted as exn:
            print(
                f"{prog}: interrupted during the {policy} run; its recording so far is in {exn.summary.rrd_path}",
                file=sys.stderr,
            )
            return EXIT_INTERRUPTED
        except project_errors() as exn:
            print(f"{prog}: error: {error_message(exn, FIELD_OPTIONS)}", file=sys.stderr)
            return EXIT_USAGE
    print(format_comparison(scenario.name, summaries))
    if json_path is not None:
        json_path.parent.mkdir(parents=True, exist_ok=True)
        json_path.write_text(json.dumps([_finite(s.to_dict()) for s in summaries], indent=1, allow_nan=False) + "\n")
    return EXIT_OK
