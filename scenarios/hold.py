"""``hold``: close on the block, settle, hold — the undisturbed CR, PCR and PGR."""

from __future__ import annotations

from scenarios.base import Constant, Scenario
from scenarios.common import HOLD_GRIP, SETTLE

SCENARIO = Scenario(
    name="hold",
    summary="Close on the block, settle, hold: the undisturbed CR, PCR, PGR (the baseline).",
    duration=2.0,
    grip=Constant(HOLD_GRIP),
    settle=SETTLE,
    description=(
        "The talon holds the 1 kg block against gravity with a constant grip set-point. "
        "The traces are flat apart from a slow creep of CR as the pads settle: PGR (about 0.15) "
        "is some eight times PCR (about 0.018), and its arg-max state lets the three inner pads "
        "detach while the outer ones stick (the force arrows' colours)."
    ),
)

if __name__ == "__main__":
    from talon.cli import scenario_main

    raise SystemExit(scenario_main(SCENARIO.name))
