"""The grasp file format's JSON Schema: shipped, printed by ``talon schema``, met by the example grasps,
and in agreement with the reader (``rb.load_snapshot``) on broken files."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest

import robustness as rb
from robustness.snapshot import PYRAMID_SIDES_RANGE
from talon.cli import main

SCHEMA_PATH = Path(rb.__file__).parent / "data" / "grasp_snapshot.schema.json"

# Two contacts of a pinch, every field given (a grasp need not be immobilised to be a valid file).
FULL = {
    "contacts": [
        {"position": [0.05, 0, 0], "normal": [-1, 0, 0], "force": [-5, 0, 2.45], "friction": 0.8,
         "max_force": 20, "stiffness": [1, 2]},
        {"position": [-0.05, 0, 0], "normal": [1, 0, 0], "force": [5, 0, 2.45], "friction": 0.8,
         "max_force": 20, "stiffness": [1, 2]},
    ],
    "reference_point": [0, 0, 0],
    "hand_jacobian": [[-1, 0], [0, 0], [0, 0], [1, 0], [0, 0], [0, 1]],
    "joint_stiffness": [[2, 0.5], [0.5, 1]],
    "wrench": [0, 0, -4.9, 0, 0, 0],
    "wrench_scale": [1, 1, 1, 0.1, 0.1, 0.1],
    "friction_model": "pyramidal",
    "pyramid_sides": 6,
    "characteristic_length": 0.05,
}  # fmt: skip


@pytest.fixture(scope="module")
def validator():
    schema = json.loads(SCHEMA_PATH.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _loads(tmp_path: Path, data) -> bool:
    """Whether ``rb.load_snapshot`` accepts ``data`` written as a file (``False``: a SnapshotError)."""
    path = tmp_path / "grasp.json"
    path.write_text(json.dumps(data))
    try:
        rb.load_snapshot(path)
    except rb.SnapshotError:
        return False
    return True


def test_talon_schema_prints_the_shipped_schema(capsys):
    """``talon schema`` prints the file shipped in the package, a draft 2020-12 schema; ``--path``
    prints where it is."""
    assert main(["schema"]) == 0
    out = capsys.readouterr().out
    assert out == SCHEMA_PATH.read_text()
    schema = json.loads(out)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(schema)
    assert main(["schema", "--path"]) == 0
    assert Path(capsys.readouterr().out.strip()).samefile(SCHEMA_PATH)


def test_schema_names_every_key_of_the_format(validator):
    """Every top-level and per-contact key the writer can produce is described, with a unit or range."""
    props = validator.schema["properties"]
    contact = props["contacts"]["items"]["properties"]
    written = rb.GraspSnapshot.from_dict(FULL).to_dict()
    assert set(written) <= set(props) and set(written["contacts"][0]) <= set(contact)
    assert set(props) == set(FULL) and set(contact) == set(FULL["contacts"][0])
    for name, spec in [*props.items(), *contact.items()]:
        assert spec.get("description"), name


def test_shipped_and_written_grasps_validate(validator, tmp_path, paper_snapshot):
    """The paper grasp shipped with the package, snapshots written by ``GraspSnapshot.to_json`` (the
    paper grasp, every field given, the fewest fields) and hand-written variants validate, and the
    reader accepts each."""
    paper = json.loads(rb.paper_grasp_path().read_text())
    minimal = {"contacts": [{k: c[k] for k in ("position", "normal", "force", "friction")} for c in FULL["contacts"]]}
    nulls = dict(
        minimal, reference_point=None, hand_jacobian=None, joint_stiffness=None, wrench=None, wrench_scale=None,
        characteristic_length=None, contacts=[dict(c, max_force=None) for c in minimal["contacts"]],
    )  # fmt: skip
    no_joint = dict(minimal, hand_jacobian=[], joint_stiffness=[])
    written = []
    for snap in (paper_snapshot, rb.GraspSnapshot.from_dict(FULL), rb.GraspSnapshot.from_dict(minimal)):
        path = tmp_path / "written.json"
        snap.to_json(path)
        written.append(json.loads(path.read_text()))
    for data in (paper, FULL, minimal, nulls, no_joint, *written):
        errors = [e.message for e in validator.iter_errors(data)]
        assert not errors, errors
        assert _loads(tmp_path, data)


def _broken() -> dict[str, object]:
    """Broken files, by what is wrong: a missing key, a wrong type, a wrong length, an unknown key,
    a value out of range."""
    cases: dict[str, object] = {}

    def case(name, edit):
        data = copy.deepcopy(FULL)
        edit(data)
        cases[name] = data

    for key in ("position", "normal", "force", "friction"):
        case(f"missing contacts[0].{key}", lambda d, k=key: d["contacts"][0].pop(k))
    case("missing contacts", lambda d: d.pop("contacts"))
    case("max_force on one contact only", lambda d: d["contacts"][1].pop("max_force"))
    case("max_force null on one contact only", lambda d: d["contacts"][1].update(max_force=None))
    wrong_types = {
        "friction": "0.8", "position": "0 0 0", "force": [5, "0", 2.45], "max_force": True, "stiffness": None,
        "normal": {"x": 1},
    }  # fmt: skip
    for key, value in wrong_types.items():
        case(f"contacts[1].{key} = {json.dumps(value)}", lambda d, k=key, v=value: d["contacts"][1].update({k: v}))
    top_types = {
        "contacts": {"position": [0, 0, 0]}, "reference_point": "origin", "hand_jacobian": [1, 0, 0, 1, 0, 0],
        "joint_stiffness": 2.0, "wrench": [0, 0, True, 0, 0, 0], "wrench_scale": 1, "friction_model": None,
        "pyramid_sides": "6", "characteristic_length": "5 cm",
    }  # fmt: skip
    for key, value in top_types.items():
        case(f"{key} = {json.dumps(value)}", lambda d, k=key, v=value: d.update({k: v}))
    case("a contact that is a list", lambda d: d["contacts"].append([0, 0, 0]))
    lengths = {"position": [0, 0], "normal": [1, 0, 0, 0], "force": [], "stiffness": [1, 1, 1], "friction": [0.8]}
    for key, value in lengths.items():
        case(f"contacts[0].{key} of {len(value)}", lambda d, k=key, v=value: d["contacts"][0].update({k: v}))
    for key, n in (("reference_point", 2), ("wrench", 5), ("wrench_scale", 7)):
        case(f"{key} of {n}", lambda d, k=key, n=n: d.update({k: [1.0] * n}))
    case("unknown top-level key", lambda d: d.update(gravity=[0, 0, -9.81]))
    case("unknown contact key", lambda d: d["contacts"][1].update(colour="red"))
    lo, hi = PYRAMID_SIDES_RANGE
    out_of_range = {
        "pyramid_sides": [lo - 1, hi + 1], "friction_model": ["cone", "Elliptic"], "characteristic_length": [0, -1],
    }  # fmt: skip
    for key, values in out_of_range.items():
        for v in values:
            case(f"{key} = {v}", lambda d, k=key, v=v: d.update({k: v}))
    contact_range = {
        "friction": [0, -0.1],
        "max_force": [0, -20],
        "stiffness": [[0, 1], [1, -1]],
        "normal": [[0, 0, 0]],
    }
    for key, values in contact_range.items():
        for v in values:
            case(f"contacts[0].{key} = {v}", lambda d, k=key, v=v: d["contacts"][0].update({k: v}))
    case("wrench_scale with a zero", lambda d: d.update(wrench_scale=[1, 1, 1, 0, 1, 1]))
    cases["top level is a list"] = [FULL]
    return cases


BROKEN = _broken()


@pytest.mark.parametrize("name", list(BROKEN))
def test_schema_and_reader_reject_the_same_broken_files(name, validator, tmp_path):
    """Each broken file fails the schema and the reader alike."""
    data = BROKEN[name]
    assert not validator.is_valid(data), name
    assert not _loads(tmp_path, data), name


def test_schema_and_reader_agree_on_random_edits(validator, tmp_path):
    """Random single edits of the full file (a key dropped, a value replaced by one of another
    kind or length): the schema and the reader accept or reject each alike, apart from what the
    schema's description says it cannot express (array shapes that depend on n and q)."""
    rng = np.random.default_rng(27)
    replacements = [None, "x", True, 0, -1.0, 2.5, 7, [], [1.0], [1.0, 2.0], [0.1, 0.2, 0.3], [[1.0]], {}]
    shape_dependent = {"hand_jacobian", "joint_stiffness"}
    checked = 0
    for _ in range(150):
        data = copy.deepcopy(FULL)
        target = data if rng.random() < 0.5 else data["contacts"][int(rng.integers(2))]
        key = sorted(target)[int(rng.integers(len(target)))]
        if key in shape_dependent or key == "contacts":
            continue
        if rng.random() < 0.2:
            target.pop(key)
        else:
            target[key] = copy.deepcopy(replacements[int(rng.integers(len(replacements)))])
        assert validator.is_valid(data) == _loads(tmp_path, data), (key, target.get(key, "(dropped)"))
        checked += 1
    assert checked > 50
