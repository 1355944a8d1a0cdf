"""Any MJCF hand through its description: several motors, coupled joints, joint springs, and
the closing procedure, on a small two-finger hand written here (and the talon without its
keyframe, which must close to the keyframe's grasp)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from talon.errors import ModelError
from talon.sim import TalonSim

TWO_FINGER_XML = """<mujoco model="two-finger test hand">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10"
          noslip_iterations="20" noslip_tolerance="1e-12"/>
  <!-- NoSlip: static friction, so that the object held against gravity (-z) comes to rest -->
  <default>
    <joint armature="0.001" damping="0.05"/>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.6 1"/>
    <default class="pad">
      <geom type="box" size="0.002 0.015 0.01" contype="1" conaffinity="1" condim="3" friction="1"/>
    </default>
  </default>
  <worldbody>
    <body name="palm">
      <geom type="box" pos="0 -0.01 0" size="0.05 0.005 0.02"/>
      <body name="left_proximal" pos="-0.035 0 0">
        <joint name="left_proximal" type="hinge" axis="0 0 -1" range="-0.5 1.2"/>
        <geom type="capsule" fromto="0 0 0 0 0.04 0" size="0.004"/>
        <body name="left_middle" pos="0 0.04 0">
          <joint name="left_middle" type="hinge" axis="0 0 -1" stiffness="0.3"/>
          <geom type="capsule" fromto="0 0 0 0 0.01 0" size="0.003"/>
          <body name="left_distal" pos="0 0.01 0">
            <joint name="left_distal" type="hinge" axis="0 0 -1" stiffness="0.2"/>
            <geom type="capsule" fromto="0 0 0 0 0.03 0" size="0.003"/>
            <geom name="left_pad" class="pad" pos="0.004 0.015 0"/>
          </body>
        </body>
      </body>
      <body name="right_proximal" pos="0.035 0 0">
        <joint name="right_proximal" type="hinge" axis="0 0 1" range="-0.5 1.2"/>
        <geom type="capsule" fromto="0 0 0 0 0.04 0" size="0.004"/>
        <body name="right_distal" pos="0 0.04 0">
          <joint name="right_distal" type="hinge" axis="0 0 1" stiffness="0.3"/>
          <geom type="capsule" fromto="0 0 0 0 0.04 0" size="0.003"/>
          <geom name="right_pad" class="pad" pos="-0.004 0.025 0"/>
        </body>
      </body>
    </body>
    <body name="box" pos="0 0.065 0">
      <freejoint/>
      <geom type="box" size="0.02 0.02 0.02" mass="0.1" contype="1" conaffinity="1" condim="3" friction="1"/>
    </body>
  </worldbody>
  <equality>
    <joint joint1="left_middle" joint2="left_proximal" polycoef="0 0.8 0 0 0"
           solref="0.002 1" solimp="0.99 0.999 0.001"/>
    <joint joint1="left_distal" joint2="left_middle" polycoef="0 0.5 0 0 0"
           solref="0.002 1" solimp="0.99 0.999 0.001"/>
    <joint joint1="right_distal" joint2="right_proximal" polycoef="0 0.5 0 0 0"
           solref="0.002 1" solimp="0.99 0.999 0.001"/>
  </equality>
  <actuator>
    <position name="left" joint="left_proximal" kp="2" kv="0.05" ctrlrange="-0.5 1.2"/>
    <position name="right" joint="right_proximal" kp="2" kv="0.1" gear="2" ctrlrange="-1 2.4"/>
  </actuator>
