"""The command line's conventions: ``--version``, ``python -m talon``, one-line errors that name
what the user typed (with ``did you mean`` for a near miss), ``--spawn`` without a display, help
text with an example in every subcommand, and the LICENSE and CITATION.cff files.

Everything runs in-process through :func:`talon.cli.main` (capsys) except ``python -m talon``.
"""

from __future__ import annotations

import copy
import importlib
import importlib.metadata
import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import robustness as rb
from talon.cli import SUBCOMMANDS, main

ROOT = Path(__file__).resolve().parents[1]

EXIT_USAGE = 2
"""Exit status of every usage and input error (see ``talon --help``)."""

SUBPROCESS_TIMEOUT = 120.0
"""Wall-clock limit of one ``python -m talon`` [s] (a loaded machine)."""


def status(argv: list[str]) -> int:
    """Exit status of ``talon ARGV``: argparse's usage errors exit through SystemExit."""
    try:
        return main(argv)
    except SystemExit as exn:
        return int(exn.code or 0)


def one_error_line(argv: list[str], capsys) -> str:
    """Run ``talon ARGV``, assert exit 2, nothing on stdout and one line on stderr; return it."""
    rc = status(argv)
    out = capsys.readouterr()
    assert rc == EXIT_USAGE, (rc, out.out, out.err)
    assert out.out == "", out.out
    lines = [ln for ln in out.err.splitlines() if ln.strip()]
    assert len(lines) == 1, out.err
    assert "Traceback" not in out.err
    return lines[0]


# ------------------------------------------------------------------ --version and python -m talon
def pyproject_version() -> str:
    with open(ROOT / "pyproject.toml", "rb") as f:
        return tomllib.load(f)["project"]["version"]


def test_version_prints_the_installed_version(capsys):
    """`talon --version` prints `talon X.Y.Z`, the installed metadata's version, which is
    pyproject's."""
    assert status(["--version"]) == 0
    out = capsys.readouterr().out
    assert out == f"talon {importlib.metadata.version('talon-robustness')}\n"
    assert out == f"talon {pyproject_version()}\n"


def test_package_version_attribute():
    """`talon.__version__` is the same version."""
    import talon

    assert talon.__version__ == pyproject_version()


@pytest.mark.slow
def test_python_dash_m_talon():
    """`python -m talon --version` and `python -m talon rn` behave as the `talon` command."""
    run = [sys.executable, "-m", "talon"]
    proc = subprocess.run([*run, "--version"], capture_output=True, text=True, timeout=SUBPROCESS_TIMEOUT)
    assert proc.returncode == 0 and proc.stdout == f"talon {pyproject_version()}\n", proc.stderr
    proc = subprocess.run([*run, "rn"], capture_output=True, text=True, timeout=SUBPROCESS_TIMEOUT)
    assert proc.returncode == EXIT_USAGE
    assert proc.stderr.count("\n") == 1 and "did you mean 'run'?" in proc.stderr, proc.stderr


