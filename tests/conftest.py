"""Session set-up shared by every test module."""

from __future__ import annotations


def pytest_sessionstart(session) -> None:
    """Compile (or load from numba's cache) the engine's kernels once, before any test runs:
    in the process of a plain ``pytest`` run, or in the controller of a ``pytest -n`` run before
    it starts its workers, which then load them from the cache instead of each compiling its own.
    Tests that start ``talon`` in a subprocess also load the cached kernels instead of compiling
    them inside their own time-outs (a first compile takes minutes on a loaded machine)."""
    if hasattr(session.config, "workerinput"):  # a worker of pytest-xdist: its controller did it
        return
    from grasps import random_grasp

    import robustness as rb

    rb.analyze(rb.load_snapshot(rb.paper_grasp_path()))  # CR, PCR and the one-joint search
    for q in (2, 3):  # the search of two and three joints
        rb.potential_grasp_robustness(rb.GraspSnapshot(**random_grasp(7, 4, q=q).kwargs()))
