"""``talon validate``: do the measures predict the physics? Ramps on MuJoCo, on Dask.

The study is :mod:`talon.studies.validation`; it needs the ``study`` extra (Dask, matplotlib).
"""

from __future__ import annotations

import argparse

HELP = (
    "validation study: raise disturbances quasi-statically on MuJoCo until slip and loss; compare with CR, PCR, "
    "PGR, epsilon and the linear model"
)

EXAMPLES = (
    "talon validate --quick --out runs/validate-quick",
    "talon validate --contact-model soft --workers 2",
    "talon validate --from-table --out runs/validate",
)
"""Shown at the end of ``talon validate --help`` (the study needs ``pip install -e ".[study]"``)."""

DEFAULT_OUT = "runs/validate"
"""Default output directory."""


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the command's options to ``parser``."""
    parser.add_argument(
        "--quick",
        action="store_true",
        help="3 grasps x (2 random + 3 adversarial directions), the quasi-static check on their worst directions",
    )
    parser.add_argument(
        "--directions",
        type=int,
        default=None,
        metavar="N",
        help="random directions per grasp (default 64; 3 adversarial ones are added)",
    )
    parser.add_argument(
        "--contact-model",
        default=None,
        metavar="NAME",
        help="contact model of the scene: lumped (the default) or soft (MuJoCo's soft contacts)",
    )
    parser.add_argument(
        "--grip-policy",
        default=None,
        metavar="P",
        help="the grip controller during each ramp: fixed (the grasp's set-point held, default), optimal (track "
        "PCR's y*), optimal:pgr (track the y* of PGR's arg-max state)",
    )
    parser.add_argument(
        "--no-adversarial",
        action="store_true",
        help="random directions only: leave out the 3 adversarial ones (the linear model's worst and +/- the leading "
        "singular vector)",
    )
    parser.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the directions (default 0)")
    parser.add_argument("--scheduler", default=None, metavar="ADDR", help="run on an existing Dask scheduler")
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="K",
        help="worker processes of the local Dask cluster (default: one per core; 1 runs in this process)",
    )
    parser.add_argument(
        "--quasi-static",
        type=int,
        default=None,
        metavar="N",
        help="random directions re-run with the step and rest tolerances halved, beside every grasp's worst "
        "directions, to check the protocol is quasi-static (default 6, --quick 0)",
    )
    parser.add_argument("--out", default=DEFAULT_OUT, metavar="DIR", help=f"output directory (default {DEFAULT_OUT})")
    parser.add_argument(
        "--from-table",
        action="store_true",
        help="recompute summary.json, the figures and worst.rrd from the results.csv already in --out (no study)",
    )
    parser.add_argument("--no-recording", action="store_true", help="skip the Rerun recording of the worst ramp")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Run the study (or recompute its summary); a ``TalonError`` propagates to the CLI (one line,
    status 2), the first being a missing ``study`` extra (:mod:`talon.studies.extra`)."""
    from talon.studies.extra import require_study_libraries

    require_study_libraries()
    from talon.errors import ConfigError
    from talon.model import DEFAULT_CONTACT_MODEL
    from talon.studies import validation as study

    from ..cli import near_miss
    from .run import contact_model_allowed

    if args.from_table:
        from pathlib import Path

        if not (Path(args.out) / "results.csv").is_file():
            raise ConfigError("--out", args.out, "must hold a results.csv of an earlier run for --from-table")
        if args.grip_policy is not None:
            raise ConfigError(
                "--grip-policy", args.grip_policy, "cannot be given with --from-table (the table records its own)"
            )
        print(study.format_report(study.resummarise(args.out, record=not args.no_recording)))
        return 0

    model = DEFAULT_CONTACT_MODEL if args.contact_model is None else args.contact_model
    allowed = contact_model_allowed(model)
    if allowed is not None:
        raise ConfigError("--contact-model", model, allowed)
    from talon.grip import GRIP_POLICIES

    policy = "fixed" if args.grip_policy is None else args.grip_policy
    if policy not in GRIP_POLICIES:
        hint = near_miss(policy, list(GRIP_POLICIES))
        raise ConfigError(
            "--grip-policy", policy, f"must be one of: {', '.join(GRIP_POLICIES)}" + (f" ({hint})" if hint else "")
        )
    if args.directions is not None and args.directions < 1:
        raise ConfigError("--directions", args.directions, "must be an integer >= 1")
    if args.seed < 0:
        raise ConfigError("--seed", args.seed, "must be an integer >= 0")
    if args.workers is not None and args.workers < 1:
        raise ConfigError("--workers", args.workers, "must be an integer >= 1")
    if args.quasi_static is not None and args.quasi_static < 0:
        raise ConfigError("--quasi-static", args.quasi_static, "must be an integer >= 0")
    if args.scheduler is not None and args.workers is not None:
        raise ConfigError("--workers", args.workers, "cannot be given with --scheduler (the cluster has its own)")
    changes = {"seed": args.seed, "grip_policy": policy, "adversarial": not args.no_adversarial}
    if args.directions is not None:
        changes["n_directions"] = args.directions
    if args.quasi_static is not None:
        changes["quasi_static"] = args.quasi_static
    make = study.StudyConfig.quick if args.quick else study.StudyConfig
    config = make(**changes).on_contact_model(model)
    summary = study.run_study(
        config,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
        record=not args.no_recording,
    )
    print(study.format_report(summary))
    print(
        f"\nwrote {args.out}/results.csv, summary.json, predicted_vs_actual.png, rank_correlation.png"
        + ("" if args.no_recording else ", worst.rrd")
    )
    return 0