# ------------------------------------------------------------------ near misses on the command line
@pytest.mark.parametrize(
    ("argv", "typed", "suggestion"),
    [
        (["run", "paper-disturbance"], "paper-disturbance", "did you mean 'paper-disturbances'?"),
        (["run", "paper_disturbances"], "paper_disturbances", "did you mean 'paper-disturbances'?"),
        (["compare-grip", "pull_out"], "pull_out", "did you mean 'pull-out'?"),
        (["rn", "hold"], "'rn'", "did you mean 'run'?"),
        (["analyse", "grasp.json"], "'analyse'", "did you mean 'analyze'?"),
        (["check-contact"], "'check-contact'", "did you mean 'check-contacts'?"),
        (["--verison"], "--verison", "did you mean '--version'?"),
        (["run", "hold", "--duraton", "0.5"], "--duraton", "did you mean '--duration'?"),
        (["run", "hold", "--jsnol", "x.jsonl"], "--jsnol", "did you mean '--jsonl'?"),
        (["analyze", "g.json", "--jsn"], "--jsn", "did you mean '--json'?"),
        (["snapshot", "--setle", "1"], "--setle", "did you mean '--settle'?"),
        (["run", "hold", "--grip-policy", "optmal"], "'optmal'", "did you mean 'optimal'?"),
        (["analyze", "g.json", "--solver", "scop"], "'scop'", "did you mean 'socp'?"),
        (["run", "hold", "--contact-model", "lumpd"], "lumpd", "did you mean 'lumped'?"),
        (["compare-grip", "hold", "--contact-model", "sof"], "sof", "did you mean 'soft'?"),
        (["snapshot", "--contact-model", "sotf"], "sotf", "did you mean 'soft'?"),
        (["check-contacts", "--contact-model", "lumpde"], "lumpde", "did you mean 'lumped'?"),
    ],
)
def test_near_miss_is_one_line_with_a_suggestion(argv, typed, suggestion, capsys):
    """A misspelled scenario, command, option or choice: one line naming what was typed and the
    nearest spelling."""
    line = one_error_line(argv, capsys)
    assert line.startswith("talon"), line
    assert typed in line and suggestion in line, line


@pytest.mark.parametrize(
    ("argv", "typed"),
    [
        (["run", "nope"], "nope"),
        (["frobnicate"], "'frobnicate'"),
        (["run", "hold", "--bogus"], "--bogus"),
        (["run", "hold", "--grip-policy", "rigid"], "'rigid'"),
    ],
)
def test_far_miss_has_no_suggestion(argv, typed, capsys):
    """Nothing near: one line naming what was typed and what is allowed, without a guess."""
    line = one_error_line(argv, capsys)
    assert typed in line and "did you mean" not in line, line


def test_no_command_lists_the_commands(capsys):
    """`talon` alone: one line listing the commands."""
    line = one_error_line([], capsys)
    assert all(name in line for name in SUBCOMMANDS), line


def test_unknown_scenario_lists_the_available_ones():
    """The Python error names the nearest scenario and lists them all."""
    import scenarios

    with pytest.raises(scenarios.UnknownScenarioError) as info:
        scenarios.get_scenario("squeze")
    assert "did you mean 'squeeze'?" in str(info.value)
    assert "available: " + ", ".join(scenarios.scenario_names()) in str(info.value)


# ------------------------------------------------------------------ bad numbers, missing files
@pytest.mark.parametrize(
    ("argv", "shows"),
    [
        (["run", "hold", "--duration", "abc"], "--duration: got 'abc'"),
        (["run", "hold", "--duration", "1e9"], "--duration: got 1000000000.0"),
        (["run", "hold", "--seed", "-3"], "--seed: got '-3'"),
        (["run", "hold", "--analysis-period", "0"], "--analysis-period: got '0'"),
        (["compare-grip", "hold", "--duration", "1e9"], "--duration: got 1000000000.0"),
        (["snapshot", "--settle", "abc"], "--settle: invalid float value: 'abc'"),
        (["check-contacts", "--force", "x"], "--force: invalid float value: 'x'"),
        (["analyze", "/no/such/grasp.json"], "/no/such/grasp.json"),
        (["snapshot", "--model", "/no/such/talon.xml"], "--model: got /no/such/talon.xml"),
    ],
)
def test_bad_number_or_missing_file_is_one_line(argv, shows, capsys):
    """A number that is not one or out of range, a missing file: one line naming the option and
    the text typed."""
    line = one_error_line(argv, capsys)
    assert shows in line, line


