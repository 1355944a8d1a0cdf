"""``paper-disturbances``: the paper's Figure 4 — four disturbances applied by hand, one by one.

Each disturbance rises smoothly (like a hand pushing), is held, and is released before the
next begins: a pull up against gravity (to twice the block's weight), a lateral push out of the
finger plane, a twist about the vertical, and a push out of the claw (away from the palm). PGR
drops while each acts and recovers after release.
"""

from __future__ import annotations

from scenarios.base import Constant, Disturbance, Scenario, SmoothPulse
from scenarios.common import HOLD_GRIP, LATERAL, PULL_OUT, PULL_UP, SETTLE, TWIST

RISE = 0.4
"""Time a hand takes to build up each disturbance [s]."""
HOLD = 0.4
"""Time each disturbance is held at its peak [s]."""
FALL = 0.4
"""Time to release it [s]."""
GAP = 0.8
"""Undisturbed time before the first and after each disturbance [s] (the grasp re-settles)."""

PEAKS = {"pull": 20.0, "lateral": 5.0, "twist": 0.15, "push": 12.0}
"""Peak of each disturbance, in the order applied [N, or N·m for the twist]: each makes PGR dip
clearly but leaves the block in the hand. The push out of the claw comes last because the inner
pads stay lifted off the block after it. The twist about the gravity axis needs 0.15 N·m: by the
paper's eq. 5 with the grasp's own G, J, K_s and R_q, PGR moves by at most 3 % up to 0.06 N·m
(+1 % at 0.06) and falls by 22 % at 0.15 (issue 13; the soft contacts' 0.06 N·m dip came from
their creep, not from the stiffness model)."""

_DIRECTIONS = {"pull": PULL_UP, "lateral": LATERAL, "twist": TWIST, "push": PULL_OUT}


def _pulse(i: int, peak: float) -> SmoothPulse:
    return SmoothPulse(start=GAP + i * (RISE + HOLD + FALL + GAP), rise=RISE, hold=HOLD, fall=FALL, peak=peak)


DISTURBANCES = tuple(Disturbance(label, _DIRECTIONS[label], _pulse(i, PEAKS[label])) for i, label in enumerate(PEAKS))

SCENARIO = Scenario(
    name="paper-disturbances",
    summary="The paper's Figure 4: pull, lateral push, twist, push by hand; PGR dips and recovers.",
    duration=GAP + len(PEAKS) * (RISE + HOLD + FALL + GAP),
    grip=Constant(HOLD_GRIP),
    disturbances=DISTURBANCES,
    settle=SETTLE,
    description=(
        "Four disturbances, each a smooth hand-like ramp, held, then released before the next: "
        + ", ".join(f"{d.label} (peak {PEAKS[d.label]:g})" for d in DISTURBANCES)
        + ". Watch /measures/pgr fall while each acts and return to its undisturbed value, "
        "and the force arrows change colour as PGR's arg-max state changes."
    ),
)

if __name__ == "__main__":
    from talon.cli import scenario_main

    raise SystemExit(scenario_main(SCENARIO.name))
