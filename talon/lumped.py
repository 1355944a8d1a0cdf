"""The lumped-spring contact model for any hand, generated from its soft scene with ``MjSpec``.

The paper lumps the grasp's elasticity in springs at hard-finger point contacts with static
friction (``K_s`` per contact), in series with the servo stiffness ``R_q``; everything else is
rigid. ``models/talon_lumped.xml`` builds that by hand for the talon (see ``models/README.md``):
each pad on three damped slide springs, a near-rigid contact with the block, and MuJoCo's NoSlip
pass for static friction. :func:`lumped_spec` makes the same construction for any soft scene:

* each contact geom is moved onto a new child body of its body (the *pad body*, named as the
  geom, or ``<geom>_pad`` when a body has that name); the geom keeps its pose and every
  attribute. The pad body's frame is its parent's (so every attribute of the geom, a mesh's
  offset included, means what it meant before); its
  three slide joints ``<geom>_t1``, ``<geom>_n``, ``<geom>_t2`` run along the geom's own x, y, z
  axes, each a spring of stiffness ``k`` [N/m] with a damper ``c`` [N s/m] (``talon/bridge.py``
  reads ``K_s`` from them: with three equal springs ``K_s = k I`` whatever the axes); the pad's
  mass sits at the geom's centre;
* the pad body collides with what the geom collided with before: the excludes of its parent
  are copied to it, and it is excluded from its parent and every body MuJoCo's collision filter
  kept from the geom on its old body (same weld body, weld parent or child);
* the contact geoms and the object's geoms get the near-rigid ``solref`` / ``solimp`` of the
  talon's lumped scene (MuJoCo mixes the two geoms' parameters, so both sides are set, as the
  talon's scene does); the options get its ``noslip_tolerance`` and enough NoSlip iterations
  (:data:`NOSLIP_ITERATIONS`);
* every keyframe gains the new slides at rest (0): its other coordinates are kept.

The talon's numbers are the defaults (see ``models/README.md``, "The lumped contact model").
One difference by construction: the hand-written talon scene touches the pads with six small
spheres on the block (one contact point per pad); the generated one keeps the soft scene's
object geoms (the block's box edges on the pad faces: two points per pad).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from .errors import ModelError

__all__ = [
    "PAD_STIFFNESS",
    "PAD_DAMPING",
    "PAD_MASS",
    "PAD_ARMATURE",
    "CONTACT_SOLREF",
    "CONTACT_SOLIMP",
    "NOSLIP_ITERATIONS",
    "NOSLIP_TOLERANCE",
    "SLIDE_SUFFIXES",
    "lumped_spec",
    "object_body_name",
    "pad_body_name",
]

PAD_STIFFNESS = 2.0e4
"""Each pad slide's spring [N/m] (the talon's lumped model: ``K_s = k I``)."""
PAD_DAMPING = 40.0
"""Each pad slide's damper [N s/m] (``c / k`` = 2 ms, the talon's)."""
PAD_MASS = 0.02
"""The pad body's mass [kg] (the talon's 20 g)."""
PAD_ARMATURE = 0.03
"""Each pad slide's armature [kg]: inertia along the slide, no weight (the talon's 30 g; with the
pad's mass the spring's period is 2 pi sqrt(0.05 / 2e4) = 10 ms, ten 1 ms steps)."""
PAD_INERTIA = 2.0e-8
"""The pad body's principal moments of inertia [kg m^2] (the talon's; the pad cannot turn)."""
CONTACT_SOLREF = (0.002, 1.0)
"""The near-rigid contact's ``solref`` [s, 1] (the talon's lumped scene)."""
CONTACT_SOLIMP = (0.99, 0.99, 0.001, 0.5, 2.0)
"""The near-rigid contact's ``solimp`` (impedance 0.99; the talon's lumped scene)."""
NOSLIP_ITERATIONS = 100
"""MuJoCo's NoSlip iterations (static friction). The talon's hand-written scene has 20 for its six
contact points; the generated talon scene has twelve (the block's box edges on the box pads, two
points per pad), and at 20 to 80 iterations it never settles (the block turns at ~1e-2 rad/s
after 2 s); from 100 on it comes to rest (6e-9 m/s) in the same state at 100, 150 and 300."""
NOSLIP_TOLERANCE = 1e-12
"""MuJoCo's NoSlip tolerance (so that the pass runs all its iterations; the talon's)."""
SLIDE_SUFFIXES = ("_t1", "_n", "_t2")
"""Suffixes of a pad's three slide joints, along the geom's local x, y, z axes."""

_GEOM_FIELDS = (
    "type", "size", "pos", "quat", "fromto", "mass", "density", "typeinertia", "friction", "solref",
    "solimp", "solmix", "condim", "contype", "conaffinity", "priority", "margin", "gap", "rgba", "group",
    "material", "meshname", "hfieldname", "fitscale", "fluid_ellipsoid", "fluid_coefs", "userdata",
)  # fmt: skip
_ORIENTATION_FIELDS = ("type", "axisangle", "xyaxes", "zaxis", "euler")


def object_body_name(spec: mujoco.MjSpec) -> str:
    """The one body of ``spec`` with a free joint (the grasped object).

    Raises:
        ModelError: none or several bodies have a free joint.
    """
    free = [b.name for b in spec.bodies if any(j.type == mujoco.mjtJoint.mjJNT_FREE for j in b.joints)]
    if len(free) != 1:
        raise ModelError("object body", f"bodies with a free joint: {free}", "exactly one (or name object_body)")
    return free[0]


def pad_body_name(spec: mujoco.MjSpec, geom: str) -> str:
    """The name of the pad body generated for contact geom ``geom``: the geom's name, or (when a
    body already has it, as a phalanx whose geom is named like its body) ``<geom>_pad``,
    ``<geom>_pad1``, ... (the first free one)."""
    taken = {b.name for b in spec.bodies}
    if geom not in taken:
        return geom
    name, k = f"{geom}_pad", 1
    while name in taken:
        name, k = f"{geom}_pad{k}", k + 1
    return name


def _copy_geom(old: mujoco.MjsGeom, body: mujoco.MjsBody) -> mujoco.MjsGeom:
    """A copy of ``old`` (every attribute that defines it, not its name) on ``body``."""
    new = body.add_geom()
    for field in _GEOM_FIELDS:
        if hasattr(old, field):
            setattr(new, field, getattr(old, field))
    for field in _ORIENTATION_FIELDS:
        setattr(new.alt, field, getattr(old.alt, field))
    return new


def _check_names(spec: mujoco.MjSpec, contact_geoms: Sequence[str]) -> None:
    """Every contact geom exists, once, and no joint name the generator needs is taken."""
    if len(set(contact_geoms)) != len(contact_geoms):
        raise ModelError("contact geoms", list(contact_geoms), "each geom once")
    if not contact_geoms:
        raise ModelError("contact geoms", "[]", "at least one geom name")
    geoms = {g.name for g in spec.geoms if g.name}
    joints = {j.name for j in spec.joints}
    for name in contact_geoms:
        if name not in geoms:
            raise ModelError(f"contact geom '{name}'", "not in the model", f"one of: {', '.join(sorted(geoms))}")
        taken = [name + s for s in SLIDE_SUFFIXES if name + s in joints]
        if taken:
            raise ModelError(f"pad slides of '{name}'", f"joints {taken} exist", "names no joint has")


def lumped_spec(
    spec: mujoco.MjSpec,
    contact_geoms: Sequence[str],
    *,
    stiffness: float = PAD_STIFFNESS,
    damping: float = PAD_DAMPING,
    pad_mass: float = PAD_MASS,
    armature: float = PAD_ARMATURE,
    object_body: str | None = None,
    solref: Sequence[float] = CONTACT_SOLREF,
    solimp: Sequence[float] = CONTACT_SOLIMP,
    noslip_iterations: int = NOSLIP_ITERATIONS,
    noslip_tolerance: float = NOSLIP_TOLERANCE,
) -> mujoco.MjSpec:
    """The lumped-spring scene of a soft scene ``spec`` (modified in place and returned).

    Args:
        spec: The soft scene (hand, object, options); it must compile.
        contact_geoms: Names of the contact geoms (the pads), each once.
        stiffness: Each slide's spring ``k`` [N/m] (> 0): the snapshot's ``K_s = k I``.
        damping: Each slide's damper ``c`` [N s/m] (>= 0).
        pad_mass: The pad body's mass [kg] (> 0).
        armature: Each slide's armature [kg] (>= 0).
        object_body: The object's body (its geoms get the near-rigid contact too); default the
            one body with a free joint.
        solref, solimp: The near-rigid contact's parameters (set on the pads and the object).
        noslip_iterations, noslip_tolerance: MuJoCo's NoSlip pass (static friction).

    Raises:
        ModelError: a contact geom is missing or named twice, a generated name is taken, the
            object body is missing or ambiguous, or ``spec`` does not compile.
        ValueError: a non-positive stiffness or mass, a negative damping or armature.
    """
    if not (stiffness > 0 and pad_mass > 0 and damping >= 0 and armature >= 0):
        raise ValueError(
            f"lumped_spec: stiffness {stiffness}, pad_mass {pad_mass} must be > 0, "
            f"damping {damping}, armature {armature} >= 0"
        )
    contact_geoms = list(contact_geoms)
    _check_names(spec, contact_geoms)
    obj = object_body if object_body is not None else object_body_name(spec)
    if spec.body(obj) is None:
        raise ModelError("object body", obj, f"one of: {', '.join(b.name for b in spec.bodies)}")
    try:
        model = spec.compile()
    except ValueError as exc:
        raise ModelError("model", str(exc).splitlines()[0], "an MJCF scene that compiles") from exc
    old_qpos = _keyframe_coordinates(model)

    for name in contact_geoms:
        geom = spec.geom(name)
        parent = geom.parent
        gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
        pid = int(model.geom_bodyid[gid])
        _freeze_inertia(spec.body(model.body(pid).name), model, pid)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[gid])
        axes = rot.reshape(3, 3).T  # rows: the geom's x, y, z axes in the parent's frame
        pad = parent.add_body(name=pad_body_name(spec, name), pos=[0, 0, 0], quat=[1, 0, 0, 0])
        pad.explicitinertial = True
        pad.mass = pad_mass
        pad.ipos = model.geom_pos[gid].copy()
        pad.iquat = [1, 0, 0, 0]
        pad.inertia = [PAD_INERTIA] * 3
        for suffix, axis in zip(SLIDE_SUFFIXES, axes, strict=True):
            joint = pad.add_joint(name=name + suffix, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
            joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
            joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
            joint.stiffness, joint.damping = [stiffness, 0.0, 0.0], [damping, 0.0, 0.0]
            joint.armature = armature
            joint.springref, joint.ref = 0.0, 0.0
            joint.frictionloss = 0.0
            joint.pos = model.geom_pos[gid].copy()
        new = _copy_geom(geom, pad)
        spec.delete(geom)
        new.name = name
        new.solref, new.solimp = list(solref), list(solimp)
        _exclude_like_parent(spec, model, pad, pid)
    for g in spec.body(obj).geoms:
        g.solref, g.solimp = list(solref), list(solimp)
    spec.option.noslip_iterations = noslip_iterations
    spec.option.noslip_tolerance = noslip_tolerance
    _extend_keyframes(spec, {n + s for n in contact_geoms for s in SLIDE_SUFFIXES}, old_qpos)
    return spec


def _freeze_inertia(body: mujoco.MjsBody, model: mujoco.MjModel, bid: int) -> None:
    """Give ``body`` its compiled mass and inertia explicitly, so that moving a geom off it
    (a phalanx's own collision geom, say) does not change its dynamics."""
    if body.explicitinertial or bid == 0:
        return
    body.explicitinertial = True
    body.mass = float(model.body_mass[bid])
    body.ipos = model.body_ipos[bid].copy()
    body.iquat = model.body_iquat[bid].copy()
    body.inertia = model.body_inertia[bid].copy()
    body.fullinertia = [np.nan] * 6


def _parent_filtered(model: mujoco.MjModel, body: int) -> list[int]:
    """The bodies whose geoms MuJoCo's collision filter keeps from touching a geom of ``body``
    (same weld body, or, neither welded to the world, one's weld body the other's weld parent;
    ``filterBodyPair`` in MuJoCo's collision driver)."""
    weld = model.body_weldid
    parent = weld[model.body_parentid[weld]]  # each body's weld parent
    filterparent = not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FILTERPARENT
    w = weld[body]
    out = []
    for other in range(model.nbody):
        wo = weld[other]
        same = w == wo
        related = filterparent and w != 0 and wo != 0 and (w == parent[other] or wo == parent[body])
        if other != body and (same or related):
            out.append(other)
    return out


def _exclude_like_parent(spec: mujoco.MjSpec, model: mujoco.MjModel, pad: mujoco.MjsBody, parent: int) -> None:
    """Exclude the pad body from every body the geom could not touch on its old body: the
    parent's explicit excludes, and what the collision filter kept from it (the new pad body is
    its own weld body, so the filter no longer does)."""
    name = model.body(parent).name
    others = {e.bodyname2 for e in spec.excludes if e.bodyname1 == name}
    others |= {e.bodyname1 for e in spec.excludes if e.bodyname2 == name}
    others |= {model.body(b).name for b in _parent_filtered(model, parent)}
    others.add(name)
    for other in sorted(others - {pad.name}):
        spec.add_exclude(bodyname1=pad.name, bodyname2=other)


def _keyframe_coordinates(model: mujoco.MjModel) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Each keyframe's (qpos, qvel) slices, one per joint in the model's order."""
    sizes = {int(mujoco.mjtJoint.mjJNT_FREE): (7, 6), int(mujoco.mjtJoint.mjJNT_BALL): (4, 3)}
    keys = []
    for k in range(model.nkey):
        per_joint = []
        for j in range(model.njnt):
            qa, da = int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])
            nq, nd = sizes.get(int(model.jnt_type[j]), (1, 1))
            per_joint.append((model.key_qpos[k, qa : qa + nq].copy(), model.key_qvel[k, da : da + nd].copy()))
        keys.append(per_joint)
    return keys


def _extend_keyframes(spec: mujoco.MjSpec, new_joints: set[str], old_keys: list) -> None:
    """Rewrite every keyframe's qpos / qvel for the new joints (the slides at rest, 0). The old
    joints keep their relative order in the new model, so they are matched by position."""
    if not old_keys:
        return
    for k in spec.keys:
        k.qpos, k.qvel = [], []
    model = spec.compile()
    old_joints = [j for j in range(model.njnt) if model.joint(j).name not in new_joints]
    for k, per_joint in zip(spec.keys, old_keys, strict=True):
        qpos, qvel = model.qpos0.copy(), np.zeros(model.nv)
        for j, (p, v) in zip(old_joints, per_joint, strict=True):
            qa, da = int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])
            qpos[qa : qa + len(p)] = p
            qvel[da : da + len(v)] = v
        k.qpos, k.qvel = qpos.tolist(), qvel.tolist()
