"""``talon run NAME``: simulate a scenario with the online monitor and record it in Rerun."""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from ..cli import EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, error_message, near_miss, one_line_errors

EXIT_FAILURE = 1
"""Exit status of a run whose outputs could not be written (e.g. a full disk)."""

WHAT = "simulate, evaluate CR/PCR/PGR every step, record to Rerun"
"""What a run does (the help line of ``talon run`` and of ``python scenarios/NAME.py``)."""

HELP = f"run a scenario: {WHAT}"

EXAMPLES = (
    "talon run --list",
    "talon run hold --duration 0.5",
    "talon run paper-disturbances --grip-policy optimal --jsonl runs/paper.jsonl",
)
"""Shown at the end of ``talon run --help``."""

FIELD_OPTIONS = {
    "duration": "--duration",
    "seed": "--seed",
    "analysis_period": "--analysis-period",
    "contact_model": "--contact-model",
    "grip_policy": "--grip-policy",
    "hand": "--hand",
    "object": "--object",
}
"""The scenario's and the runner's parameter names -> the options of ``talon run`` (and of
``talon compare-grip``), for the one-line errors (:func:`talon.cli.error_message`)."""

DISPLAY_VARIABLES = ("DISPLAY", "WAYLAND_DISPLAY")
"""Environment variables of which one must be set for ``--spawn`` to open a viewer on Linux."""


class UsageError(Exception):
    """A bad option value; printed as one line, exit status 2."""


def configure(parser: argparse.ArgumentParser, *, with_name: bool = True) -> None:
    """Add the options of ``talon run`` (values are checked in :func:`run`, as one-line errors)."""
    one_line_errors(parser)
    if with_name:
        parser.add_argument("name", nargs="?", metavar="NAME", help="scenario to run (see --list)")
        parser.add_argument("--list", action="store_true", help="list the scenarios and exit")
    parser.add_argument(
        "--rrd", metavar="PATH", default=None, help="the Rerun recording to write (default: runs/<scenario>.rrd)"
    )
    parser.add_argument("--spawn", action="store_true", help="also open the Rerun viewer and stream to it")
    parser.add_argument(
        "--jsonl", metavar="PATH", default=None, help="also write one JSON object per analysed step to PATH"
    )
    parser.add_argument(
        "--frame-period",
        metavar="SECONDS",
        default=None,
        help="time between two 3D frames in the recording (bodies, contacts, force arrows; the time series "
        "keep every step); makes long recordings smaller (default: every step)",
    )
    add_scenario_options(parser, analysis="the measures")
    add_hand_options(parser)
    add_grip_policy(parser)
    parser.add_argument(
        "--anchor",
        choices=("model", "measured"),
        default="model",
        help="where PCR and PGR place the forces: the paper's -G_K^R w + E y (model, default) or the measured "
        "forces + E y, keeping the preload no motor can change (measured; see docs/measures.md)",
    )


def add_scenario_options(parser: argparse.ArgumentParser, *, analysis: str) -> None:
    """The options every command that runs a scenario takes: ``--duration``, ``--seed``,
    ``--analysis-period`` (what is evaluated then: ``analysis``), ``--no-progress`` and
    ``--contact-model`` (values checked by :func:`positive_seconds`, :func:`seed_option`,
    :func:`contact_model_factory`)."""
    parser.add_argument(
        "--duration", metavar="SECONDS", default=None, help="simulated duration (default: the scenario's)"
    )
    parser.add_argument("--seed", metavar="N", default=None, help="random seed (default: the scenario's)")
    parser.add_argument(
        "--analysis-period",
        metavar="SECONDS",
        default=None,
        help=f"time between two evaluations of {analysis} (default: every 1 ms step)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--contact-model",
        metavar="NAME",
        default=None,
        help="contact model of the scene: lumped (default, the paper's lumped springs; generated for a hand "
        "without a hand-written lumped scene) or soft (MuJoCo's soft contacts)",
    )


def add_hand_options(parser: argparse.ArgumentParser) -> None:
    """``--hand NAME|FILE`` and ``--object NAME|FILE`` (checked by :func:`contact_model_factory`)."""
    parser.add_argument(
        "--hand",
        metavar="NAME|FILE",
        default=None,
        help="the hand: a shipped one (see talon hands; default talon) or a hand description .toml file",
    )
    parser.add_argument(
        "--object",
        metavar="NAME|FILE",
        default=None,
        help="the object, placed at the hand's object pose: a shipped one or an object description .toml file "
        "(default: the hand's own object)",
    )


