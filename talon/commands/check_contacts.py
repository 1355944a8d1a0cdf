"""``talon check-contacts``: does a contact model obey the paper's stiffness model (δt = -G_K^R δw)?"""

from __future__ import annotations

import argparse
import sys

HELP = "check a contact model against the paper's force distribution dt = -G_K^R dw (twelve axis disturbances)"


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the command's options to ``parser``."""
    from talon.contact_check import DEFAULT_DURATIONS, DEFAULT_FORCE, DEFAULT_MOMENT, DEFAULT_SETTLE
    from talon.model import CONTACT_MODELS, DEFAULT_CONTACT_MODEL

    parser.add_argument(
        "--contact-model",
        choices=list(CONTACT_MODELS),
        default=DEFAULT_CONTACT_MODEL,
        help=f"contact model of the paper's scene (default {DEFAULT_CONTACT_MODEL})",
    )
    parser.add_argument(
        "--durations",
        type=float,
        nargs="+",
        default=list(DEFAULT_DURATIONS),
        metavar="SECONDS",
        help="times after the disturbance is applied at which the forces are compared "
        f"(default {' '.join(f'{d:g}' for d in DEFAULT_DURATIONS)})",
    )
    parser.add_argument(
        "--force",
        type=float,
        default=DEFAULT_FORCE,
        metavar="N",
        help=f"force disturbances [N] (default {DEFAULT_FORCE:g})",
    )
    parser.add_argument(
        "--moment",
        type=float,
        default=DEFAULT_MOMENT,
        metavar="NM",
        help=f"moment disturbances [N m] (default {DEFAULT_MOMENT:g})",
    )
    parser.add_argument(
        "--settle",
        type=float,
        default=DEFAULT_SETTLE,
        metavar="SECONDS",
        help=f"undisturbed settling before each reference snapshot [s] (default {DEFAULT_SETTLE:g})",
    )


def run(args: argparse.Namespace) -> int:
    """Run the check and print its table; a ``TalonError`` propagates to the CLI (one line, status 2)."""
    from talon.contact_check import check_contacts

    def progress(label: str) -> None:
        print(f"  {label} ...", file=sys.stderr, flush=True)

    result = check_contacts(
        args.contact_model,
        args.durations,
        force=args.force,
        moment=args.moment,
        settle=args.settle,
        progress=progress if sys.stderr.isatty() else None,
    )
    print(result.table())
    return 0
