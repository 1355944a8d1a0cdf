"""The simulator contract: TalonSim has every member of talon.simulator.Simulator, of the right
kind, and the study's methods agree with what talon/validate.py computed from MuJoCo directly at
51b7121 (its code is repeated here as the reference, so the test outlives its rewrite)."""

from __future__ import annotations

import inspect

import mujoco
import numpy as np
import pytest

from talon.contacts import PadContactReader
from talon.errors import ConfigError
from talon.sim import TalonSim
from talon.simulator import Pose, SetpointRange, Simulator

SETTLE_TIME = 0.3
"""Settling time of the fixture's grasp [s]."""

STEPS = 40
"""Steps taken from a restored state [steps]."""

DISTURBANCE = np.array([3.0, -4.0, 1.0, 0.02, -0.01, 0.03])
"""A wrench that makes the block move against the pads [N, N m]."""


# ---------------------------------------------------------------------- validate.py's code at 51b7121
def reference_get_state(sim: TalonSim) -> np.ndarray:
    """``talon.validate._get_state``."""
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(sim.model, spec))
    mujoco.mj_getState(sim.model, sim.data, state, spec)
    return state


def reference_set_state(sim: TalonSim, state: np.ndarray) -> None:
    """``talon.validate._set_state``."""
    mujoco.mj_setState(sim.model, sim.data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(sim.model, sim.data)


def reference_pose_in_palm(sim: TalonSim) -> tuple[np.ndarray, np.ndarray]:
    """``talon.validate.PoseTracker._relative`` of the block against the palm."""
    d, body, ref = sim.data, sim.ids.block_body, sim.ids.palm_body
    R = d.xmat[ref].reshape(3, 3)
    p = R.T @ (d.xipos[body] - d.xpos[ref])
    qref_inv = np.empty(4)
    mujoco.mju_negQuat(qref_inv, d.xquat[ref])
    q = np.empty(4)
    mujoco.mju_mulQuat(q, qref_inv, d.xquat[body])
    return p, q


def reference_sliding_speeds(sim: TalonSim, contacts) -> np.ndarray:
    """``talon.validate.sliding_speeds`` of the contacts' pads, points and normals."""
    model, data, body = sim.model, sim.data, sim.ids.block_body
    pad_bodies = np.asarray(sim.ids.pad_bodies, dtype=np.int64)[contacts.index]
    points, normals = contacts.position, contacts.normal

    def point_velocity(bodies: np.ndarray) -> np.ndarray:
        v = data.cvel[bodies]  # (k, 6): rot, lin
        com = data.subtree_com[model.body_rootid[bodies]]
        return v[:, 3:] + np.cross(v[:, :3], points - com)

    rel = point_velocity(np.full(points.shape[0], body)) - point_velocity(pad_bodies)
    rel -= (rel * normals).sum(axis=1)[:, None] * normals
    return np.sqrt((rel * rel).sum(axis=1))


# ---------------------------------------------------------------------- the contract
def _typed(sim: TalonSim) -> Simulator:
    """For a static type checker: a TalonSim is a Simulator (never called)."""
    return sim


def protocol_members() -> dict[str, object]:
    """The Simulator protocol's own public members, by name."""
    return {name: value for name, value in vars(Simulator).items() if not name.startswith("_")}


def test_the_protocol_lists_the_members_the_loop_needs():
    """The contract names every member the run loop and the studies are written against."""
    expected = {
        *("dt", "time", "steps", "pad_names", "contact_model", "gravity", "reset", "step", "warm_up"),
        *("set_grip", "grip_setpoint", "setpoint_range", "set_disturbance", "disturbance"),
        *("block_position", "block_pose", "block_com", "block_drift", "check_grasp"),
        *("joint_angles", "pad_contacts", "sensed_contact_arrays", "contact_reader"),
        *("snapshot", "geometry", "geom_poses"),
        *("get_state", "set_state", "set_friction", "object_pose_in_palm", "sliding_speeds"),
    }
    assert set(protocol_members()) == expected


@pytest.mark.parametrize("name", sorted(protocol_members()))
def test_talon_sim_has_every_member_of_the_right_kind(name):
    """A property of the protocol is a property of TalonSim; a method a method whose parameters
    take the protocol's (same names, a default wherever the protocol has one)."""
    member = protocol_members()[name]
    assert member.__doc__, f"Simulator.{name} has no docstring"
    ours = inspect.getattr_static(TalonSim, name, None)
    assert ours is not None, f"TalonSim has no {name}"
    if isinstance(member, property):
        assert isinstance(ours, property), f"TalonSim.{name} must be a property"
        return
    assert inspect.isfunction(member) and inspect.isfunction(ours), f"TalonSim.{name} must be a method"
    want = list(inspect.signature(member).parameters.values())
    have = inspect.signature(ours).parameters
    for p in want:
        assert p.name in have, f"TalonSim.{name} lacks parameter {p.name}"
        if p.default is not inspect.Parameter.empty:
            assert have[p.name].default == p.default, f"TalonSim.{name}({p.name}) default"
    extra = [p for n, p in have.items() if n not in {q.name for q in want}]
    assert all(p.default is not inspect.Parameter.empty for p in extra), f"TalonSim.{name}: extra required parameter"


def test_the_protocol_is_not_probed_at_run_time():
    """A static contract: isinstance against it is an error, not a capability probe."""
    with pytest.raises(TypeError):
        isinstance(TalonSim(), Simulator)


def test_public_members_replace_the_private_ones(settled):
    """setpoint_range, contact_reader and gravity: what runner.py and validate.py read privately."""
    sim = settled
    lo, hi = sim.model.actuator_ctrlrange[sim.ids.actuator]
    assert sim.model.actuator_ctrllimited[sim.ids.actuator]
    assert sim.setpoint_range == SetpointRange(float(lo), float(hi)) == (lo, hi)
    assert isinstance(sim.contact_reader, PadContactReader) and sim.contact_reader is sim.contact_reader
    assert sim.contact_reader.n_pads == len(sim.ids.pads)
    g = sim.gravity
    np.testing.assert_array_equal(g, sim.model.opt.gravity)
    assert g.shape == (3,) and not g.flags.writeable
    assert sim.pad_names == tuple(sim.contact_reader.names)
    assert isinstance(sim.block_pose(), Pose)


def test_set_state_restores_the_exact_state(settled):
    """Stepping twice from one restored state gives the same qpos, bit for bit; the state is the
    one talon/validate.py gets from MuJoCo."""
    sim = settled
    state = sim.get_state()
    np.testing.assert_array_equal(state, reference_get_state(sim))
    runs = []
    for _ in range(2):
        sim.set_state(state)
        sim.set_disturbance(DISTURBANCE)
        sim.step(STEPS)
        runs.append((sim.data.qpos.copy(), sim.data.qvel.copy(), sim.time))
    sim.set_state(state)
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    assert runs[0][2] == runs[1][2]
    np.testing.assert_array_equal(sim.get_state(), state)
    np.testing.assert_array_equal(sim.disturbance, np.zeros(6))  # the applied wrench is state too


def test_set_state_is_validate_set_state(settled):
    """set_state and validate.py's leave the same MjData (mj_setState, then mj_forward)."""
    sim = settled
    state = sim.get_state()
    sim.set_disturbance(DISTURBANCE)
    sim.step(STEPS)
    later = sim.get_state()
    reference_set_state(sim, state)
    theirs = (sim.data.qpos.copy(), sim.data.efc_force.copy(), sim.data.xipos.copy())
    sim.set_state(later)
    sim.set_state(state)
    ours = (sim.data.qpos.copy(), sim.data.efc_force.copy(), sim.data.xipos.copy())
    for a, b in zip(theirs, ours, strict=True):
        np.testing.assert_array_equal(a, b)


def test_set_state_renews_the_sensor_reading(settled):
    """A reading taken at the same step count before set_state is not the restored state's."""
    sim = settled
    state = sim.get_state()
    sim.set_disturbance(DISTURBANCE)
    sim.step(STEPS)
    sim.sensed_contact_arrays()  # a reading of the disturbed state, at this step count
    sim.set_state(state)
    now = sim.sensed_contact_arrays()
    truth = sim.contact_reader.read_arrays(sim.data)
    np.testing.assert_array_equal(now.index, truth.index)
    np.testing.assert_array_equal(now.force, truth.force)


def test_set_state_rejects_a_wrong_state(settled):
    with pytest.raises(ConfigError, match="state"):
        settled.set_state(np.zeros(3))
    bad = settled.get_state()
    bad[1] = np.nan
    with pytest.raises(ConfigError, match="state"):
        settled.set_state(bad)


def test_object_pose_in_palm_is_pose_trackers(settled):
    """The block's pose in the palm is what validate.PoseTracker measures from."""
    sim = settled
    state = sim.get_state()
    sim.set_disturbance(DISTURBANCE)
    sim.step(STEPS)
    try:
        p, q = reference_pose_in_palm(sim)
        pose = sim.object_pose_in_palm()
    finally:
        sim.set_state(state)
    assert isinstance(pose, Pose)
    np.testing.assert_array_equal(pose.position, p)
    np.testing.assert_array_equal(pose.quaternion, q)
    np.testing.assert_allclose(np.linalg.norm(pose.quaternion), 1.0, rtol=1e-12)


def test_sliding_speeds_are_validates(settled):
    """sliding_speeds(contacts) equals validate.sliding_speeds of the same pads, points, normals."""
    sim = settled
    state = sim.get_state()
    sim.set_disturbance(DISTURBANCE)
    sim.step(STEPS)
    try:
        c = sim.sensed_contact_arrays()
        ours = sim.sliding_speeds(c)
        theirs = reference_sliding_speeds(sim, c)
    finally:
        sim.set_state(state)
    assert ours.shape == (len(c),) and len(c) > 0
    np.testing.assert_array_equal(ours, theirs)
    assert (ours > 0.0).any()  # the disturbance moves the block against some pad
    assert sim.sliding_speeds(type(c).empty()).shape == (0,)


def test_set_friction_is_make_sims():
    """set_friction sets the pads' and the block's sliding friction as validate.make_sim does."""
    mu = 0.37
    ours = TalonSim()
    ours.set_friction(mu)
    theirs = TalonSim()
    geoms = list(theirs.ids.pads) + list(theirs.ids.block_geoms)
    theirs.model.geom_friction[geoms, 0] = mu
    np.testing.assert_array_equal(ours.model.geom_friction, theirs.model.geom_friction)
    for sim in (ours, theirs):
        sim.reset()
        sim.settle(0.05)
    np.testing.assert_array_equal(ours.sensed_contact_arrays().friction, theirs.sensed_contact_arrays().friction)
    np.testing.assert_allclose(ours.sensed_contact_arrays().friction, mu)
    for bad in (0.0, -1.0, float("nan"), float("inf"), True, "0.5"):
        with pytest.raises(ConfigError, match="friction"):
            ours.set_friction(bad)


def test_mj_state_spec_is_the_integration_state():
    """get_state holds MuJoCo's integration state (what validate.py saves and restores)."""
    sim = TalonSim()
    assert sim.get_state().shape == (mujoco.mj_stateSize(sim.model, mujoco.mjtState.mjSTATE_INTEGRATION),)
