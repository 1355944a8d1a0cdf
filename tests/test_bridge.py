"""The MuJoCo bridge: loading, per-pad contacts, Jacobian, stiffness, wrenches, sensing, snapshot."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import mujoco
import numpy as np
import pytest

from robustness.errors import SnapshotError
from robustness.snapshot import GraspSnapshot
from robustness.snapshot_file import load_snapshot
from talon.errors import ConfigError, GraspLostError, ModelError, TalonError
from talon.model import CONTACT_MODELS, MODELS_DIR, PAD_NAMES, SOFT_MODEL
from talon.sensing import Sensor, SensorModel
from talon.sim import DEFAULT_MAX_FORCE, TalonSim

SETTLE_SECONDS = 1.0  # [s]
FD_STEP = 1e-6  # [rad] finite-difference step of the coupled joint
JACOBIAN_TOL = 1e-8  # [m/rad] |J - finite difference|, absolute
STIFFNESS_RTOL = 0.05  # [-] measured pad stiffness vs Δforce/Δpenetration
SERVO_RTOL = 1e-6  # [-] servo stiffness vs finite difference of the actuator torque
WRENCH_FORCE_TOL = 0.02  # [N] known vs estimated wrench at rest (force part)
WRENCH_MOMENT_TOL = 2e-3  # [N m] known vs estimated wrench at rest (moment part)
RANK_RTOL = 1e-9  # [-] relative singular-value tolerance for ranks
LUMPED_PAD_SPRING = 2e4  # [N/m] the pads' slide springs in models/talon_lumped.xml
NOISE_RTOL = 0.1  # [-] sample standard deviation vs configured, 600+ samples
PAPER_SERVO_KP = 50.0  # [N m/rad] the grip actuator's kp in models/talon.xml and talon_lumped.xml
POINTS_PER_PAD = {"soft": 2, "lumped": 1}  # box pad on a block edge: its two ends; pad on a sphere: one


# ---------------------------------------------------------------------- loading
def test_missing_model_file_is_a_clear_error(tmp_path):
    """A model path that does not exist raises ModelError naming the field and the path."""
    path = tmp_path / "nope.xml"
    with pytest.raises(ModelError) as info:
        TalonSim(path)
    assert info.value.field == "model_path"
    assert info.value.value == str(path)
    assert "existing MJCF" in str(info.value)
    assert isinstance(info.value, TalonError)


def test_invalid_model_file_is_a_clear_error(tmp_path):
    """A file MuJoCo cannot compile raises ModelError quoting MuJoCo's first line."""
    path = tmp_path / "bad.xml"
    path.write_text("<mujoco><worldbody><body><geom type='box'/></wrong></worldbody></mujoco>")
    with pytest.raises(ModelError, match="valid MJCF") as info:
        TalonSim(path)
    assert info.value.field == "model_path"


def test_model_without_pads_lists_the_geoms_it_has(tmp_path):
    """A model lacking the talon's pads is rejected with the geom names it does have."""
    path = tmp_path / "box.xml"
    path.write_text(
        """<mujoco><worldbody><body name="block"><freejoint/>
        <geom name="cube" type="box" size="0.1 0.1 0.1"/></body></worldbody></mujoco>"""
    )
    with pytest.raises(ModelError) as info:
        TalonSim(path)
    assert info.value.field == "geom 'thumb_inner_pad'"
    assert "'cube'" in str(info.value)


def _scene_copy(tmp_path: Path, old: str, new: str) -> Path:
    """The paper's soft-contact scene with one text substitution, next to a copy of the hand."""
    shutil.copy(MODELS_DIR / "talon.xml", tmp_path / "talon.xml")
    text = SOFT_MODEL.read_text()
    assert old in text
    path = tmp_path / "scene.xml"
    path.write_text(text.replace(old, new))
    return path


