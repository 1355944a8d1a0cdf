"""The MJCF talon: it compiles, holds the block, and settles into the paper's grasp."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from grasps import PAPER_NORMALS, PAPER_POSITIONS_CM  # the paper's table (contacts 5-6 mirror 3-4 in z)

from talon.model import CONTACT_MODELS, PAD_NAMES, contact_model_path, find_ids, load_model
from talon.sim import TalonSim

PAPER_JOINT_ANGLES_DEG = np.array([35.0, -35.0, -35.0])
BLOCK_MASS = 1.0  # [kg]

POSITION_TOL = 0.003  # [m] contact position vs the paper's table
NORMAL_TOL_DEG = 5.0  # [deg] contact normal vs the paper's table
JOINT_ANGLE_TOL_DEG = 1.0  # [deg] settled joint angles vs the paper's
DRIFT_TOL = 0.001  # [m] block drift over the 5 s hold
HOLD_SECONDS = 5.0  # [s]
COUPLING_TOL = 1e-3  # [rad] |q_finger + q_thumb| under load
BALANCE_FORCE_TOL = 0.01  # [N] |contact force + weight| at rest
BALANCE_MOMENT_TOL = 1e-3  # [N m] |contact moment| about the COM at rest
SETTLE_SECONDS = 1.0  # [s]
NOSLIP_ITERATIONS = {"soft": 0, "lumped": 20}  # models/talon_scene.xml, talon_lumped_scene.xml


@pytest.mark.parametrize("contact_model", list(CONTACT_MODELS))
def test_model_compiles_with_the_documented_options(contact_model):
    """The scene compiles with 1 ms steps, implicitfast, elliptic cones and impratio 10 (and the
    lumped model's NoSlip pass)."""
    model = load_model(contact_model_path(contact_model))
    assert model.opt.timestep == pytest.approx(0.001)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.impratio == pytest.approx(10.0)
    assert model.opt.noslip_iterations == NOSLIP_ITERATIONS[contact_model]
    np.testing.assert_allclose(model.opt.gravity, [9.81, 0.0, 0.0])


@pytest.mark.parametrize("contact_model", list(CONTACT_MODELS))
def test_one_motor_and_the_named_elements(contact_model):
    """One actuator (on the thumb), six named pads, three hinges, a 1 kg free block."""
    model = load_model(contact_model_path(contact_model))
    ids = find_ids(model)
    assert model.nu == 1
    assert len(ids.pads) == len(PAD_NAMES) == 6
    assert model.body_mass[ids.block_body] == pytest.approx(BLOCK_MASS)
    pad_set = set(ids.pads) | set(ids.block_geoms)
    colliding = {g for g in range(model.ngeom) if model.geom_contype[g] or model.geom_conaffinity[g]}
    assert colliding <= pad_set, "only the pads and the block may collide"
    assert set(ids.pads) <= colliding, "every pad collides"


@pytest.mark.parametrize("contact_model", list(CONTACT_MODELS))
def test_block_held_for_five_seconds(contact_model):
    """Under gravity the block stays within 1 mm of its grasp pose for 5 simulated seconds."""
    sim = TalonSim(contact_model=contact_model)
    start = sim.block_com()
    worst = 0.0
    for _ in range(int(HOLD_SECONDS / 0.1)):
        sim.step(int(round(0.1 / sim.dt)))
        worst = max(worst, float(np.linalg.norm(sim.block_com() - start)))
    print(f"\nblock drift over {HOLD_SECONDS} s: max {1e3 * worst:.4f} mm")
    assert sim.time == pytest.approx(HOLD_SECONDS)
    assert worst < DRIFT_TOL


def test_exactly_six_contacts_one_per_pad(settled):
    """The settled grasp has one aggregated contact per pad and the block touches nothing else."""
    contacts = settled.pad_contacts()
    assert [c.pad for c in contacts] == list(PAD_NAMES)
    assert [c.index for c in contacts] == list(range(6))
    d, ids = settled.data, settled.ids
    block = set(ids.block_geoms)
    for i in range(d.ncon):
        pair = {int(g) for g in d.contact.geom[i]}
        if pair & block:
            assert (pair - block) <= set(ids.pads)


def test_contact_geometry_matches_the_paper(settled):
    """Settled contact points within 3 mm and normals within 5 deg of the paper's table."""
    contacts = settled.pad_contacts()
    pos = settled.to_hand_frame(np.array([c.position for c in contacts]))
    nrm = settled.vectors_to_hand_frame(np.array([c.normal for c in contacts]))
    paper_n = PAPER_NORMALS / np.linalg.norm(PAPER_NORMALS, axis=1, keepdims=True)
    err_mm = 1e3 * np.linalg.norm(pos - PAPER_POSITIONS_CM / 100, axis=1)
    err_deg = np.degrees(np.arccos(np.clip(np.sum(nrm * paper_n, axis=1), -1, 1)))
    print(
        "\ncontact  pad                 paper pos (cm)       sim pos (cm)          err(mm)"
        "  paper normal          sim normal             err(deg)"
    )
    for i, c in enumerate(contacts):
        print(
            f"{i + 1:>7}  {c.pad:<18}  {_v(PAPER_POSITIONS_CM[i])}  {_v(100 * pos[i], 3)}  "
            f"{err_mm[i]:7.3f}  {_v(PAPER_NORMALS[i], 2)}  {_v(nrm[i], 3)}  {err_deg[i]:7.3f}"
        )
    assert np.all(err_mm < 1e3 * POSITION_TOL)
    assert np.all(err_deg < NORMAL_TOL_DEG)


def test_joint_angles_are_the_papers(settled):
    """The settled joint angles are the paper's q1 = 35 deg, q2 = -35 deg."""
    q = np.degrees(settled.joint_angles())
    np.testing.assert_allclose(q, PAPER_JOINT_ANGLES_DEG, atol=JOINT_ANGLE_TOL_DEG)


@pytest.mark.parametrize("contact_model", list(CONTACT_MODELS))
def test_coupling_mirrors_the_thumb_under_load(contact_model):
    """Fingers stay at q2 = -q1 within 1 mrad while squeezing harder and pushing the block."""
    sim = TalonSim(contact_model=contact_model)
    sim.settle(0.2)
    sim.set_grip(sim.grip_setpoint + 0.05)  # about 2.5 N m more squeeze
    sim.set_disturbance([3.0, -2.0, 1.0, 0.0, 0.0, 0.05])
    worst = 0.0
    for _ in range(500):
        sim.step()
        q = sim.joint_angles()
        worst = max(worst, abs(q[1] + q[0]), abs(q[2] + q[0]))
    print(f"\nworst coupling error under load: {1e3 * worst:.4f} mrad")
    assert worst < COUPLING_TOL


def test_quasi_static_balance(settled):
    """At rest the pads' wrench on the block plus gravity is zero (Newton-Euler, a = 0)."""
    residual = settled.contact_wrench() + settled.known_wrench()
    weight = BLOCK_MASS * np.linalg.norm(settled.model.opt.gravity)
    print(f"\nbalance residual: force {residual[:3]} N, moment {residual[3:]} N m (weight {weight:.2f} N)")
    assert np.linalg.norm(residual[:3]) < BALANCE_FORCE_TOL
    assert np.linalg.norm(residual[3:]) < BALANCE_MOMENT_TOL


def _v(v, digits: int = 2) -> str:
    return "(" + ", ".join(f"{x:+.{digits}f}" for x in v) + ")"


def test_the_shared_fixtures_cover_every_contact_model():
    """conftest's ``settled`` fixture runs over exactly the scenes ``CONTACT_MODELS`` names."""
    from conftest import CONTACT_MODEL_NAMES

    assert set(CONTACT_MODEL_NAMES) == set(CONTACT_MODELS)
