"""The ``talon`` command line: one subcommand per module in :mod:`talon.commands`.

Each subcommand module defines ``HELP`` (one line), ``configure(parser)`` and ``run(args) -> int``
and imports its heavy dependencies inside ``run`` so that ``talon --help`` stays instant.
Errors of the project (``RobustnessError``, ``TalonError``) become one line on stderr and exit
status 2; Ctrl-C exits with status 130 after the command has closed what it was writing (during
start-up, while the modules load, at once: see :mod:`talon.interrupts`).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

SUBCOMMANDS = {
    "analyze": "talon.commands.analyze",
    "snapshot": "talon.commands.snapshot",
    "run": "talon.commands.run",
    "check-contacts": "talon.commands.check_contacts",
    "compare-grip": "talon.commands.compare_grip",
    "validate": "talon.commands.validate",
    "schema": "talon.commands.schema",
}

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


def one_line_errors(parser: argparse.ArgumentParser) -> None:
    """Make the parser report a usage error as one line (no usage block), exit status 2."""

    def error(message: str) -> None:
        print(f"{parser.prog}: error: {message} (see --help)", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)

    parser.error = error  # type: ignore[method-assign]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="talon",
        description="Contact and grasp robustness testbed: the Instrumented Talon in MuJoCo, "
        "the CR/PCR/PGR measures, and Rerun recordings.",
    )
    one_line_errors(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module_name in SUBCOMMANDS.items():
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exn:
            if exn.name != module_name:
                raise
            continue  # subcommand not installed in this checkout
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        one_line_errors(p)
        module.configure(p)
        p.set_defaults(_run=module.run)
    return parser


def project_errors() -> tuple[type[BaseException], ...]:
    """The project's root errors that exist in this checkout (reported as one line, exit 2)."""
    errors: list[type[BaseException]] = []
    from robustness.errors import RobustnessError

    errors.append(RobustnessError)
    try:
        from talon.errors import TalonError
    except ModuleNotFoundError:
        pass
    else:
        errors.append(TalonError)
    return tuple(errors)


def scenario_main(name: str, argv: list[str] | None = None) -> int:
    """Entry point of ``python scenarios/NAME.py``: ``talon run NAME`` with the same options.

    Args:
        name: The scenario's registered name (``scenarios.scenario_names()``).
        argv: The options (default: the script's command line).

    Returns:
        The exit status (0 done, 2 bad input, 130 interrupted; see ``talon run --help``).
    """
    from .commands.run import script_main

    return script_main(name, argv)


def main(argv: list[str] | None = None) -> int:
    # First of all: a Ctrl-C (or SIGTERM, SIGHUP) while the modules load exits at once with status
    # 130 and one line, never a traceback. `talon run` keeps this until its files are open.
    from .interrupts import install_startup_guard, restore

    previous = install_startup_guard("talon")
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if args.command != "run":  # the other commands keep Python's KeyboardInterrupt, caught below
            restore(previous)
        return _main(args)
    finally:
        restore(previous)


def _main(args: argparse.Namespace) -> int:
    try:
        from robustness.runtime import single_threaded_blas

        single_threaded_blas()
        return int(args._run(args) or 0)
    except project_errors() as exn:
        print(f"talon {args.command}: error: {exn}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"talon {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `talon analyze --json FILE | head`: the reader has gone
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