def test_block_that_falls_raises_grasp_lost(tmp_path):
    """A scene whose block starts clear of the pads (3 cm out) makes settle raise GraspLostError."""
    path = _scene_copy(tmp_path, "0 0.0805 0 1 0 0 0", "0 0.1105 0 1 0 0 0")
    sim = TalonSim(path)
    with pytest.raises(GraspLostError) as info:
        sim.settle(1.0)
    assert info.value.field == "block displacement"
    assert sim.time < 1.0, "settle stops as soon as the block is lost"


@pytest.mark.parametrize("contact_model", list(CONTACT_MODELS))
def test_opening_the_hand_drops_the_block(contact_model):
    """Opening the grip below contact lets the block fall, reported as GraspLostError."""
    sim = TalonSim(contact_model=contact_model)
    sim.set_grip(0.3)
    with pytest.raises(GraspLostError, match="fell out"):
        sim.settle(1.0)


def test_bad_options_are_config_errors():
    """Out-of-range options raise ConfigError naming the option and the allowed range."""
    with pytest.raises(ConfigError, match="pad_stiffness"):
        TalonSim(pad_stiffness=-1.0)
    with pytest.raises(ConfigError, match="wrench_source"):
        TalonSim(wrench_source="guess")
    with pytest.raises(ConfigError, match="contact_model: got stiff; must be one of: lumped, soft"):
        TalonSim(contact_model="stiff")
    with pytest.raises(ConfigError, match="contact_model"):
        TalonSim(SOFT_MODEL, contact_model="soft")
    sim = TalonSim()
    with pytest.raises(ConfigError, match=r"range \[0.0, 1.4\]"):
        sim.set_grip(2.0)
    with pytest.raises(ConfigError, match="disturbance"):
        sim.set_disturbance([1.0, 2.0])
    with pytest.raises(ConfigError, match="seconds"):
        sim.settle(-1.0)
    with pytest.raises(ConfigError, match="moving_average"):
        SensorModel(moving_average=0)
    with pytest.raises(ConfigError, match="force_noise"):
        SensorModel(force_noise=-0.1)


# ---------------------------------------------------------------------- contacts
def test_pad_contacts_follow_the_papers_conventions(settled):
    """Each pad pushes the block (force . inward normal > 0), inside its friction cone."""
    for c in settled.pad_contacts():
        assert np.linalg.norm(c.normal) == pytest.approx(1.0)
        assert c.normal_force > 0.0
        assert np.linalg.norm(c.tangential_force) <= c.friction * c.normal_force * (1 + 1e-6)
        assert c.friction == pytest.approx(0.78)
        assert c.points == POINTS_PER_PAD[settled.contact_model]


def test_aggregated_force_is_the_sum_of_mujocos_points(settled):
    """Summed pad forces equal the total contact force MuJoCo applies to the block (cfrc_ext)."""
    m, d = settled.model, settled.data
    mujoco.mj_rnePostConstraint(m, d)
    b = settled.ids.block_body
    # cfrc_ext: [torque, force] about the subtree COM of the world, world frame, on the body.
    total = sum(c.force for c in settled.pad_contacts())
    np.testing.assert_allclose(d.cfrc_ext[b, 3:], total, atol=1e-9)


def _pads_by_point_loop(sim: TalonSim) -> dict[int, dict[str, np.ndarray | float]]:
    """The per-pad aggregation of the module docstring of talon.contacts, written out as a loop over
    MuJoCo's points with mj_contactForce (the reference of the reader's compiled loop)."""
    m, d = sim.model, sim.data
    pad_of = {g: i for i, g in enumerate(sim.ids.pads)}
    block = set(sim.ids.block_geoms)
    out: dict[int, dict] = {}
    buf = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        g0, g1 = int(c.geom[0]), int(c.geom[1])
        if c.efc_address < 0:
            continue
        if g0 in pad_of and g1 in block:
            pad, side = pad_of[g0], 1.0
        elif g1 in pad_of and g0 in block:
            pad, side = pad_of[g1], -1.0
        else:
            continue
        mujoco.mj_contactForce(m, d, i, buf)
        frame = side * c.frame.reshape(3, 3)
        fn = max(buf[0], 0.0)
        e = out.setdefault(pad, {"force": np.zeros(3), "fp": np.zeros(3), "fnrm": np.zeros(3), "fn": 0.0, "n": 0})
        e["force"] += buf[:3] @ frame
        e["fp"] += fn * c.pos
        e["fnrm"] += fn * frame[0]
        e["fn"] += fn
        e["n"] += 1
        e["friction"] = float(c.friction[0])
    return {p: e for p, e in out.items() if e["fn"] > 1e-9}


