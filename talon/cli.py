"""The ``talon`` command line: one subcommand per module in :mod:`talon.commands`.

Each subcommand module defines ``HELP`` (one lowercase line, no full stop), ``EXAMPLES`` (command
lines shown at the end of its ``--help``), ``configure(parser)`` and ``run(args) -> int``, and
optionally ``FIELD_OPTIONS`` (see :func:`error_message`); it imports its heavy dependencies inside
``run`` so that ``talon --help`` stays instant.

Every error a user can make is one line on stderr naming what they typed, exit status 2:
argparse's own complaints (:func:`one_line_errors`, with ``did you mean`` for a near miss of a
command, an option or a choice) and the project's errors (``RobustnessError``, ``TalonError``,
with internal parameter names mapped back to the options, :func:`error_message`). Ctrl-C exits
with status 130 after the command has closed what it was writing (during start-up, while the
modules load, at once: see :mod:`talon.interrupts`).
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import itertools
import os
import re
import sys
import textwrap
from collections.abc import Mapping
from typing import Any

SUBCOMMANDS = {
    "analyze": "talon.commands.analyze",
    "snapshot": "talon.commands.snapshot",
    "run": "talon.commands.run",
    "check-contacts": "talon.commands.check_contacts",
    "compare-grip": "talon.commands.compare_grip",
    "validate": "talon.commands.validate",
    "schema": "talon.commands.schema",
    "hands": "talon.commands.hands",
}

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130

DISTRIBUTION = "talon-robustness"
"""The installed distribution whose version ``talon --version`` prints."""

HELP_WIDTH = 88
"""Width the descriptions and epilogs are wrapped to [characters]."""


def package_version() -> str:
    """The installed version of :data:`DISTRIBUTION` (``importlib.metadata``), or ``"unknown"``."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return "unknown (not installed)"


class _VersionAction(argparse.Action):
    """``--version``: print ``talon X.Y.Z`` and exit (the metadata is read only when asked)."""

    def __init__(self, option_strings: list[str], dest: str = argparse.SUPPRESS, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, namespace: Any, values: Any, option: Any = None) -> None:
        print(f"talon {package_version()}")
        parser.exit()


def near_miss(word: str, choices: list[str]) -> str:
    """``"did you mean 'x'?"`` for the choice :func:`difflib.get_close_matches` finds closest to
    ``word``, or ``""`` (the same rule as :func:`robustness.errors.did_you_mean`, without importing
    the engine for a usage error)."""
    close = difflib.get_close_matches(word, choices, n=1)
    return f"did you mean {close[0]!r}?" if close else ""


def parser_options(parser: argparse.ArgumentParser) -> list[str]:
    """The option strings (``-h``, ``--help``, ``--duration``) a parser's help lists (the first
    column of its option lines)."""
    options: set[str] = set()
    for line in parser.format_help().splitlines():
        if re.match(r"^ {2}-", line):
            column = re.split(r" {2,}", line.strip(), maxsplit=1)[0]
            options.update(re.findall(r"(?<![\w-])(--?[A-Za-z][\w-]*)", column))
    return sorted(options)


def _with_suggestion(message: str, parser: argparse.ArgumentParser) -> str:
    """argparse's message, with ``did you mean`` for an invalid choice or an unknown option that
    is a near miss, and the commands listed when none was given."""
    if message == "the following arguments are required: COMMAND":
        return f"give a COMMAND: {', '.join(SUBCOMMANDS)}"
    choice = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)$", message)
    if choice:
        hint = near_miss(choice[1], re.findall(r"'([^']*)'", choice[2]))
        return f"{message}; {hint}" if hint else message
    unknown = re.match(r"unrecognized arguments: (.*)$", message)
    if unknown:
        options = parser_options(parser)
        for token in unknown[1].split():
            hint = near_miss(token.split("=")[0], options) if token.startswith("-") else ""
            if hint:
                return f"{message}; {hint}"
    return message


def one_line_errors(parser: argparse.ArgumentParser) -> None:
    """Make the parser report a usage error as one line (no usage block), exit status 2, with
    ``did you mean`` for a near miss of a choice or an option."""

    def error(message: str) -> None:
        print(f"{parser.prog}: error: {_with_suggestion(message, parser)} (see --help)", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)

    parser.error = error  # type: ignore[method-assign]


def sentence(text: str) -> str:
    """A help line as a sentence: capitalised, with a full stop (the description of ``--help``)."""
    text = text.strip()
    return text[:1].upper() + text[1:] + ("" if text.endswith(".") else ".")


