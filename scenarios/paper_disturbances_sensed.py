"""``paper-disturbances-sensed``: the paper's Figure 4 experiment through the paper's own instrument.

The same four disturbances as ``paper-disturbances``, but the measures see what the Instrumented
Talon saw (section 4): forces in the finger plane only, with sensor noise, averaged, and the
external wrench estimated from those forces (``w = -G t``) instead of known
(:meth:`talon.sensing.SensorModel.paper`). Compare its PCR and PGR, and PGR/PCR, with the paper's
(0.002, 0.1594, about 80) and with the ground-truth run (``scripts/paper_sensing.py`` runs both).
"""

from __future__ import annotations

from scenarios import paper_disturbances
from scenarios.base import Sensing

SCENARIO = paper_disturbances.SCENARIO.with_options(
    name="paper-disturbances-sensed",
    summary="paper-disturbances through the paper's sensing: in-plane forces, noise, averaging, estimated wrench.",
    sensing=Sensing.paper(),
    description=(
        paper_disturbances.SCENARIO.description
        + " The measures here see the paper's instrument: in-plane forces with noise, averaged, and the "
        "wrench estimated from them; compare with the ground-truth run of paper-disturbances."
    ),
)

if __name__ == "__main__":
    from talon.cli import scenario_main

    raise SystemExit(scenario_main(SCENARIO.name))
