"""``talon check-contacts``: does a contact model obey the paper's stiffness model (δt = -G_K^R δw)?

The check itself is :func:`talon.studies.contact_check.check_contacts`; this module only parses the
options (imported lazily, so that ``talon --help`` stays instant: the defaults quoted in the help
are those of :mod:`talon.studies.contact_check`).
"""

from __future__ import annotations

import argparse
import sys

HELP = "check a contact model against the paper's force distribution dt = -G_K^R dw (twelve axis disturbances)"

EXAMPLES = (
    "talon check-contacts",
    "talon check-contacts --contact-model soft --durations 0.5 2 5",
)
"""Shown at the end of ``talon check-contacts --help``."""

FIELD_OPTIONS = {
    "contact_model": "--contact-model",
    "hand": "--hand",
    "object": "--object",
    "durations": "--durations",
    "force": "--force",
    "moment": "--moment",
    "settle": "--settle",
    "seconds": "--settle",
}
"""The check's parameter names -> this command's options (:func:`talon.cli.error_message`)."""


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the command's options to ``parser`` (values are checked by the check, as one-line errors)."""
    parser.add_argument(
        "--contact-model",
        metavar="NAME",
        default=None,
        help="contact model of the hand's scene: lumped (default) or soft",
    )
    from .run import add_hand_options

    add_hand_options(parser)
    parser.add_argument(
        "--durations",
        type=float,
        nargs="+",
        default=None,
        metavar="SECONDS",
        help="times after the disturbance is applied at which the forces are compared (default 0.5 5)",
    )
    parser.add_argument("--force", type=float, default=None, metavar="N", help="force disturbances [N] (default 2)")
    parser.add_argument(
        "--moment", type=float, default=None, metavar="NM", help="moment disturbances [N m] (default 0.02)"
    )
    parser.add_argument(
        "--settle",
        type=float,
        default=None,
        metavar="SECONDS",
        help="undisturbed settling before each reference snapshot [s] (default 1)",
    )


def given(value, default):
    """``value``, or ``default`` when the option was not given (``None``)."""
    return default if value is None else value


def run(args: argparse.Namespace) -> int:
    """Run the check and print its table; a ``TalonError`` propagates to the CLI (one line, status 2)."""
    from talon.errors import ConfigError
    from talon.model import DEFAULT_CONTACT_MODEL
    from talon.studies import contact_check as cc

    from .run import contact_model_allowed, contact_model_factory

    allowed = contact_model_allowed(args.contact_model)
    if allowed is not None:
        raise ConfigError("--contact-model", args.contact_model, allowed)
    model = given(args.contact_model, DEFAULT_CONTACT_MODEL)
    # another hand or object: a fresh simulation of it for each disturbance (None: the talon's)
    other = args.hand is not None or args.object is not None
    factory = contact_model_factory(model, args.hand, args.object) if other else None

    def progress(label: str) -> None:
        print(f"  {label} ...", file=sys.stderr, flush=True)

    result = cc.check_contacts(
        model,
        given(args.durations, cc.DEFAULT_DURATIONS),
        force=given(args.force, cc.DEFAULT_FORCE),
        moment=given(args.moment, cc.DEFAULT_MOMENT),
        settle=given(args.settle, cc.DEFAULT_SETTLE),
        progress=progress if sys.stderr.isatty() else None,
        sim_factory=factory,
    )
    print(result.table())
    return 0
