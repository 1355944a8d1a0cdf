"""Session set-up shared by every test module."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels() -> None:
    """Compile (or load from numba's cache) the engine's kernels once, in this process, before
    the first test. Tests that start ``talon`` in a subprocess then load the cached kernels
    instead of compiling them inside their own time-outs (a first compile takes tens of seconds,
    more on a loaded machine)."""
    import robustness as rb

    rb.analyze(rb.load_snapshot(rb.paper_grasp_path()))
