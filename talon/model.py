"""Loading a hand's MJCF and finding the elements its description names (:mod:`talon.hand`).

A hand description's names are the model's interface: :func:`find_ids` looks them up (the
contact geoms, the motors' actuators and joints, the joints coupled to them, the palm, the
object body, the keyframe); a model that lacks one is rejected with one
:class:`~talon.errors.ModelError` line listing the names it does have. The talon's constants
here (:data:`PAD_NAMES`, :data:`CONTACT_MODELS`) are read from its description,
``talon/hands/talon.toml``.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from .errors import ConfigError, ModelError
from .hand import DEFAULT_HAND, HandDescription, load_hand

__all__ = [
    "MODELS_DIR",
    "DEFAULT_MODEL",
    "SOFT_MODEL",
    "CONTACT_MODELS",
    "DEFAULT_CONTACT_MODEL",
    "contact_model_path",
    "TALON",
    "PAD_NAMES",
    "BLOCK_BODY",
    "ACTUATOR",
    "PALM_BODY",
    "GRASP_KEYFRAME",
    "HandIds",
    "TalonIds",
    "load_model",
    "find_ids",
    "contact_geoms",
    "hand_joints",
    "joint_couplings",
]


def _models_dir() -> Path:
    """The installed package ``talon.models`` (the repository's ``models/`` folder, mapped by
    ``pyproject.toml``), or that folder beside the sources in a checkout used without installing."""
    try:
        path = Path(str(resources.files("talon.models")))
    except ModuleNotFoundError:  # not installed, or installed before the mapping existed
        path = None
    if path is not None and (path / "talon_scene.xml").is_file():
        return path
    return Path(__file__).resolve().parents[1] / "models"


MODELS_DIR = _models_dir()
"""The folder of the MJCF models (``models/`` in the repository; the package ``talon.models`` once installed)."""

TALON = load_hand(DEFAULT_HAND)
"""The default hand's description (``talon/hands/talon.toml``): every talon name below is its."""

CONTACT_MODELS = {"lumped": TALON.lumped_model.name, "soft": TALON.model.name}
"""The paper's scene under each contact model, by name (files in ``models/``, see its README):
``lumped``, the paper's lumped contact springs (pads on slide springs, near-rigid no-slip
contacts); ``soft``, MuJoCo's soft contacts on box pads."""

DEFAULT_CONTACT_MODEL = "lumped"
"""The contact model of the default scene."""

DEFAULT_MODEL = MODELS_DIR / CONTACT_MODELS[DEFAULT_CONTACT_MODEL]
"""The paper's scene: the talon holding the 1 kg block (default contact model)."""

SOFT_MODEL = MODELS_DIR / CONTACT_MODELS["soft"]
"""The paper's scene with MuJoCo's soft contacts."""


def contact_model_path(name: str) -> Path:
    """The scene file of contact model ``name`` (a key of :data:`CONTACT_MODELS`).

    Raises:
        ConfigError: an unknown name (lists the known ones).
    """
    if name not in CONTACT_MODELS:
        raise ConfigError("contact_model", name, f"must be one of: {', '.join(CONTACT_MODELS)}")
    return MODELS_DIR / CONTACT_MODELS[name]


PAD_NAMES: tuple[str, ...] = TALON.contacts.geoms or ()
"""The talon's pad geoms in the paper's contact order 1..6 (its description's ``contacts.geoms``)."""

BLOCK_BODY = TALON.object.body
"""The talon scene's object body (its description's ``object.body``)."""
ACTUATOR = TALON.motors[0].actuator
PALM_BODY = TALON.palm
GRASP_KEYFRAME = TALON.grasp.keyframe


@dataclass(frozen=True)
class HandIds:
    """MuJoCo ids of a hand description's elements in one model (all ``int`` or tuples of ``int``).

    ``joints`` are the hand's coordinates' joints: each motor's joint, then the joints that joint
    equality constraints tie to it (directly or through another), in equality order.
    """

    pads: tuple[int, ...]  # contact geom ids, in contact order
    pad_bodies: tuple[int, ...]  # body id of each pad
    joints: tuple[int, ...]  # joint ids (see above)
    dofs: tuple[int, ...]  # dof address of each joint
    qpos: tuple[int, ...]  # qpos address of each joint
    block_body: int  # the object body
    block_geoms: tuple[int, ...]  # every geom of the object body
    block_dof: int  # first dof of the object's free joint
    actuators: tuple[int, ...]  # one per motor, in motor order
    motor_joints: tuple[int, ...]  # the joint each motor drives
    palm_body: int
    keyframe: int  # -1 when the model has no such keyframe (or the description names none)
    pad_names: tuple[str, ...] = ()  # name of each pad geom (the contact's label)
    joint_names: tuple[str, ...] = ()  # label of each joint: the description's joint_labels, or the model's names

    @property
    def actuator(self) -> int:
        """The first motor's actuator id (the only one of a one-motor hand)."""
        return self.actuators[0]


