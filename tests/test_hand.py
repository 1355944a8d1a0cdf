"""Hand descriptions: the shipped ones validate against the schema, the parser refuses what the
schema refuses (one line naming the file and the key path), and the names resolve in the model."""

from __future__ import annotations

import copy
import json
import tomllib
from importlib import resources
from pathlib import Path

import jsonschema
import pytest

from talon.errors import ConfigError, ModelError
from talon.hand import (
    DEFAULT_HAND,
    HandDescription,
    load_hand,
    parse_hand,
    resolve_path,
    shipped_hand_path,
    shipped_hands,
)

SCHEMA = json.loads(resources.files("talon").joinpath("data/hand.schema.json").read_text(encoding="utf-8"))
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)


def _talon_document() -> dict:
    with shipped_hand_path(DEFAULT_HAND).open("rb") as f:
        return tomllib.load(f)


def test_the_schema_is_a_valid_2020_12_schema():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)


@pytest.mark.parametrize("name", shipped_hands())
def test_every_shipped_hand_validates_and_parses(name):
    """Each shipped file is valid by the schema and gives a description whose files exist."""
    path = shipped_hand_path(name)
    with path.open("rb") as f:
        doc = tomllib.load(f)
    VALIDATOR.validate(doc)
    hand = load_hand(name)
    assert isinstance(hand, HandDescription)
    assert hand.name == doc["name"]
    assert hand.model.is_file()
    assert hand.lumped_model is None or hand.lumped_model.is_file()
    assert len(hand.synergy.close) == len(hand.synergy.open) == len(hand.motors)


def test_the_talon_is_the_default_and_listed_first():
    assert shipped_hands()[0] == DEFAULT_HAND == load_hand(None).name
    assert load_hand("talon") is load_hand(None)  # parsed once


# Each edit makes a document the schema refuses; the parser must refuse it too, naming the key.
def _set(path: tuple, value):
    def edit(doc: dict) -> None:
        node = doc
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return edit


def _delete(path: tuple):
    def edit(doc: dict) -> None:
        node = doc
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]

    return edit


REFUSED = {
    "unknown top key": (_set(("colour",), "red"), "colour"),
    "unknown key in a table": (_set(("contacts", "pads"), ["a"]), "contacts.pads"),
    "unknown key in grasp": (_set(("grasp", "speed"), 1.0), "grasp.speed"),
    "unknown key in a motor": (lambda d: d["motors"][0].update(gain=3.0), "motors[0].gain"),
    "a geom name of the wrong type": (lambda d: d["contacts"]["geoms"].__setitem__(2, 3), "contacts.geoms[2]"),
    "an empty geom list": (_set(("contacts", "geoms"), []), "contacts.geoms"),
    "a repeated geom": (lambda d: d["contacts"]["geoms"].__setitem__(1, d["contacts"]["geoms"][0]), "geoms[1]"),
    "both geoms and bodies": (_set(("contacts", "bodies"), ["palm"]), "contacts"),
    "neither geoms nor bodies": (_delete(("contacts", "geoms")), "contacts"),
    "another format version": (_set(("schema",), 2), "schema"),
    "a name that is a number": (_set(("name",), 7), "name"),
    "no palm": (_delete(("palm",)), "palm"),
    "no motors": (_set(("motors",), []), "motors"),
    "a motor without an actuator": (_set(("motors",), [{}]), "motors[0].actuator"),
    "a synergy that is a string": (_set(("synergy", "close"), "1.0"), "synergy.close"),
    "a synergy entry that is a string": (_set(("synergy", "close"), ["x"]), "synergy.close[0]"),
    "a pose of six numbers": (_set(("object", "pose"), [0, 0, 0, 1, 0, 0]), "object.pose"),
    "a negative close speed": (_set(("grasp", "close_speed"), -0.5), "grasp.close_speed"),
    "a zero max close": (_set(("grasp", "max_close"), 0), "grasp.max_close"),
    "a gravity flag that is a number": (_set(("grasp", "gravity_on_after_close"), 1), "grasp.gravity_on_after_close"),
    "contacts that is a list": (_set(("contacts",), ["a"]), "contacts"),
}


@pytest.mark.parametrize("case", list(REFUSED))
def test_the_parser_refuses_what_the_schema_refuses(case, tmp_path):
    edit, key = REFUSED[case]
    doc = copy.deepcopy(_talon_document())
    edit(doc)
    assert not VALIDATOR.is_valid(doc), "the edit must make a document the schema refuses"
    source = tmp_path / "my_hand.toml"
    with pytest.raises(ConfigError) as info:
        parse_hand(doc, source, shipped_hand_path(DEFAULT_HAND).parent)
    message = str(info.value)
    assert "\n" not in message
    assert str(source) in message and key in message, message


def test_a_valid_edit_is_accepted_by_both(tmp_path):
    """Optional keys may go (summary, lumped_model, object, grasp, joint_labels) and contacts by
    bodies is an alternative: the schema and the parser both accept these."""
    doc = copy.deepcopy(_talon_document())
    for key in ("summary", "lumped_model", "object", "grasp", "joint_labels"):
        del doc[key]
    doc["contacts"] = {"bodies": ["thumb", "finger_a"]}
    assert VALIDATOR.is_valid(doc)
    hand = parse_hand(doc, tmp_path / "h.toml", shipped_hand_path(DEFAULT_HAND).parent)
    assert hand.contacts.bodies == ("thumb", "finger_a") and hand.contacts.geoms is None
    assert hand.lumped_model is None and hand.grasp.keyframe is None


