"""``pull-out``: ramp one disturbance until the block is lost; when does each measure hit zero?

The summary and the JSON lines report the disturbance at which CR, PCR and PGR first reach zero
and the one at which the block has really moved (2 mm from its held pose): how conservative
each measure is against the physics.
"""

from __future__ import annotations

from scenarios.base import Constant, Disturbance, Ramp, Scenario
from scenarios.common import HOLD_GRIP, PULL_OUT, SETTLE

START = 0.2
"""Time the pull starts [s]."""
RATE = 10.0
"""Growth rate of the pull [N/s]."""
DURATION = 4.0
"""Longest run [s]; the run ends earlier once the block is lost."""
LOST = 0.02
"""The block is lost once it is this far from its held pose [m]."""

SCENARIO = Scenario(
    name="pull-out",
    summary="Ramp a pull on the block until it is lost; report when CR, PCR, PGR hit zero and it moved.",
    duration=DURATION,
    grip=Constant(HOLD_GRIP),
    disturbances=(Disturbance("pull-out", PULL_OUT, Ramp(START, DURATION, 0.0, RATE * (DURATION - START))),),
    settle=SETTLE,
    stop_displacement=LOST,
    description=(
        f"A pull out of the claw (away from the palm) grows at {RATE:g} N/s from t = {START:g} s until the block is "
        f"{LOST * 1e3:g} mm from its held pose. The events table gives the force at which each "
        "measure first reached zero and at which the block moved 2 mm."
    ),
)

if __name__ == "__main__":
    from talon.cli import scenario_main

    raise SystemExit(scenario_main(SCENARIO.name))