INTERNAL_NAME = re.compile(
    r"(?<![-\w])(model_path|seconds|durations|contact_model|pad_stiffness|max_force|force_noise|position_noise"
    r"|moving_average|analysis_period|settle|force|moment|duration|grip|sensor\.\w+):"
)
"""An internal parameter name used as the subject of a message (``seconds: got ...``)."""


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["snapshot", "--settle", "-1"], "--settle: got -1.0"),
        (["snapshot", "--settle", "inf"], "--settle: got inf"),
        (["snapshot", "--pad-stiffness", "0"], "--pad-stiffness: got 0.0"),
        (["snapshot", "--max-force", "-2"], "--max-force: got -2.0"),
        (["snapshot", "--force-noise", "-1"], "--force-noise: got -1.0"),
        (["snapshot", "--position-noise", "nan"], "--position-noise: got nan"),
        (["snapshot", "--moving-average", "0"], "--moving-average: got 0"),
        (["snapshot", "--grip", "nan"], "--grip: got nan"),
        (["snapshot", "--grip", "9"], "--grip: got 9.0"),
        (["snapshot", "--seed", "-1"], "--seed: got -1"),
        (["snapshot", "--model", "m.xml", "--contact-model", "soft"], "--contact-model: got soft"),
        (["check-contacts", "--durations", "-1"], "--durations: got [-1.0]"),
        (["check-contacts", "--durations", "0.5", "nan"], "--durations: got [0.5, nan]"),
        (["check-contacts", "--force", "0"], "--force: got 0.0"),
        (["check-contacts", "--moment", "-1"], "--moment: got -1.0"),
        (["check-contacts", "--settle", "0"], "--settle: got 0.0"),
    ],
)
def test_errors_name_the_option_not_the_parameter(argv, option, capsys):
    """A bad option value reported by the library is mapped back to the option the user wrote
    (never `model_path:`, `seconds:`, `durations:`), and says nothing of Python's None."""
    line = one_error_line(argv, capsys)
    assert option in line, line
    assert not INTERNAL_NAME.search(line), line
    assert "None" not in line, line


# ------------------------------------------------------------------ grasp files
def paper() -> dict:
    return json.loads(rb.paper_grasp_path().read_text())


def analyze_line(d: dict | str, tmp_path, capsys) -> str:
    path = tmp_path / "grasp.json"
    path.write_text(d if isinstance(d, str) else json.dumps(d))
    line = one_error_line(["analyze", str(path)], capsys)
    assert line.startswith("talon analyze: error: "), line
    return line


@pytest.mark.parametrize(
    ("where", "wrong", "right"),
    [
        ("contact", "frction", "friction"),
        ("contact", "max_forces", "max_force"),
        ("contact", "normals", "normal"),
        ("contact", "stifness", "stiffness"),
        ("top", "wrench_scal", "wrench_scale"),
        ("top", "refrence_point", "reference_point"),
        ("top", "friction-model", "friction_model"),
        ("top", "Contacts", "contacts"),
    ],
)
def test_misspelled_json_key_gets_a_suggestion(where, wrong, right, tmp_path, capsys):
    """A misspelled key (renamed from a valid one): one line naming the key as written, where it
    is, and the key it is closest to."""
    d = paper()
    if where == "contact":
        c = d["contacts"][2]
        c[wrong] = c.pop(right) if right in c else [1e4, 1e4]
        field = f"contacts[2].{wrong}"
    else:
        d[wrong] = d.pop(right) if right in d else [1.0] * 6 if right == "wrench_scale" else "elliptic"
        field = wrong
    line = analyze_line(d, tmp_path, capsys)
    assert f"error: {field}: got " in line, line
    assert f"did you mean {right!r}?" in line, line


def test_unknown_key_far_from_any_has_no_suggestion(tmp_path, capsys):
    d = paper()
    d["colour"] = "blue"
    line = analyze_line(d, tmp_path, capsys)
    assert "colour" in line and "unknown field" in line and "did you mean" not in line, line
    assert "allowed: characteristic_length, contacts," in line, line


def with_contact_key(key: str, value) -> dict:
    d = paper()
    d["contacts"][1][key] = value
    return d


