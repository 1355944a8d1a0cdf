"""The grip synergy: one scalar that moves every motor of a hand together.

A hand description's ``[synergy]`` says ``ctrl_i = open_i + close_i s`` for its motors' position
actuators (:class:`talon.hand.Synergy`). :class:`MotorSynergy` applies it to one ``MjData``: the
set-point ``s`` (:meth:`~MotorSynergy.set`, :attr:`~MotorSynergy.value`), the range of ``s`` the
actuators' control ranges allow, every motor's set-point, and the synergy's direction in the
motors' joint coordinates (the grip law's ``c``, :mod:`talon.grip`). The talon's synergy is its
thumb's set-point [rad], one motor moved one for one.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from .errors import ConfigError
from .hand import Synergy
from .simulator import SetpointRange

__all__ = ["MotorSynergy"]


class MotorSynergy:
    """The synergy of the motors ``actuators`` (ids, motor order) of ``model`` in ``data``.

    Args:
        model, data: The scene (``data.ctrl`` is written and read).
        actuators: The motors' actuator ids. Shape (q,).
        synergy: The description's ``close`` and ``open``, one entry per motor.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, actuators: Any, synergy: Synergy) -> None:
        self.model, self.data = model, data
        self.actuators = np.asarray(actuators, dtype=np.int64)
        self.close = np.asarray(synergy.close, dtype=float)
        self.open = np.asarray(synergy.open, dtype=float)
        # the value is read back through the first motor the synergy moves
        self._lead = int(np.flatnonzero(self.close)[0])
        self._one = (
            (int(self.actuators[0]), float(self.open[0]), float(self.close[0])) if self.close.size == 1 else None
        )
        self.range = self._range()
        """The synergy values every motor's control range allows, or ``None`` when none is limited."""

    def _range(self) -> SetpointRange | None:
        m, low, high, limited = self.model, -math.inf, math.inf, False
        for a, c, o in zip(self.actuators.tolist(), self.close.tolist(), self.open.tolist(), strict=True):
            if c == 0.0 or not m.actuator_ctrllimited[a]:
                continue
            lo, hi = sorted(((float(m.actuator_ctrlrange[a, 0]) - o) / c, (float(m.actuator_ctrlrange[a, 1]) - o) / c))
            low, high, limited = max(low, lo), min(high, hi), True
        return SetpointRange(low, high) if limited else None

    @property
    def value(self) -> float:
        """The synergy value of the set-points now, ``(ctrl - open) / close`` of the lead motor."""
        i = self._lead
        return (float(self.data.ctrl[self.actuators[i]]) - float(self.open[i])) / float(self.close[i])

    def set(self, q: float) -> None:
        """Every motor's set-point to ``open + close q``.

        Raises:
            ConfigError: ``q`` not finite, or outside :attr:`range`.
        """
        if not math.isfinite(q):
            raise ConfigError("grip", q, "must be a finite angle [rad]")
        limits = self.range
        if limits is not None and not (limits.low <= q <= limits.high):
            raise ConfigError("grip", q, f"must be within the actuator's range [{limits.low}, {limits.high}] rad")
        if self._one is not None:  # one motor: one assignment (the talon's, every step)
            a, o, c = self._one
            self.data.ctrl[a] = o + c * q
        else:
            self.data.ctrl[self.actuators] = self.open + self.close * q

    def reset(self) -> None:
        """Every motor at its ``open`` set-point."""
        self.data.ctrl[self.actuators] = self.open

    @property
    def setpoints(self) -> np.ndarray:
        """Every motor's set-point now (ctrl units). Shape (q,)."""
        return self.data.ctrl[self.actuators]

    def set_setpoints(self, values: Any) -> None:
        """Set every motor's set-point (ctrl units), each within its actuator's range.

        Raises:
            ConfigError: not ``q`` finite numbers, or one outside its actuator's range.
        """
        v = np.asarray(values, dtype=float)
        if v.shape != self.actuators.shape or not np.isfinite(v).all():
            raise ConfigError("motor set-points", values, f"must be {self.actuators.size} finite numbers")
        m = self.model
        for a, x in zip(self.actuators.tolist(), v.tolist(), strict=True):
            lo, hi = m.actuator_ctrlrange[a]
            if m.actuator_ctrllimited[a] and not (lo <= x <= hi):
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a)
                raise ConfigError(f"set-point of '{name}'", float(x), f"must be within its range [{lo}, {hi}]")
        self.data.ctrl[self.actuators] = v

    @property
    def direction(self) -> np.ndarray | None:
        """Each motor's joint-coordinate change per unit synergy, ``close_i / gear_i`` (the grip
        law's ``c``), shape (q,); ``None`` for one motor moved one for one (the talon's)."""
        c = self.close / self.model.actuator_gear[self.actuators, 0]
        return None if c.shape == (1,) and c[0] == 1.0 else c
