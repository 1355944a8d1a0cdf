"""A generated corpus of bad grasp files through the real ``talon analyze`` entry point.

Every file is the paper's grasp (or a compliant-joint variant) with one thing wrong: a value of
the wrong JSON type, a non-finite or out-of-range number, a wrong shape, a duplicate key, a
missing or unknown field, broken JSON, or not a regular file at all. Each must end with exit
status 2 and exactly one line on stderr that names the field (and nothing on stdout), never a
traceback, never a hang. Most run in-process through :func:`talon.cli.main`; the devices, the
FIFO and the full disk also run as subprocesses with a timeout.
"""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import robustness as rb
from talon.cli import main

EXIT_BAD_INPUT = 2
"""Exit status of ``talon analyze`` for a bad file (see its --help)."""

SUBPROCESS_TIMEOUT = 120.0
"""Wall-clock limit of one subprocess run [s]: generous for a loaded machine; a blocking open or
an unbounded read would exceed it."""

MARK = "@@RAW@@"
"""Placeholder replaced by raw JSON text (literals json.dumps cannot write)."""

BIG_INT = "1" + "0" * 400  # 1e400 written as an integer: beyond the float range
HUGE_INT = "9" * 5000  # beyond Python's default int-string conversion limit (4300 digits)


def paper() -> dict:
    return json.loads(rb.paper_grasp_path().read_text())


def compliant() -> dict:
    d = paper()
    d["joint_stiffness"] = [[50.0]]
    for c in d["contacts"]:
        c["stiffness"] = [1.27e6, 1.27e6]
    return d


def render(d: dict, raw: str | None = None) -> str:
    text = json.dumps(d, indent=1)
    if raw is not None:
        assert text.count(json.dumps(MARK)) == 1
        text = text.replace(json.dumps(MARK), raw)
    return text


# ------------------------------------------------------------------------------ the corpus
WRONG_NUMBERS = {
    # name: (raw JSON text, what the message must show of it)
    "string": ('"0.78"', "string"),
    "true": ("true", "boolean"),
    "false": ("false", "boolean"),
    "null": ("null", "null"),
    "object": ('{"value": 1}', "object"),
    "nan": ("NaN", "NaN"),
    "infinity": ("Infinity", "Infinity"),
    "-infinity": ("-Infinity", "Infinity"),
    "1e400": ("1e400", "1e400"),
    "-1e400": ("-1e400", "1e400"),
    "int400": (BIG_INT, "float range"),
    "int5000": (HUGE_INT, "float range"),
}


