"""``talon hands [HAND ...]``: the shipped hands (or the named ones) with their contacts, joints and motors."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

HELP = "list the hands (shipped, or the named descriptions) with their contacts, joints and motors"

EXAMPLES = ("talon hands", "talon hands my_hand.toml", "talon hands --json")
"""Shown at the end of ``talon hands --help``."""

FIELD_OPTIONS = {"hand": "HAND"}
"""The loader's parameter names -> this command's arguments (:func:`talon.cli.error_message`)."""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "hands", nargs="*", metavar="HAND", help="a shipped hand's name or a description .toml (default: every shipped)"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object per hand instead of the text")
    parser.epilog = (
        "Each hand's soft scene is compiled and its description's names are looked up in it, so a description "
        "that names a part its model lacks is reported here (one line, exit status 2)."
    )


def describe(hand: Any) -> dict[str, Any]:
    """What ``talon hands`` shows of one description: its model's contacts, joints and motors.

    Raises:
        talon.errors.ModelError: the model does not compile or lacks a part the description names.
    """
    import mujoco

    from ..model import contact_geoms, hand_joints
    from ..scene import soft_model

    model = soft_model(hand)
    _, pads = contact_geoms(model, hand)
    motors, motor_joints = [], []
    for i, motor in enumerate(hand.motors):
        a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, motor.actuator)
        if a < 0:
            from ..errors import ModelError

            have = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, k) for k in range(model.nu)]
            raise ModelError(f"actuator '{motor.actuator}'", "missing", f"motors[{i}].actuator; actuators: {have}")
        joint = int(model.actuator_trnid[a, 0])
        motor_joints.append(joint)
        motors.append(
            {
                "actuator": motor.actuator,
                "joint": mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, joint),
                "kp": -float(model.actuator_biasprm[a, 1]),
                "gear": float(model.actuator_gear[a, 0]),
            }
        )
    joints = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in hand_joints(model, tuple(motor_joints))]
    return {
        "name": hand.name,
        "summary": hand.summary,
        "model": str(hand.model),
        "lumped_model": None if hand.lumped_model is None else str(hand.lumped_model),
        "contacts": list(pads),
        "joints": joints,
        "motors": motors,
        "synergy_close": list(hand.synergy.close),
        "object": hand.object.body or hand.object.default_object,
        "grasp": f"keyframe {hand.grasp.keyframe}" if hand.grasp.keyframe else "closing procedure",
    }


def text(d: dict[str, Any]) -> str:
    """The text block of one :func:`describe` dict."""
    motors = ", ".join(f"{m['actuator']} (joint {m['joint']}, kp {m['kp']:g}, gear {m['gear']:g})" for m in d["motors"])
    lumped = "generated from the soft scene" if d["lumped_model"] is None else d["lumped_model"]
    return "\n".join(
        [
            f"{d['name']}: {d['summary']}",
            f"  model     {d['model']}",
            f"  lumped    {lumped}",
            f"  contacts  {len(d['contacts'])}: {', '.join(d['contacts'])}",
            f"  joints    {len(d['joints'])}: {', '.join(d['joints'])}",
            f"  motors    {len(d['motors'])}: {motors}",
            f"  object    {d['object'] or 'from --object'}; grasp by {d['grasp']}",
        ]
    )


def run(args: argparse.Namespace) -> int:
    from ..hand import load_hand, shipped_hands

    names = args.hands or list(shipped_hands())
    described = [describe(load_hand(name)) for name in names]
    if args.json:
        for d in described:
            print(json.dumps(d))
    else:
        sys.stdout.write("\n\n".join(text(d) for d in described) + "\n")
    return 0
