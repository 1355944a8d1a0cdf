"""Placing an object in a scene: :func:`insert_object` replaces the geoms of the named free body
of an ``MjSpec`` (or adds a free body) with the object's, its centre of mass at a given pose; MuJoCo
computes mass and inertia from the geometry and the object's mass or density.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

from ..errors import ConfigError, ModelError
from .description import ObjectDescription

__all__ = ["TORSIONAL_FRICTION", "ROLLING_FRICTION", "insert_object"]

TORSIONAL_FRICTION = 0.005
"""MuJoCo's torsional friction of an inserted geom when the replaced one had none [m]."""
ROLLING_FRICTION = 0.0001
"""MuJoCo's rolling friction of an inserted geom when the replaced one had none [m]."""

_SHAPE = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "mesh": mujoco.mjtGeom.mjGEOM_MESH,
}
# Geom attributes kept from the replaced geom (the scene's contact parameters for the object).
_CONTACT_FIELDS = ("contype", "conaffinity", "condim", "solref", "solimp", "priority", "margin", "gap", "rgba")


def _pose(pose: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    arr = np.asarray(pose, dtype=float)
    if arr.shape != (7,) or not np.all(np.isfinite(arr)) or not np.linalg.norm(arr[3:]) > 0:
        raise ConfigError("object pose", list(pose), "must be [x, y, z, qw, qx, qy, qz] (m, a non-zero quaternion)")
    return arr[:3], arr[3:] / np.linalg.norm(arr[3:])


def _mesh_name(spec: mujoco.MjSpec, body: str) -> str:
    taken = {m.name for m in spec.meshes}
    name, k = f"{body}_mesh", 1
    while name in taken:
        name, k = f"{body}_mesh{k}", k + 1
    return name


def _add_geom(
    spec: mujoco.MjSpec, target: mujoco.MjsBody, obj: ObjectDescription, like: dict[str, Any], friction: list[float]
) -> None:
    """The object's geom on ``target`` (attributes ``like``, ``friction`` = [sliding, torsional,
    rolling]), its centre of mass at the body origin."""
    geom = target.add_geom(name=target.name, type=_SHAPE[obj.shape])
    for field, value in like.items():
        setattr(geom, field, value)
    geom.friction = friction
    if obj.mass is not None:
        geom.mass = obj.mass
    else:
        geom.density = obj.density
    if obj.shape != "mesh":
        geom.size = list(obj.size) + [0.0] * (3 - len(obj.size))
        return
    mesh = spec.add_mesh(name=_mesh_name(spec, target.name))
    if obj.mesh is not None:
        mesh.file = str(obj.mesh.resolve())
    else:
        mesh.uservert = np.asarray(obj.vertices, dtype=float).ravel().tolist()
    mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_CONVEX
    geom.meshname = mesh.name
    # MuJoCo moves a mesh to its centre of mass; shift the geom so that the centre of mass (not
    # the file's origin) is at the body origin, where the pose puts it.
    probe = mujoco.MjSpec()
    copy = probe.add_mesh(name="m")
    copy.file, copy.uservert, copy.inertia = mesh.file, mesh.uservert, mesh.inertia
    b = probe.worldbody.add_body(name="b")
    b.add_freejoint()
    b.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="m", density=1000.0)
    try:
        m = probe.compile()
    except ValueError as exc:
        raise ModelError(f"object '{obj.name}' mesh", str(exc).splitlines()[0], "a mesh MuJoCo can compile") from exc
    geom.pos = -m.body_ipos[1]


