"""Grasp snapshot: validation messages (field, value, what is allowed) and the JSON round trip."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from grasps import paper_grasp_from_table, random_grasp, two_pinches

import robustness as rb

ROUNDTRIP_ATOL = 1e-12
"""Absolute tolerance of a JSON round trip on any stored number [SI unit of the field]."""


def base_dict() -> dict:
    """A valid snapshot in the file format (the two-pinch grasp, written out by hand)."""
    d = two_pinches().to_dict()
    for c in d["contacts"]:
        c["force"] = [float(x) for x in c["force"]]
    return d


def raises_snapshot_error(d: dict, field: str, value_text: str) -> rb.SnapshotError:
    """Assert from_dict(d) raises SnapshotError naming ``field`` and showing ``value_text``."""
    with pytest.raises(rb.SnapshotError) as info:
        rb.GraspSnapshot.from_dict(d)
    err = info.value
    msg = str(err)
    assert field in msg, f"field {field!r} not named in message {msg!r}"
    assert value_text in msg, f"value {value_text!r} not shown in message {msg!r}"
    assert err.field == field
    assert isinstance(err.allowed, str) and err.allowed
    return err


def test_error_hierarchy():
    """SnapshotError is a RobustnessError and a ValueError; MissingDataError a RobustnessError."""
    assert issubclass(rb.SnapshotError, rb.RobustnessError)
    assert issubclass(rb.SnapshotError, ValueError)
    assert issubclass(rb.MissingDataError, rb.RobustnessError)


def test_valid_dict_builds():
    """A well-formed file dict builds a snapshot with the given arrays and normalised normals."""
    d = base_dict()
    d["contacts"][0]["normal"] = [-3.0, 0.0, 0.0]  # not unit: must be normalised
    snap = rb.GraspSnapshot.from_dict(d)
    assert snap.positions.shape == (4, 3)
    np.testing.assert_allclose(np.linalg.norm(snap.normals, axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose(snap.normals[0], [-1.0, 0.0, 0.0], atol=1e-15)
    assert snap.hand_jacobian.shape == (12, 1)
    assert snap.joint_stiffness is None


def test_default_reference_point_is_centroid():
    """Without reference_point the moments are taken about the contact centroid."""
    d = base_dict()
    d["contacts"][0]["position"] = [0.07, 0.01, 0.02]
    del d["reference_point"]
    snap = rb.GraspSnapshot.from_dict(d)
    expected = np.mean([c["position"] for c in d["contacts"]], axis=0)
    np.testing.assert_allclose(snap.reference_point, expected, atol=1e-15)


def test_default_stiffness_is_one():
    """A contact without stiffness gets [1, 1]."""
    d = base_dict()
    for c in d["contacts"]:
        del c["stiffness"]
    snap = rb.GraspSnapshot.from_dict(d)
    np.testing.assert_array_equal(snap.stiffness, np.ones((4, 2)))


@pytest.mark.parametrize("key", ["position", "normal", "force"])
def test_nan_per_contact_vector(key):
    """NaN inside a contact vector names contacts[i].<key> and shows nan."""
    d = base_dict()
    d["contacts"][2][key] = [0.1, float("nan"), 0.0]
    raises_snapshot_error(d, f"contacts[2].{key}", "nan")


def test_inf_friction():
    """An infinite friction coefficient names contacts[1].friction and shows inf."""
    d = base_dict()
    d["contacts"][1]["friction"] = float("inf")
    raises_snapshot_error(d, "contacts[1].friction", "inf")


def test_nan_string_friction():
    """The string "NaN" as a friction is rejected (no silent NaN), naming the contact."""
    d = base_dict()
    d["contacts"][3]["friction"] = "NaN"
    with pytest.raises(rb.SnapshotError) as info:
        rb.GraspSnapshot.from_dict(d)
    assert "contacts[3].friction" in str(info.value)


def test_nan_top_level_wrench():
    """NaN in the wrench names the wrench field."""
    d = base_dict()
    d["wrench"] = [0, 0, float("nan"), 0, 0, 0]
    raises_snapshot_error(d, "wrench", "nan")


@pytest.mark.parametrize("mu", [0.0, -0.25])
def test_non_positive_friction(mu):
    """mu <= 0 names contacts[2].friction and shows the value."""
    d = base_dict()
    d["contacts"][2]["friction"] = mu
    raises_snapshot_error(d, "contacts[2].friction", repr(mu))


def test_zero_normal():
    """A zero normal names contacts[1].normal and shows the vector."""
    d = base_dict()
    d["contacts"][1]["normal"] = [0.0, 0.0, 0.0]
    raises_snapshot_error(d, "contacts[1].normal", "0.0")


def test_negative_stiffness():
    """A negative contact stiffness names contacts[3].stiffness and shows the value."""
    d = base_dict()
    d["contacts"][3]["stiffness"] = [100.0, -5.0]
    raises_snapshot_error(d, "contacts[3].stiffness", "-5.0")


def test_non_positive_max_force():
    """max_force <= 0 names contacts[0].max_force."""
    d = base_dict()
    d["contacts"][0]["max_force"] = -1.5
    raises_snapshot_error(d, "contacts[0].max_force", "-1.5")


def test_wrong_length_position():
    """A position with two numbers names contacts[1].position and shows it."""
    d = base_dict()
    d["contacts"][1]["position"] = [0.1, 0.2]
    raises_snapshot_error(d, "contacts[1].position", "0.2")


def test_wrong_length_stiffness():
    """A stiffness with three numbers names contacts[0].stiffness."""
    d = base_dict()
    d["contacts"][0]["stiffness"] = [1.0, 2.0, 3.0]
    raises_snapshot_error(d, "contacts[0].stiffness", "3.0")


def test_wrong_length_wrench():
    """A five-number wrench names the wrench field and what is allowed."""
    d = base_dict()
    d["wrench"] = [0.0, 0.0, 1.0, 0.0, 0.0]
    err = raises_snapshot_error(d, "wrench", "5")
    assert "6" in err.allowed


def test_wrong_rows_hand_jacobian():
    """A hand Jacobian without 3n rows names hand_jacobian."""
    d = base_dict()
    d["hand_jacobian"] = d["hand_jacobian"][:-1]
    with pytest.raises(rb.SnapshotError) as info:
        rb.GraspSnapshot.from_dict(d)
    assert "hand_jacobian" in str(info.value)
    assert "12" in str(info.value)  # 3n rows expected


def test_wrong_length_arrays_constructor():
    """Array constructor: normals with n-1 rows are rejected naming the normal field."""
    g = two_pinches()
    kw = g.kwargs()
    kw["normals"] = kw["normals"][:3]
    with pytest.raises(rb.SnapshotError) as info:
        rb.GraspSnapshot(**kw)
    assert "normal" in str(info.value)


def test_friction_length_constructor():
    """Array constructor: friction with the wrong number of entries is rejected."""
    kw = two_pinches().kwargs()
    kw["friction"] = np.array([0.5, 0.5])
    with pytest.raises(rb.SnapshotError) as info:
        rb.GraspSnapshot(**kw)
    assert "friction" in str(info.value)


def test_nan_constructor_names_contact():
    """Array constructor: NaN in forces[2] names contacts[2].force."""
    kw = two_pinches().kwargs()
    forces = kw["forces"].copy()
    forces[2, 1] = np.nan
    kw["forces"] = forces
    with pytest.raises(rb.SnapshotError) as info:
        rb.GraspSnapshot(**kw)
    assert "contacts[2].force" in str(info.value)
    assert "nan" in str(info.value)


def test_non_symmetric_joint_stiffness():
    """A non-symmetric R_q names joint_stiffness and shows its entries."""
    g = random_grasp(1, 4, q=2)
    d = g.to_dict()
    d["joint_stiffness"] = [[2.0, 0.7], [0.1, 3.0]]
    err = raises_snapshot_error(d, "joint_stiffness", "0.7")
    assert "symmetric" in str(err)


def test_indefinite_joint_stiffness():
    """A symmetric indefinite R_q names joint_stiffness and says positive definite."""
    g = random_grasp(1, 4, q=2)
    d = g.to_dict()
    d["joint_stiffness"] = [[1.0, 2.0], [2.0, 1.0]]  # eigenvalues 3, -1
    err = raises_snapshot_error(d, "joint_stiffness", "2.0")
    assert "definite" in str(err)


def test_wrong_shape_joint_stiffness():
    """A 1x1 R_q with q = 2 joints names joint_stiffness."""
    d = random_grasp(1, 4, q=2).to_dict()
    d["joint_stiffness"] = [[5.0]]
    with pytest.raises(rb.SnapshotError) as info:
        rb.GraspSnapshot.from_dict(d)
    assert "joint_stiffness" in str(info.value)


def test_unknown_top_level_field():
    """An unknown top-level field is an error naming it and its value, and listing allowed ones."""
    d = base_dict()
    d["colour"] = "blue"
    err = raises_snapshot_error(d, "colour", "blue")
    assert "contacts" in err.allowed


def test_unknown_contact_field():
    """An unknown per-contact field names contacts[i].<field> and its value."""
    d = base_dict()
    d["contacts"][2]["pressure"] = 3.25
    err = raises_snapshot_error(d, "contacts[2].pressure", "3.25")
    assert "friction" in err.allowed


def test_unknown_friction_model():
    """An unknown friction model names friction_model and lists the models."""
    d = base_dict()
    d["friction_model"] = "conical"
    err = raises_snapshot_error(d, "friction_model", "conical")
    assert "elliptic" in err.allowed and "pyramidal" in err.allowed


@pytest.mark.parametrize("sides", [2, 0, 3.5, True])
def test_bad_pyramid_sides(sides):
    """pyramid_sides must be an integer >= 3."""
    d = base_dict()
    d["friction_model"] = "pyramidal"
    d["pyramid_sides"] = sides
    with pytest.raises(rb.SnapshotError) as info:
        rb.GraspSnapshot.from_dict(d)
    assert "pyramid_sides" in str(info.value)


def test_missing_required_contact_field():
    """A contact without friction names contacts[1].friction."""
    d = base_dict()
    del d["contacts"][1]["friction"]
    with pytest.raises(rb.SnapshotError) as info:
        rb.GraspSnapshot.from_dict(d)
    assert "contacts[1].friction" in str(info.value)


def test_not_an_object():
    """A top level that is a list is rejected."""
    with pytest.raises(rb.SnapshotError):
        rb.GraspSnapshot.from_dict([1, 2, 3])


def assert_same_snapshot(a: rb.GraspSnapshot, b: rb.GraspSnapshot) -> None:
    for name in (
        "positions",
        "normals",
        "forces",
        "friction",
        "max_force",
        "stiffness",
        "reference_point",
        "hand_jacobian",
        "joint_stiffness",
        "wrench",
        "wrench_scale",
    ):
        x, y = getattr(a, name), getattr(b, name)
        if x is None or y is None:
            assert x is None and y is None, name
        else:
            np.testing.assert_allclose(x, y, atol=ROUNDTRIP_ATOL, err_msg=name)
    assert a.friction_model == b.friction_model
    if a.friction_model == "pyramidal":
        assert a.pyramid_sides == b.pyramid_sides


@pytest.mark.parametrize("seed", [0, 1])
def test_json_roundtrip_file(tmp_path, seed):
    """to_json(path) then load_snapshot(path) gives back the same snapshot."""
    g = random_grasp(seed, 5, q=2, rigid=False, wrench_scale=True)
    kw = g.kwargs()
    kw["wrench"] = np.array([0.5, -1.0, 2.0, 0.01, 0.02, -0.03])
    snap = rb.GraspSnapshot(**kw)
    path = tmp_path / "snap.json"
    snap.to_json(path)
    back = rb.load_snapshot(path)
    assert_same_snapshot(snap, back)


def test_dict_roundtrip_pyramidal_strict_json():
    """from_dict(to_dict()) is the identity, and to_dict is strict JSON (no NaN/inf)."""
    snap = rb.GraspSnapshot(**two_pinches().kwargs(), friction_model="pyramidal", pyramid_sides=7)
    d = snap.to_dict()
    text = json.dumps(d, allow_nan=False)
    back = rb.GraspSnapshot.from_dict(json.loads(text))
    assert_same_snapshot(snap, back)
    assert back.pyramid_sides == 7


def test_roundtrip_without_max_force():
    """A snapshot without max_force stays without it through JSON."""
    kw = two_pinches().kwargs()
    kw["max_force"] = None
    snap = rb.GraspSnapshot(**kw)
    back = rb.GraspSnapshot.from_dict(json.loads(snap.to_json()))
    assert back.max_force is None


def test_paper_grasp_data_matches_table():
    """The shipped paper grasp equals the grasp rebuilt from measures.md's table."""
    snap = rb.load_snapshot(rb.paper_grasp_path())
    ref = paper_grasp_from_table()
    np.testing.assert_allclose(snap.positions, ref.positions, atol=1e-12)
    np.testing.assert_allclose(snap.normals, ref.normals, atol=1e-12)
    np.testing.assert_allclose(snap.forces, ref.forces, atol=1e-9)
    np.testing.assert_allclose(snap.hand_jacobian, ref.hand_jacobian, atol=1e-12)
    np.testing.assert_allclose(snap.reference_point, ref.reference_point, atol=1e-12)
    np.testing.assert_allclose(snap.max_force, 20.0)
    np.testing.assert_allclose(snap.friction, 0.78)
    assert snap.joint_stiffness is None
    # the forces balance the 1 kg block's weight along +x (measures.md: -10.04 N)
    assert math.isclose(snap.forces[:, 0].sum(), -10.04, abs_tol=0.005)


