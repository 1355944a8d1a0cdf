"""The documentation site builds strictly (``mkdocs build --strict``), and what it generates is there.

A broken link, a page missing from the nav or the disk, or an API reference that does not resolve
fails the build; the checks below read the built HTML: the API reference holds the docstrings
(read from the source files here, not imported), the CLI reference every option of every
subcommand's parser, the study's tables the committed ``summary.json`` values, and the site builds
whether or not the results files exist.
"""

from __future__ import annotations

import ast
import contextlib
import html
import io
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
BUILD_TIMEOUT = 300.0
"""Longest one site build may take before the test gives up [s]."""
HELP_COLUMNS = "100"
"""The width the site's CLI reference wraps argparse's help to (docs/hooks.py) [characters]."""


def _build(config: Path, site: Path) -> subprocess.CompletedProcess[str]:
    env = os.environ | {"NO_MKDOCS_2_WARNING": "1", "COLUMNS": HELP_COLUMNS}
    return subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(config), "-d", str(site)],
        cwd=config.parent,
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT,
        env=env,
        check=False,
    )


def _text(page: Path) -> str:
    """A built page's text, tags dropped and entities decoded."""
    return html.unescape(re.sub(r"<[^>]+>", "", page.read_text()))


def _first_line_of_docstring(path: Path, name: str) -> str:
    """The first line of the docstring of a top-level function or class of a source file, as the
    rendered page reads it (Sphinx roles and backticks dropped)."""
    tree = ast.parse(path.read_text())
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef) and node.name == name:
            line = ast.get_docstring(node).splitlines()[0]
            return re.sub(r"(:[a-z]+:)?`+~?([^`]*)`+", r"\2", line)  # as it reads rendered: no roles, no backticks
    raise AssertionError(f"{name} not defined in {path}")


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    pytest.importorskip("mkdocs", reason="the docs extra installs it (the test extra includes it)")
    out = tmp_path_factory.mktemp("site")
    proc = _build(ROOT / "mkdocs.yml", out)
    assert proc.returncode == 0, f"mkdocs build --strict failed:\n{proc.stdout}\n{proc.stderr}"
    return out


def test_api_reference_holds_the_docstrings(site: Path) -> None:
    talon_page = _text(site / "api" / "talon" / "index.html")
    for path, name in (
        (ROOT / "talon" / "runner.py", "run_scenario"),
        (ROOT / "talon" / "runner.py", "RunOptions"),
        (ROOT / "talon" / "loop.py", "Loop"),
        (ROOT / "talon" / "simulator.py", "Simulator"),
    ):
        assert _first_line_of_docstring(path, name) in talon_page, name
    rb_page = _text(site / "api" / "robustness" / "index.html")
    for path, name in (
        (ROOT / "robustness" / "measures.py", "analyze"),
        (ROOT / "robustness" / "measures.py", "potential_grasp_robustness"),
        (ROOT / "robustness" / "snapshot_file.py", "load_snapshot"),
        (ROOT / "robustness" / "snapshot.py", "GraspSnapshot"),
        (ROOT / "robustness" / "results.py", "PGRResult"),
    ):
        assert _first_line_of_docstring(path, name) in rb_page, name
    scenarios_page = _text(site / "api" / "scenarios" / "index.html")
    assert _first_line_of_docstring(ROOT / "scenarios" / "__init__.py", "get_scenario") in scenarios_page
    assert ":class:" not in talon_page  # the docstrings' Sphinx roles are dropped


def test_cli_reference_is_the_parser(site: Path) -> None:
    """Every option of every subcommand, as the installed parser prints it, is on the page."""
    from talon.cli import SUBCOMMANDS, build_parser

    page = _text(site / "cli" / "index.html")
    for name in SUBCOMMANDS:
        out = io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
            build_parser().parse_args([name, "--help"])
        usage = out.getvalue().splitlines()[0]
        assert usage.startswith(f"usage: talon {name}"), usage
        assert f"talon {name}" in page
        options = set(re.findall(r"--[a-z][a-z-]+", out.getvalue()))
        assert options, name
        missing = sorted(o for o in options if o not in page)
        assert not missing, f"talon {name}: {missing}"


