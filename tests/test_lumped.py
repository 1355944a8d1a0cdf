"""The generated lumped-spring scene (talon/lumped.py) against the hand-written talon one and
against the springs' own law."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from talon.errors import ModelError
from talon.lumped import PAD_STIFFNESS, SLIDE_SUFFIXES, lumped_spec
from talon.model import DEFAULT_MODEL, PAD_NAMES, SOFT_MODEL
from talon.sim import TalonSim

SETTLE_TIME = 1.0
"""Settling from the grasp keyframe [s] (as tests/conftest.py's settled scenes)."""
BALANCE_TOL = 1e-6
"""Static balance: |sum of pad forces + weight| and |net moment| [N, N m] (at rest: rounding)."""
REST_SPEED = 1e-6
"""The object at rest: speed of its free joint's coordinates [m/s, rad/s]."""
JOINT_TOL = 5e-4
"""Joint angles, generated vs hand-written [rad]. Measured 1.0e-4: the generated pads touch the
block's box edges at two points each, the hand-written ones a 1.5 mm sphere per pad."""
POSITION_TOL = 1e-4
"""Each pad's contact point (its points' centre), generated vs hand-written [m]. Measured 2.9e-5."""
FORCE_TOL = 0.5
"""Each pad's force, generated vs hand-written [N] (forces 2.9-5.0 N). Measured 0.45 N: the six pads
hold the block hyperstatically, so how the load is shared among them depends on the contact
geometry (two points per pad here, one there), not only on the springs; the sum does not."""
ROUNDING_RTOL = 1e-12
"""A spring constant rotated into the contact frame (``k_n = n^T S n``) [-]: rounding only."""
XML_DIGITS_TOL = 1e-6
"""A coordinate written by MuJoCo's XML writer (six significant digits) [rad, m]."""
SPRING_RTOL = 1e-6
NEAR = 0.05
"""A collision margin that takes in every geom pair of the hand [m]."""
"""A pad spring measured by a finite difference against its stiffness [-]."""


@pytest.fixture(scope="module")
def generated_path(tmp_path_factory) -> Path:
    spec = mujoco.MjSpec.from_file(str(SOFT_MODEL))
    lumped_spec(spec, PAD_NAMES)
    path = tmp_path_factory.mktemp("lumped") / "talon_generated_lumped.xml"
    path.write_text(spec.to_xml())
    return path


@pytest.fixture(scope="module")
def settled_pair(generated_path: Path) -> tuple[TalonSim, TalonSim]:
    sims = TalonSim(generated_path), TalonSim(DEFAULT_MODEL)
    for sim in sims:
        sim.settle(SETTLE_TIME)
    return sims


def test_the_generated_scene_has_the_hand_written_layout(generated_path: Path) -> None:
    gen = mujoco.MjModel.from_xml_path(str(generated_path))
    hand = mujoco.MjModel.from_xml_path(str(DEFAULT_MODEL))
    assert [gen.joint(j).name for j in range(gen.njnt)] == [hand.joint(j).name for j in range(hand.njnt)]
    np.testing.assert_allclose(gen.key_qpos, hand.key_qpos, atol=XML_DIGITS_TOL)
    for pad in PAD_NAMES:
        body = gen.geom(pad).bodyid[0]
        assert gen.body(body).name == pad
        for suffix in SLIDE_SUFFIXES:
            j = gen.joint(pad + suffix)
            assert j.type[0] == mujoco.mjtJoint.mjJNT_SLIDE and j.bodyid[0] == body
            assert gen.jnt_stiffness[j.id] == hand.jnt_stiffness[hand.joint(pad + suffix).id] == PAD_STIFFNESS
            assert gen.dof_damping[j.dofadr[0]] == hand.dof_damping[hand.joint(pad + suffix).dofadr[0]]
            assert gen.dof_armature[j.dofadr[0]] == hand.dof_armature[hand.joint(pad + suffix).dofadr[0]]
        assert gen.body_mass[body] == hand.body_mass[hand.body(pad).id]


def test_the_geoms_keep_their_pose_and_collisions() -> None:
    soft = mujoco.MjSpec.from_file(str(SOFT_MODEL))
    gen = lumped_spec(mujoco.MjSpec.from_file(str(SOFT_MODEL)), PAD_NAMES)
    models = []
    for spec in (soft, gen):
        for geom in spec.geoms:
            geom.margin = NEAR  # every pair the collision filter lets through, not only touching ones
        models.append(spec.compile())
    soft, gen = models
    pairs = []
    for m in (soft, gen):
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        mujoco.mj_forward(m, d)
        pairs.append(sorted({tuple(sorted((m.geom(c.geom1).name, m.geom(c.geom2).name))) for c in d.contact}))
        if m is soft:
            poses = {p: (d.geom(p).xpos.copy(), d.geom(p).xmat.copy()) for p in PAD_NAMES}
        else:
            for p in PAD_NAMES:
                np.testing.assert_allclose(d.geom(p).xpos, poses[p][0], atol=1e-15)
                np.testing.assert_allclose(d.geom(p).xmat, poses[p][1], atol=1e-15)
    assert pairs[0] == pairs[1]
    assert {p for pair in pairs[0] for p in pair} == {*PAD_NAMES, "block"}


def test_the_snapshot_springs_are_the_hand_written_ones(settled_pair) -> None:
    gen, hand = settled_pair
    assert gen.pads_on_springs and hand.pads_on_springs
    s_gen, s_hand = gen.snapshot(), hand.snapshot()
    np.testing.assert_allclose(s_gen.stiffness, s_hand.stiffness, rtol=ROUNDING_RTOL)
    np.testing.assert_allclose(s_gen.stiffness, np.full((len(PAD_NAMES), 2), PAD_STIFFNESS), rtol=ROUNDING_RTOL)
    np.testing.assert_allclose(s_gen.joint_stiffness, s_hand.joint_stiffness)


def _contact_wrench(m: mujoco.MjModel, d: mujoco.MjData, body: int) -> tuple[np.ndarray, np.ndarray]:
    """Net force [N] and moment about the body's centre of mass [N m] of every contact point on ``body``."""
    force, moment, f6 = np.zeros(3), np.zeros(3), np.zeros(6)
    for i, c in enumerate(d.contact):
        sides = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
        if body not in sides:
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        f = c.frame.reshape(3, 3).T @ f6[:3]  # on geom2, world frame
        f = f if sides[1] == body else -f
        force += f
        moment += np.cross(c.pos - d.xipos[body], f)
    return force, moment


def test_the_settled_grasps_agree(settled_pair) -> None:
    gen, hand = settled_pair
    for sim in settled_pair:
        m, d = sim.model, sim.data
        dof = m.jnt_dofadr[m.body_jntadr[m.body("block").id]]
        assert np.abs(d.qvel[dof : dof + 6]).max() < REST_SPEED
        contacts = sim.pad_contacts()
        assert [c.pad for c in contacts] == list(PAD_NAMES)
        weight = m.body_subtreemass[m.body("block").id] * m.opt.gravity
        forces = np.array([c.force for c in contacts])
        np.testing.assert_allclose(forces.sum(axis=0), -weight, atol=BALANCE_TOL)
        force, moment = _contact_wrench(m, d, m.body("block").id)
        np.testing.assert_allclose(force, -weight, atol=BALANCE_TOL)
        np.testing.assert_allclose(moment, 0.0, atol=BALANCE_TOL)
    np.testing.assert_allclose(gen.joint_angles(), hand.joint_angles(), atol=JOINT_TOL)
    a, b = gen.pad_contacts(), hand.pad_contacts()
    np.testing.assert_allclose([c.position for c in a], [c.position for c in b], atol=POSITION_TOL)
    np.testing.assert_allclose([c.force for c in a], [c.force for c in b], atol=FORCE_TOL)


def test_a_pushed_pad_measures_its_spring() -> None:
    """A force F on a free pad along each slide: at rest the slide's displacement is F / k."""
    spec = mujoco.MjSpec.from_file(str(SOFT_MODEL))
    model = lumped_spec(spec, PAD_NAMES, stiffness=1.5e4).compile()
    model.opt.gravity[:] = 0
    data = mujoco.MjData(model)
    push = 0.8  # [N]
    for pad in ("thumb_outer_pad", "finger_b_inner_pad"):
        for suffix in SLIDE_SUFFIXES:
            mujoco.mj_resetDataKeyframe(model, data, 0)
            data.qpos[model.jnt_qposadr[model.joint("block").id] + 1] += 1.0  # the block far away
            data.ctrl[:] = data.qpos[model.joint("thumb").qposadr[0]]  # the claws hold still
            mujoco.mj_forward(model, data)
            joint = model.joint(pad + suffix)
            axis = data.xaxis[joint.id].copy()
            data.xfrc_applied[model.body(pad).id, :3] = push * axis
            for _ in range(2000):  # 2 s: the free pad's spring (period 10 ms) is damped at 0.6
                mujoco.mj_step(model, data)
            along = push * float(data.xaxis[joint.id] @ axis)  # the push along the slide now [N]
            assert along / data.qpos[joint.qposadr[0]] == pytest.approx(1.5e4, rel=SPRING_RTOL)


def test_bad_contact_geoms_are_refused() -> None:
    with pytest.raises(ModelError, match="no_such_pad"):
        lumped_spec(mujoco.MjSpec.from_file(str(SOFT_MODEL)), ["no_such_pad"])
    with pytest.raises(ModelError, match="once"):
        lumped_spec(mujoco.MjSpec.from_file(str(SOFT_MODEL)), ["thumb_inner_pad", "thumb_inner_pad"])
    with pytest.raises(ModelError, match="thumb_inner_pad_n"):
        spec = mujoco.MjSpec.from_file(str(SOFT_MODEL))
        spec.body("thumb").add_joint(name="thumb_inner_pad_n", type=mujoco.mjtJoint.mjJNT_SLIDE)
        lumped_spec(spec, ["thumb_inner_pad"])


def test_a_pad_body_takes_a_free_name() -> None:
    spec = mujoco.MjSpec.from_file(str(SOFT_MODEL))
    spec.geom("thumb_inner_pad").name = "thumb"  # a geom named as its body
    model = lumped_spec(spec, ["thumb"]).compile()
    assert model.body(model.geom("thumb").bodyid[0]).name == "thumb_pad"
    assert model.joint("thumb_n").bodyid[0] == model.body("thumb_pad").id
