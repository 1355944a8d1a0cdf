"""``talon analyze FILE [--json]``: CR, PCR and PGR of a grasp snapshot file."""

from __future__ import annotations

import argparse
import json
import os
import sys

HELP = "analyse a grasp snapshot JSON file: CR, PCR, PGR, binding constraint and arg-max states"

EXAMPLES = (
    "talon analyze robustness/data/paper_talon_grasp.json",
    "talon analyze my_grasp.json --json --solver socp",
    "talon analyze my_grasp.json --anchor measured",
)
"""Shown at the end of ``talon analyze --help``."""

EXIT_NOT_IMMOBILISED = 1


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "file",
        metavar="FILE",
        help="grasp snapshot JSON file (its format: below)",
    )
    parser.add_argument("--json", action="store_true", help="print the analysis as one JSON object instead of a table")
    parser.add_argument(
        "--solver",
        choices=("auto", "socp", "lp"),
        default="auto",
        help="inner solver: fastest exact path (auto), Clarabel SOCP for every case, or LP (pyramidal model only)",
    )
    parser.add_argument(
        "--anchor",
        choices=("model", "measured"),
        default="model",
        help="where PCR and PGR place the forces: the paper's -G_K^R w + E y (model), or also the measured "
        "forces + E y, which keeps the preload no motor can change (measured; docs/measures.md)",
    )
    parser.epilog = (
        "The grasp file's format: docs/grasp-file.md; an example: robustness/data/paper_talon_grasp.json "
        "(robustness.paper_grasp_path() in Python).\n"
        "Exit status: 0 analysed, 1 the grasp is not immobilised (measures are null), 2 the file is missing or invalid "
        "(or the result could not be written)."
    )


EXIT_BAD_INPUT = 2


def run(args: argparse.Namespace) -> int:
    import robustness as rb

    from ..compile_notice import compile_notice

    snapshot = rb.load_snapshot(args.file)
    # The first analysis after installation compiles the engine's kernels: say so while it lasts.
    with compile_notice(sys.stderr, bar=sys.stderr.isatty()):
        analysis = rb.analyze(snapshot, solver=args.solver)
    classical = rb.classical_metrics(snapshot)
    anchored = anchored_measures(snapshot, args.solver) if args.anchor == "measured" else None
    if args.json:
        extra = {} if anchored is None else {"anchored": anchored}
        text = json.dumps({**analysis.to_dict(), **classical.to_dict(), **extra}, indent=1)
    else:
        text = format_table(analysis, snapshot) + "\n" + format_classical(classical)
        if anchored is not None:
            text += "\n" + format_anchored(anchored)
    if not _write_stdout(text + "\n"):
        return EXIT_BAD_INPUT
    if not analysis.cr.immobilised:
        if not args.json:
            print(f"talon analyze: {analysis.cr.reason}", file=sys.stderr)
        return EXIT_NOT_IMMOBILISED
    return 0


def anchored_measures(snapshot, solver: str) -> dict:
    """PCR and PGR anchored at the measured forces (``robustness.analyze(..., anchor="measured")``)
    and the preload outside ``F_a`` (:func:`robustness.anchored.preload_outside_fa`), as plain data."""
    import robustness as rb
    from robustness.anchored import preload_outside_fa

    a = rb.analyze(snapshot, solver=solver, anchor="measured")
    return {
        "pcr": a.pcr.value,
        "pgr": a.pgr.value,
        "pgr_states": None if a.pgr.value is None else list(a.pgr.states),
        "preload_outside_fa": preload_outside_fa(snapshot),
    }


def format_anchored(a: dict) -> str:
    """The anchored measures in three lines."""
    pgr = _fmt(a["pgr"]) + ("" if a["pgr_states"] is None else f"  states {', '.join(a['pgr_states'])}")
    return (
        f"\nAnchored at the measured forces (preload outside F_a: {_fmt(a['preload_outside_fa'], '.4g')} N):\n"
        f"  PCR = {_fmt(a['pcr'])}\n"
        f"  PGR = {pgr}"
    )


def _write_stdout(text: str) -> bool:
    """Write and flush the result; on a write error (a full disk, ``> /dev/full``) say so in one
    line on stderr and return False. A closed pipe (``| head``) is left to the command line."""
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except BrokenPipeError:
        raise
    except OSError as exn:
        # What could not be written must not be flushed again at exit (a second error there).
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            os.close(devnull)
        except (OSError, ValueError):
            pass
        print(f"talon analyze: error: (stdout): could not write the result ({exn.strerror or exn})", file=sys.stderr)
        return False
    return True


def _fmt(x: float | None, spec: str = ".6g") -> str:
    return "—" if x is None or x != x else format(x, spec)


def format_classical(m) -> str:
    """The classical metrics (Ferrari–Canny ε, σ_min(G), isotropy) in three lines."""
    eps = _fmt(m.epsilon_l1, ".4g") + ("" if m.force_closure else f" ({m.reason})")
    return (
        f"\nClassical metrics (moments / L = {m.characteristic_length:.4g} m):\n"
        f"  epsilon_l1 = {eps}  [N per N of total normal force, {m.pyramid_sides}-sided pyramids]\n"
        f"  sigma_min_g = {_fmt(m.sigma_min_g, '.4g')}, isotropy_g = {_fmt(m.isotropy_g, '.4g')}"
    )


def format_table(analysis, snapshot) -> str:
    """A readable report: a line about the grasp, then the table ``print(analysis)`` shows
    (:func:`robustness.results.format_analysis`: measures, binding constraints, per-contact
    states and distances)."""
    from robustness.results import format_analysis

    grasp = (
        f"Grasp: {snapshot.n_contacts} contacts, {snapshot.n_joints} controllable joint(s), "
        f"{'rigid' if snapshot.rigid_joints else 'compliant'} joints, {snapshot.friction_model} friction"
    )
    return f"{grasp}\n\n{format_analysis(analysis)}"