NULL_CASES = {
    "friction-null": (with_contact_key("friction", None), "contacts[1].friction: got null"),
    "position-null": (with_contact_key("position", None), "contacts[1].position: got null"),
    "position-element-null": (with_contact_key("position", [0.0, None, 0.0]), "contacts[1].position: got null"),
    "stiffness-null": (with_contact_key("stiffness", None), "contacts[1].stiffness: got null"),
    "max_force-null": (with_contact_key("max_force", None), "contacts[1].max_force: got null"),
    "wrench-null-element": (dict(paper(), wrench=[0, 0, None, 0, 0, 0]), "wrench: got null"),
    "friction_model-null": (dict(paper(), friction_model=None), "friction_model: got null"),
    "pyramid_sides-null": (dict(paper(), pyramid_sides=None), "pyramid_sides: got null"),
    "top-level-null": ("null", "(top level): got null"),
    "contacts-null": ('{"contacts": null}', "contacts: got null"),
    "contact-null": ('{"contacts": [null]}', "contacts[0]: got null"),
    "unknown-key-null": (dict(paper(), colour=None), "colour: got null"),
    "unknown-key-list-with-null": (dict(paper(), colour=[1, None, True]), "colour: got a list [1, null, true]"),
    "characteristic_length-true": (dict(paper(), characteristic_length=True), "got a boolean (true)"),
}


@pytest.mark.parametrize("case", list(NULL_CASES))
def test_json_null_is_reported_as_null(case, tmp_path, capsys):
    """A JSON null (or true) is shown in JSON's spelling, never as Python's None (or True)."""
    d, shows = NULL_CASES[case]
    line = analyze_line(d, tmp_path, capsys)
    assert shows in line, line
    assert "None" not in line and "True" not in line, line


@pytest.mark.parametrize("key", ["position", "normal", "force", "friction"])
def test_missing_required_key_says_missing(key, tmp_path, capsys):
    """A required key left out: one line naming it and saying it is missing (not `got None`)."""
    d = paper()
    del d["contacts"][4][key]
    line = analyze_line(d, tmp_path, capsys)
    assert f"contacts[4].{key}: required field is missing (" in line, line
    assert "None" not in line, line


def test_max_force_missing_on_one_contact(tmp_path, capsys):
    d = paper()
    del d["contacts"][3]["max_force"]
    line = analyze_line(d, tmp_path, capsys)
    assert "contacts[3].max_force: missing; give max_force for every contact or for none" in line, line


def test_friction_model_near_miss(tmp_path, capsys):
    line = analyze_line(dict(paper(), friction_model="eliptic"), tmp_path, capsys)
    assert 'friction_model: got a string ("eliptic")' in line and "did you mean 'elliptic'?" in line, line


# ------------------------------------------------------------------ --spawn without a display
def test_spawn_without_a_display_is_one_line_before_the_run(monkeypatch, tmp_path, capsys):
    """No DISPLAY and no WAYLAND_DISPLAY on Linux: one line naming --spawn and the recording to
    open instead, exit 2, and nothing written (the run never starts)."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    rrd = tmp_path / "hold.rrd"
    line = one_error_line(["run", "hold", "--spawn", "--duration", "0.01", "--rrd", str(rrd)], capsys)
    assert line.startswith("talon run: error: --spawn: no display"), line
    assert "DISPLAY" in line and "WAYLAND_DISPLAY" in line and f"rerun {rrd}" in line, line
    assert not rrd.exists()


def test_spawn_problem_only_without_any_display():
    """The check itself: either variable is enough; other platforms are not checked."""
    from talon.commands.run import spawn_problem

    assert spawn_problem("r.rrd", environ={}, platform="linux") is not None
    assert spawn_problem("r.rrd", environ={"DISPLAY": ""}, platform="linux") is not None
    assert spawn_problem("r.rrd", environ={"DISPLAY": ":0"}, platform="linux") is None
    assert spawn_problem("r.rrd", environ={"WAYLAND_DISPLAY": "wayland-0"}, platform="linux") is None
    assert spawn_problem("r.rrd", environ={}, platform="darwin") is None
    assert spawn_problem("r.rrd", environ={}, platform="win32") is None


# ------------------------------------------------------------------ help text
def help_text(argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as info:
        main([*argv, "--help"])
    assert info.value.code == 0
    return capsys.readouterr().out


def installed_subcommands() -> list[str]:
    names = []
    for name, module_name in SUBCOMMANDS.items():
        try:
            importlib.import_module(module_name)
        except ModuleNotFoundError:
            continue
        names.append(name)
    return names


@pytest.mark.parametrize("name", installed_subcommands())
def test_every_subcommand_help_ends_with_an_example(name, capsys):
    """Each subcommand's --help ends with an `examples:` section whose lines run that subcommand."""
    text = help_text([name], capsys)
    head, sep, examples = text.rpartition("\nexamples:\n")
    assert sep, text
    lines = [ln.strip() for ln in examples.splitlines() if ln.strip()]
    assert lines and all(ln.startswith(f"talon {name}") for ln in lines), lines


