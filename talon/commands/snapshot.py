"""``talon snapshot``: settle the paper's scene and write its grasp snapshot (JSON)."""

from __future__ import annotations

import argparse
import sys

HELP = "settle the talon holding the 1 kg block and write its grasp snapshot (JSON)"

EXAMPLES = (
    "talon snapshot -o grasp.json",
    "talon snapshot --settle 2 --rigid-joints --in-plane-only -o grasp.json",
    "talon snapshot --contact-model soft -o soft.json && talon analyze soft.json",
)
"""Shown at the end of ``talon snapshot --help``."""

FIELD_OPTIONS = {
    "model_path": "--model",
    "contact_model": "--contact-model",
    "hand": "--hand",
    "object": "--object",
    "seconds": "--settle",
    "grip": "--grip",
    "pad_stiffness": ("--pad-stiffness", "must be a finite number > 0 N/m"),
    "max_force": "--max-force",
    "sensor.force_noise": "--force-noise",
    "sensor.position_noise": "--position-noise",
    "sensor.moving_average": "--moving-average",
}
"""The bridge's parameter names -> this command's options, for the one-line errors
(:func:`talon.cli.error_message`)."""

DEFAULT_SETTLE = 1.0
"""Default settling time [s]."""


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the command's options to ``parser``."""
    parser.add_argument(
        "--settle",
        type=float,
        default=DEFAULT_SETTLE,
        metavar="SECONDS",
        help=f"simulated time to hold the grip before the snapshot [s] (default {DEFAULT_SETTLE})",
    )
    parser.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        default=None,
        help="write the snapshot to FILE (default: print it on stdout)",
    )
    parser.add_argument(
        "--model",
        metavar="PATH",
        default=None,
        help="the MJCF scene, its parts named as --hand says (default: the hand's scene of --contact-model)",
    )
    from .run import add_hand_options

    add_hand_options(parser)
    parser.add_argument(
        "--contact-model",
        metavar="NAME",
        default=None,
        help="contact model of the hand's scene: lumped (default, the paper's lumped springs) or soft "
        "(MuJoCo's soft contacts); not with --model",
    )
    parser.add_argument(
        "--grip",
        type=float,
        default=None,
        metavar="RAD",
        help="grip synergy set-point, the talon's thumb angle [rad] (default: the grasp's, from the keyframe "
        "or the closing procedure)",
    )
    parser.add_argument(
        "--rigid-joints",
        action="store_true",
        help="report rigid joints (R_q -> inf, as in the paper) instead of the servo stiffness",
    )
    parser.add_argument(
        "--pad-stiffness",
        type=float,
        default=None,
        metavar="N_PER_M",
        help="pad stiffness k_t = k_n [N/m] (default: the pads' springs, or MuJoCo's measured normal "
        "stiffness for pads without)",
    )
    parser.add_argument(
        "--max-force",
        type=float,
        default=None,
        metavar="N",
        help="force limit of every pad [N] (default 20)",
    )
    parser.add_argument(
        "--wrench",
        choices=("known", "estimated"),
        default="known",
        help="external wrench in the snapshot: known (gravity + disturbance, default) or "
        "estimated from the sensed forces (w = -G t)",
    )
    sensing = parser.add_argument_group("sensor model (default: ground truth)")
    sensing.add_argument(
        "--in-plane-only",
        action="store_true",
        help="sense forces in the finger plane only, as the paper's talon",
    )
    sensing.add_argument(
        "--force-noise", type=float, default=0.0, metavar="N", help="std of Gaussian noise on each force component [N]"
    )
    sensing.add_argument(
        "--position-noise",
        type=float,
        default=0.0,
        metavar="M",
        help="std of Gaussian noise along each pad tangent [m]",
    )
    sensing.add_argument(
        "--moving-average",
        type=int,
        default=1,
        metavar="STEPS",
        help="average the sensed contacts over this many steps",
    )
    sensing.add_argument("--seed", type=int, default=None, help="seed of the sensor noise")


def run(args: argparse.Namespace) -> int:
    """Settle, snapshot, write; a ``TalonError`` propagates to the CLI (one line, status 2)."""
    from talon.errors import ConfigError
    from talon.sensing import SensorModel
    from talon.sim import DEFAULT_MAX_FORCE, TalonSim

    from .run import contact_model_allowed

    allowed = contact_model_allowed(args.contact_model)
    if allowed is not None:
        raise ConfigError("--contact-model", args.contact_model, allowed)
    if args.model is not None and args.contact_model is not None:
        raise ConfigError("--contact-model", args.contact_model, "cannot be given with --model (pick one)")
    if args.model is not None and args.object is not None:
        raise ConfigError("--object", args.object, "cannot be given with --model (pick one)")
    if args.seed is not None and args.seed < 0:
        raise ConfigError("--seed", args.seed, "must be an integer >= 0")
    sensor = SensorModel(
        in_plane_only=args.in_plane_only,
        force_noise=args.force_noise,
        position_noise=args.position_noise,
        moving_average=args.moving_average,
        seed=args.seed,
    )
    from talon.hand import load_hand

    hand = load_hand(args.hand)
    sim = TalonSim(
        args.model,
        contact_model=args.contact_model,
        hand=hand,
        object=args.object,
        sensor=sensor,
        pad_stiffness=args.pad_stiffness,
        rigid_joints=args.rigid_joints,
        max_force=DEFAULT_MAX_FORCE if args.max_force is None else args.max_force,
        wrench_source=args.wrench,
    )
    if args.grip is not None:
        sim.set_grip(args.grip)
    sim.settle(args.settle)
    snap = sim.snapshot()
    if args.output is None:
        print(snap.to_json())
        return 0
    try:
        snap.to_json(args.output)
    except OSError as exn:
        raise ConfigError("--output", args.output, f"must be a writable file ({exn.strerror})") from exn
    q = sim.joint_angles()
    print(
        f"wrote {args.output}: {snap.n_contacts} contacts at t = {sim.time:.3f} s, "
        f"q = ({', '.join(f'{v:+.2f}' for v in q * 180 / 3.141592653589793)}) deg, "
        f"object drift {1000 * sim.block_drift():.3f} mm",
        file=sys.stderr,
    )
    return 0
