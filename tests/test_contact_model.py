"""The lumped contact model: the paper's contact springs made physical, and the check against eq. 5.

The ``lumped`` scene (the default) puts each pad on three damped slide springs against a
near-rigid, no-slip contact, so that a disturbance ``δw`` changes the pad forces by the paper's
``δt = -G_K^R δw`` with the model's own spring constants and servo gain. These tests check the
model's structure (one contact point per pad, K_s = the springs), the spring law at the pads,
the force-distribution check on a few directions (and that the soft contacts fail it: the check
can fail) and the command line.
"""

from __future__ import annotations

import re
import shutil

import mujoco
import numpy as np
import pytest

from talon.cli import main
from talon.commands.run import contact_model_factory
from talon.errors import ConfigError, ModelError
from talon.model import MODELS_DIR, PAD_NAMES, contact_model_path
from talon.sim import TalonSim
from talon.studies.contact_check import (
    ERROR_TOL,
    RESIDUAL_TOL,
    axis_disturbances,
    check_contacts,
    predicted_force_change,
)

SETTLE_SECONDS = 1.0  # [s]
PAD_SPRING = 2e4  # [N/m] the slide springs of models/talon_lumped.xml
SERVO_KP = 50.0  # [N m/rad] the grip servo
SPRING_LAW_RTOL = 0.03  # [-] Δ pad force vs spring matrix x Δ slide deflection (the contact's own
# compliance, about 1.2e6 N/m in series with 2e4 N/m, and the pad's 20 g weight take up to ~2 %)
ANISOTROPIC_KT, ANISOTROPIC_KN = 1e4, 3e4  # [N/m] a variant with softer tangential springs
SOFT_CREEP_ERROR = 0.5  # [-] the soft contacts after 2 s of a moment about y: hundreds of percent
# in issue 13's table; anything above 50 % shows that the check can fail


def _slides(model: mujoco.MjModel, pad: str) -> dict[str, int]:
    """The slide joints of a pad by suffix (t1, n, t2), looked up by name."""
    out = {}
    for suffix in ("t1", "n", "t2"):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{pad}_{suffix}")
        assert j >= 0, f"{pad}_{suffix}"
        out[suffix] = j
    return out


# ---------------------------------------------------------------------- structure
def test_default_model_is_lumped_and_soft_is_selectable():
    """TalonSim() is the lumped scene (pads on springs); contact_model="soft" the soft one."""
    lumped, soft = TalonSim(), TalonSim(contact_model="soft")
    assert lumped.contact_model == "lumped" and lumped.pads_on_springs
    assert lumped.model_path == contact_model_path("lumped")
    assert soft.contact_model == "soft" and not soft.pads_on_springs
    with pytest.raises(ConfigError, match="pad springs"):
        soft.pad_spring_stiffness()


def test_one_mujoco_contact_per_pad(settled_lumped):
    """The settled lumped grasp: six MuJoCo contact points, one per pad, each with the block."""
    d, ids = settled_lumped.data, settled_lumped.ids
    block = set(ids.block_geoms)
    pads = []
    for i in range(d.ncon):
        g1, g2 = (int(g) for g in d.contact.geom[i])
        (pad,) = {g1, g2} - block
        assert {g1, g2} & block
        pads.append(ids.pads.index(pad))
    assert sorted(pads) == list(range(6))
    assert [c.points for c in settled_lumped.pad_contacts()] == [1] * 6


def test_snapshot_stiffness_is_the_pad_springs_and_servo(settled_lumped):
    """K_s of the snapshot is the slide joints' stiffness (read by name), R_q the servo's kp."""
    m = settled_lumped.model
    for pad in PAD_NAMES:
        for j in _slides(m, pad).values():
            assert m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE
            assert m.jnt_stiffness[j] == PAD_SPRING
    snap = settled_lumped.snapshot()
    np.testing.assert_allclose(snap.stiffness, PAD_SPRING, rtol=1e-12)
    np.testing.assert_allclose(snap.joint_stiffness, [[SERVO_KP]])


def _lumped_copy(tmp_path, hand_edit):
    """The lumped scene next to a copy of its hand with ``hand_edit(text) -> text`` applied."""
    shutil.copy(contact_model_path("lumped"), tmp_path / "scene.xml")
    hand = (MODELS_DIR / "talon_lumped.xml").read_text()
    (tmp_path / "talon_lumped.xml").write_text(hand_edit(hand))
    return tmp_path / "scene.xml"


