"""Attaching a hand model to a scene with ``MjSpec``: a hand that a package ships without a world
(no options, no object, no actuators, e.g. dm_control's Kinova Jaco hand) runs inside a small
scene file that has them (``models/jaco_scene.xml``).

The scene names a frame (``<frame name="hand_mount"/>`` inside a fixed body); :func:`attach_hand`
attaches every top-level body of the hand to it, with the hand's meshes, materials, joints,
equalities, actuators and contact excludes, every name prefixed (MuJoCo's attach needs a
non-empty prefix for the result to be saved as XML). The scene's actuators and keyframes refer
to the hand's prefixed names; they are resolved when the combined spec compiles.
"""

from __future__ import annotations

from pathlib import Path

import mujoco

from .errors import ModelError

__all__ = ["DEFAULT_FRAME", "attach_hand", "load_attached"]

DEFAULT_FRAME = "hand_mount"
"""The scene's frame the hand is attached to, by default."""


def attach_hand(scene: mujoco.MjSpec, hand: mujoco.MjSpec, *, frame: str = DEFAULT_FRAME, prefix: str) -> mujoco.MjSpec:
    """Attach every top-level body of ``hand`` to the frame ``frame`` of ``scene`` (modified in
    place and returned), names prefixed by ``prefix``.

    Raises:
        ModelError: the scene has no such frame, the hand has no body, or the prefix is empty.
    """
    if not prefix:
        raise ModelError("attach prefix", prefix, "a non-empty prefix such as 'jaco/'")
    mount = scene.frame(frame)
    if mount is None:
        frames = [f.name for f in scene.frames if f.name]
        raise ModelError("attach frame", frame, f"a frame of the scene; it has: {frames}")
    bodies = list(hand.worldbody.bodies)
    if not bodies:
        raise ModelError("hand model", "no body under <worldbody>", "a hand with at least one body")
    for body in bodies:
        mount.attach_body(body, prefix, "")
    return scene


def load_attached(
    scene_path: str | Path, hand_path: str | Path, *, frame: str = DEFAULT_FRAME, prefix: str
) -> mujoco.MjSpec:
    """The scene file with the hand file attached (:func:`attach_hand`); the spec compiles.

    Raises:
        ModelError: a file is missing or does not parse, or the combined model does not compile.
    """
    specs = []
    for path in (scene_path, hand_path):
        if not Path(path).is_file():
            raise ModelError("model file", str(path), "an existing MJCF file")
        try:
            specs.append(mujoco.MjSpec.from_file(str(path)))
        except ValueError as exc:
            raise ModelError(
                "model file", str(path), f"an MJCF file MuJoCo can read ({str(exc).splitlines()[0]})"
            ) from exc
    scene, hand = specs
    attach_hand(scene, hand, frame=frame, prefix=prefix)
    try:
        scene.compile()
    except ValueError as exc:
        raise ModelError(
            "attached model", f"{scene_path} + {hand_path}", f"a scene that compiles ({str(exc).splitlines()[0]})"
        ) from exc
    return scene
