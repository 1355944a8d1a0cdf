"""The scene builder, --hand/--object on the command line, scenarios for any grasp and the grip
synergy: checked against the talon's own scene, closed forms and invariances."""

from __future__ import annotations

import numpy as np
import pytest

from talon.errors import ConfigError, ModelError

JOINT_ANGLE_TOL_DEG = 0.05  # [deg] the talon with its block inserted vs its own scene
GRIP_TOL = 2e-3  # [rad] the closing procedure's set-point vs the keyframe's


def test_the_talons_own_scene_is_its_file():
    """Without --object the talon's hand-written scenes are compiled as they are."""
    from talon.model import CONTACT_MODELS, MODELS_DIR
    from talon.scene import build_scene

    for name, file in CONTACT_MODELS.items():
        scene = build_scene("talon", None, name)
        assert scene.path == MODELS_DIR / file and not scene.generated and scene.object is None


@pytest.mark.parametrize("contact_model", ["lumped", "soft"])
def test_the_talon_holding_its_block_from_the_object_library(contact_model):
    """--object block-1kg (the same block, inserted at the description's pose, the lumped model
    generated) closes to the grasp of the talon's own scene: same pads, joint angles, set-point."""
    from talon.sim import TalonSim

    inserted = TalonSim(object="block-1kg", contact_model=contact_model)
    own = TalonSim(contact_model=contact_model)
    own.settle(1.0)
    assert inserted.object is not None and inserted.object.name == "block-1kg"
    assert [c.pad for c in inserted.pad_contacts()] == list(own.pad_names)
    np.testing.assert_allclose(
        np.degrees(inserted.joint_angles()), np.degrees(own.joint_angles()), atol=JOINT_ANGLE_TOL_DEG
    )
    assert inserted.grip_setpoint == pytest.approx(own.grip_setpoint, abs=GRIP_TOL)
    assert inserted.model.body_subtreemass[inserted.ids.block_body] == pytest.approx(1.0)
    if contact_model == "lumped":
        assert inserted.pads_on_springs  # generated pad springs: K_s = 2e4 N/m, the talon's
        np.testing.assert_allclose(inserted.snapshot().stiffness, own.snapshot().stiffness)


def test_another_object_is_held_at_rest():
    """A cylinder the talon's V pads cannot all reach: the closing stops when the motor stalls on
    it, and the object stays held (drift < 1 mm over 0.5 s)."""
    from talon.sim import TalonSim

    sim = TalonSim(object="cylinder")
    assert 1 <= len(sim.pad_contacts()) <= 6
    sim.settle(0.5)
    assert sim.block_drift() < 1e-3


def test_scene_errors_are_one_line(tmp_path):
    from talon.scene import build_scene

    with pytest.raises(ConfigError, match="contact_model"):
        build_scene("talon", None, "stiff")
    with pytest.raises(ConfigError, match="--object"):
        build_scene("talon", "no-such-object", "soft")
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><body><geom type='box'/></body></worldbody></mujoco>", encoding="utf-8")
    (tmp_path / "h.toml").write_text(
        'schema = 1\nname = "broken"\nmodel = "broken.xml"\npalm = "palm"\n[contacts]\ngeoms = ["a"]\n'
        '[[motors]]\nactuator = "m"\n[synergy]\nclose = [1.0]\n[object]\nbody = "b"\n',
        encoding="utf-8",
    )
    for contact_model in ("lumped", "soft"):  # generated from the file; the file as it is
        with pytest.raises(ModelError) as info:
            build_scene(tmp_path / "h.toml", None, contact_model)
        message = str(info.value)
        assert "\n" not in message and "h.toml: model" in message and "broken.xml" in message, message


