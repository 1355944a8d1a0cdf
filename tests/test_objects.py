"""Object descriptions: the shipped files against the JSON Schema, the parser against the schema on
broken files, and the inserted objects' mass and inertia against closed forms."""

from __future__ import annotations

import copy
import json
import math
import tomllib
from pathlib import Path

import jsonschema
import mujoco
import numpy as np
import pytest

import talon
from talon.errors import ConfigError, ModelError
from talon.model import SOFT_MODEL
from talon.objects import ObjectDescription, insert_object, load_object, parse_object, shipped_objects

SCHEMA_PATH = Path(talon.__file__).parent / "data" / "object.schema.json"
MASS_RTOL = 1e-9
"""Relative tolerance of a mass or inertia against its closed form [-] (MuJoCo computes primitive
geoms' inertia in closed form too: only rounding remains)."""
MESH_RTOL = 1e-4
"""Relative tolerance of the mesh's volume against the prism's closed form [-]: prism.obj gives its
vertices to 1 um, 4e-5 of the 26 mm it spans in y."""
DENSITY = 1000.0  # [kg/m^3]


@pytest.fixture(scope="module")
def validator() -> jsonschema.Draft202012Validator:
    schema = json.loads(SCHEMA_PATH.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _table(name: str) -> dict:
    return tomllib.loads(shipped_objects()[name].read_text())


def test_the_shipped_objects_cover_every_shape(validator) -> None:
    shapes = set()
    for name, path in shipped_objects().items():
        table = tomllib.loads(path.read_text())
        validator.validate(table)
        obj = load_object(name)
        assert obj.name == name == path.stem
        shapes.add(obj.shape)
    assert shapes == {"box", "cylinder", "sphere", "ellipsoid", "capsule", "mesh"}
    assert sum(load_object(n).shape == "box" for n in shipped_objects()) >= 3


BROKEN = {
    "unknown key": lambda t: t.update(colour="red"),
    "no schema": lambda t: t.pop("schema"),
    "schema 2": lambda t: t.update(schema=2),
    "name not a string": lambda t: t.update(name=3),
    "empty name": lambda t: t.update(name=""),
    "bad shape": lambda t: t.update(shape="cone"),
    "size too short": lambda t: t.update(size=[0.05, 0.01]),
    "size not a list": lambda t: t.update(size=0.05),
    "negative size": lambda t: t.update(size=[0.05, -0.01, 0.06]),
    "size of strings": lambda t: t.update(size=["a", "b", "c"]),
    "mass and density": lambda t: t.update(density=1000.0),
    "neither mass nor density": lambda t: t.pop("mass"),
    "zero mass": lambda t: t.update(mass=0.0),
    "mass a string": lambda t: t.update(mass="1 kg"),
    "no friction": lambda t: t.pop("friction"),
    "negative friction": lambda t: t.update(friction=-0.5),
    "friction a bool": lambda t: t.update(friction=True),
    "vertices on a box": lambda t: t.update(vertices=[[0, 0, 0]] * 4),
    "mesh without file or vertices": lambda t: (t.update(shape="mesh"), t.pop("size")),
    "mesh with size": lambda t: t.update(shape="mesh", vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]),
    "too few vertices": lambda t: (t.update(shape="mesh", vertices=[[0, 0, 0]] * 3), t.pop("size")),
    "a vertex of two numbers": lambda t: (
        t.update(shape="mesh", vertices=[[0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]),
        t.pop("size"),
    ),
    "summary a number": lambda t: t.update(summary=1),
}


@pytest.mark.parametrize("case", BROKEN)
def test_the_parser_refuses_what_the_schema_refuses(validator, case: str) -> None:
    table = copy.deepcopy(_table("block-1kg"))
    BROKEN[case](table)
    assert not validator.is_valid(table), case
    with pytest.raises(ConfigError) as info:
        parse_object(table, "bad.toml")
    message = str(info.value)
    assert message.startswith("bad.toml: ") and "\n" not in message


def test_a_vertex_mesh_is_valid_for_both(validator) -> None:
    table = {"schema": 1, "name": "tet", "shape": "mesh", "mass": 0.1, "friction": 0.5,
             "vertices": [[0, 0, 0], [0.05, 0, 0], [0, 0.05, 0], [0, 0, 0.05]]}  # fmt: skip
    validator.validate(table)
    assert parse_object(table).vertices[1] == (0.05, 0.0, 0.0)


def test_load_object_names_what_is_shipped(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="block-1kg"):
        load_object("no-such-object")
    with pytest.raises(ConfigError, match="existing"):
        load_object(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("schema = 1\nname = \n")
    with pytest.raises(ConfigError, match="TOML"):
        load_object(bad)
    missing_mesh = tmp_path / "m.toml"
    missing_mesh.write_text('schema = 1\nname = "m"\nshape = "mesh"\nmesh = "none.obj"\nmass = 1.0\nfriction = 0.5\n')
    with pytest.raises(ConfigError, match="mesh"):
        load_object(missing_mesh)


def _compiled(obj: ObjectDescription, pose=(0.1, -0.2, 0.3, 1, 0, 0, 0)) -> tuple[mujoco.MjModel, int]:
    spec = mujoco.MjSpec()
    insert_object(spec, obj, body="object", pose=pose)
    model = spec.compile()
    return model, model.body("object").id


# Closed-form volumes [m^3] of MuJoCo's primitive shapes (size: half-sizes; radius, half-length).
VOLUMES = {
    "box": lambda s: 8 * s[0] * s[1] * s[2],
    "cylinder": lambda s: math.pi * s[0] ** 2 * 2 * s[1],
    "sphere": lambda s: 4 / 3 * math.pi * s[0] ** 3,
    "ellipsoid": lambda s: 4 / 3 * math.pi * s[0] * s[1] * s[2],
    "capsule": lambda s: math.pi * s[0] ** 2 * 2 * s[1] + 4 / 3 * math.pi * s[0] ** 3,
}
SIZES = {"box": (0.03, 0.02, 0.05), "cylinder": (0.025, 0.07), "sphere": (0.04,), "ellipsoid": (0.02, 0.03, 0.05),
         "capsule": (0.015, 0.04)}  # fmt: skip


@pytest.mark.parametrize("shape", VOLUMES)
def test_mass_is_density_times_volume(shape: str) -> None:
    obj = ObjectDescription(name=shape, shape=shape, size=SIZES[shape], friction=0.5, density=DENSITY)
    model, body = _compiled(obj)
    assert model.body_mass[body] == pytest.approx(DENSITY * VOLUMES[shape](SIZES[shape]), rel=MASS_RTOL)
    given = ObjectDescription(name=shape, shape=shape, size=SIZES[shape], friction=0.5, mass=0.37)
    assert _compiled(given)[0].body_mass[body] == pytest.approx(0.37, rel=MASS_RTOL)


def test_box_and_sphere_inertia_are_the_closed_forms() -> None:
    a, b, c = SIZES["box"]
    model, body = _compiled(ObjectDescription(name="b", shape="box", size=(a, b, c), friction=0.5, mass=2.0))
    expected = 2.0 / 3.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])  # m (2a)^2... / 12
    np.testing.assert_allclose(np.sort(model.body_inertia[body]), np.sort(expected), rtol=MASS_RTOL)
    (r,) = SIZES["sphere"]
    model, body = _compiled(ObjectDescription(name="s", shape="sphere", size=(r,), friction=0.5, mass=0.5))
    np.testing.assert_allclose(model.body_inertia[body], 2.0 / 5.0 * 0.5 * r * r * np.ones(3), rtol=MASS_RTOL)