def test_anisotropic_springs_give_k_t_and_k_n(tmp_path):
    """Softer tangential slides (k_t = 1e4, k_n = 3e4 N/m): the snapshot reports each along the
    contact frame (the pad's normal is its slide n axis), and with them -G_K^R δw predicts the
    force change of a 2 N pull (1.4 %), while k_t = k_n = 2e4 would be 51 % off."""

    def edit(text: str) -> str:
        for axis, k in (("1 0 0", ANISOTROPIC_KT), ("0 1 0", ANISOTROPIC_KN), ("0 0 1", ANISOTROPIC_KT)):
            old = f'<joint axis="{axis}"/>'
            assert old in text
            text = text.replace(old, f'<joint axis="{axis}" stiffness="{k:g}"/>')
        return text

    path = _lumped_copy(tmp_path, edit)
    sim = TalonSim(path)
    sim.settle(0.5)
    snap = sim.snapshot()
    assert snap.n_contacts == 6
    np.testing.assert_allclose(snap.stiffness[:, 0], ANISOTROPIC_KT, rtol=1e-9)
    np.testing.assert_allclose(snap.stiffness[:, 1], ANISOTROPIC_KN, rtol=1e-9)
    # These K_s predict the force change; taking them isotropic (the soft model's k_t = k_n) does not.
    pull = [(label, w) for label, w in axis_disturbances() if label == "+Fy"]
    right = check_contacts("anisotropic", (0.5,), disturbances=pull, sim_factory=lambda: TalonSim(path))
    wrong = check_contacts(
        "as isotropic", (0.5,), disturbances=pull, sim_factory=lambda: TalonSim(path, pad_stiffness=PAD_SPRING)
    )
    assert right.passed(), right.table()
    assert wrong.rows[0].error > ERROR_TOL, wrong.table()


def test_pads_with_and_without_springs_are_rejected(tmp_path):
    """A model where only some pads sit on slides is a ModelError naming the pads that do."""

    def edit(text: str) -> str:
        return re.sub(r'\s*<joint name="finger_[ab]_(inner|outer)_pad_(t1|n|t2)" class="pad_(t1|n|t2)"/>', "", text)

    path = _lumped_copy(tmp_path, edit)
    scene = path.read_text()
    path.write_text(re.sub(r"<keyframe>.*</keyframe>", "", scene, flags=re.S))
    with pytest.raises(ModelError, match="every pad or none"):
        TalonSim(path)


