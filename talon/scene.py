"""The scene builder: a hand description, an object and a contact model -> one ``MjModel``.

:func:`build_scene` loads the hand's MJCF, and

* with no object given and a hand-written scene for the contact model (the talon's
  ``talon_scene.xml`` / ``talon_lumped_scene.xml``), compiles that file as it is;
* otherwise edits the soft scene with ``mujoco.MjSpec``: the object (``--object``, or the hand's
  ``object.default_object`` when the model has none) replaces the model's object body, placed
  at the hand's ``object.pose`` in the palm frame (:func:`talon.objects.insert_object`; the
  model's keyframes, made for its own object, are dropped: the grasp is then acquired by the
  closing procedure, :mod:`talon.acquire`); for the ``lumped`` contact model without a
  hand-written scene, the pads are put on slide springs (:func:`talon.lumped.lumped_spec`).

Every problem is one :class:`~talon.errors.ModelError` or :class:`~talon.errors.ConfigError`
line naming the description's field and what the model has.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import mujoco

from .errors import ConfigError, ModelError
from .hand import Contacts, HandDescription, load_hand
from .model import CONTACT_MODELS, DEFAULT_CONTACT_MODEL, contact_geoms, load_model

__all__ = [
    "Scene",
    "open_scene",
    "build_scene",
    "hand_spec",
    "soft_model",
    "load_spec",
    "compile_spec",
    "DEFAULT_OBJECT_BODY",
]

DEFAULT_OBJECT_BODY = "object"
"""The name of an inserted object's body when the hand's model has none of its own."""


@dataclass(frozen=True)
class Scene:
    """A compiled scene and what was made of the description.

    Attributes:
        model: The compiled model.
        path: The MJCF file it was made from.
        hand: The description, with ``contacts.bodies`` resolved into the geoms' names (so that
            it names the same geoms in the generated lumped model, where they sit on pad bodies).
        object_body: The object body's name in ``model``.
        object: The inserted object's description, or ``None`` (the model's own object).
        generated: Whether the model was edited through ``MjSpec`` (not a file as written).
        contact_model: The contact model's name, or ``None`` (a file given as it is).
    """

    model: mujoco.MjModel
    path: Path
    hand: HandDescription
    object_body: str | None
    object: Any = None
    generated: bool = False
    contact_model: str | None = None


def load_spec(path: Path, field: str = "model") -> mujoco.MjSpec:
    """``MjSpec.from_file``, with MuJoCo's complaint as one line.

    Raises:
        ModelError: the file cannot be parsed.
    """
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exn:  # mujoco raises ValueError for XML errors
        raise ModelError(field, str(path), f"must be a valid MJCF file ({_first_line(exn)})") from exn


def hand_spec(hand: HandDescription) -> mujoco.MjSpec:
    """The hand's soft scene as an ``MjSpec``: its model, or its model attached to its scene
    (:func:`talon.attach.load_attached`).

    Raises:
        ModelError: a file does not parse, or the attached scene does not compile.
    """
    if hand.scene is None:
        return load_spec(hand.model, _where(hand, "model"))
    from .attach import load_attached

    return load_attached(hand.scene.file, hand.model, frame=hand.scene.frame, prefix=hand.scene.prefix)


def soft_model(hand: HandDescription | str | Path | None = None) -> mujoco.MjModel:
    """The hand's soft scene compiled as its files say (no object inserted, nothing generated).

    Raises:
        ModelError: the scene does not compile.
    """
    hand = load_hand(hand)
    if hand.scene is None:
        return load_model(hand.model)
    return compile_spec(hand_spec(hand), _where(hand, "model"), hand.model)


def compile_spec(spec: mujoco.MjSpec, field: str, path: Path) -> mujoco.MjModel:
    """``spec.compile()``, with MuJoCo's complaint as one line naming ``field`` and ``path``.

    Raises:
        ModelError: the scene does not compile.
    """
    try:
        return spec.compile()
    except Exception as exn:
        raise ModelError(field, str(path), f"must compile ({_first_line(exn)})") from exn


def _first_line(exn: BaseException) -> str:
    text = str(exn).strip()
    return text.splitlines()[0] if text else type(exn).__name__


def open_scene(
    hand: HandDescription | str | Path | None = None,
    object: Any = None,
    contact_model: str | None = None,
    model_path: str | Path | None = None,
) -> Scene:
    """:func:`build_scene`, or with ``model_path`` that MJCF file compiled as it is (the hand's
    names are looked up in it; no object may be inserted, no contact model chosen).

    Raises:
        ConfigError: ``model_path`` with ``contact_model`` or ``object``; see :func:`build_scene`.
        ModelError: see :func:`build_scene` and :func:`talon.model.load_model`.
    """
    hand = load_hand(hand)
    if model_path is None:
        return build_scene(hand, object, DEFAULT_CONTACT_MODEL if contact_model is None else contact_model)
    if contact_model is not None:
        raise ConfigError("contact_model", contact_model, "must not be given together with model_path (pick one)")
    if object is not None:
        raise ConfigError("object", str(object), "must not be given together with model_path (pick one)")
    return Scene(load_model(model_path), Path(model_path), hand, hand.object.body)


def build_scene(
    hand: HandDescription | str | Path | None = None, object: Any = None, contact_model: str = "lumped"
) -> Scene:
    """The scene of ``hand`` (description, shipped name or ``.toml``; ``None``: the talon) holding
    ``object`` (an object description, a shipped object's name or a ``.toml`` file; ``None``:
    the model's own object, or the hand's ``default_object``) under ``contact_model``.

    Raises:
        ConfigError: an unknown contact model, hand or object.
        ModelError: the MJCF does not compile, or lacks a part the description names.
    """
    hand = load_hand(hand)
    if contact_model not in CONTACT_MODELS:
        raise ConfigError("contact_model", contact_model, f"must be one of: {', '.join(CONTACT_MODELS)}")
    if object is None and hand.object.body is None:
        if hand.object.default_object is None:
            raise ConfigError(
                "object",
                "none",
                f"the {hand.name} hand's model has no object: give --object (a shipped object or a .toml)",
            )
        object = hand.object.default_object
    written = hand.scene_path(contact_model)
    if object is None and written is not None:
        key = "model" if written == hand.model else "lumped_model"
        return Scene(_load_file(hand, written, key), written, hand, hand.object.body, contact_model=contact_model)

    spec = hand_spec(hand)
    soft = compile_spec(spec, _where(hand, "model"), hand.model)
    hand = _resolve_contacts(hand, soft, spec)
    body = hand.object.body
    description = None
    if object is not None:
        description, body = _insert(spec, hand, object)
    if contact_model == "lumped" and (written is None or description is not None):
        from .lumped import lumped_spec

        lumped_spec(spec, hand.contacts.geoms or (), object_body=body)
    model = compile_spec(spec, _where(hand, "model"), hand.model)
    return Scene(model, hand.model, hand, body, description, generated=True, contact_model=contact_model)


def _load_file(hand: HandDescription, path: Path, key: str) -> mujoco.MjModel:
    """:func:`talon.model.load_model` of the description's file ``key``, its error naming that key."""
    try:
        return load_model(path)
    except ModelError as exn:
        raise ModelError(_where(hand, key), str(path), exn.allowed) from exn


