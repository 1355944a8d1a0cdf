"""The paper's instrument (``SensorModel.paper``, ``paper-disturbances-sensed``): its options reach
the simulator, and the wrench it estimates obeys Newton's law on a settled grasp."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios import get_scenario
from talon.errors import ConfigError
from talon.runner import make_sim
from talon.sensing import PAPER_FORCE_NOISE, PAPER_MOVING_AVERAGE, SensorModel

STATIC_WRENCH_ATOL = 0.02
"""How far the wrench estimated from the true contact forces of a settled grasp may be from the
block's weight [N, N m]: the grasp is at rest (accelerations of mm/s^2 at most), so the contacts
carry the weight (Newton's first law) up to the block's residual motion."""


def test_paper_sensor_is_the_papers_instrument():
    """In-plane forces, noise, averaging and the estimated wrench; each can be overridden."""
    s = SensorModel.paper()
    assert s.in_plane_only and s.estimate_wrench
    assert (s.force_noise, s.moving_average) == (PAPER_FORCE_NOISE, PAPER_MOVING_AVERAGE)
    assert s.wrench_source == "estimated" and not s.ground_truth
    assert SensorModel().wrench_source == "known"
    assert SensorModel.paper(force_noise=0.0).force_noise == 0.0
    # estimating the wrench alone leaves the contacts as simulated
    assert SensorModel(estimate_wrench=True).ground_truth


def test_estimate_wrench_must_be_a_bool():
    with pytest.raises(ConfigError, match="estimate_wrench"):
        SensorModel(estimate_wrench="yes")


def test_sensed_scenario_is_the_paper_experiment_with_the_papers_sensing():
    """Same disturbances, grip and duration as ``paper-disturbances``; only the sensing differs."""
    truth, sensed = get_scenario("paper-disturbances"), get_scenario("paper-disturbances-sensed")
    assert sensed.sensing == SensorModel.paper() and truth.sensing.ground_truth
    assert sensed.disturbances == truth.disturbances and sensed.duration == truth.duration
    t = np.linspace(0.0, truth.duration, 101)
    np.testing.assert_array_equal(sensed.grip_at(t), truth.grip_at(t))


@pytest.mark.slow
def test_estimated_wrench_of_a_settled_grasp_is_the_weight():
    """The runner gives a scenario estimating its wrench a simulator that does; on the settled
    grasp the estimate (``-G t`` of the true forces) equals the known wrench (the weight), and the
    snapshot carries the estimate."""
    sc = get_scenario("hold").with_options(sensing=SensorModel(estimate_wrench=True))
    sim = make_sim(sc)
    assert sim.wrench_source == "estimated"
    sim.reset()
    from talon import loop

    loop.settle(sim, 0.5)
    known, estimated = sim.known_wrench(), sim.estimated_wrench()
    np.testing.assert_allclose(estimated, known, atol=STATIC_WRENCH_ATOL)
    np.testing.assert_allclose(sim.snapshot().wrench, estimated, rtol=0, atol=1e-12)
    assert make_sim(get_scenario("hold")).wrench_source == "known"


def test_readme_table_is_the_committed_result():
    """The README's table of the paper's experiment holds the numbers of
    ``docs/data/paper-sensing.json`` (written by ``scripts/paper_sensing.py``), to the digits shown."""
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    result = json.loads((root / "docs" / "data" / "paper-sensing.json").read_text())
    readme = (root / "README.md").read_text()
    table = readme.split("<!-- paper-sensing -->", 1)[1].split("\n\n", 1)[0]
    rows = {line.split("|")[1].strip(): line for line in table.splitlines() if line.startswith("| ")}
    for label, run in result["runs"].items():
        cells = [c.strip() for c in rows[label].split("|")[2:-1]]
        shown = [f"{run['pcr_rest']:.3g}", f"{run['pgr_rest']:.4g}", f"{run['pgr_over_pcr']:.3g}"]
        push = run["min_pgr_per_disturbance"]["push"]
        assert cells == [*shown, f"{push:+.3g}" if push > 0 else f"{push:.3g}"], (label, cells)