def test_unknown_key_suggests_the_near_miss(tmp_path):
    doc = copy.deepcopy(_talon_document())
    doc["grasp"]["squeez"] = 0.1
    with pytest.raises(ConfigError, match="did you mean 'squeeze'"):
        parse_hand(doc, tmp_path / "h.toml", None)


def test_a_synergy_of_the_wrong_length_is_refused(tmp_path):
    """One entry per motor (the schema cannot say it; the parser does)."""
    doc = copy.deepcopy(_talon_document())
    doc["synergy"]["close"] = [1.0, 0.5]
    with pytest.raises(ConfigError, match=r"synergy\.close.*list of 1"):
        parse_hand(doc, tmp_path / "h.toml", None)


def test_names_and_files(tmp_path):
    with pytest.raises(ConfigError, match="did you mean 'talon'"):
        load_hand("talom")
    with pytest.raises(ConfigError, match="existing hand description"):
        load_hand(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [", encoding="utf-8")
    with pytest.raises(ConfigError, match="must be a TOML file") as info:
        load_hand(bad)
    assert str(bad) in str(info.value)


def test_paths_relative_to_the_file_and_in_packages(tmp_path):
    (tmp_path / "scene.xml").write_text("<mujoco/>", encoding="utf-8")
    assert resolve_path("scene.xml", tmp_path, "f: model") == tmp_path / "scene.xml"
    inside = resolve_path("package:talon.models/talon_scene.xml", None, "f: model")
    from talon.model import SOFT_MODEL

    assert inside.samefile(SOFT_MODEL)
    with pytest.raises(ConfigError, match="not installed"):
        resolve_path("package:no_such_package_xyz/a.xml", None, "f: model")
    with pytest.raises(ConfigError, match="existing file"):
        resolve_path("missing.xml", tmp_path, "f: model")


def test_a_description_copied_elsewhere_finds_its_files(tmp_path):
    """The talon's description works from any folder (its models are package paths)."""
    copy_path = tmp_path / "talon_copy.toml"
    copy_path.write_text(shipped_hand_path(DEFAULT_HAND).read_text(encoding="utf-8"), encoding="utf-8")
    assert load_hand(copy_path).model == load_hand("talon").model


# ---------------------------------------------------------------------- names in the model
def _talon_variant(tmp_path: Path, edit) -> Path:
    text = shipped_hand_path(DEFAULT_HAND).read_text(encoding="utf-8")
    path = tmp_path / "variant.toml"
    path.write_text(edit(text), encoding="utf-8")
    return path


def test_contacts_by_bodies_are_the_pads_in_body_order(tmp_path):
    """The soft talon's claw bodies hold exactly its two pads each (the only colliding geoms):
    ``contacts.bodies`` finds the same geoms, in the same order, as ``contacts.geoms``."""
    from talon.model import SOFT_MODEL, find_ids, load_model

    model = load_model(SOFT_MODEL)
    by_geoms = find_ids(model)
    path = _talon_variant(
        tmp_path,
        lambda t: (
            t.split("[contacts]")[0]
            + '[contacts]\nbodies = ["thumb", "finger_a", "finger_b"]\n'
            + "[[motors]]"
            + t.split("[[motors]]")[1]
        ),
    )
    by_bodies = find_ids(model, load_hand(path))
    assert by_bodies.pads == by_geoms.pads
    assert by_bodies.pad_names == by_geoms.pad_names


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            '"finger_a_outer_pad"',
            '"finger_a_outer_pod"',
            r"geom 'finger_a_outer_pod'.*contacts\.geoms\[3\].*finger_a_outer_pad",
        ),
        ('actuator = "grip"', 'actuator = "grab"', r"actuator 'grab'.*motors\[0\]\.actuator.*grip"),
        ('palm = "palm"', 'palm = "hand"', r"body 'hand'.*palm.*'palm'"),
        ('body = "block"', 'body = "brick"', r"body 'brick'.*object\.body"),
        ('"finger_a_outer_pad"', '"finger_a_inner_pad"', r"must not repeat"),
    ],
)
def test_a_name_the_model_lacks_is_one_line_listing_what_it_has(tmp_path, old, new, message):
    from talon.model import SOFT_MODEL, find_ids, load_model

    path = _talon_variant(tmp_path, lambda t: t.replace(old, new, 1))
    with pytest.raises((ModelError, ConfigError), match=message) as info:
        find_ids(load_model(SOFT_MODEL), load_hand(path))
    assert "\n" not in str(info.value)


def test_the_same_pad_twice_through_bodies_is_refused(tmp_path):
    """A body listed with a geom of it already listed: two descriptions of the same pad."""
    from talon.model import SOFT_MODEL, contact_geoms, load_model

    doc = copy.deepcopy(_talon_document())
    doc["contacts"] = {"bodies": ["thumb", "finger_a"]}
    hand = parse_hand(doc, tmp_path / "h.toml", shipped_hand_path(DEFAULT_HAND).parent)
    model = load_model(SOFT_MODEL)
    ids, names = contact_geoms(model, hand)
    assert len(ids) == 4
    from dataclasses import replace

    from talon.hand import Contacts

    twice = replace(hand, contacts=Contacts(bodies=("thumb", "thumb")))
    with pytest.raises(ConfigError):  # the parser refuses a repeated body ...
        parse_hand({**doc, "contacts": {"bodies": ["thumb", "thumb"]}}, tmp_path / "h.toml", None)
    with pytest.raises(ModelError, match="described twice"):  # ... and the model check a repeated geom
        contact_geoms(model, twice)
