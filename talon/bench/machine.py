"""Where the benchmark ran: the machine, the libraries, and the git state of the benchmarked code."""

from __future__ import annotations

import os
import platform
import subprocess
from pathlib import Path
from typing import Any

import numpy as np

from .config import REPO


def machine_info() -> dict[str, Any]:
    """Python, library versions, platform, CPUs and the BLAS-related environment."""
    from importlib import metadata

    versions = {}
    for pkg in ("numpy", "scipy", "clarabel", "qpsolvers", "mujoco", "rerun-sdk"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    cpu_model = None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu_model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    env = ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    return {
        "python": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "numpy": np.__version__,
        "versions": versions,
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu_model": cpu_model,
        "cpu_count": os.cpu_count(),
        "cpu_usable": usable,
        "env": {k: os.environ.get(k) for k in env},
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }


BENCHMARKED_PATHS = ("robustness", "talon", "scenarios")
"""The code whose speed the benchmark measures (others may edit it while it runs)."""


def git_info(repo: Path = REPO) -> dict[str, Any]:
    """Commit of the tree, and the files under :data:`BENCHMARKED_PATHS` that differ from it (others
    edit concurrently); changes elsewhere (docs, tests) are not listed."""

    def git(*args: str) -> str | None:
        try:
            p = subprocess.run(["git", *args], cwd=repo, capture_output=True, text=True, timeout=10, check=False)
        except (OSError, subprocess.TimeoutExpired):
            return None
        return p.stdout.rstrip("\n") if p.returncode == 0 else None  # keep the leading status column

    status = git("status", "--porcelain", "--untracked-files=all", "--", *BENCHMARKED_PATHS)
    modified = [line[3:] for line in status.splitlines()] if status else []
    return {
        "commit": git("rev-parse", "HEAD"),
        "subject": git("log", "-1", "--format=%s"),
        "dirty": bool(modified) if status is not None else None,
        "modified": modified,
    }


def changed_paths(start: dict[str, Any], end: dict[str, Any], repo: Path = REPO) -> list[str]:
    """Benchmarked paths (robustness/, talon/, scenarios/) that differ between two :func:`git_info`."""
    changed = set(start["modified"]) ^ set(end["modified"])
    if start["commit"] and end["commit"] and start["commit"] != end["commit"]:
        try:
            p = subprocess.run(
                ["git", "diff", "--name-only", start["commit"], end["commit"], "--", *BENCHMARKED_PATHS],
                cwd=repo,
                capture_output=True,
                text=True,
                timeout=10,
                check=False,
            )
            changed |= set(p.stdout.split()) if p.returncode == 0 else {"(unknown: git diff failed)"}
        except (OSError, subprocess.TimeoutExpired):
            changed.add("(unknown: git diff failed)")
    return sorted(changed)