def insert_object(
    spec: mujoco.MjSpec,
    obj: ObjectDescription,
    *,
    body: str,
    pose: Sequence[float],
    frame: str | None = None,
    like_geom: str | None = None,
) -> mujoco.MjSpec:
    """Put ``obj`` into ``spec`` (modified in place and returned) with its centre of mass at ``pose``.

    If ``body`` exists (it must have a free joint) its geoms are replaced by the object's, keeping
    the contact parameters of its first colliding geom (contype, conaffinity, condim, solref,
    solimp, margin, gap, rgba; friction's torsional and rolling parts); its inertia then comes
    from the new geom. Otherwise a free body ``body`` (free joint ``body``) is added to the
    world, with the contact parameters of ``like_geom`` (say, a contact pad) or MuJoCo's
    defaults. The geom is named ``body``; its priority is above every other geom's, so that its
    contacts take the object's friction (MuJoCo would otherwise take the larger of the two
    geoms' friction). Every keyframe's free-joint coordinates of ``body`` are set to the new pose
    (their other coordinates are kept).

    Insert the object before generating the lumped model (:func:`talon.lumped.lumped_spec`):
    that sets the near-rigid contact parameters on the object's geoms.

    Args:
        spec: The scene.
        obj: The object.
        body: The object body's name.
        pose: ``[x, y, z, qw, qx, qy, qz]`` of the object's centre of mass [m] in ``frame``.
        frame: A body of ``spec`` whose frame (at the model's reference configuration) ``pose``
            is in (the hand's palm), or ``None`` for the world frame.
        like_geom: A geom whose contact parameters a new body's geom takes (ignored when
            ``body`` exists).

    Raises:
        ConfigError: a bad pose.
        ModelError: ``body`` exists without a free joint, ``frame`` is missing, the scene does
            not compile with the object.
    """
    pos, quat = _pose(pose)
    if frame is not None:
        if spec.body(frame) is None:
            raise ModelError("object frame", frame, f"one of: {', '.join(b.name for b in spec.bodies)}")
        m = spec.compile()
        d = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d)
        fid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, frame)
        rot = d.xmat[fid].reshape(3, 3)
        pos = d.xpos[fid] + rot @ pos
        out = np.zeros(4)
        mujoco.mju_mulQuat(out, d.xquat[fid], quat)
        quat = out
    target = spec.body(body)
    like: dict[str, Any] = {}
    friction = [obj.friction, TORSIONAL_FRICTION, ROLLING_FRICTION]
    top = max((g.priority for g in spec.geoms), default=0)
    added = target is None
    if added:
        if like_geom is not None:
            source = spec.geom(like_geom)
            if source is None:
                raise ModelError("like_geom", like_geom, "a geom of the model")
            like = {f: np.array(getattr(source, f)).tolist() for f in _CONTACT_FIELDS if f != "rgba"}
            friction[1:] = [float(source.friction[1]), float(source.friction[2])]
        target = spec.worldbody.add_body(name=body)
        target.add_freejoint(name=body)
    else:
        if not any(j.type == mujoco.mjtJoint.mjJNT_FREE for j in target.joints):
            raise ModelError(f"object body '{body}'", "no free joint", "the object body must have a free joint")
        if target.parent is not None and target.parent.name != "world":
            raise ModelError(f"object body '{body}'", f"child of '{target.parent.name}'", "a child of the world")
        geoms = list(target.geoms)
        colliding = [g for g in geoms if g.contype or g.conaffinity] or geoms
        if colliding:
            first = colliding[0]
            like = {f: np.array(getattr(first, f)).tolist() for f in _CONTACT_FIELDS}  # copies: the geom goes
            friction[1:] = [float(first.friction[1]), float(first.friction[2])]
        for g in geoms:
            spec.delete(g)
        target.explicitinertial = False
    like["priority"] = top + 1
    _add_geom(spec, target, obj, like, friction)
    target.pos, target.quat = pos.tolist(), quat.tolist()
    _place_in_keyframes(spec, body, pos, quat, added)
    return spec


def _place_in_keyframes(spec: mujoco.MjSpec, body: str, pos: np.ndarray, quat: np.ndarray, added: bool) -> None:
    """Set ``body``'s free-joint coordinates in every keyframe to the pose (inserting them, and
    zero velocities, when the body was ``added``)."""
    keys = [k for k in spec.keys if len(k.qpos) or len(k.qvel)]
    if not keys:
        return
    saved = [(np.array(k.qpos), np.array(k.qvel)) for k in keys]
    for k in keys:
        k.qpos, k.qvel = [], []
    try:
        m = spec.compile()
    except ValueError as exc:
        raise ModelError("model with the object", str(exc).splitlines()[0], "a scene that compiles") from exc
    joint = m.body_jntadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)]
    qa, da = int(m.jnt_qposadr[joint]), int(m.jnt_dofadr[joint])
    for k, (qpos, qvel) in zip(keys, saved, strict=True):
        if len(qpos):
            if added:
                qpos = np.concatenate([qpos[:qa], np.zeros(7), qpos[qa:]])
            if len(qpos) != m.nq:
                raise ModelError(f"keyframe '{k.name}'", f"{len(qpos)} coordinates", f"{m.nq} (the model's nq)")
            qpos[qa : qa + 7] = np.concatenate([pos, quat])
            k.qpos = qpos.tolist()
        if len(qvel):
            if added:
                qvel = np.concatenate([qvel[:da], np.zeros(6), qvel[da:]])
            if len(qvel) != m.nv:
                raise ModelError(f"keyframe '{k.name}'", f"{len(qvel)} velocities", f"{m.nv} (the model's nv)")
            qvel[da : da + 6] = 0.0
            k.qvel = qvel.tolist()