def _cases() -> list[tuple[str, str, str, str]]:
    """(id, file text, field the message must name, other text it must contain)."""
    cases: list[tuple[str, str, str, str]] = []

    def add(name: str, d: dict, field: str, raw: str | None = None, shows: str = "") -> None:
        cases.append((name, render(d, raw), field, shows))

    # 1. Per-contact numbers: a wrong value in place of a number, or as one element of a vector.
    for key in ("position", "normal", "force", "friction", "max_force", "stiffness"):
        for i in (0, 4):
            for wname, (raw, shows) in WRONG_NUMBERS.items():
                if key == "max_force" and wname == "null":
                    shows = "every contact or for none"  # null max_force means "no limit"
                if key == "stiffness" and wname == "null":
                    shows = "left out"
                d = paper()
                c = d["contacts"][i]
                if key in ("friction", "max_force"):
                    c[key] = MARK
                elif wname in ("int400", "true", "string", "nan", "1e400") or key == "stiffness":
                    if key == "stiffness":
                        c[key] = [1.0, MARK] if wname != "null" else MARK
                    else:
                        c[key] = [c[key][0], MARK, c[key][2]]
                else:
                    continue
                add(f"contacts[{i}].{key}={wname}", d, f"contacts[{i}].{key}", raw, shows)
    # 2. Top-level numeric fields.
    tops = {
        "reference_point": lambda d: [d["reference_point"][0], MARK, 0.0],
        "hand_jacobian": lambda d: [r if k != 3 else [MARK] for k, r in enumerate(d["hand_jacobian"])],
        "wrench": lambda d: [0.0, 0.0, 9.81, MARK, 0.0, 0.0],
        "wrench_scale": lambda d: [1.0, 1.0, 1.0, 1.0, MARK, 1.0],
    }
    for key, put in tops.items():
        for wname, (raw, shows) in WRONG_NUMBERS.items():
            d = paper()
            d[key] = put(d)
            add(f"{key}={wname}", d, key, raw, shows)
    for wname in ("string", "true", "nan", "1e400", "int400"):
        d = compliant()
        d["joint_stiffness"] = [[MARK]]
        add(f"joint_stiffness={wname}", d, "joint_stiffness", WRONG_NUMBERS[wname][0], WRONG_NUMBERS[wname][1])
    for key in ("reference_point", "hand_jacobian", "wrench", "wrench_scale", "joint_stiffness"):
        for wname in ("string", "true", "object"):
            d = paper()
            d[key] = MARK
            add(f"{key}=whole-{wname}", d, key, WRONG_NUMBERS[wname][0], "")
    # 3. Wrong shapes.
    shapes = [
        ("contacts[2].position", lambda d: d["contacts"][2].__setitem__("position", [0.1, 0.2])),
        ("contacts[2].position", lambda d: d["contacts"][2].__setitem__("position", [[0.1, 0.2, 0.0]])),
        ("contacts[1].normal", lambda d: d["contacts"][1].__setitem__("normal", [1.0, 0.0, 0.0, 0.0])),
        ("contacts[3].force", lambda d: d["contacts"][3].__setitem__("force", [])),
        ("contacts[0].friction", lambda d: d["contacts"][0].__setitem__("friction", [0.5, 0.5])),
        ("contacts[0].max_force", lambda d: d["contacts"][0].__setitem__("max_force", [20.0])),
        ("contacts[5].stiffness", lambda d: d["contacts"][5].__setitem__("stiffness", [1.0, 2.0, 3.0])),
        ("reference_point", lambda d: d.__setitem__("reference_point", [0.0, 0.0])),
        ("wrench", lambda d: d.__setitem__("wrench", [0.0, 0.0, 1.0, 0.0, 0.0])),
        ("wrench_scale", lambda d: d.__setitem__("wrench_scale", [1.0] * 7)),
        ("hand_jacobian", lambda d: d.__setitem__("hand_jacobian", d["hand_jacobian"][:-1])),
        ("hand_jacobian", lambda d: d.__setitem__("hand_jacobian", [[1.0, 2.0]] + d["hand_jacobian"][1:])),
        ("hand_jacobian", lambda d: d.__setitem__("hand_jacobian", [1.0] * 18)),
        ("joint_stiffness", lambda d: d.__setitem__("joint_stiffness", [[50.0, 0.0], [0.0, 50.0]])),
        ("joint_stiffness", lambda d: d.__setitem__("joint_stiffness", [50.0, 1.0])),
        ("joint_stiffness", lambda d: d.__setitem__("joint_stiffness", [])),
    ]
    for k, (field, change) in enumerate(shapes):
        d = paper()
        change(d)
        add(f"shape-{k}-{field}", d, field)
    # 4. Invalid values and values outside the documented range.
    bad_values = [
        ("contacts[1].friction", "friction", 1, 0.0),
        ("contacts[1].friction", "friction", 1, -0.3),
        ("contacts[2].friction", "friction", 2, 1e155),
        ("contacts[2].friction", "friction", 2, 1e7),
        ("contacts[0].max_force", "max_force", 0, -1.5),
        ("contacts[0].max_force", "max_force", 0, 0.0),
        ("contacts[3].max_force", "max_force", 3, 1e200),
        ("contacts[3].max_force", "max_force", 3, 2e6),
        ("contacts[3].max_force", "max_force", 3, 1e-9),
        ("contacts[4].stiffness", "stiffness", 4, [1.0, -5.0]),
        ("contacts[4].stiffness", "stiffness", 4, [0.0, 1.0]),
        ("contacts[4].stiffness", "stiffness", 4, [1e13, 1e13]),
        ("contacts[4].stiffness", "stiffness", 4, [1e-5, 1.0]),
        ("contacts[1].normal", "normal", 1, [0.0, 0.0, 0.0]),
        ("contacts[1].normal", "normal", 1, [1e-300, 0.0, 0.0]),
        ("contacts[2].force", "force", 2, [1e7, 0.0, 0.0]),
        ("contacts[2].force", "force", 2, [1e300, 1e300, 0.0]),
        ("contacts[0].position", "position", 0, [1e5, 0.0, 0.0]),
        ("contacts[5].position", "position", 5, [0.0, -2e4, 0.0]),
    ]
    for field, key, i, value in bad_values:
        d = paper()
        d["contacts"][i][key] = value
        add(f"value-{field}={value}", d, field)
    # every contact stiffness in range, but one 1e9 times the softest
    d = paper()
    for c in d["contacts"]:
        c["stiffness"] = [1.0, 1.0]
    d["contacts"][1]["stiffness"] = [1e9, 1e9]
    add("stiffness-ratio-1e9", d, "contacts[1].stiffness", shows="times the softest")
    # the whole grasp far too small, far too large, all contacts at one point
    for scale in (1e-7, 1e5):
        d = paper()
        for c in d["contacts"]:
            c["position"] = [x * scale for x in c["position"]]
        d["reference_point"] = [x * scale for x in d["reference_point"]]
        add(f"grasp-size-x{scale}", d, "contacts[" if scale > 1 else "contacts[*].position")
    d = paper()
    for c in d["contacts"]:
        c["position"] = [0.01, 0.02, 0.0]
    add("all-contacts-at-one-point", d, "contacts[*].position")
    d = paper()  # a 7 µm grasp 5 km from the origin: the coordinates leave too few digits for it
    for c in d["contacts"]:
        c["position"] = [x * 1e-4 + 5e3 for x in c["position"]]
    d["reference_point"] = [x * 1e-4 + 5e3 for x in d["reference_point"]]
    add("grasp-far-from-origin", d, "contacts[*].position", shows="grasp sizes")
    d = paper()  # a 0.4 mm grasp with the moments taken 1 km away: 2.8e6 grasp sizes
    for c in d["contacts"]:
        c["position"] = [x * 1e-2 for x in c["position"]]
    d["reference_point"] = [1e3, 0.0, 0.0]
    add("reference-point-far", d, "reference_point")
    d = paper()
    d["reference_point"] = [2e4, 0.0, 0.0]
    add("reference-point-outside", d, "reference_point")
    for w in ([1e7, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 1e11], [1e308, 0, 0, 0, 0, 0]):
        d = paper()
        d["wrench"] = w
        add(f"wrench={w}", d, "wrench")
    for s in ([0, 1, 1, 1, 1, 1], [1, 1, 1, -1, 1, 1], [1e13] * 6, [1e-13] * 6, [1e6, 1e6, 1e6, 1e-12, 1e-12, 1e-12]):
        d = paper()
        d["wrench_scale"] = s
        add(f"wrench_scale={s}", d, "wrench_scale")
    d = paper()  # a reference point 100 m away with moments weighted 1e-9: condition number 1e14
    d["reference_point"] = [100.0, 0.0, 0.0]
    d["wrench_scale"] = [1.0, 1.0, 1.0, 1e-9, 1e-9, 1e-9]
    add("wrench-weighting-condition", d, "reference_point", shows="condition number")
    for sides in (2, 0, -4, 257, 10**7, 10**9, 3.5, True, "4", None, [4]):
        d = paper()
        d["friction_model"] = "pyramidal"
        d["pyramid_sides"] = sides
        add(f"pyramid_sides={sides!r}", d, "pyramid_sides")
    d = paper()
    d["friction_model"] = "pyramidal"
    d["pyramid_sides"] = MARK
    add("pyramid_sides=int400", d, "pyramid_sides", BIG_INT)
    for model in ("conical", 5, None, ["elliptic"], True):
        d = paper()
        d["friction_model"] = model
        add(f"friction_model={model!r}", d, "friction_model")
    for Rq, shows in (
        ([[2.0, 0.7], [0.1, 3.0]], "symmetric"),
        ([[1.0, 2.0], [2.0, 1.0]], "definite"),
        ([[-50.0]], "definite"),
        ([[0.0]], "definite"),
        ([[1e-20]], "factor"),
        ([[1e25]], "factor"),
    ):
        d = compliant()
        if len(Rq) == 2:
            d["hand_jacobian"] = [[r[0], 0.5 * r[0]] for r in d["hand_jacobian"]]
        d["joint_stiffness"] = Rq
        add(f"joint_stiffness={Rq}", d, "joint_stiffness", shows=shows)
    # 5. Structure: unknown, missing and duplicate fields, wrong containers.
    for key in ("position", "normal", "force", "friction"):
        for i in (0, 5):
            d = paper()
            del d["contacts"][i][key]
            add(f"missing-contacts[{i}].{key}", d, f"contacts[{i}].{key}", shows="missing")
    d = paper()
    del d["contacts"][2]["max_force"]
    add("missing-one-max_force", d, "contacts[2].max_force", shows="every contact or for none")
    d = paper()
    d["colour"] = "blue"
    add("unknown-top", d, "colour", shows="unknown field")
    d = paper()
    d["contacts"][3]["pressure"] = 3.25
    add("unknown-contact", d, "contacts[3].pressure", shows="unknown field")
    for raw, field in (('{"contacts": 5}', "contacts"), ('{"contacts": {"a": 1}}', "contacts"),
                       ('{"contacts": null}', "contacts"), ('{"contacts": [1, 2]}', "contacts[0]"),
                       ('{"contacts": ["x"]}', "contacts[0]"), ("[1, 2, 3]", "(top level)"),
                       ('"grasp"', "(top level)"), ("3.5", "(top level)"), ("null", "(top level)"),
                       ("{}", "contacts")):  # fmt: skip
        cases.append((f"structure-{raw[:20]}", raw, field, ""))
    for where, old, new, field in (
        ("top", '"hand_jacobian":', '"friction_model": "elliptic", "hand_jacobian":', None),
        ("contacts", '"reference_point":', '"contacts": [], "reference_point":', "contacts"),
        ("contact", '"friction": 0.78,', '"friction": 0.78, "friction": 0.5,', "contacts[0].friction"),
        ("position", '"position": [', '"position": [0, 0, 0], "position": [', "contacts[0].position"),
        ("contact-last", '"max_force": 20.0\n  }\n ]', '"max_force": 20.0, "max_force": 1e3\n  }\n ]',
         "contacts[5].max_force"),
    ):  # fmt: skip
        d = paper()
        if where == "top":
            d["friction_model"] = "elliptic"
            field = "friction_model"
        text = json.dumps(d, indent=1).replace(old, new, 1)
        assert text.count(new) >= 1, where
        cases.append((f"duplicate-{where}", text, field, "only once"))
    d = paper()  # nested as deep as the JSON parser allows, inside a number field
    d["contacts"][2]["position"] = MARK
    add("deeply-nested-position", d, "contacts[2].position", "[" * 900 + "1" + "]" * 900, "nested")
    deep = "[" * 900 + "]" * 900
    d = paper()  # a deeply nested value where no number is expected: shown abbreviated
    d["colour"] = MARK
    add("deeply-nested-unknown-field", d, "colour", deep, "unknown field")
    cases.append(("deeply-nested-contact", '{"contacts": [' + deep + "]}", "contacts[0]", "must be an object"))
    d = paper()  # 18 contacts: CR is computed, PGR refuses more than 14 (3^n states)
    d["contacts"] = [dict(c, position=[x + 1e-3 * k for x in c["position"]]) for k in range(3) for c in d["contacts"]]
    d["hand_jacobian"] = d["hand_jacobian"] * 3
    cases.append(("too-many-contacts-for-pgr", render(d), "contacts", "at most 14"))
    # 6. Not JSON.
    good = render(paper())
    for name, text in (
        ("empty", ""),
        ("truncated", good[: len(good) // 2]),
        ("trailing-comma", good.replace("]\n}", "],\n}", 1) if "]\n}" in good else good[:-2] + ",}"),
        ("single-quotes", good.replace('"', "'")),
        ("comment", "// a grasp\n" + good),
        ("two-documents", good + good),
        ("deep-nesting", "[" * 100000 + "]" * 100000),
        ("garbage", "\x00\x01\x02 not json"),
    ):
        cases.append((f"json-{name}", text, "(file)", ""))
    return cases


CASES = _cases()


def test_corpus_is_large_and_names_are_unique():
    """At least 200 generated bad files, each a distinct case."""
    assert len(CASES) >= 200, len(CASES)
    assert len({c[0] for c in CASES}) == len(CASES)


def analyze_in_process(path: Path, capsys) -> tuple[int, str, str]:
    rc = main(["analyze", str(path)])
    out = capsys.readouterr()
    return rc, out.out, out.err


def assert_one_line_error(rc: int, out: str, err: str, field: str, shows: str = "") -> None:
    assert rc == EXIT_BAD_INPUT, (rc, out, err)
    assert "Traceback" not in out + err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert out == "", out
    assert lines[0].startswith("talon analyze: error: "), lines[0]
    assert field in lines[0], (field, lines[0])
    assert shows in lines[0], (shows, lines[0])
    assert "None" not in lines[0], lines[0]  # JSON's null is written null, never Python's None


@pytest.mark.parametrize(("name", "text", "field", "shows"), CASES, ids=[c[0] for c in CASES])
def test_bad_file_is_one_line_naming_the_field(name, text, field, shows, tmp_path, capsys):
    """Exit 2, one line on stderr naming the field, nothing on stdout, no traceback."""
    path = tmp_path / "grasp.json"
    path.write_text(text)
    rc, out, err = analyze_in_process(path, capsys)
    assert_one_line_error(rc, out, err, field, shows)


def test_non_utf8_file(tmp_path, capsys):
    """Bytes that are not UTF-8: one line naming the file and the byte."""
    path = tmp_path / "grasp.json"
    path.write_bytes(b'{"contacts": [\xff\xfe]}')
    rc, out, err = analyze_in_process(path, capsys)
    assert_one_line_error(rc, out, err, "(file)", "UTF-8")


@pytest.mark.parametrize(
    ("what", "shows"),
    [("missing", "No such file"), ("directory", "directory"), ("too-large", "64 MB"), ("symlink-to-device", "device")],
)
def test_not_a_readable_regular_file(what, shows, tmp_path, capsys):
    """A missing path, a directory, a file over the size cap (a sparse file: never read) and a
    symbolic link to a device are each one line naming (file)."""
    path = tmp_path / "grasp.json"
    if what == "directory":
        path.mkdir()
    elif what == "too-large":
        with open(path, "wb") as f:
            f.truncate(rb.snapshot_file.MAX_FILE_BYTES + 1)
    elif what == "symlink-to-device":
        path.symlink_to("/dev/zero")
    rc, out, err = analyze_in_process(path, capsys)
    assert_one_line_error(rc, out, err, "(file)", shows)


def run_cli(args: list[str], stdout=subprocess.PIPE) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "talon.cli", "analyze", *args],
        stdout=stdout,
        stderr=subprocess.PIPE,
        text=True,
        timeout=SUBPROCESS_TIMEOUT,
        cwd=Path(__file__).parent,
    )