READER_ATOL = 1e-12  # [N], [m], [-] compiled aggregation vs the loop (same sums, maybe rounded in another order)


@pytest.mark.parametrize("cone", ["elliptic", "pyramidal"])
@pytest.mark.parametrize("contact_model", list(CONTACT_MODELS))
def test_reader_matches_a_loop_over_mujocos_points(contact_model, cone, tmp_path):
    """Every pad's force, centroid, normal, friction and point count equal a plain loop over MuJoCo's
    points under a disturbance (elliptic cones read efc_force; pyramids go through mj_contactForce)."""
    path = MODELS_DIR / CONTACT_MODELS[contact_model]
    if cone == "pyramidal":
        text = path.read_text()
        assert 'cone="elliptic"' in text
        for f in path.parent.glob("*.xml"):
            shutil.copy(f, tmp_path / f.name)
        path = tmp_path / path.name
        path.write_text(text.replace('cone="elliptic"', 'cone="pyramidal"'))
    sim = TalonSim(path)
    sim.settle(0.3)
    sim.set_disturbance([1.0, 2.0, 0.5, 0.01, 0.0, 0.01])
    sim.step(30)
    arrays = sim.contact_reader.read_arrays(sim.data)
    ref = _pads_by_point_loop(sim)
    assert arrays.index.tolist() == sorted(ref)
    assert arrays.checked
    for row, p in enumerate(arrays.index.tolist()):
        e = ref[p]
        np.testing.assert_allclose(arrays.force[row], e["force"], atol=READER_ATOL)
        np.testing.assert_allclose(arrays.position[row], e["fp"] / e["fn"], atol=READER_ATOL)
        np.testing.assert_allclose(arrays.normal[row], e["fnrm"] / np.linalg.norm(e["fnrm"]), atol=READER_ATOL)
        assert arrays.friction[row] == e["friction"]
        assert arrays.points[row] == e["n"]
    with pytest.raises(ValueError, match="read-only"):
        arrays.force[0, 0] = 0.0


FLIP_FORCE_TOL = 0.01  # [N] same grasp simulated with the contact geoms in the other order
# [m] the reordered model is a slightly different simulation (bodies and geoms in another order
# change the solver's sweep): 12 um apart after the settle with MuJoCo 4.1, against 1 mm pads.
FLIP_POSITION_TOL = 5e-5


def test_contacts_do_not_depend_on_mujocos_geom_order(tmp_path):
    """With the block as geom[0] of every contact (block defined first), pads read the same."""
    shutil.copy(MODELS_DIR / "talon.xml", tmp_path / "talon.xml")
    include = '  <include file="talon.xml"/>\n'
    text = SOFT_MODEL.read_text().replace(include, "").replace("  <keyframe>", include + "  <keyframe>")
    hand_q = "0.6108652382 -0.6108652382 -0.6108652382"
    text = text.replace(f'qpos="{hand_q} 0 0.0805 0 1 0 0 0"', f'qpos="0 0.0805 0 1 0 0 0 {hand_q}"')
    (tmp_path / "flipped.xml").write_text(text)
    usual, flipped = TalonSim(contact_model="soft"), TalonSim(tmp_path / "flipped.xml")
    usual.settle(0.5)
    flipped.settle(0.5)
    block = set(flipped.ids.block_geoms)
    assert all(int(g[0]) in block for g in flipped.data.contact.geom[: flipped.data.ncon])
    for a, b in zip(usual.pad_contacts(), flipped.pad_contacts(), strict=True):
        assert a.pad == b.pad
        np.testing.assert_allclose(b.force, a.force, atol=FLIP_FORCE_TOL)
        np.testing.assert_allclose(b.position, a.position, atol=FLIP_POSITION_TOL)
        np.testing.assert_allclose(b.normal, a.normal, atol=1e-6)