GRIP_POLICY_CHOICES = ("fixed", "optimal", "optimal:pgr")
""":data:`talon.grip.GRIP_POLICIES`, spelled out: building the parser must not import numpy (``talon
--help`` stays instant, and a signal during start-up finds the modules still loading)."""


def add_grip_policy(parser: argparse.ArgumentParser) -> None:
    """``--grip-policy fixed|optimal|optimal:pgr`` (a bad value is argparse's one-line error)."""
    parser.add_argument(
        "--grip-policy",
        choices=GRIP_POLICY_CHOICES,
        default="fixed",
        help="how the grip set-point is decided: fixed (the scenario's own, default), optimal (track PCR's y*), "
        "optimal:pgr (track the y* of PGR's arg-max state)",
    )


def positive_seconds(text: str | None, option: str) -> float | None:
    """The value of a duration option (``None`` when not given) [s].

    Raises:
        UsageError: not a finite number > 0 (the message names ``option`` and the text).
    """
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        raise UsageError(f"{option}: got {text!r}; must be a number of seconds > 0") from None
    if not math.isfinite(value) or value <= 0:
        raise UsageError(f"{option}: got {text!r}; must be a number of seconds > 0")
    return value


def seed_option(text: str | None) -> int | None:
    """The value of ``--seed`` (``None`` when not given).

    Raises:
        UsageError: not an integer >= 0.
    """
    if text is None:
        return None
    try:
        value = int(text)
    except ValueError:
        raise UsageError(f"--seed: got {text!r}; must be an integer >= 0") from None
    if value < 0:
        raise UsageError(f"--seed: got {text!r}; must be an integer >= 0")
    return value


def _check_outputs(rrd: str | None, jsonl: str | None) -> None:
    """Both outputs writable and distinct, before the slow imports (see :mod:`talon.outputs`)."""
    from ..outputs import output_problems

    problems = output_problems({"--rrd": rrd, "--jsonl": jsonl})
    if problems:
        raise UsageError(problems[0].message)


def contact_model_factory(contact_model: str | None, hand: str | None = None, object: str | None = None):  # noqa: A002
    """``TalonSim`` of the named contact model, hand and object for the runner, or ``None`` for
    the default scene (the talon's, its own block, the lumped model).

    The hand's and the object's descriptions are read here (a bad one is a one-line error before
    anything runs); the scene is built by the factory.

    Raises:
        UsageError: an unknown contact model.
        talon.errors.ConfigError: an unknown or invalid hand or object description.
    """
    if contact_model is None and hand is None and object is None:
        return None
    allowed = contact_model_allowed(contact_model)
    if allowed is not None:
        raise UsageError(f"--contact-model: got {contact_model!r}; {allowed}")
    import functools

    from ..hand import load_hand
    from ..sim import TalonSim

    options: dict = {} if contact_model is None else {"contact_model": contact_model}
    if hand is not None:
        options["hand"] = load_hand(hand)
    if object is not None:
        from ..objects import load_object

        options["object"] = load_object(object)
    return functools.partial(TalonSim, **options)


def spawn_problem(rrd: str, environ: dict | None = None, platform: str | None = None) -> str | None:
    """Why ``--spawn`` cannot open a viewer here, or ``None``: on Linux, neither ``DISPLAY`` nor
    ``WAYLAND_DISPLAY`` is set (the viewer would fail to start, after seconds of its errors).

    Args:
        rrd: The recording the run writes (named in the message: it can be opened elsewhere).
        environ: The environment (default ``os.environ``).
        platform: ``sys.platform`` (default: this one's).
    """
    environ = os.environ if environ is None else environ
    platform = sys.platform if platform is None else platform
    if not platform.startswith("linux") or any(environ.get(v) for v in DISPLAY_VARIABLES):
        return None
    return (
        f"--spawn: no display to open the Rerun viewer on ({' and '.join(DISPLAY_VARIABLES)} are unset); "
        f"leave out --spawn and open the recording later with `rerun {rrd}`"
    )