def help_epilog(epilog: str | None, examples: tuple[str, ...] | list[str], name: str) -> str:
    """The end of a subcommand's ``--help``: its notes (each line a paragraph, wrapped) and an
    ``examples:`` section."""
    paragraphs = epilog.split("\n") if epilog else []
    parts = [textwrap.fill(p, HELP_WIDTH, break_on_hyphens=False) for p in paragraphs if p.strip()]
    if examples:
        parts.append("examples:\n" + "\n".join(f"  {e}" for e in examples))
    else:
        parts.append(f"examples:\n  talon {name} --help")
    return "\n\n".join(parts)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="talon",
        description=textwrap.fill(
            "Contact and grasp robustness testbed: the Instrumented Talon in MuJoCo, the CR/PCR/PGR measures, "
            "and Rerun recordings.",
            HELP_WIDTH,
        ),
        epilog="examples:\n  talon run hold\n  talon analyze robustness/data/paper_talon_grasp.json\n"
        "  talon COMMAND --help",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(parser)
    parser.add_argument("--version", action=_VersionAction, help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module_name in SUBCOMMANDS.items():
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exn:
            if exn.name != module_name:
                raise
            continue  # subcommand not installed in this checkout
        p = sub.add_parser(
            name,
            help=module.HELP,
            description=textwrap.fill(sentence(module.HELP), HELP_WIDTH, break_on_hyphens=False),
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        one_line_errors(p)
        module.configure(p)
        p.epilog = help_epilog(p.epilog, getattr(module, "EXAMPLES", ()), name)
        p.set_defaults(command_run=module.run, command_parser=p, command_fields=getattr(module, "FIELD_OPTIONS", {}))
    return parser


def error_message(exn: BaseException, options: Mapping[str, str | tuple[str, str]]) -> str:
    """The one-line message of a project error, naming the option the user wrote.

    Args:
        exn: The error (a :class:`~robustness.errors.FieldError` names its ``field``).
        options: Internal parameter name (``model_path``, ``seconds``) -> the option it came from
            (``--model``, ``--settle``), or -> ``(option, what is allowed)`` when the library's
            wording of what is allowed does not fit the command line (``or None``).

    Returns:
        ``option: got value; allowed`` for a mapped field, else ``str(exn)``.
    """
    field = getattr(exn, "field", None)
    if not isinstance(field, str) or field not in options:
        return str(exn)
    from robustness.errors import short_repr  # loaded already: it defines the error

    option = options[field]
    option, allowed = option if isinstance(option, tuple) else (option, exn.allowed)  # type: ignore[attr-defined]
    return f"{option}: got {short_repr(exn.value)}; {allowed}"  # type: ignore[attr-defined]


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
    """The ``talon`` command: parse ``argv`` (default: the command line), run the subcommand.

    Returns:
        The exit status (0 done, 1 see the subcommand, 2 bad input, 130 interrupted). A usage
        error (argparse's) raises ``SystemExit(2)`` after its one line.
    """
    # First of all: a Ctrl-C (or SIGTERM, SIGHUP) while the modules load exits at once with status
    # 130 and one line, never a traceback. `talon run` keeps this until its files are open.
    from .interrupts import install_startup_guard, restore

    argv = sys.argv[1:] if argv is None else list(argv)
    previous = install_startup_guard("talon")
    try:
        parser = build_parser()
        _check_leading_options(parser, argv)
        args, extras = parser.parse_known_args(argv)
        if extras:  # reported by the subcommand's parser, which knows its own options
            args.command_parser.error(f"unrecognized arguments: {' '.join(extras)}")
        if args.command != "run":  # the other commands keep Python's KeyboardInterrupt, caught below
            restore(previous)
        return _main(args)
    finally:
        restore(previous)


def _check_leading_options(parser: argparse.ArgumentParser, argv: list[str]) -> None:
    """An unknown option before the command (``talon --verison``) is reported as unknown, not as
    a missing command."""
    known = parser_options(parser)
    for token in itertools.takewhile(lambda a: a.startswith("-") and a != "--", argv):
        option = token.split("=")[0]
        if not any(k == option or (option.startswith("--") and k.startswith(option)) for k in known):
            parser.error(f"unrecognized arguments: {token}")


def _main(args: argparse.Namespace) -> int:
    try:
        from robustness.runtime import single_threaded_blas

        single_threaded_blas()
        return int(args.command_run(args) or 0)
    except project_errors() as exn:
        print(f"talon {args.command}: error: {error_message(exn, args.command_fields)}", file=sys.stderr)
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
