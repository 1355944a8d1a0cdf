"""``squeeze``: ramp the grip set-point up and back; what squeezing harder does to the measures.

Squeezing changes the actual internal forces: CR, evaluated at the measured forces, grows as
the contacts are pushed deeper inside their friction cones. PCR and PGR already optimise the
internal forces over the controllable subspace, so they show how far a grasp-force controller
could take this grasp; the squeeze moves CR towards that bound (past it, even: CR ignores the
20 N force limits that PCR keeps).
"""

from __future__ import annotations

from scenarios.base import Keyframes, Scenario
from scenarios.common import HOLD_GRIP, SETTLE

SQUEEZE_GRIP = HOLD_GRIP + 0.15
"""Tightest grip set-point of the squeeze [rad]."""

SCENARIO = Scenario(
    name="squeeze",
    summary="Ramp the grip set-point up and back: squeezing raises CR towards what PCR says is possible.",
    duration=4.0,
    grip=Keyframes(
        (
            (0.0, HOLD_GRIP),
            (0.5, HOLD_GRIP),
            (2.0, SQUEEZE_GRIP),
            (2.5, SQUEEZE_GRIP),
            (3.5, HOLD_GRIP),
            (4.0, HOLD_GRIP),
        )
    ),
    settle=SETTLE,
    description=(
        "No disturbance: the grip set-point ramps from the hold value up by 0.15 rad and back. "
        "The normal forces (/contacts/normal_force) grow, pushing every contact deeper inside its "
        "friction cone: CR rises several-fold with the squeeze and falls back on release. PCR and "
        "PGR, which optimise the internal forces themselves, stay nearly flat: they are the bound "
        "a grasp-force controller could reach by choosing the squeeze."
    ),
)

if __name__ == "__main__":
    from talon.cli import scenario_main

    raise SystemExit(scenario_main(SCENARIO.name))
