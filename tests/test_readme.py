"""The README: short, its links to the docs resolve, its test command is where CI finds it, and its
Python example runs as written."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MAX_LINES = 200
"""The README's length limit (issue 27: "at most about 200 lines") [lines]."""
EXAMPLE_TIMEOUT = 900.0
"""Longest the README's example may take, a first compile of the kernels included [s]."""


def _block_after(marker: str) -> str:
    """The fenced code block that follows ``marker`` in the README."""
    m = re.search(re.escape(marker) + r"\s*\n```[a-z]*\n(.*?)\n```", README.read_text(), re.DOTALL)
    assert m, f"no code block after {marker!r} in README.md"
    return m.group(1)


def test_readme_is_short() -> None:
    lines = README.read_text().splitlines()
    assert len(lines) <= MAX_LINES, f"README.md has {len(lines)} lines (at most {MAX_LINES})"


def test_readme_links_to_pages_that_exist() -> None:
    """Every relative link to a Markdown page resolves (images, LICENSE and CITATION.cff come
    from other parts of the work and are not checked here)."""
    targets = re.findall(r"\]\(([^)#\s]+\.md)(?:#[^)]*)?\)", README.read_text())
    assert targets
    missing = [t for t in targets if not (ROOT / t).is_file()]
    assert not missing, missing


def test_ci_finds_the_test_command() -> None:
    """.ci/run's own awk finds one command line after the marker, and it runs pytest."""
    awk = shutil.which("awk")
    if awk is None:
        pytest.skip("no awk on this machine")
    script = (ROOT / ".ci" / "run").read_text()
    program = re.search(r"awk '([^']+)' README.md", script).group(1)
    out = subprocess.run([awk, program, str(README)], capture_output=True, text=True, check=True).stdout
    command = out.strip()
    assert command == _block_after("<!-- test-command -->").strip()
    assert 'pip install -e ".[test]"' in command and "-m pytest" in command


@pytest.mark.slow
def test_python_example_runs(tmp_path: Path) -> None:
    """The example analyses the paper grasp and runs a scenario; its recording lands where it says
    (relative to the working directory, here a temporary one)."""
    code = _block_after("<!-- readme-example -->")
    assert len(code.splitlines()) <= 12, "the README's example should stay about ten lines"
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=EXAMPLE_TIMEOUT
    )
    assert proc.returncode == 0, proc.stderr
    assert "PGR" in proc.stdout
    assert (tmp_path / "runs" / "hold.rrd").stat().st_size > 0


def test_readme_hand_rows_are_the_committed_benchmark():
    """The README's per-hand table is the one the docs generate from ``docs/data/bench-hands.json``
    (``scripts/bench.py --hands``): regenerate both together."""
    import json
    import sys

    sys.path.insert(0, str(ROOT / "docs"))
    try:
        import hooks
    finally:
        sys.path.pop(0)
    result = json.loads((ROOT / "docs" / "data" / "bench-hands.json").read_text())
    expected = hooks.hand_table(result).strip()
    readme = (ROOT / "README.md").read_text()
    shown = readme.split("<!-- bench-hands -->", 1)[1].strip().split("\n\n", 1)[0].strip()
    assert shown == expected