@pytest.mark.slow
@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom", "/dev/null"])
def test_devices_are_refused_at_once(device):
    """A character device is never opened: one line, exit 2 (an unbounded read would time out)."""
    if not os.path.exists(device):
        pytest.skip(f"no {device}")
    proc = run_cli([device])
    assert_one_line_error(proc.returncode, proc.stdout, proc.stderr, "(file)", "device")


@pytest.mark.slow
def test_fifo_without_writer_is_refused_at_once(tmp_path):
    """A FIFO nobody writes to: open() would block forever; it is refused from its stat."""
    fifo = tmp_path / "grasp.json"
    os.mkfifo(fifo)
    proc = run_cli([str(fifo)])
    assert_one_line_error(proc.returncode, proc.stdout, proc.stderr, "(file)", "FIFO")


@pytest.mark.slow
@pytest.mark.parametrize("name", ["int5000", "string", "1e400"])
def test_bad_numbers_in_a_subprocess(name, tmp_path):
    """A few corpus cases through the installed entry point in a process of their own."""
    d = paper()
    d["contacts"][1]["friction"] = MARK
    path = tmp_path / "grasp.json"
    path.write_text(render(d, WRONG_NUMBERS[name][0]))
    proc = run_cli([str(path)])
    assert_one_line_error(proc.returncode, proc.stdout, proc.stderr, "contacts[1].friction", WRONG_NUMBERS[name][1])


