"""The wheel: the MJCF models are package data, every source file is in it, and the installed
layout finds its models (talon.models) rather than the checkout's folder."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("robustness", "talon", "scenarios")
"""Source folders that ship as packages (``models/`` ships as ``talon.models``)."""
BUILD_TIMEOUT = 600.0
"""Longest the wheel build may take before the test gives up [s]."""


def _copy_sources(dest: Path) -> None:
    """The files a build reads, without caches (numba's, Python's) or earlier build folders."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc", "build", "*.egg-info")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, dest / name)
    for folder in (*PACKAGES, "models"):
        shutil.copytree(ROOT / folder, dest / folder, ignore=ignore)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    pytest.importorskip("setuptools", minversion="70.1", reason="the test extra installs it")
    src = tmp_path_factory.mktemp("src")
    out = tmp_path_factory.mktemp("dist")
    _copy_sources(src)
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "--no-build-isolation", "-q", "-w", str(out)],
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    (built,) = out.glob("talon_robustness-*.whl")
    return built


def _source_files(folder: Path, suffixes: tuple[str, ...]) -> set[str]:
    return {
        p.relative_to(folder).as_posix()
        for p in folder.rglob("*")
        if p.is_file() and p.suffix in suffixes and "__pycache__" not in p.parts
    }


@pytest.mark.slow
def test_wheel_carries_the_models(wheel):
    """Every model file of models/ (MJCF, README) is in the wheel under talon/models/."""
    names = set(zipfile.ZipFile(wheel).namelist())
    models = _source_files(ROOT / "models", (".xml", ".md", ".stl", ".obj", ".msh", ".png"))
    assert {"talon_scene.xml", "talon.xml"} <= models
    missing = sorted(m for m in models if f"talon/models/{m}" not in names)
    assert not missing, f"model files missing from the wheel: {missing}"


@pytest.mark.slow
def test_wheel_carries_every_source_file(wheel):
    """Every .py file of the packages (a subpackage not listed in pyproject.toml would be missing)
    and the data files (the engine's grasp, the benchmark's targets) are in the wheel."""
    names = set(zipfile.ZipFile(wheel).namelist())
    for package in PACKAGES:
        files = _source_files(ROOT / package, (".py", ".json", ".toml"))
        missing = sorted(f for f in files if f"{package}/{f}" not in names)
        assert not missing, f"{package}: missing from the wheel: {missing}"
    assert "robustness/data/paper_talon_grasp.json" in names
    assert "talon/bench/targets.toml" in names


@pytest.mark.slow
def test_installed_layout_finds_its_own_models(wheel, tmp_path):
    """Unpacked (as pip installs it), talon.model resolves the models inside the package, and
    MuJoCo compiles the default scene from there."""
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); "
        "import talon, talon.model as m; "
        "print(talon.__file__); print(m.MODELS_DIR); print(m.load_model(m.DEFAULT_MODEL).ngeom)"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run(
        [sys.executable, "-c", code, str(site)], capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    talon_file, models_dir, ngeom = proc.stdout.split()
    assert Path(talon_file).is_relative_to(site)
    assert Path(models_dir) == site / "talon" / "models"
    assert int(ngeom) > 0
