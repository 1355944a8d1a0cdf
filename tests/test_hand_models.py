"""The shipped hands' models (models/*_scene.xml, dm_control's Jaco) against their descriptions
(talon/hands/*.toml): they compile, have the described elements and the right joint and motor
counts, and, stepped in plain MuJoCo from their grasp keyframe, hold the object at rest with
every described contact touching, under the soft and the generated lumped contact model."""

from __future__ import annotations

import tomllib
from pathlib import Path

import mujoco
import numpy as np
import pytest

import talon
from talon.attach import load_attached
from talon.lumped import lumped_spec
from talon.objects import resolve_path

HANDS_DIR = Path(talon.__file__).parent / "hands"
HOLD_TIME = 1.0
"""Stepping from the keyframe [s]."""
REST_SPEED = 1e-4
"""The object at rest: its speed [m/s] (the design's settled criterion)."""
REST_SPIN = 1e-3
"""The object at rest: its angular speed [rad/s] (the design's settled criterion)."""
MAX_DRIFT = 2e-3
"""The object held: its displacement from the keyframe [m]."""
MIN_FORCE = 1e-3
"""A contact touching: its summed normal force [N]."""

# name: (joints other than the object's free joint, their type, motors, least contact geoms)
EXPECTED = {
    "parallel-jaw": (2, mujoco.mjtJoint.mjJNT_SLIDE, 1, 4),
    "three-finger": (6, mujoco.mjtJoint.mjJNT_HINGE, 3, 3),
    "four-finger": (16, mujoco.mjtJoint.mjJNT_HINGE, 4, 10),
    "jaco": (3, mujoco.mjtJoint.mjJNT_HINGE, 3, 4),
}


def _description(name: str) -> dict:
    path = HANDS_DIR / f"{name}.toml"
    return tomllib.loads(path.read_text()), path


def _spec(name: str) -> mujoco.MjSpec:
    table, path = _description(name)
    model = resolve_path(table["model"], path.parent, str(path), "model")
    if "scene" in table:
        scene = table["scene"]
        file = resolve_path(scene["file"], path.parent, str(path), "scene.file")
        return load_attached(file, model, frame=scene["frame"], prefix=scene["prefix"])
    return mujoco.MjSpec.from_file(str(model))


def _contact_geoms(name: str, model: mujoco.MjModel) -> list[str]:
    contacts = _description(name)[0]["contacts"]
    if "geoms" in contacts:
        return list(contacts["geoms"])
    names = []
    for body in contacts["bodies"]:
        b = model.body(body).id
        names += [
            model.geom(g).name
            for g in range(model.ngeom)
            if model.geom_bodyid[g] == b and (model.geom_contype[g] or model.geom_conaffinity[g])
        ]
    return names


@pytest.fixture(params=sorted(EXPECTED))
def hand(request) -> str:
    if request.param == "jaco":
        pytest.importorskip("dm_control")
    return request.param


def test_the_model_has_the_described_elements(hand: str) -> None:
    table, _ = _description(hand)
    model = _spec(hand).compile()
    n_joints, kind, n_motors, n_contacts = EXPECTED[hand]
    joints = [j for j in range(model.njnt) if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE]
    assert len(joints) == n_joints and all(model.jnt_type[j] == kind for j in joints)
    motors = [m["actuator"] for m in table["motors"]]
    assert len(motors) == n_motors == model.nu
    assert len(table["synergy"]["close"]) == len(table["synergy"]["open"]) == n_motors
    geoms = _contact_geoms(hand, model)
    assert len(geoms) >= n_contacts and len(set(geoms)) == len(geoms)
    for g in geoms:
        assert model.geom(g).id >= 0
    assert model.body(table["palm"]).id >= 0
    obj = model.body(table["object"]["body"])
    assert model.jnt_type[model.body_jntadr[obj.id]] == mujoco.mjtJoint.mjJNT_FREE
    assert model.key(table["grasp"]["keyframe"]).id >= 0
    # Every joint is a motor's, or follows one through a joint equality (one coordinate per motor).
    driven = {int(model.actuator_trnid[a, 0]) for a in range(model.nu)}
    assert all(model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT for a in range(model.nu))
    assert all(model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE for a in range(model.nu))
    joint_eq = [e for e in range(model.neq) if model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT]
    followers = {int(model.eq_obj1id[e]): int(model.eq_obj2id[e]) for e in joint_eq}
    for j in joints:
        assert j in driven or followers.get(j) in driven, model.joint(j).name
    # The object's pose in the palm frame, as described, is where the model's own object starts.
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    palm = model.body(table["palm"]).id
    rot = data.xmat[palm].reshape(3, 3)
    pose = np.asarray(table["object"]["pose"], dtype=float)
    np.testing.assert_allclose(data.xpos[palm] + rot @ pose[:3], data.xpos[obj.id], atol=1e-9)


def _hold(model: mujoco.MjModel, hand: str) -> None:
    table, _ = _description(hand)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(table["grasp"]["keyframe"]).id)
    mujoco.mj_forward(model, data)
    obj = model.body(table["object"]["body"]).id
    start = data.xpos[obj].copy()
    while data.time < HOLD_TIME:
        mujoco.mj_step(model, data)
    dof = model.jnt_dofadr[model.body_jntadr[obj]]
    assert np.linalg.norm(data.qvel[dof : dof + 3]) < REST_SPEED
    assert np.linalg.norm(data.qvel[dof + 3 : dof + 6]) < REST_SPIN
    assert np.linalg.norm(data.xpos[obj] - start) < MAX_DRIFT
    force = dict.fromkeys(_contact_geoms(hand, model), 0.0)
    f6 = np.zeros(6)
    for i, c in enumerate(data.contact):
        names = model.geom(c.geom1).name, model.geom(c.geom2).name
        bodies = model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]
        if obj in bodies:
            mujoco.mj_contactForce(model, data, i, f6)
            for n in names:
                if n in force:
                    force[n] += f6[0]
    assert all(f > MIN_FORCE for f in force.values()), force