@pytest.mark.slow
@pytest.mark.parametrize("flag", [[], ["--json"]])
def test_full_stdout_is_one_line_error(flag):
    """``talon analyze FILE > /dev/full``: the result cannot be written; one line, exit 2."""
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    with open("/dev/full", "w") as full:
        proc = run_cli([str(rb.paper_grasp_path()), *flag], stdout=full)
    assert proc.returncode == EXIT_BAD_INPUT, proc.stderr
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "(stdout)" in lines[0], proc.stderr


# ------------------------------------------------------------------ accepted spellings, immutability
def test_boolean_friction_message_says_boolean():
    """``"friction": true`` is not mu = 1: the message says it got a boolean."""
    d = paper()
    d["contacts"][0]["friction"] = True
    with pytest.raises(rb.SnapshotError) as info:
        rb.GraspSnapshot.from_dict(d)
    assert info.value.field == "contacts[0].friction"
    assert "boolean (true)" in str(info.value)
    d["contacts"][0]["friction"] = 0.78
    d["contacts"][2]["max_force"] = False
    with pytest.raises(rb.SnapshotError) as info:
        rb.GraspSnapshot.from_dict(d)
    assert "boolean (false)" in str(info.value) and "0.0" not in str(info.value)


def test_no_joint_spelled_with_empty_rows_is_accepted(tmp_path):
    """q = 0 written out: 3n empty Jacobian rows and an empty joint stiffness give the same
    analysis as a grasp without hand_jacobian (and dim F_a = 0)."""
    d = paper()
    n = len(d["contacts"])
    d["hand_jacobian"] = [[] for _ in range(3 * n)]
    d["joint_stiffness"] = []
    a = rb.analyze(rb.GraspSnapshot.from_dict(d))
    d2 = paper()
    del d2["hand_jacobian"]
    b = rb.analyze(rb.GraspSnapshot.from_dict(d2))
    assert a.pcr.internal_dim == 0
    assert a.cr.value == pytest.approx(b.cr.value, rel=1e-12)
    assert a.pcr.value == pytest.approx(b.pcr.value, rel=1e-12)
    assert a.pgr.value == pytest.approx(b.pgr.value, rel=1e-12)
    d["joint_stiffness"] = [[]]
    assert rb.GraspSnapshot.from_dict(d).n_joints == 0