def test_the_mesh_prism_has_the_prism_volume_and_its_centre_at_the_pose() -> None:
    obj = load_object("prism")
    r, h = 0.03, 0.05  # circumradius, half-length [m] (talon/objects/prism.obj)
    volume = 3 * math.sqrt(3) / 2 * r * r * 2 * h
    dense = ObjectDescription(name="p", shape="mesh", size=(), friction=0.5, density=DENSITY, mesh=obj.mesh)
    pose = (0.1, -0.2, 0.3, math.cos(0.3), 0.0, math.sin(0.3), 0.0)
    model, body = _compiled(dense, pose)
    assert model.body_mass[body] == pytest.approx(DENSITY * volume, rel=MESH_RTOL)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.xipos[body], pose[:3], atol=1e-12)


def test_the_shipped_block_is_the_talon_block() -> None:
    talon_model = mujoco.MjModel.from_xml_path(str(SOFT_MODEL))
    spec = mujoco.MjSpec.from_file(str(SOFT_MODEL))
    insert_object(spec, load_object("block-1kg"), body="block", pose=[0, 0.0805, 0, 1, 0, 0, 0], frame="palm")
    model = spec.compile()
    for m in (talon_model, model):
        assert m.geom("block").bodyid[0] == m.body("block").id
    old, new = talon_model.geom("block"), model.geom("block")
    for field in ("size", "friction", "solref", "solimp", "contype", "conaffinity", "condim", "type"):
        np.testing.assert_allclose(getattr(new, field), getattr(old, field), err_msg=field)
    b0, b1 = talon_model.body("block").id, model.body("block").id
    np.testing.assert_allclose(model.body_mass[b1], talon_model.body_mass[b0])
    np.testing.assert_allclose(model.body_inertia[b1], talon_model.body_inertia[b0], rtol=MASS_RTOL)
    np.testing.assert_allclose(model.key_qpos, talon_model.key_qpos)