def contact_model_allowed(name: str | None) -> str | None:
    """What ``--contact-model`` accepts when ``name`` is not a contact model (with the nearest
    one when it is a near miss: ``sof`` -> ``did you mean 'soft'?``), or ``None`` when it is one
    (or not given)."""
    from ..model import CONTACT_MODELS

    if name is None or name in CONTACT_MODELS:
        return None
    hint = near_miss(name, list(CONTACT_MODELS))
    return f"must be one of: {', '.join(CONTACT_MODELS)}" + (f" ({hint})" if hint else "")


def list_text() -> str:
    """One line per scenario: name and summary."""
    from scenarios import all_scenarios

    items = all_scenarios()
    width = max(len(s.name) for s in items)
    return "\n".join(f"{s.name:<{width}}  {s.summary}" for s in items)


def run(args: argparse.Namespace) -> int:
    """Run ``args.name`` (or list the scenarios); 0 on success, 2 on bad input, 1 when an output
    cannot be written during the run, 130 on a stop signal. Every run that started prints its
    summary, however it ends."""
    prog = getattr(args, "prog", None) or "talon run"
    try:
        if getattr(args, "list", False):
            print(list_text())
            return EXIT_OK
        duration = positive_seconds(args.duration, "--duration")
        period = positive_seconds(args.analysis_period, "--analysis-period")
        frame_period = positive_seconds(args.frame_period, "--frame-period")
        seed = seed_option(args.seed)
        _check_outputs(args.rrd, args.jsonl)
        from scenarios import ScenarioError, get_scenario, scenario_names

        name = getattr(args, "name", None)
        if name is None:
            raise UsageError(f"give a scenario NAME (available: {', '.join(scenario_names())}) or --list")
        scenario = get_scenario(name)  # unknown name: lists the available ones
        sim_factory = contact_model_factory(
            getattr(args, "contact_model", None), getattr(args, "hand", None), getattr(args, "object", None)
        )

        from ..runner import default_rrd_path, with_overrides

        scenario = with_overrides(scenario, duration=duration, seed=seed, analysis_period=period)
        problem = spawn_problem(args.rrd or str(default_rrd_path(scenario.name))) if args.spawn else None
        if problem:
            raise UsageError(problem)
    except (UsageError, ValueError) as exn:  # ScenarioError is a ValueError
        print(f"{prog}: error: {error_message(exn, FIELD_OPTIONS)}", file=sys.stderr)
        return EXIT_USAGE

    from ..cli import project_errors
    from ..errors import OutputError
    from ..runner import RunInterrupted, format_summary, run_scenario

    def report(summary) -> None:
        print(format_summary(summary), flush=True)

    try:
        run_scenario(
            scenario,
            rrd_path=None if args.rrd is None else Path(args.rrd),
            jsonl_path=None if args.jsonl is None else Path(args.jsonl),
            progress=not args.no_progress,
            spawn=args.spawn,
            report=report,
            frame_period=frame_period,
            sim_factory=sim_factory,
            grip_policy=getattr(args, "grip_policy", "fixed"),
            anchor=getattr(args, "anchor", "model"),
        )
    except RunInterrupted as exn:
        print(f"{prog}: interrupted; the recording so far is in {exn.summary.rrd_path}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OutputError as exn:
        print(f"{prog}: error: {exn}; what could be written is closed", file=sys.stderr)
        return EXIT_FAILURE
    except (ScenarioError, *project_errors()) as exn:
        print(f"{prog}: error: {error_message(exn, FIELD_OPTIONS)}", file=sys.stderr)
        return EXIT_USAGE
    return EXIT_OK


def script_main(name: str, argv: list[str] | None = None) -> int:
    """Entry point of ``python scenarios/NAME.py``: the options of ``talon run`` for one scenario."""
    from ..interrupts import install_startup_guard, restore

    parser = argparse.ArgumentParser(
        prog=f"scenarios/{name.replace('-', '_')}.py",
        description=f"Run the '{name}' scenario: {WHAT}.",
        epilog=f"example:\n  python scenarios/{name.replace('-', '_')}.py --duration 0.5",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    previous = install_startup_guard(parser.prog)
    try:
        configure(parser, with_name=False)
        args = parser.parse_args(argv)
        args.name, args.list, args.prog = name, False, parser.prog
        return run(args)
    finally:
        restore(previous)