</mujoco>
"""

TWO_FINGER_TOML = """schema = 1
name = "two-finger"
summary = "test hand: two fingers, two motors, coupled joints"
model = "two.xml"
palm = "palm"
[contacts]
geoms = ["left_pad", "right_pad"]
[[motors]]
actuator = "left"
[[motors]]
actuator = "right"
[synergy]
close = [1.0, 2.0]
[object]
body = "box"
[grasp]
close_speed = 0.5
squeeze = 0.05
max_close = 1.2
settle_time = 1.0
"""

FD_STEP = 1e-6  # [rad] central differences
JACOBIAN_ATOL = 1e-8  # [m/rad] J against finite differences of the pads' material points
STIFFNESS_RTOL = 1e-5  # [-] R_q against finite differences of the coordinates' torques
KEYFRAME_GRIP_TOL = 2e-3  # [rad] the talon's closing procedure against its keyframe's set-point
KEYFRAME_ANGLE_TOL = 0.05  # [deg] ... and its settled joint angles
REST_SPEED = 1e-4  # [m/s] the object at rest after the closing procedure


def _hand(tmp_path: Path, toml: str = TWO_FINGER_TOML) -> Path:
    (tmp_path / "two.xml").write_text(TWO_FINGER_XML, encoding="utf-8")
    path = tmp_path / "two.toml"
    path.write_text(toml, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    """The two-finger hand, soft contacts, its grasp acquired by the closing procedure."""
    return TalonSim(hand=_hand(tmp_path_factory.mktemp("two")), contact_model="soft")


def test_coupling_matrix_has_a_column_per_motor_and_follows_chains(two):
    """C (nv x 2): the left motor moves left_middle by 0.8 and left_distal by 0.8 * 0.5 (a chain of
    two equalities), the right motor right_distal by 0.5; nothing else moves."""
    m = two.model
    C = two.coupling_matrix()
    assert C.shape == (m.nv, 2)
    dof = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j): int(m.jnt_dofadr[j]) for j in range(m.njnt)}
    expected = np.zeros((m.nv, 2))
    expected[dof["left_proximal"], 0], expected[dof["left_middle"], 0], expected[dof["left_distal"], 0] = 1, 0.8, 0.4
    expected[dof["right_proximal"], 1], expected[dof["right_distal"], 1] = 1, 0.5
    np.testing.assert_allclose(C, expected, rtol=0, atol=1e-15)
    assert two.joint_names == ("left_proximal", "right_proximal", "left_middle", "left_distal", "right_distal")


def test_hand_jacobian_matches_finite_differences_per_motor(two):
    """Each column of J (3n x 2) is the velocity of the pads' material points when the joints
    move along that column of C."""
    m = two.model
    contacts = two.pad_contacts()
    assert len(contacts) == 2
    J = two.hand_jacobian(contacts)
    assert J.shape == (6, 2)
    C = two.coupling_matrix()
    d = mujoco.MjData(m)
    d.qpos[:] = two.data.qpos
    mujoco.mj_kinematics(m, d)
    bodies = [two.ids.pad_bodies[c.index] for c in contacts]
    local = [d.xmat[b].reshape(3, 3).T @ (c.position - d.xpos[b]) for b, c in zip(bodies, contacts, strict=True)]
    q0 = d.qpos.copy()

    def points(column: int, dq: float) -> np.ndarray:
        d.qpos[:] = q0
        for j in range(m.njnt):  # hinge joints of the hand: qpos address = dof address here
            if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
                d.qpos[m.jnt_qposadr[j]] += C[m.jnt_dofadr[j], column] * dq
        mujoco.mj_kinematics(m, d)
        return np.concatenate([d.xpos[b] + d.xmat[b].reshape(3, 3) @ p for b, p in zip(bodies, local, strict=True)])

    for column in range(2):
        fd = (points(column, FD_STEP) - points(column, -FD_STEP)) / (2 * FD_STEP)
        np.testing.assert_allclose(J[:, column], fd, atol=JACOBIAN_ATOL)


def test_servo_stiffness_is_minus_the_coordinates_torque_derivative(two):
    """R_q = -d(C^T (actuator + spring torques)) / d(coordinates): kp gear^2 per motor (2 and
    2 * 2^2 = 8) plus the joint springs through C (0.3 * 0.8^2 + 0.2 * 0.4^2, 0.3 * 0.5^2)."""
    m = two.model
    C = two.coupling_matrix()
    d = mujoco.MjData(m)
    d.ctrl[:] = two.data.ctrl

    def torques(column: int, dq: float) -> np.ndarray:
        d.qpos[:] = two.data.qpos
        d.qvel[:] = 0.0
        for j in range(m.njnt):
            if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
                d.qpos[m.jnt_qposadr[j]] += C[m.jnt_dofadr[j], column] * dq
        mujoco.mj_forward(m, d)
        return C.T @ (d.qfrc_actuator + d.qfrc_spring)

    fd = np.stack([-(torques(i, FD_STEP) - torques(i, -FD_STEP)) / (2 * FD_STEP) for i in range(2)], axis=1)
    R = two.servo_stiffness_matrix()
    np.testing.assert_allclose(R, fd, rtol=STIFFNESS_RTOL, atol=1e-9)
    np.testing.assert_allclose(np.diag(R), [2 + 0.3 * 0.64 + 0.2 * 0.16, 8 + 0.3 * 0.25], rtol=1e-12)
    snap = two.snapshot()
    assert snap.hand_jacobian.shape == (6, 2)
    np.testing.assert_array_equal(snap.joint_stiffness, R)


def test_closing_procedure_holds_the_object_at_rest(two):
    """After reset (the closing procedure): both pads touch, the object is at rest at t = 0, the
    motors sit on the synergy (right = 2 x left), and a second reset restores the same state."""
    assert two.time == 0.0 and two.steps == 0
    assert [c.pad for c in two.pad_contacts()] == ["left_pad", "right_pad"]
    v = two.data.qvel[two.ids.block_dof : two.ids.block_dof + 3]
    assert np.linalg.norm(v) < REST_SPEED
    s = two.grip_setpoint
    np.testing.assert_allclose(two.motor_setpoints, [s, 2 * s], rtol=1e-12)
    state = two.get_state()
    two.step(20)
    two.reset()
    np.testing.assert_array_equal(two.get_state(), state)


def test_a_hand_that_never_touches_is_one_line(tmp_path):
    """Closing to max_close without touching: a ModelError naming grasp.max_close."""
    toml = TWO_FINGER_TOML.replace("max_close = 1.2", "max_close = 0.05")
    with pytest.raises(ModelError, match=r"grasp\.max_close.*never holds") as info:
        TalonSim(hand=_hand(tmp_path, toml), contact_model="soft")
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("contact_model", ["lumped", "soft"])
def test_the_talon_without_its_keyframe_closes_to_the_keyframes_grasp(tmp_path, contact_model):
    """The closing procedure (its squeeze: the keyframe's 2.5 degrees beyond contact) ends where
    the talon's hand-set keyframe, settled, ends: an independent check of the procedure."""
    from talon.hand import shipped_hand_path

    text = shipped_hand_path("talon").read_text(encoding="utf-8")
    path = tmp_path / "talon_closing.toml"
    path.write_text(text.replace('keyframe = "grasp"', ""), encoding="utf-8")
    closed = TalonSim(hand=path, contact_model=contact_model)
    keyed = TalonSim(contact_model=contact_model)
    keyed.settle(1.0)
    assert closed.grip_setpoint == pytest.approx(keyed.grip_setpoint, abs=KEYFRAME_GRIP_TOL)
    np.testing.assert_allclose(
        np.degrees(closed.joint_angles()), np.degrees(keyed.joint_angles()), atol=KEYFRAME_ANGLE_TOL
    )
    assert [c.pad for c in closed.pad_contacts()] == list(closed.pad_names)


def test_contacts_by_bodies_in_a_generated_lumped_scene(tmp_path):
    """``contacts.bodies`` names the fingers' distal bodies; in the generated lumped scene their
    pads sit on new spring bodies, and the contacts are still those geoms, on 2e4 N/m springs."""
    toml = TWO_FINGER_TOML.replace('geoms = ["left_pad", "right_pad"]', 'bodies = ["left_distal", "right_distal"]')
    sim = TalonSim(hand=_hand(tmp_path, toml), contact_model="lumped")
    assert sim.pad_names == ("left_pad", "right_pad")
    assert sim.pads_on_springs
    assert [c.pad for c in sim.pad_contacts()] == ["left_pad", "right_pad"]
    np.testing.assert_allclose(sim.snapshot().stiffness, 2e4)