def test_bad_poses_and_bodies_are_refused() -> None:
    spec = mujoco.MjSpec.from_file(str(SOFT_MODEL))
    with pytest.raises(ConfigError, match="pose"):
        insert_object(spec, load_object("sphere"), body="block", pose=[0, 0, 0])
    with pytest.raises(ModelError, match="free joint"):
        insert_object(spec, load_object("sphere"), body="thumb", pose=[0, 0, 0, 1, 0, 0, 0])
    with pytest.raises(ModelError, match="frame"):
        insert_object(spec, load_object("sphere"), body="block", pose=[0, 0, 0, 1, 0, 0, 0], frame="no_palm")


def test_the_object_friction_wins_at_the_contacts() -> None:
    """The pads' friction is 0.78; a contact takes the inserted object's (MuJoCo would take the larger)."""
    block = load_object("block-1kg")
    slippery = ObjectDescription(name="s", shape="box", size=block.size, friction=0.3, mass=1.0)
    spec = mujoco.MjSpec.from_file(str(SOFT_MODEL))
    insert_object(spec, slippery, body="block", pose=[0, 0.0805, 0, 1, 0, 0, 0], frame="palm")
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    assert data.ncon > 0
    np.testing.assert_allclose(data.contact.friction[:, 0], 0.3)


def test_a_new_free_body_takes_the_contact_parameters_of_like_geom() -> None:
    spec = mujoco.MjSpec.from_file(str(SOFT_MODEL))
    insert_object(spec, load_object("sphere"), body="ball", pose=[0, 0.3, 0, 1, 0, 0, 0], like_geom="thumb_inner_pad")
    model = spec.compile()
    np.testing.assert_allclose(model.geom("ball").solref, model.geom("thumb_inner_pad").solref)
    np.testing.assert_allclose(model.geom("ball").solimp, model.geom("thumb_inner_pad").solimp)
    assert model.body_mass[model.body("ball").id] == pytest.approx(1100.0 * VOLUMES["sphere"]((0.035,)), rel=MASS_RTOL)