def option_help_starts(text: str) -> list[str]:
    """The first word of each option's help in a --help text (argparse's two-column layout)."""
    starts = []
    lines = text.splitlines()
    for i, line in enumerate(lines):
        m = re.match(r"^ {2}(-\S.*?)(?: {2,}(\S.*))?$", line)
        if not m:
            continue
        desc = m[2] if m[2] else (lines[i + 1].strip() if i + 1 < len(lines) else "")
        if desc:
            starts.append(desc.split()[0])
    return starts


@pytest.mark.parametrize("name", [None, *installed_subcommands()])
def test_help_lines_are_lowercase(name, capsys):
    """Command and option help lines start in lowercase and end without a full stop, as
    argparse's own `show this help message and exit` (the convention of the whole CLI)."""
    text = help_text([] if name is None else [name], capsys)
    starts = option_help_starts(text)
    assert len(starts) >= 2, text
    for word in starts:
        assert not word[0].isupper(), (word, text)
    for module_name in SUBCOMMANDS.values():
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError:
            continue
        assert module.HELP[0].islower() and not module.HELP.endswith("."), module.HELP


def test_analyze_help_points_to_the_grasp_file_page(capsys):
    """`talon analyze --help` names the format's page and the shipped example, which exist."""
    text = " ".join(help_text(["analyze"], capsys).split())
    assert "docs/grasp-file.md" in text and "robustness/data/paper_talon_grasp.json" in text
    assert (ROOT / "docs" / "grasp-file.md").is_file()
    assert (ROOT / "robustness" / "data" / "paper_talon_grasp.json").is_file()


# ------------------------------------------------------------------ the grasp file page
def page() -> str:
    return (ROOT / "docs" / "grasp-file.md").read_text()


