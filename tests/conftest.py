"""Session set-up shared by every test module."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

_WARM_SCAN = (
    "import robustness as rb\n"
    "from grasps import random_grasp\n"
    "for q in (2, 3):\n"
    "    rb.potential_grasp_robustness(rb.GraspSnapshot(**random_grasp(7, 4, q=q).kwargs()))\n"
)
"""The search of two and three joints (kernels.scan), compiled by a process of its own."""


def pytest_sessionstart(session) -> None:
    """Compile (or load from numba's cache) the engine's kernels once, before any test runs:
    in the process of a plain ``pytest`` run, or in the controller of a ``pytest -n`` run before
    it starts its workers, which then load them from the cache instead of each compiling its own.
    Tests that start ``talon`` in a subprocess also load the cached kernels instead of compiling
    them inside their own time-outs (a first compile takes minutes on a loaded machine).

    The two halves compile at the same time, on two cores: CR, PCR and the one-joint search here
    (about 3 minutes from an empty cache), the search of two and three joints in a subprocess
    (about 2). Numba writes each kernel's cache file whole, so the two never read half of one."""
    if hasattr(session.config, "workerinput"):  # a worker of pytest-xdist: its controller did it
        return
    scan = subprocess.Popen([sys.executable, "-c", _WARM_SCAN], cwd=Path(__file__).parent)
    try:
        import robustness as rb

        rb.analyze(rb.load_snapshot(rb.paper_grasp_path()))
    finally:
        scan.wait()  # a failure there shows again in the tests of that search


# ---------------------------------------------------------------------- shared fixtures
SETTLE_TIME = 1.0
"""Settling of the shared settled scenes, from the grasp keyframe [s]."""

CONTACT_MODEL_NAMES = ("lumped", "soft")
"""The paper's scenes (``talon.model.CONTACT_MODELS``; spelled out so that collecting the tests
does not import MuJoCo; ``test_model`` checks the two agree)."""


def _settled_sim(contact_model: str):
    from talon.sim import TalonSim

    sim = TalonSim(contact_model=contact_model)
    sim.settle(SETTLE_TIME)
    return sim


@pytest.fixture(scope="module", params=CONTACT_MODEL_NAMES)
def settled(request):
    """The paper's scene settled under each contact model (one per test module: tests may step it)."""
    return _settled_sim(request.param)


@pytest.fixture(scope="module")
def settled_lumped():
    """The paper's scene under the lumped contact model (the default), settled."""
    return _settled_sim("lumped")


@pytest.fixture(scope="module")
def settled_soft():
    """The paper's scene under MuJoCo's soft contacts, settled."""
    return _settled_sim("soft")


@pytest.fixture(scope="session")
def paper_snapshot():
    """The paper's grasp, reconstructed (``robustness/data/paper_talon_grasp.json``; immutable)."""
    import robustness as rb

    return rb.load_snapshot(rb.paper_grasp_path())