def _where(hand: HandDescription, key: str) -> str:
    """An error's field: the description file and its key (``my_hand.toml: model``)."""
    return f"{hand.source}: {key}" if hand.source is not None else key


def _resolve_contacts(hand: HandDescription, model: mujoco.MjModel, spec: mujoco.MjSpec) -> HandDescription:
    """``hand`` with its contacts as geom names (``contacts.bodies`` resolved in ``model``; an
    unnamed geom is named ``<body>#<k>`` in ``spec``, so the edited scene keeps naming it)."""
    ids, names = contact_geoms(model, hand)
    if hand.contacts.geoms is not None:
        return hand
    for g, name in zip(ids, names, strict=True):
        if not mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g):
            body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.geom_bodyid[g]))
            rank = int(name.rsplit("#", 1)[1])
            spec.body(body).geoms[rank].name = name
    return replace(hand, contacts=Contacts(geoms=names))


def _insert(spec: mujoco.MjSpec, hand: HandDescription, object: Any) -> tuple[Any, str]:
    """Put the object description ``object`` into ``spec`` at the hand's ``object.pose`` (palm
    frame); its description and body name. The model's own object body, if any, takes the new
    geometry (keeping its contact parameters: :func:`talon.objects.insert_object`); the
    model's keyframes, made for its own object, go (the closing procedure acquires the grasp)."""
    from .objects import ObjectDescription, insert_object, load_object

    description = object if isinstance(object, ObjectDescription) else load_object(object)
    if hand.object.pose is None:
        raise ConfigError(
            f"{hand.source or hand.name}: object.pose",
            "missing",
            "must say where an object from --object goes (7 numbers: palm-frame position [m], quaternion wxyz)",
        )
    name = hand.object.body or DEFAULT_OBJECT_BODY
    for key in list(spec.keys):
        spec.delete(key)
    insert_object(spec, description, body=name, pose=hand.object.pose, frame=hand.palm)
    return description, name