def test_grasp_file_page_documents_every_key():
    """Every key the reader accepts (its own list, from an unknown-key error) is in the page's
    tables, and the page's example is a valid, immobilised grasp."""
    allowed = []
    for d in (dict(paper(), zzz=1), dict(paper(), contacts=[dict(paper()["contacts"][0], zzz=1)])):
        with pytest.raises(rb.SnapshotError) as info:
            rb.GraspSnapshot.from_dict(d)
        allowed += info.value.allowed.split("allowed: ")[1].split(", ")
    text = page()
    for key in allowed:
        assert f"| `{key}` |" in text, key
    blocks = re.findall(r"```json\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 1
    snap = rb.GraspSnapshot.from_dict(json.loads(blocks[0]))
    assert snap.n_contacts == 4 and snap.n_joints == 0
    assert rb.analyze(snap).cr.immobilised


def test_grasp_file_page_links_exist():
    """Every relative link of the page points to a file that exists."""
    for target in re.findall(r"\]\(([^)#]+)\)", page()):
        if "://" in target:
            continue
        assert (ROOT / "docs" / target).resolve().exists(), target


# ------------------------------------------------------------------ LICENSE and CITATION.cff
def test_license_is_mit():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License\n")
    assert "Copyright (c) 2026 The talon-robustness authors" in text
    assert 'THE SOFTWARE IS PROVIDED "AS IS"' in text
    with open(ROOT / "pyproject.toml", "rb") as f:
        assert tomllib.load(f)["project"]["license"] == {"text": "MIT"}


def read_cff(text: str) -> dict:
    """CITATION.cff as a mapping: YAML through PyYAML when installed, else read line by line: the
    top-level scalars and folded texts (``>-``), a top-level list as its items' text, and the
    scalars one level down (``preferred-citation``'s); enough for the checks below."""
    try:
        import yaml
    except ModuleNotFoundError:
        yaml = None
    if yaml is not None:
        return yaml.safe_load(text)
    out: dict = {}
    top = folding = None
    for line in text.splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        indent = len(line) - len(line.lstrip())
        key = re.match(r"^\s*([\w-]+):\s*(.*)$", line)
        item = re.match(r"^ {2}- (.*)$", line)
        if indent == 0 and key:
            top, value = key[1], key[2].strip().strip('"')
            folding = top if value in (">-", ">", "|") else None
            out[top] = "" if folding else value if value else {}
        elif folding is not None and indent > 0 and not key:
            out[folding] = (out[folding] + " " + line.strip()).strip()
        elif item and top is not None:
            if out[top] == {}:
                out[top] = []
            if isinstance(out[top], list):
                out[top].append(item[1])
        elif key and indent == 2 and isinstance(out.get(top), dict):
            out[top][key[1]] = key[2].strip().strip('"')
    return out


def test_citation_cff_has_the_software_and_the_paper():
    """CITATION.cff (1.2.0) cites this software (title, version, license) and the paper."""
    cff = read_cff((ROOT / "CITATION.cff").read_text())
    assert str(cff["cff-version"]) == "1.2.0"
    for key in ("message", "title", "authors", "version", "license", "preferred-citation"):
        assert cff.get(key), key
    assert str(cff["version"]) == pyproject_version()
    assert cff["license"] == "MIT"
    paper_ref = cff["preferred-citation"]
    assert paper_ref["title"] == "Contact and Grasp Robustness Measures: Analysis and Experiments"
    assert str(paper_ref["year"]) == "1997"
    assert paper_ref["type"] == "conference-paper"
    assert "Experimental Robotics IV" in str(paper_ref["collection-title"])
    if isinstance(paper_ref.get("authors"), list):  # parsed as YAML
        assert [a["family-names"] for a in paper_ref["authors"]] == ["Prattichizzo", "Salisbury", "Bicchi"]
    assert "223" in str(paper_ref["notes"])
    assert "ISER 1995" in (ROOT / "CITATION.cff").read_text()


def test_citation_cff_fallback_reader_agrees_with_yaml():
    """The line reader used without PyYAML gives the same scalars as PyYAML (when installed)."""
    yaml = pytest.importorskip("yaml")
    text = (ROOT / "CITATION.cff").read_text()
    parsed = yaml.safe_load(text)
    lines = _fallback_cff(text)
    for key in ("cff-version", "title", "version", "license", "message"):
        assert lines[key] == str(parsed[key]), key
    assert lines["authors"] and len(lines["authors"]) == len(parsed["authors"])
    for key in ("type", "title", "year", "collection-title", "notes"):
        assert lines["preferred-citation"][key] == str(parsed["preferred-citation"][key]), key


def _fallback_cff(text: str) -> dict:
    """:func:`read_cff` with PyYAML hidden."""
    saved = sys.modules.get("yaml")
    sys.modules["yaml"] = None  # type: ignore[assignment]  # makes `import yaml` fail
    try:
        return read_cff(text)
    finally:
        if saved is None:
            del sys.modules["yaml"]
        else:
            sys.modules["yaml"] = saved


def test_snapshot_messages_never_show_python_spellings():
    """Through the Python API too: describe() writes JSON's null/true/false inside lists."""
    from robustness.strict_json import describe

    assert describe(None) == "null"
    assert describe([None, True, False, "a", 1.5]) == 'a list [null, true, false, "a", 1.5]'
    deep = copy.deepcopy([[[[[[1]]]]]])
    assert "..." in describe(deep)
