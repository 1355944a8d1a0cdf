"""Loading the talon's MJCF and finding the elements the bridge needs by name.

The names are the model's interface (see ``models/README.md``): a model that lacks one of them
is rejected with :class:`~talon.errors.ModelError` listing the names it does have.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from .errors import ConfigError, ModelError

__all__ = [
    "MODELS_DIR",
    "DEFAULT_MODEL",
    "SOFT_MODEL",
    "CONTACT_MODELS",
    "DEFAULT_CONTACT_MODEL",
    "contact_model_path",
    "PAD_NAMES",
    "JOINT_NAMES",
    "BLOCK_BODY",
    "BLOCK_GEOM",
    "ACTUATOR",
    "PALM_BODY",
    "GRASP_KEYFRAME",
    "TalonIds",
    "load_model",
    "find_ids",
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

CONTACT_MODELS = {"lumped": "talon_lumped_scene.xml", "soft": "talon_scene.xml"}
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


PAD_NAMES = (
    "thumb_inner_pad",
    "thumb_outer_pad",
    "finger_a_inner_pad",
    "finger_a_outer_pad",
    "finger_b_inner_pad",
    "finger_b_outer_pad",
)
"""Pad geoms in the paper's contact order 1..6."""

JOINT_NAMES = ("thumb", "finger_a", "finger_b")
"""Hinges of the three claws; the thumb is the actuated one."""

BLOCK_BODY = "block"
BLOCK_GEOM = "block"
ACTUATOR = "grip"
PALM_BODY = "palm"
GRASP_KEYFRAME = "grasp"


@dataclass(frozen=True)
class TalonIds:
    """MuJoCo ids of the named elements (all ``int`` or tuples of ``int``)."""

    pads: tuple[int, ...]  # geom ids, PAD_NAMES order
    pad_bodies: tuple[int, ...]  # body id of each pad
    joints: tuple[int, ...]  # joint ids, JOINT_NAMES order
    dofs: tuple[int, ...]  # dof address of each joint
    qpos: tuple[int, ...]  # qpos address of each joint
    block_body: int
    block_geoms: tuple[int, ...]  # every geom of the block body
    block_dof: int  # first dof of the block's free joint
    actuator: int
    palm_body: int
    keyframe: int  # -1 when the model has no "grasp" keyframe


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


def _id(model: mujoco.MjModel, objtype: mujoco.mjtObj, name: str, kind: str, count: int) -> int:
    i = mujoco.mj_name2id(model, objtype, name)
    if i < 0:
        raise ModelError(
            f"{kind} '{name}'",
            "missing",
            f"the talon model needs it; {kind}s in this model: {_names(model, objtype, count)}",
        )
    return i


def find_ids(model: mujoco.MjModel) -> TalonIds:
    """Look up the talon's named elements.

    Raises:
        ModelError: an element is missing or of the wrong kind (lists what the model has).
    """
    G, B, J, A = (
        mujoco.mjtObj.mjOBJ_GEOM,
        mujoco.mjtObj.mjOBJ_BODY,
        mujoco.mjtObj.mjOBJ_JOINT,
        mujoco.mjtObj.mjOBJ_ACTUATOR,
    )
    pads = tuple(_id(model, G, name, "geom", model.ngeom) for name in PAD_NAMES)
    joints = tuple(_id(model, J, name, "joint", model.njnt) for name in JOINT_NAMES)
    for name, j in zip(JOINT_NAMES, joints, strict=True):
        if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            raise ModelError(f"joint '{name}'", int(model.jnt_type[j]), "must be a hinge")
    block = _id(model, B, BLOCK_BODY, "body", model.nbody)
    block_joint = model.body_jntadr[block]
    if model.body_jntnum[block] != 1 or model.jnt_type[block_joint] != mujoco.mjtJoint.mjJNT_FREE:
        raise ModelError(f"body '{BLOCK_BODY}'", "no free joint", "the block must have one free joint")
    block_geoms = tuple(int(g) for g in np.flatnonzero(model.geom_bodyid == block))
    if not block_geoms:
        raise ModelError(f"body '{BLOCK_BODY}'", "no geoms", "the block needs a collision geom")
    act = _id(model, A, ACTUATOR, "actuator", model.nu)
    if model.actuator_trntype[act] != mujoco.mjtTrn.mjTRN_JOINT or model.actuator_trnid[act, 0] != joints[0]:
        raise ModelError(f"actuator '{ACTUATOR}'", "other transmission", f"must drive joint '{JOINT_NAMES[0]}'")
    palm = _id(model, B, PALM_BODY, "body", model.nbody)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, GRASP_KEYFRAME)
    return TalonIds(
        pads=pads,
        pad_bodies=tuple(int(model.geom_bodyid[g]) for g in pads),
        joints=joints,
        dofs=tuple(int(model.jnt_dofadr[j]) for j in joints),
        qpos=tuple(int(model.jnt_qposadr[j]) for j in joints),
        block_body=block,
        block_geoms=block_geoms,
        block_dof=int(model.jnt_dofadr[block_joint]),
        actuator=act,
        palm_body=palm,
        keyframe=key,
    )