# ---------------------------------------------------------------------- command line
def test_talon_hands_lists_the_talon(capsys):
    from talon.cli import main

    assert main(["hands"]) == 0
    out = capsys.readouterr().out
    assert "talon:" in out and "contacts  6:" in out and "joints    3: thumb, finger_a, finger_b" in out
    assert "motors    1: grip (joint thumb, kp 50, gear 1)" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["snapshot", "--hand", "talom", "-o", "{out}"], "--hand: got talom; must be a shipped hand"),
        (["snapshot", "--object", "spere", "-o", "{out}"], "--object: got spere"),
        (["snapshot", "--model", "x.xml", "--object", "sphere", "-o", "{out}"], "--object: got sphere; cannot be"),
        (["run", "hold", "--hand", "nope.toml", "--jsonl", "{out}"], "--hand: got nope.toml"),
    ],
)
def test_bad_hands_and_objects_exit_2_writing_nothing(tmp_path, capsys, argv, message):
    from talon.cli import main

    out = tmp_path / "out.json"
    assert main([a.replace("{out}", str(out)) for a in argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err
    assert not out.exists()


# ---------------------------------------------------------------------- scenarios for any grasp
def _scale(R, weight, size, hold, squeeze):
    from scenarios.adapt import GraspScale

    return GraspScale(rotation=tuple(map(tuple, R)), weight=weight, size=size, hold_grip=hold, squeeze=squeeze)


def test_the_reference_grasp_keeps_its_scenarios():
    """The talon's own scene is the reference: every scenario comes back as the same object."""
    from scenarios import all_scenarios
    from scenarios.adapt import adapt
    from talon.scenario_run import grasp_scale
    from talon.sim import TalonSim

    scale = grasp_scale(TalonSim())
    assert scale.is_reference
    for sc in all_scenarios():
        assert adapt(sc, scale) is sc


def test_adapted_disturbances_rotate_and_scale():
    """Forces scale with the weight, moments with weight x size, both turn with the grasp frame;
    the grip keeps its offsets from the hold, scaled by the squeeze; the stop distance by size."""
    from scenarios import get_scenario
    from scenarios.adapt import REFERENCE_SIZE, REFERENCE_SQUEEZE, REFERENCE_WEIGHT, adapt
    from scenarios.common import HOLD_GRIP

    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 deg about z
    scale = _scale(R, 2 * REFERENCE_WEIGHT, 3 * REFERENCE_SIZE, 0.4, 2 * REFERENCE_SQUEEZE)
    base = get_scenario("paper-disturbances")
    new = adapt(base, scale)
    t = np.linspace(0.0, base.duration, 200)
    w0, w1 = base.disturbance_at(t), new.disturbance_at(t)
    np.testing.assert_allclose(w1[:, :3], 2 * w0[:, :3] @ R.T, atol=1e-12)
    np.testing.assert_allclose(w1[:, 3:], 6 * w0[:, 3:] @ R.T, atol=1e-12)
    squeeze = get_scenario("squeeze")
    g0, g1 = squeeze.grip_at(t), adapt(squeeze, scale).grip_at(t)
    np.testing.assert_allclose(g1, 0.4 + 2 * (g0 - HOLD_GRIP), atol=1e-12)
    pull = get_scenario("pull-out")
    assert adapt(pull, scale).stop_displacement == pytest.approx(3 * pull.stop_displacement)


def test_the_grasp_frame_of_a_turned_hand_is_turned():
    """The talon without its keyframe (not the reference), its frame x along gravity (+x), y from
    the palm to the block (+y): the grasp frame is the world's, the weight the block's 9.81 N."""
    from scenarios.adapt import REFERENCE_SIZE
    from talon.hand import shipped_hand_path
    from talon.scenario_run import grasp_scale
    from talon.sim import TalonSim

    sim = TalonSim(object="block-1kg", contact_model="soft")
    scale = grasp_scale(sim)
    assert not scale.is_reference
    np.testing.assert_allclose(np.asarray(scale.rotation), np.eye(3), atol=1e-3)
    assert scale.weight == pytest.approx(9.81)
    assert scale.size == pytest.approx(REFERENCE_SIZE, rel=1e-9)
    assert shipped_hand_path("talon").is_file()


# ---------------------------------------------------------------------- grip synergy
def test_the_controller_steps_along_the_synergy():
    """A two-motor grasp driven along c: an unlimited update moves the synergy set-point by
    b . (y* - y_now) / |b|^2 with b = E^T A c, from the public set-point map (eq. of the law)."""
    from grasps import random_grasp

    import robustness as rb
    from talon.grip import GripConfig, GripController, internal_force, setpoint_map

    snap = rb.GraspSnapshot(**random_grasp(5, 6, q=2, rigid=False).kwargs())
    c = np.array([1.0, 0.5])
    smap = setpoint_map(snap)
    assert smap is not None and smap.A.shape == (18, 2)
    b = smap.B @ c
    pcr = rb.potential_contact_robustness(snap)
    y_now, y_star = internal_force(smap), np.asarray(pcr.y_star, dtype=float)
    expected = float(b @ (y_star - y_now)) / float(b @ b)
    free = GripConfig(gain=1.0, max_rate=1e9, force_margin=0.0, contact_force_min=0.0)
    ctrl = GripController("optimal", 0.0, synergy=c, config=free)
    ctrl.update(snap, pcr, None, 0.0)  # the first update has no elapsed time: no step
    s = ctrl.update(snap, pcr, None, 1.0)
    assert ctrl.last.status == "track"  # no limit cut it
    assert s == pytest.approx(expected, rel=1e-9)
    one = GripController("optimal", 0.0, config=free)  # one motor: the grasp has two joints
    one.update(snap, pcr, None, 0.0)
    assert one.last.status == "hold" and "2 joints" in one.last.reason
    with pytest.raises(ValueError, match="synergy"):
        GripController("optimal", 0.0, synergy=[0.0, 0.0])


@pytest.mark.parametrize("object_name", ["box-small", "sphere"])
@pytest.mark.parametrize("hand", ["three-finger", "parallel-jaw"])
def test_shipped_hands_close_on_shipped_objects(hand, object_name):
    """The closing procedure on another hand and object: every described contact touches, and
    the object stays held over 0.5 s (drift < 1 mm) under both contact models."""
    from talon.hand import shipped_hands
    from talon.sim import TalonSim

    if hand not in shipped_hands():
        pytest.skip(f"{hand} is not shipped in this checkout")
    for contact_model in ("lumped", "soft"):
        sim = TalonSim(hand=hand, object=object_name, contact_model=contact_model)
        assert [c.pad for c in sim.pad_contacts()] == list(sim.pad_names)
        sim.settle(0.5)
        assert sim.block_drift() < 1e-3