def test_the_keyframe_grasp_holds_the_object(hand: str) -> None:
    _hold(_spec(hand).compile(), hand)


def test_the_generated_lumped_model_holds_the_object(hand: str) -> None:
    spec = _spec(hand)
    model = lumped_spec(spec, _contact_geoms(hand, spec.compile())).compile()
    _hold(model, hand)


NEAR = 0.05
"""A collision margin that takes in every geom pair of a hand [m]."""
POSE_TOL = 1e-12
"""A geom's world position [m] and rotation [-] before and after the lumped construction."""


def test_the_lumped_construction_keeps_poses_and_collision_pairs(hand: str) -> None:
    """With a large margin MuJoCo reports every pair its filters let through: the generated pad
    bodies must collide with exactly what their geoms collided with before (excludes, parent filter)."""
    table, _ = _description(hand)
    soft = _spec(hand)
    geoms = _contact_geoms(hand, soft.compile())
    lumped = lumped_spec(_spec(hand), geoms)
    results = []
    for spec in (soft, lumped):
        for geom in spec.geoms:
            geom.margin = NEAR
        model = spec.compile()
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key(table["grasp"]["keyframe"]).id)
        mujoco.mj_forward(model, data)
        pairs = {tuple(sorted((model.geom(c.geom1).name, model.geom(c.geom2).name))) for c in data.contact}
        poses = np.array([np.concatenate([data.geom(g).xpos, data.geom(g).xmat]) for g in geoms])
        inertia = {
            model.body(b).name: np.concatenate([[model.body_mass[b]], model.body_inertia[b]])
            for b in range(model.nbody)
        }
        results.append((pairs, poses, inertia))
    assert results[0][0] == results[1][0]
    np.testing.assert_allclose(results[1][1], results[0][1], atol=POSE_TOL)
    # The hand's bodies keep their mass and inertia (a geom that carried mass leaves it behind).
    for body, before in results[0][2].items():
        np.testing.assert_allclose(results[1][2][body], before, rtol=1e-12, err_msg=body)


# ---------------------------------------------------------------------- through the scene builder
OBJECT_HOLD_TIME = 0.5
"""Stepping after the closing procedure settled [s]."""
OBJECT_MAX_DRIFT = 1e-3
"""The object held over OBJECT_HOLD_TIME: its displacement [m]."""

# hand: the two shipped objects it holds with every described contact touching (closing
# procedure, talon/acquire.py), under both contact models; see docs/hands-shipped.md.
HELD_OBJECTS = {
    "parallel-jaw": ("sphere", "cylinder"),
    "three-finger": ("sphere", "capsule"),
    "four-finger": ("cylinder", "bottle"),
}
# The Jaco under the lumped model only (docs/hands-shipped.md: under the soft one it drops the
# cube, and the ball creeps at 1.6e-4 m/s): the cube with every contact, the ball with the
# documented subset, its three tips (the knuckle never reaches a ball).
SUBSET_CASES = [
    ("jaco", "box-small", "lumped", None),
    ("jaco", "sphere", "lumped", ("jaco/finger_tip_1", "jaco/finger_tip_2", "jaco/finger_tip_3")),
]
CASES = [(h, o, m, None) for h, objs in HELD_OBJECTS.items() for o in objs for m in ("lumped", "soft")]


@pytest.mark.slow
@pytest.mark.parametrize(("hand", "object_name", "contact_model", "touching"), CASES + SUBSET_CASES)
def test_shipped_hands_acquire_and_immobilise_their_objects(hand, object_name, contact_model, touching):
    """The real scene builder and closing procedure: every described contact (or the documented
    subset) touches, the object stays held and at rest, and the snapshot immobilises it (H1: CR
    is a number, not None)."""
    from robustness import contact_robustness
    from talon.sim import TalonSim

    sim = TalonSim(hand=hand, object=object_name, contact_model=contact_model)
    sim.settle(OBJECT_HOLD_TIME)
    expected = list(sim.pad_names) if touching is None else list(touching)
    assert [c.pad for c in sim.pad_contacts()] == expected
    assert sim.block_drift() < OBJECT_MAX_DRIFT
    m = sim.model
    dof = int(m.jnt_dofadr[m.body_jntadr[sim.ids.block_body]])
    v = sim.data.qvel[dof : dof + 6]
    assert np.linalg.norm(v[:3]) < REST_SPEED and np.linalg.norm(v[3:]) < REST_SPIN
    cr = contact_robustness(sim.snapshot())
    assert cr.immobilised and cr.value is not None, cr.reason


def test_mesh_geoms_are_described_for_the_viewer():
    """The Jaco's links are meshes: the visual description carries each mesh's triangles, in the
    geom's frame (inside the bounding sphere MuJoCo computes for the geom), so the recording can draw
    them; primitive geoms carry none."""
    pytest.importorskip("dm_control")
    from talon.sim import TalonSim

    sim = TalonSim(hand="jaco")
    m = sim.model
    meshes = [g for g in sim.geometry() if g["type"] == "mesh"]
    assert meshes, "the Jaco has mesh geoms"
    for g in meshes:
        v, f = g["vertices"], g["faces"]
        assert v.ndim == 2 and v.shape[1] == 3 and f.ndim == 2 and f.shape[1] == 3 and len(f) > 0
        assert f.max() < len(v)
        assert np.linalg.norm(v, axis=1).max() <= m.geom_rbound[g["geom_id"]] * (1 + 1e-6)
    assert all("vertices" not in g for g in sim.geometry() if g["type"] != "mesh")