def test_replace_validates():
    """replace() returns a validated copy: a bad new value raises SnapshotError."""
    snap = rb.GraspSnapshot(**two_pinches().kwargs())
    other = snap.replace(friction=np.full(4, 0.3))
    np.testing.assert_array_equal(other.friction, 0.3)
    np.testing.assert_array_equal(snap.friction, 0.8)
    with pytest.raises(rb.SnapshotError):
        snap.replace(friction=np.array([0.3, 0.3, -1.0, 0.3]))


def test_load_missing_file(tmp_path):
    """load_snapshot of a missing file raises SnapshotError (not a bare OSError)."""
    with pytest.raises(rb.SnapshotError) as info:
        rb.load_snapshot(tmp_path / "nope.json")
    assert "nope.json" in str(info.value)


def test_load_not_json(tmp_path):
    """load_snapshot of a non-JSON file raises SnapshotError."""
    p = tmp_path / "bad.json"
    p.write_text("{not json")
    with pytest.raises(rb.SnapshotError):
        rb.load_snapshot(p)


def test_from_dict_does_not_mutate_input():
    """from_dict leaves its input dict unchanged."""
    d = base_dict()
    before = copy.deepcopy(d)
    rb.GraspSnapshot.from_dict(d)
    assert d == before


def test_empty_contact_list_is_handled():
    """No contacts: either rejected as a SnapshotError naming contacts, or analysed as "not
    immobilised" (None values with a reason) -- never a bare numpy error."""
    try:
        snap = rb.GraspSnapshot.from_dict({"contacts": []})
    except rb.SnapshotError as err:
        assert "contacts" in str(err)
        return
    a = rb.analyze(snap)
    assert a.cr.value is None and a.cr.reason


