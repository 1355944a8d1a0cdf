"""``squeeze``: ramp the grip set-point up and back; internal forces raise PCR (and PGR)."""

from __future__ import annotations

from scenarios.base import Keyframes, Scenario
from scenarios.common import HOLD_GRIP, SETTLE

SQUEEZE_GRIP = HOLD_GRIP + 0.15
"""Tightest grip set-point of the squeeze [rad]."""

SCENARIO = Scenario(
    name="squeeze",
    summary="Ramp the grip set-point up and back: squeezing harder raises PCR through internal forces.",
    duration=4.0,
    grip=Keyframes(((0.0, HOLD_GRIP), (0.5, HOLD_GRIP), (2.0, SQUEEZE_GRIP), (2.5, SQUEEZE_GRIP),
                    (3.5, HOLD_GRIP), (4.0, HOLD_GRIP))),
    settle=SETTLE,
    description=(
        "No disturbance: the grip set-point ramps from the hold value up by 0.15 rad and back. "
        "The normal forces grow, pushing every contact deeper inside its friction cone: CR and PCR "
        "rise with the squeeze (until a force limit binds) and fall back when it is released."
    ),
)

if __name__ == "__main__":
    from talon.commands.run import script_main

    raise SystemExit(script_main(SCENARIO.name))
