"""The ``study`` extra: Dask and matplotlib are the validation study's only, so that the core
install runs every other command, and ``talon validate`` without them says in one line which
extra to install (exit status 2)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from talon.studies.extra import STUDY_LIBRARIES, MissingExtraError, missing_study_libraries

ROOT = Path(__file__).resolve().parents[1]
STUDY_ONLY = ("dask", "distributed", "matplotlib")
"""Top-level modules that only the validation study may import."""
SUBPROCESS_TIMEOUT = 600.0
"""Longest a command may take before the test gives up [s] (the first run compiles the kernels)."""

STUB = 'raise ImportError("{name} is stubbed out by the test: not installed")\n'


def _without_extra(tmp_path: Path) -> dict[str, str]:
    """An environment in which importing dask, distributed or matplotlib fails (stub packages
    first on the path, each raising ImportError), as in an install without the extra."""
    stubs = tmp_path / "stubs"
    for name in STUDY_ONLY:
        (stubs / name).mkdir(parents=True)
        (stubs / name / "__init__.py").write_text(STUB.format(name=name))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(stubs), str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    return env


def _talon(args: list[str], env: dict[str, str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "talon.cli", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=SUBPROCESS_TIMEOUT,
    )


@pytest.mark.slow
def test_the_stubs_hide_the_extra(tmp_path):
    """The test's own premise: with the stubs, the study's libraries do not import."""
    code = "from talon.studies.extra import missing_study_libraries as m; print(','.join(m()))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_without_extra(tmp_path))
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.split() == [",".join(name for name, _ in STUDY_LIBRARIES)]


@pytest.mark.slow
@pytest.mark.parametrize(
    "argv", [["validate", "--quick"], ["validate", "--from-table"], ["validate", "--directions", "0"]]
)
def test_validate_without_the_extra_is_one_line_naming_it(argv, tmp_path):
    out = tmp_path / "out"
    proc = _talon([*argv, "--out", str(out), "--no-progress"], _without_extra(tmp_path), tmp_path)
    assert proc.returncode == 2, proc.stderr[-2000:]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    line = lines[0]
    assert line.startswith("talon validate: error: ") and "Traceback" not in line
    assert 'pip install "talon-robustness[study]"' in line and "dask" in line and "matplotlib" in line
    assert proc.stdout == "" and not out.exists()


@pytest.mark.slow
def test_run_without_the_extra_works(tmp_path):
    """``talon run`` (the core install's first command) needs neither Dask nor matplotlib."""
    rrd = tmp_path / "hold.rrd"
    proc = _talon(
        ["run", "hold", "--duration", "0.05", "--no-progress", "--rrd", str(rrd)], _without_extra(tmp_path), tmp_path
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert rrd.is_file() and rrd.stat().st_size > 0


@pytest.mark.slow
def test_no_module_but_the_study_imports_the_extra_when_imported():
    """Importing every module of the project (the validation study's included: they import Dask
    and matplotlib where they use them) loads neither."""
    code = (
        "import importlib, pkgutil, sys\n"
        "import robustness, scenarios, talon\n"
        "packages = (robustness, scenarios, talon)\n"
        "names = [m.name for p in packages for m in pkgutil.walk_packages(p.__path__, p.__name__ + '.')]\n"
        "assert any(n.endswith('.__main__') for n in names)  # imported too: they must run nothing\n"
        "for n in names:\n"
        "    importlib.import_module(n)\n"
        f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {STUDY_ONLY!r})\n"
        "print(len(names), bad, 'imported every module')\n"
        "sys.exit(1 if bad or len(names) < 20 else 0)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr[-2000:]
    assert "imported every module" in proc.stdout  # no module ended the walk early (SystemExit at import)


def test_the_check_passes_with_the_extra_and_its_error_names_the_extra():
    assert missing_study_libraries() == []  # the test extra installs the study extra
    exn = MissingExtraError(["matplotlib"])
    assert exn.field == "study extra" and exn.value == ["matplotlib"]
    assert "\n" not in str(exn) and "missing: matplotlib" in str(exn) and "talon-robustness[study]" in str(exn)