def test_snapshot_is_immutable():
    """Every array of a validated snapshot is read-only: ``snap.forces[0, 0] = nan`` raises,
    and the caller's own arrays stay writeable (the snapshot holds copies)."""
    snap = rb.load_snapshot(rb.paper_grasp_path())
    for name in ("positions", "normals", "forces", "friction", "max_force", "stiffness", "reference_point",
                 "hand_jacobian", "wrench_scale"):  # fmt: skip
        arr = getattr(snap, name)
        with pytest.raises(ValueError):
            arr.reshape(-1)[0] = np.nan
    forces = np.array(snap.forces)
    again = snap.replace(forces=forces)
    forces[0, 0] = 1.0  # the caller's array is not frozen, and not shared
    assert again.forces[0, 0] == snap.forces[0, 0]
    with pytest.raises(ValueError):
        again.forces[0, 0] = np.nan


def test_numeric_strings_and_booleans_in_arrays_are_rejected():
    """Array constructor: boolean or string arrays are not numbers."""
    snap = rb.load_snapshot(rb.paper_grasp_path())
    with pytest.raises(rb.SnapshotError) as info:
        snap.replace(friction=np.ones(6, dtype=bool))
    assert "friction" in str(info.value) and "bool" in str(info.value)
    with pytest.raises(rb.SnapshotError) as info:
        snap.replace(positions=np.array(snap.positions, dtype=str))
    assert "position" in str(info.value)