def _all_fields(snap: rb.GraspSnapshot) -> dict:
    """Every field of ``snap`` by name (what ``GraspSnapshot.build`` takes)."""
    import dataclasses

    return {f.name: getattr(snap, f.name) for f in dataclasses.fields(snap)}


def test_build_without_skip_checks_is_the_constructor():
    """build(..., skip_checks=False) validates and copies, as GraspSnapshot(...) does."""
    snap = rb.GraspSnapshot(**two_pinches().kwargs())
    fields = _all_fields(snap)
    built = rb.GraspSnapshot.build(**fields)
    for name, value in fields.items():
        if isinstance(value, np.ndarray):
            assert getattr(built, name) is not value, name  # copied
            np.testing.assert_array_equal(getattr(built, name), value, err_msg=name)
        else:
            assert getattr(built, name) == value, name
    bad = dict(fields, friction=np.array([0.5, -1.0, 0.5, 0.5]))
    with pytest.raises(rb.SnapshotError, match=r"contacts\[1\]\.friction"):
        rb.GraspSnapshot.build(**bad)


def test_build_with_skip_checks_takes_the_fields_as_given():
    """skip_checks=True neither checks nor copies: the snapshot shares the caller's arrays."""
    snap = rb.GraspSnapshot(**two_pinches().kwargs())
    fields = _all_fields(snap)
    trusted = rb.GraspSnapshot.build(**fields, skip_checks=True)
    for name, value in fields.items():
        assert getattr(trusted, name) is value, name
    assert trusted.n_contacts == snap.n_contacts and trusted.n_joints == snap.n_joints
    assert rb.analyze(trusted).cr.value == rb.analyze(snap).cr.value
    with pytest.raises(TypeError):  # every field is required: a trusted caller gives them all
        rb.GraspSnapshot.build(positions=snap.positions, skip_checks=True)
