"""Numbers the scenarios share: the talon's grip set-points and the world directions.

World frame of the talon model (``talon/sim.py``): see the constants below. Only numbers live
here — the scenarios stay declarative.
"""

from __future__ import annotations

HOLD_GRIP = 0.6545
"""Grip set-point of the paper's hold: the thumb at 35 deg plus 2.5 deg of squeeze beyond
contact, the model's ``grasp`` keyframe [rad]."""

SETTLE = 0.5
"""Unrecorded settling time before each scenario's recording starts [s]."""

# World frame of the talon scene = the paper's hand frame: the fingers close in the xy plane,
# the palm is at y = -1.2 cm below the block, the thumb on the -x side, fingers A and B on the
# +x side at z = +-1.6 cm, and gravity acts along +x.

PULL_UP = (-1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
"""Unit wrench: pull the block up, against gravity [N]."""

PULL_OUT = (0.0, 1.0, 0.0, 0.0, 0.0, 0.0)
"""Unit wrench: pull the block out of the claw, away from the palm [N]."""

LATERAL = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
"""Unit wrench: push the block sideways, out of the finger plane [N]."""

TWIST = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
"""Unit wrench: twist the block about the vertical (the gravity axis) [N·m]."""