@pytest.mark.parametrize("contact_model", list(CONTACT_MODELS))
def test_inactive_pads_are_skipped(contact_model):
    """With the block pulled off the thumb, only the finger pads are reported."""
    sim = TalonSim(contact_model=contact_model)
    sim.settle(0.1)
    sim.set_disturbance([6.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # pull towards the fingers
    sim.set_grip(0.55)  # and open the hand a little
    sim.step(50)
    names = [c.pad for c in sim.pad_contacts()]
    assert "thumb_inner_pad" not in names and "thumb_outer_pad" not in names
    assert all(name.startswith("finger") for name in names)


# ---------------------------------------------------------------------- Jacobian
def test_coupling_column_is_minus_one_for_the_fingers(settled):
    """C = (1, -1, -1) on the thumb and finger dofs, zero on the block's (and the pads' slides)."""
    C = settled.coupling_column()
    np.testing.assert_array_equal(C[list(settled.ids.dofs)], [1.0, -1.0, -1.0])
    assert np.count_nonzero(C) == 3


def test_coupled_jacobian_matches_finite_differences(settled):
    """J (3n x 1) equals the central difference of each pad's material point along the coupled DOF."""
    m, ids = settled.model, settled.ids
    contacts = settled.pad_contacts()
    J = settled.hand_jacobian(contacts)
    assert J.shape == (18, 1)
    d = mujoco.MjData(m)
    d.qpos[:] = settled.data.qpos
    mujoco.mj_kinematics(m, d)
    local = []
    for c in contacts:
        b = ids.pad_bodies[c.index]
        local.append(d.xmat[b].reshape(3, 3).T @ (c.position - d.xpos[b]))
    q0 = settled.data.qpos[list(ids.qpos)].copy()

    def points(dq: float) -> np.ndarray:
        # Along the model's coupling: the thumb by +dq, the fingers by -dq (q_finger = -q_thumb).
        d.qpos[list(ids.qpos)] = q0 + np.array([dq, -dq, -dq])
        mujoco.mj_kinematics(m, d)
        return np.concatenate(
            [
                d.xpos[ids.pad_bodies[c.index]] + d.xmat[ids.pad_bodies[c.index]].reshape(3, 3) @ p
                for c, p in zip(contacts, local, strict=True)
            ]
        )

    fd = (points(FD_STEP) - points(-FD_STEP)) / (2 * FD_STEP)
    np.testing.assert_allclose(J[:, 0], fd, atol=JACOBIAN_TOL)


def test_jacobian_closes_the_hand(settled):
    """Closing the coupled DOF moves every pad into the block (J_i . n_i > 0)."""
    contacts = settled.pad_contacts()
    J = settled.hand_jacobian(contacts).reshape(-1, 3)
    assert all(J[i] @ c.normal > 0 for i, c in enumerate(contacts))


# ---------------------------------------------------------------------- stiffness
def test_pad_stiffness_matches_force_over_penetration():
    """MuJoCo's measured pad stiffness equals Δ normal force / Δ penetration under a small push."""
    sim = TalonSim(contact_model="soft")
    sim.settle(SETTLE_SECONDS)
    before = sim.pad_contacts()
    sim.set_disturbance([-2.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    sim.settle(SETTLE_SECONDS)
    after = sim.pad_contacts()
    for b, a in zip(before, after, strict=True):
        dpen = a.penetration - b.penetration
        dfn = a.normal_force - b.normal_force
        assert abs(dpen) > 1e-8, "the push must change every pad's load"
        assert dfn / dpen == pytest.approx(0.5 * (a.stiffness + b.stiffness), rel=STIFFNESS_RTOL)
        print(f"\n{a.pad}: measured {a.stiffness:.4g} N/m, finite difference {dfn / dpen:.4g} N/m")


def test_servo_stiffness_is_the_actuators_gain(settled):
    """R_q equals minus the derivative of the actuator torque with the thumb angle (and kp)."""
    m = settled.model
    d = mujoco.MjData(m)
    d.qpos[:] = settled.data.qpos
    d.ctrl[:] = settled.data.ctrl
    a, q = settled.ids.actuator, settled.ids.qpos[0]

    def torque(dq: float) -> float:
        d.qpos[q] = settled.data.qpos[q] + dq
        mujoco.mj_forward(m, d)
        return float(d.actuator_force[a])

    fd = -(torque(FD_STEP) - torque(-FD_STEP)) / (2 * FD_STEP)
    assert settled.servo_stiffness() == pytest.approx(fd, rel=SERVO_RTOL)
    assert settled.servo_stiffness() == pytest.approx(PAPER_SERVO_KP)


# ---------------------------------------------------------------------- wrenches
@pytest.mark.parametrize("contact_model", list(CONTACT_MODELS))
def test_known_and_estimated_wrench_agree_at_rest(contact_model):
    """Under a held disturbance, -G t from the contact forces equals gravity plus disturbance."""
    sim = TalonSim(contact_model=contact_model)
    disturbance = np.array([1.0, -1.5, 0.5, 0.0, 0.0, 0.02])
    sim.set_disturbance(disturbance)
    sim.settle(SETTLE_SECONDS)
    known = sim.known_wrench()
    np.testing.assert_allclose(known[:3], [9.81 + 1.0, -1.5, 0.5])
    np.testing.assert_allclose(known[3:], disturbance[3:])
    est = sim.estimated_wrench()
    np.testing.assert_allclose(est[:3], known[:3], atol=WRENCH_FORCE_TOL)
    np.testing.assert_allclose(est[3:], known[3:], atol=WRENCH_MOMENT_TOL)


# ---------------------------------------------------------------------- sensor model
def _contacts(settled):
    return settled.pad_contacts()


def test_ground_truth_sensor_is_the_simulation(settled):
    """The default sensor reports the simulated contacts unchanged."""
    assert SensorModel().ground_truth
    truth = _contacts(settled)
    sensed = Sensor().reading(truth)
    for t, s in zip(truth, sensed, strict=True):
        np.testing.assert_array_equal(t.force, s.force)
        np.testing.assert_array_equal(t.position, s.position)


def test_in_plane_sensor_drops_the_out_of_plane_force(settled):
    """An in-plane sensor reports the force projected on the finger plane (z = 0), xy exact."""
    truth = _contacts(settled)
    with_z = [type(c)(**{**c.__dict__, "force": c.force + [0.0, 0.0, 0.3]}) for c in truth]
    sensed = Sensor(SensorModel(in_plane_only=True)).reading(with_z)
    for t, s in zip(with_z, sensed, strict=True):
        assert s.force[2] == 0.0
        np.testing.assert_array_equal(s.force[:2], t.force[:2])


def test_noise_is_seeded_and_has_the_configured_spread(settled):
    """Force and position noise are reproducible from the seed, with the configured std;
    position noise stays tangent to the pad."""
    truth = _contacts(settled)
    model = SensorModel(force_noise=0.05, position_noise=0.001, seed=7)
    a, b = Sensor(model), Sensor(model)
    df, dp, dn = [], [], []
    for _ in range(100):
        ra, rb = a.reading(truth), b.reading(truth)
        for t, x, y in zip(truth, ra, rb, strict=True):
            np.testing.assert_array_equal(x.force, y.force)
            df.append(x.force - t.force)
            dp.append(x.position - t.position)
            dn.append((x.position - t.position) @ t.normal)
    assert np.std(df) == pytest.approx(0.05, rel=NOISE_RTOL)
    # 2 tangent directions with std 1 mm each: E|dp|^2 = 2 (1 mm)^2.
    assert np.sqrt(np.mean(np.sum(np.square(dp), axis=1) / 2)) == pytest.approx(0.001, rel=NOISE_RTOL)
    np.testing.assert_allclose(dn, 0.0, atol=1e-15)


def test_moving_average_reduces_noise_by_sqrt_n():
    """A 16-step moving average of white force noise has 1/4 of its standard deviation."""
    window = 16
    sim = TalonSim(sensor=SensorModel(force_noise=0.1, moving_average=window), seed=3)
    sim.settle(0.2)
    errors = []
    for _ in range(40):
        sim.step(window)  # disjoint windows: independent averages
        truth = {c.index: c.force for c in sim.pad_contacts()}
        errors += [c.force - truth[c.index] for c in sim.sensed_contacts()]
    assert np.std(errors) == pytest.approx(0.1 / np.sqrt(window), rel=2 * NOISE_RTOL)


# ---------------------------------------------------------------------- snapshot
def _contact_frames(normals: np.ndarray) -> np.ndarray:
    frames = []
    for n in normals:
        h = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
        t1 = np.cross(n, h)
        t1 /= np.linalg.norm(t1)
        frames.append(np.column_stack([t1, np.cross(n, t1), n]))
    return np.array(frames)  # (n, 3, 3), columns x, y, z = normal


def _rank(A: np.ndarray) -> int:
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > RANK_RTOL * max(s.max(initial=0.0), 1e-300)))


SNAPSHOT_RTOL = 1e-14  # [-] snapshot of the reader's arrays vs the validated copy (its normals renormalised)


def test_snapshot_of_checked_arrays_is_the_validated_one(settled):
    """The snapshot built without validation equals the engine's validated copy of it, field by
    field, under a disturbance; every array is read-only."""
    settled.set_disturbance([1.0, -2.0, 0.5, 0.01, -0.01, 0.02])
    settled.step(20)
    try:
        snap = settled.snapshot()
        validated = GraspSnapshot(**{f.name: getattr(snap, f.name) for f in dataclasses.fields(GraspSnapshot)})
    finally:
        settled.set_disturbance(np.zeros(6))
    for f in dataclasses.fields(GraspSnapshot):
        a, b = getattr(snap, f.name), getattr(validated, f.name)
        if isinstance(b, np.ndarray):
            assert not a.flags.writeable, f.name
            np.testing.assert_allclose(a, b, rtol=SNAPSHOT_RTOL, atol=0.0, err_msg=f.name)
        else:
            assert a == b, f.name


def test_compiled_jacobian_is_mj_jacs(settled):
    """J C from the joints' axes and anchors equals mj_jac's Jacobian times C at every pad."""
    contacts = settled.sensed_contact_arrays()
    C = settled.coupling_column()
    J, finite = settled.bridge.hand_jacobian(contacts.index, contacts.position, C)
    assert finite
    np.testing.assert_allclose(J, settled.bridge.hand_jacobian_mj_jac(contacts.index, contacts.position, C), atol=1e-15)


def test_snapshot_of_a_diverged_state_is_a_clear_error():
    """A non-finite state is not trusted: the engine's validation names the field."""
    sim = TalonSim()
    sim.settle(0.05)
    sim.data.xanchor[:] = np.nan  # the joints' anchors, what the Jacobian is made of
    with pytest.raises(SnapshotError, match="hand_jacobian"):
        sim.snapshot()


def test_settled_snapshot_dimensions_are_the_papers(settled):
    """dim ker G = 12 and dim F_a = 1 for the settled grasp (paper, section 4)."""
    snap = settled.snapshot()
    n = snap.n_contacts
    R = _contact_frames(snap.normals)
    G = np.zeros((6, 3 * n))  # (6, 3n), G_i = [R_i; [c_i - o]x R_i]
    for i in range(n):
        r = snap.positions[i] - snap.reference_point
        rx = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        G[:3, 3 * i : 3 * i + 3] = R[i]
        G[3:, 3 * i : 3 * i + 3] = rx @ R[i]
    assert 3 * n - _rank(G) == 12
    J = np.vstack([R[i].T @ snap.hand_jacobian[3 * i : 3 * i + 3] for i in range(n)])  # (3n, 1)
    Ks = np.diag(np.concatenate([[k[0], k[0], k[1]] for k in snap.stiffness]))  # (3n, 3n)
    Rq = snap.joint_stiffness
    K = Ks - Ks @ J @ np.linalg.solve(J.T @ Ks @ J + Rq, J.T @ Ks)  # eq. 5
    GKR = K @ G.T @ np.linalg.inv(G @ K @ G.T)  # (3n, 6)
    Fa = (np.eye(3 * n) - GKR @ G) @ K @ J
    assert _rank(Fa) == 1


def test_snapshot_fields(settled):
    """Reference point = block COM, f_max = 20 N, R_q = kp, wrench = gravity, elliptic cones."""
    snap = settled.snapshot()
    assert isinstance(snap, GraspSnapshot)
    assert snap.n_contacts == 6 and snap.n_joints == 1
    np.testing.assert_allclose(snap.reference_point, settled.block_com())
    np.testing.assert_array_equal(snap.max_force, np.full(6, DEFAULT_MAX_FORCE))
    np.testing.assert_allclose(snap.joint_stiffness, [[PAPER_SERVO_KP]])
    np.testing.assert_allclose(snap.wrench, [9.81, 0, 0, 0, 0, 0])
    assert snap.friction_model == "elliptic"
    np.testing.assert_allclose(snap.stiffness[:, 0], snap.stiffness[:, 1])
    if settled.contact_model == "soft":
        assert np.all(snap.stiffness > 1e5)  # MuJoCo's contact, measured (see test_pad_stiffness_...)
    else:
        np.testing.assert_allclose(snap.stiffness, LUMPED_PAD_SPRING, rtol=1e-12)


def test_snapshot_options_rigid_and_configured_stiffness():
    """rigid_joints gives R_q = None; pad_stiffness sets every [k_t, k_n]."""
    sim = TalonSim(rigid_joints=True, pad_stiffness=1000.0, wrench_source="estimated")
    sim.settle(0.3)
    snap = sim.snapshot()
    assert snap.joint_stiffness is None
    np.testing.assert_array_equal(snap.stiffness, np.full((6, 2), 1000.0))
    np.testing.assert_allclose(snap.wrench, sim.estimated_wrench())


def test_snapshot_json_round_trip(settled, tmp_path):
    """A snapshot written to JSON reads back equal."""
    snap = settled.snapshot()
    path = tmp_path / "snap.json"
    snap.to_json(path)
    back = load_snapshot(path)
    np.testing.assert_allclose(back.positions, snap.positions)
    np.testing.assert_allclose(back.forces, snap.forces)
    np.testing.assert_allclose(back.hand_jacobian, snap.hand_jacobian)


# ---------------------------------------------------------------------- visualisation
def test_geometry_and_poses_are_consistent(settled):
    """geometry() and geom_poses() list the same geoms; pads' poses are MuJoCo's."""
    geoms = settled.geometry()
    pos, quat = settled.geom_poses()
    assert len(geoms) == pos.shape[0] == quat.shape[0]
    np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0)
    pads = [g for g in geoms if g["pad"] is not None]
    assert [g["name"] for g in pads] == list(PAD_NAMES)
    assert all(g["type"] == "box" for g in pads)
    mat = np.zeros(9)
    for row, g in enumerate(geoms):
        np.testing.assert_allclose(pos[row], settled.data.geom_xpos[g["geom_id"]])
        mujoco.mju_quat2Mat(mat, quat[row])
        np.testing.assert_allclose(mat, settled.data.geom_xmat[g["geom_id"]], atol=1e-12)