def test_study_tables_are_the_committed_summaries(site: Path) -> None:
    page = _text(site / "validation" / "index.html")
    summaries = sorted((ROOT / "docs" / "validate").glob("*/summary.json"))
    assert summaries
    for path in summaries:
        s = json.loads(path.read_text())
        for g in s["per_grasp"]:
            assert g["grasp"] in page, g["grasp"]
            assert f"{g['pgr']:.3g}" in page and f"{g['pcr']:.3g}" in page, (path.parent.name, g["grasp"])
        assert f"{s['proposition_1']['violations']} violations in {s['proposition_1']['directions']}" in page
    assert "Not measured yet" not in page


def test_performance_page_says_what_it_has(site: Path) -> None:
    page = _text(site / "performance" / "index.html")
    bench = ROOT / "docs" / "data" / "bench.json"
    if bench.is_file():
        r = json.loads(bench.read_text())
        assert (r["git"]["commit"] or "?")[:10] in page
        for key in r["targets"]:
            assert key in page
    else:
        assert "Not measured yet" in page


def _copy_project(dest: Path) -> Path:
    """The site's sources in ``dest``: mkdocs.yml and docs/ copied, the packages linked."""
    shutil.copy(ROOT / "mkdocs.yml", dest / "mkdocs.yml")
    shutil.copytree(ROOT / "docs", dest / "docs", ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("robustness", "talon", "scenarios"):
        (dest / name).symlink_to(ROOT / name, target_is_directory=True)
    return dest / "mkdocs.yml"


def test_builds_without_results_files(tmp_path: Path) -> None:
    """No summary.json and no bench.json: the pages say "not measured yet" and still build."""
    pytest.importorskip("mkdocs", reason="the docs extra installs it")
    (tmp_path / "src").mkdir()
    config = _copy_project(tmp_path / "src")
    for path in (config.parent / "docs" / "validate").glob("*/summary.json"):
        path.unlink()
    (config.parent / "docs" / "data" / "bench.json").unlink(missing_ok=True)
    proc = _build(config, tmp_path / "site")
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr}"
    assert "Not measured yet" in _text(tmp_path / "site" / "validation" / "index.html")
    assert "Not measured yet" in _text(tmp_path / "site" / "performance" / "index.html")


@pytest.mark.parametrize(
    "page",
    [
        "A [link](no-such-page.md) to nowhere.\n",
        "An [anchor](measures.md#no-such-heading) that is not there.\n",
        "::: robustness.no_such_function\n",
        "<!-- generated: no-such-block -->\n",
    ],
    ids=["broken-link", "broken-anchor", "unresolved-api-reference", "unknown-generated-block"],
)
def test_strict_build_fails_on(tmp_path: Path, page: str) -> None:
    pytest.importorskip("mkdocs", reason="the docs extra installs it")
    (tmp_path / "src").mkdir()
    config = _copy_project(tmp_path / "src")
    index = config.parent / "docs" / "index.md"
    index.write_text(index.read_text() + "\n" + page)
    proc = _build(config, tmp_path / "site")
    assert proc.returncode != 0, f"the build passed with {page!r}:\n{proc.stdout}\n{proc.stderr}"


def test_strict_build_fails_on_a_missing_page(tmp_path: Path) -> None:
    """A page of the nav that is not on disk (here the grip controller's) fails the build."""
    pytest.importorskip("mkdocs", reason="the docs extra installs it")
    (tmp_path / "src").mkdir()
    config = _copy_project(tmp_path / "src")
    (config.parent / "docs" / "grip.md").unlink()
    proc = _build(config, tmp_path / "site")
    assert proc.returncode != 0, f"the build passed without docs/grip.md:\n{proc.stdout}\n{proc.stderr}"