def test_pad_force_follows_the_spring_law():
    """Under a 2 N push the change of each pad's force on the block is S Δx, S the pad's spring
    matrix (world) and Δx the change of its slide deflections: the springs carry the load."""
    sim = TalonSim()
    sim.settle(SETTLE_SECONDS)
    m, d = sim.model, sim.data

    def state():
        forces = np.array([c.force for c in sim.pad_contacts()])
        deflections = []
        for pad, body in zip(PAD_NAMES, sim.ids.pad_bodies, strict=True):
            R = d.xmat[body].reshape(3, 3)
            x = [d.qpos[m.jnt_qposadr[j]] for j in _slides(m, pad).values()]  # along t1, n, t2 = x, y, z
            deflections.append(R @ np.array(x))
        return forces, np.array(deflections)

    f0, x0 = state()
    sim.set_disturbance([-2.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    sim.settle(0.5)
    f1, x1 = state()
    # The spring pushes the pad back (-k x); the pad pushes the block with the same force.
    spring = -PAD_SPRING * (x1 - x0)
    for i, pad in enumerate(PAD_NAMES):
        assert np.linalg.norm(f1[i] - f0[i]) > 0.05, f"{pad}: the push must load every pad"
        np.testing.assert_allclose(f1[i] - f0[i], spring[i], atol=SPRING_LAW_RTOL * np.linalg.norm(spring[i]))


# ---------------------------------------------------------------------- the check
CHECKED = ("+Fy", "-Fz", "+Mx", "-My", "+Mz")


def test_lumped_forces_follow_the_stiffness_model():
    """After 0.5 s and 5 s of a constant disturbance, the pad forces changed by -G_K^R δw within
    10 %, the block is at rest (||G δt + δw|| < 1 % of ||δw||) and no pad let go."""
    chosen = [(label, w) for label, w in axis_disturbances() if label in CHECKED]
    result = check_contacts("lumped", (0.5, 5.0), disturbances=chosen)
    print("\n" + result.table())
    assert [r.label for r in result.rows] == [label for label in CHECKED for _ in (0.5, 5.0)]
    for r in result.rows:
        assert r.error < ERROR_TOL, (r.label, r.duration)
        assert r.residual < RESIDUAL_TOL, (r.label, r.duration)
        assert not r.lost, (r.label, r.duration)
    assert result.passed()


def test_soft_contacts_creep_away_from_the_stiffness_model():
    """The soft contacts fail the same check (their friction creeps): the check can fail."""
    (item,) = [(label, w) for label, w in axis_disturbances() if label == "+My"]
    result = check_contacts("soft", (2.0,), disturbances=[item])
    assert result.rows[0].error > SOFT_CREEP_ERROR
    assert not result.passed()


def test_prediction_is_a_force_distribution_that_balances_the_disturbance(settled_lumped):
    """-G_K^R δw of the snapshot balances δw exactly (G (-G_K^R δw) + δw = 0) for every axis."""
    snap = settled_lumped.snapshot()
    for _, w in axis_disturbances():
        dt, G, frames = predicted_force_change(snap, w)
        assert dt.shape == (18,) and frames.shape == (6, 3, 3)
        np.testing.assert_allclose(G @ dt + w, 0.0, atol=1e-12)


def test_axis_disturbances_are_the_twelve_of_the_issue():
    """±2 N along and ±0.02 N·m about each axis, labelled."""
    items = axis_disturbances()
    assert [label for label, _ in items] == [f"{s}{k}{a}" for k in "FM" for a in "xyz" for s in "+-"]
    W = np.array([w for _, w in items])
    np.testing.assert_array_equal(np.abs(W).sum(axis=1), [2.0] * 6 + [0.02] * 6)
    np.testing.assert_array_equal(W[0::2] + W[1::2], 0.0)


def test_check_bad_input_is_a_config_error():
    """Unknown model, non-positive durations or magnitudes: ConfigError naming the field."""
    with pytest.raises(ConfigError, match="contact_model"):
        check_contacts("stiff")
    with pytest.raises(ConfigError, match="durations"):
        check_contacts("lumped", (0.5, -1.0))
    with pytest.raises(ConfigError, match="durations"):
        check_contacts("lumped", ())
    with pytest.raises(ConfigError, match="force"):
        check_contacts("lumped", force=0.0)


# ---------------------------------------------------------------------- command line
@pytest.mark.slow
def test_check_contacts_command_prints_the_table(capsys):
    """`talon check-contacts`: one row per axis disturbance, the durations as columns."""
    assert main(["check-contacts", "--durations", "0.2", "--settle", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "contact model 'lumped'" in out and "error 0.2 s" in out and "residual 0.2 s" in out
    for label, _ in axis_disturbances():
        assert re.search(rf"^{re.escape(label)} ", out, flags=re.M), label
    assert "every row passes" in out


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["check-contacts", "--contact-model", "stiff"], "--contact-model: got stiff; must be one of: lumped, soft"),
        (["check-contacts", "--durations", "-1"], "--durations: got [-1.0]"),
        (["check-contacts", "--moment", "0"], "--moment: got 0.0"),
    ],
)
def test_check_contacts_bad_input_is_one_line(argv, needle, capsys):
    """Bad options: one line on stderr, exit status 2."""
    assert _status(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err


def _status(argv: list[str]) -> int:
    """Exit status of ``talon ARGV`` (argparse's usage errors exit through SystemExit)."""
    try:
        return main(argv)
    except SystemExit as exn:
        return int(exn.code)


def test_snapshot_command_selects_the_contact_model(tmp_path, capsys):
    """`talon snapshot --contact-model soft` reports MuJoCo's contact stiffness; the default the springs."""
    from robustness.snapshot_file import load_snapshot

    assert main(["snapshot", "--settle", "0.3", "--contact-model", "soft", "-o", str(tmp_path / "s.json")]) == 0
    assert main(["snapshot", "--settle", "0.3", "-o", str(tmp_path / "l.json")]) == 0
    assert np.all(load_snapshot(tmp_path / "s.json").stiffness > 1e5)
    np.testing.assert_allclose(load_snapshot(tmp_path / "l.json").stiffness, PAD_SPRING)
    assert main(["snapshot", "--contact-model", "stiff"]) == 2
    assert "--contact-model: got stiff" in capsys.readouterr().err


@pytest.mark.slow
def test_run_contact_model_option_reaches_the_simulation(capsys):
    """`talon run --contact-model`: the runner's simulation is that model's; a bad name is one line."""
    assert contact_model_factory(None) is None
    assert contact_model_factory("soft")().contact_model == "soft"
    assert main(["run", "hold", "--contact-model", "stiff"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--contact-model" in err and "lumped, soft" in err


def test_check_contacts_help_quotes_the_check_defaults(capsys):
    """The defaults the help text quotes are the check's (the command imports nothing heavy to say them)."""
    from talon.studies import contact_check as cc

    assert _status(["check-contacts", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert f"(default {' '.join(f'{d:g}' for d in cc.DEFAULT_DURATIONS)})" in out
    assert f"(default {cc.DEFAULT_FORCE:g})" in out and f"(default {cc.DEFAULT_MOMENT:g})" in out
    assert f"(default {cc.DEFAULT_SETTLE:g})" in out