TalonIds = HandIds
"""The former name of :class:`HandIds` (the talon is one hand among several)."""


def load_model(path: str | Path) -> mujoco.MjModel:
    """Compile an MJCF file.

    Raises:
        ModelError: the file does not exist or MuJoCo cannot compile it.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelError("model_path", str(path), "must be an existing MJCF (.xml) file")
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except Exception as exn:  # mujoco raises ValueError for XML and compile errors
        first = str(exn).strip().splitlines()[0] if str(exn).strip() else type(exn).__name__
        raise ModelError("model_path", str(path), f"must be a valid MJCF file ({first})") from exn


def _names(model: mujoco.MjModel, objtype: mujoco.mjtObj, count: int) -> list[str]:
    return [mujoco.mj_id2name(model, objtype, i) or f"#{i}" for i in range(count)]


_GEOM, _BODY, _JOINT, _ACTUATOR = (
    mujoco.mjtObj.mjOBJ_GEOM,
    mujoco.mjtObj.mjOBJ_BODY,
    mujoco.mjtObj.mjOBJ_JOINT,
    mujoco.mjtObj.mjOBJ_ACTUATOR,
)
_COUNTS = {_GEOM: "ngeom", _BODY: "nbody", _JOINT: "njnt", _ACTUATOR: "nu"}
_HINGE, _SLIDE = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)


def _id(model: mujoco.MjModel, objtype: mujoco.mjtObj, name: str, kind: str, hand: HandDescription, key: str) -> int:
    i = mujoco.mj_name2id(model, objtype, name)
    if i < 0:
        have = _names(model, objtype, getattr(model, _COUNTS[objtype]))
        raise ModelError(
            f"{kind} '{name}'",
            "missing",
            f"the {hand.name} hand's {key} names it; {kind}s in this model: {have}",
        )
    return i


def contact_geoms(model: mujoco.MjModel, hand: HandDescription) -> tuple[tuple[int, ...], tuple[str, ...]]:
    """The hand's contact geoms in contact order: ``contacts.geoms`` by name, or every colliding
    geom (``contype`` or ``conaffinity`` non-zero) of each of ``contacts.bodies``.

    Returns:
        ``(geom ids, names)``; an unnamed geom is called ``<body>#<k>`` (its rank in the body).

    Raises:
        ModelError: a name the model lacks, a body without a colliding geom, or the same geom
            described twice (two descriptions of the same pad).
    """
    geoms: list[int] = []
    names: list[str] = []
    if hand.contacts.geoms is not None:
        for i, name in enumerate(hand.contacts.geoms):
            geoms.append(_id(model, _GEOM, name, "geom", hand, f"contacts.geoms[{i}]"))
            names.append(name)
    else:
        for i, body_name in enumerate(hand.contacts.bodies or ()):
            body = _id(model, _BODY, body_name, "body", hand, f"contacts.bodies[{i}]")
            mine = [int(g) for g in np.flatnonzero(model.geom_bodyid == body)]
            hits = [g for g in mine if model.geom_contype[g] or model.geom_conaffinity[g]]
            if not hits:
                raise ModelError(
                    f"body '{body_name}'",
                    "no colliding geom",
                    f"contacts.bodies[{i}] must name a body with a geom that collides (contype or conaffinity)",
                )
            for g in hits:
                geoms.append(g)
                names.append(mujoco.mj_id2name(model, _GEOM, g) or f"{body_name}#{mine.index(g)}")
    for i, g in enumerate(geoms):
        if g in geoms[:i]:
            raise ModelError(
                f"contact '{names[i]}'",
                "described twice",
                f"each contact geom must appear once (it is also contact {geoms.index(g)})",
            )
    return tuple(geoms), tuple(names)


def joint_couplings(model: mujoco.MjModel, motor_joints: tuple[int, ...]) -> tuple[tuple[int, int, int], ...]:
    """The joint equalities ``q1 = poly(q2)`` that tie a joint to a motor's, directly or through
    another: ``(equality id, joint1, joint2)`` with ``joint2`` reached before ``joint1``, in the
    order they are reached (equality order within each round)."""
    reached = set(motor_joints)
    out = []
    grown = True
    while grown:
        grown = False
        for e in range(model.neq):
            if model.eq_type[e] != mujoco.mjtEq.mjEQ_JOINT:
                continue
            j1, j2 = int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
            if j2 in reached and j1 not in reached:
                out.append((e, j1, j2))
                reached.add(j1)
                grown = True
    return tuple(out)


def hand_joints(model: mujoco.MjModel, motor_joints: tuple[int, ...]) -> tuple[int, ...]:
    """The motor joints, then every joint a joint equality ties to one of them, directly or
    through another, in the order :func:`joint_couplings` reaches them."""
    return tuple(motor_joints) + tuple(j1 for _, j1, _ in joint_couplings(model, motor_joints))


def find_ids(
    model: mujoco.MjModel, hand: HandDescription | str | None = None, *, object_body: str | None = None
) -> HandIds:
    """Look up a hand description's elements (default: the talon's).

    Args:
        model: The compiled scene.
        hand: The description, a shipped name or a ``.toml`` file (``None``: the talon).
        object_body: The object body's name (default: the description's ``object.body``; the
            scene builder passes the body it inserted).

    Raises:
        ModelError: an element is missing or of the wrong kind (lists what the model has).
    """
    hand = load_hand(hand)
    pads, pad_names = contact_geoms(model, hand)
    actuators, motor_joints = [], []
    for i, motor in enumerate(hand.motors):
        a = _id(model, _ACTUATOR, motor.actuator, "actuator", hand, f"motors[{i}].actuator")
        joint = int(model.actuator_trnid[a, 0])
        if model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT or int(model.jnt_type[joint]) not in (_HINGE, _SLIDE):
            raise ModelError(
                f"actuator '{motor.actuator}'",
                "other transmission",
                "a motor must drive one hinge or slide joint (joint transmission)",
            )
        if not (model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE and model.actuator_biasprm[a, 1] < 0):
            raise ModelError(
                f"actuator '{motor.actuator}'",
                "not a position servo",
                "a motor must be a position actuator (kp > 0: <position kp=...>)",
            )
        actuators.append(a)
        motor_joints.append(joint)
    joints = hand_joints(model, tuple(motor_joints))
    for j in joints:
        if int(model.jnt_type[j]) not in (_HINGE, _SLIDE):
            name = mujoco.mj_id2name(model, _JOINT, j) or f"#{j}"
            raise ModelError(f"joint '{name}'", int(model.jnt_type[j]), "a coupled joint must be a hinge or a slide")
    body_name = object_body or hand.object.body
    if body_name is None:
        raise ModelError("object.body", "none", f"the {hand.name} hand's scene needs an object (give --object)")
    block = _id(model, _BODY, body_name, "body", hand, "object.body")
    block_joint = model.body_jntadr[block]
    if model.body_jntnum[block] != 1 or model.jnt_type[block_joint] != mujoco.mjtJoint.mjJNT_FREE:
        raise ModelError(f"body '{body_name}'", "no free joint", "the object must have one free joint")
    block_geoms = tuple(int(g) for g in np.flatnonzero(model.geom_bodyid == block))
    if not block_geoms:
        raise ModelError(f"body '{body_name}'", "no geoms", "the object needs a collision geom")
    palm = _id(model, _BODY, hand.palm, "body", hand, "palm")
    key = hand.grasp.keyframe
    keyframe = -1 if key is None else mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, key)
    return HandIds(
        pads=pads,
        pad_bodies=tuple(int(model.geom_bodyid[g]) for g in pads),
        joints=joints,
        dofs=tuple(int(model.jnt_dofadr[j]) for j in joints),
        qpos=tuple(int(model.jnt_qposadr[j]) for j in joints),
        block_body=block,
        block_geoms=block_geoms,
        block_dof=int(model.jnt_dofadr[block_joint]),
        actuators=tuple(actuators),
        motor_joints=tuple(motor_joints),
        palm_body=palm,
        keyframe=keyframe,
        pad_names=pad_names,
        joint_names=_joint_labels(model, hand, joints),
    )


def _joint_labels(model: mujoco.MjModel, hand: HandDescription, joints: tuple[int, ...]) -> tuple[str, ...]:
    """The description's ``joint_labels`` when it labels every joint, else the model's names."""
    if hand.joint_labels is not None and len(hand.joint_labels) == len(joints):
        return hand.joint_labels
    return tuple(mujoco.mj_id2name(model, _JOINT, j) or f"joint{j}" for j in joints)