def test_huge_normals_are_normalised_exactly():
    """Normals given as 1e155 (or 1e300, 1e-9) times a unit vector are that unit vector: same
    measures (their squares would overflow)."""
    d = paper()
    ref = rb.analyze(rb.GraspSnapshot.from_dict(d))
    for factor in (1e155, 1e300, 1e-9):
        e = copy.deepcopy(d)
        for c in e["contacts"]:
            c["normal"] = [x * factor for x in c["normal"]]
        a = rb.analyze(rb.GraspSnapshot.from_dict(e))
        assert a.cr.value == pytest.approx(ref.cr.value, rel=1e-12)
        assert a.pcr.value == pytest.approx(ref.pcr.value, rel=1e-12)
        assert a.pgr.value == pytest.approx(ref.pgr.value, rel=1e-12)


# ------------------------------------------------------------------------------------- fuzzing
JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**30), 10**30)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=8,
)
FIELDS = ["position", "normal", "force", "friction", "max_force", "stiffness"]
TOP = ["reference_point", "hand_jacobian", "joint_stiffness", "wrench", "wrench_scale", "friction_model",
       "pyramid_sides", "contacts"]  # fmt: skip


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    where=st.sampled_from(["top", "contact", "element"]),
    top=st.sampled_from(TOP),
    contact=st.integers(0, 5),
    field=st.sampled_from(FIELDS),
    index=st.integers(0, 2),
    value=JSON_VALUES,
)
def test_random_mutation_never_a_traceback(where, top, contact, field, index, value, tmp_path, capsys):
    """Any JSON value anywhere in the paper's grasp: analysed (exit 0 or 1) or one clean line
    (exit 2); never an exception out of the command line."""
    d = paper()
    if where == "top":
        d[top] = value
    elif where == "contact":
        d["contacts"][contact][field] = value
    else:
        old = d["contacts"][contact].setdefault(field, [1.0, 1.0])  # the paper gives no stiffness
        if isinstance(old, list):
            old[index % len(old)] = value
        else:
            d["contacts"][contact][field] = [old, value]
    path = tmp_path / "fuzz.json"
    path.write_text(json.dumps(d))
    rc, out, err = analyze_in_process(path, capsys)
    assert rc in (0, 1, 2), rc
    assert "Traceback" not in out + err
    if rc == EXIT_BAD_INPUT:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith("talon analyze: error: "), err
