"""Declarative building blocks of a scenario: time profiles, disturbances, sensing, the scenario.

A scenario says *what happens over time* — the grip set-point, the external wrenches applied to
the block, the sensing options (``Sensing``: the simulator's own :class:`talon.sensing.SensorModel`,
defined once), how long it lasts — and nothing about how it is simulated: no
MuJoCo, no numerics beyond evaluating its profiles. Profiles are vectorised: ``profile(t)`` takes
an array of times [s] and returns one value per time, so a runner can tabulate a whole run once.

All times are seconds from the start of the recorded run (after the unrecorded settling phase);
angles are radians, forces newtons, moments newton-metres, in the simulator's world frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Protocol, runtime_checkable

import numpy as np

from robustness.errors import FieldError
from talon.sensing import SensorModel as Sensing

__all__ = [
    "Constant",
    "Disturbance",
    "Keyframes",
    "Profile",
    "Ramp",
    "Scenario",
    "ScenarioError",
    "Sensing",
    "SmoothPulse",
]


MAX_DURATION = 3600.0
"""Longest scenario [s]: a run tabulates its profiles up front (3.6 million 1 ms steps)."""


class ScenarioError(FieldError, ValueError):
    """A scenario or one of its options is invalid (the message names the field and the range).

    Attributes:
        field: Name of the offending field or option.
        value: The offending value.
        allowed: What would have been accepted.
    """


@runtime_checkable
class Profile(Protocol):
    """A scalar function of time, evaluated on arrays: ``profile(t) -> values``, same shape."""

    def __call__(self, t: np.ndarray) -> np.ndarray: ...


def _smoothstep(s: np.ndarray) -> np.ndarray:
    """Cosine ease from 0 (s <= 0) to 1 (s >= 1) with zero slope at both ends, like a hand."""
    s = np.clip(s, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(math.pi * s)


@dataclass(frozen=True)
class Constant:
    """The same value at every time."""

    value: float

    def __call__(self, t: np.ndarray) -> np.ndarray:
        return np.full(np.shape(t), float(self.value))


@dataclass(frozen=True)
class Ramp:
    """``start_value`` until ``start_time``, a ramp to ``end_value`` at ``end_time``, then held.

    Attributes:
        start_time, end_time: Ramp interval [s], ``end_time >= start_time``.
        start_value, end_value: Values before and after the ramp.
        smooth: Cosine ease (zero slope at both ends) instead of a straight line.
    """

    start_time: float
    end_time: float
    start_value: float
    end_value: float
    smooth: bool = False

    def __post_init__(self) -> None:
        if not self.end_time >= self.start_time:
            raise ScenarioError("Ramp.end_time", self.end_time, f"must be >= start_time {self.start_time}")

    def __call__(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        span = self.end_time - self.start_time
        if span <= 0.0:
            s = (t >= self.start_time).astype(float)
        else:
            s = np.clip((t - self.start_time) / span, 0.0, 1.0)
        if self.smooth:
            s = _smoothstep(s)
        return self.start_value + (self.end_value - self.start_value) * s


@dataclass(frozen=True)
class Keyframes:
    """Piecewise-linear through ``points`` = ((t0, v0), (t1, v1), ...), held outside them."""

    points: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        times = [p[0] for p in self.points]
        if not times or any(b < a for a, b in zip(times, times[1:], strict=False)):
            raise ScenarioError("Keyframes.points", self.points, "must be a non-empty list sorted by time")

    def __call__(self, t: np.ndarray) -> np.ndarray:
        times, values = zip(*self.points, strict=True)
        return np.interp(np.asarray(t, dtype=float), times, values)


@dataclass(frozen=True)
class SmoothPulse:
    """A hand-like push: zero, a smooth rise to ``peak``, held, a smooth release back to zero.

    Attributes:
        start: Time the rise begins [s].
        rise: Rise duration [s] (> 0).
        hold: Time spent at the peak [s] (>= 0).
        fall: Release duration [s] (> 0).
        peak: Peak magnitude (multiplies the disturbance direction).
    """

    start: float
    rise: float
    hold: float
    fall: float
    peak: float = 1.0

    def __post_init__(self) -> None:
        for name in ("rise", "fall"):
            if not getattr(self, name) > 0.0:
                raise ScenarioError(f"SmoothPulse.{name}", getattr(self, name), "must be > 0 s")
        if not self.hold >= 0.0:
            raise ScenarioError("SmoothPulse.hold", self.hold, "must be >= 0 s")

    @property
    def end(self) -> float:
        """Time the release is complete [s]."""
        return self.start + self.rise + self.hold + self.fall

    def __call__(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        up = _smoothstep((t - self.start) / self.rise)
        down = _smoothstep((t - (self.start + self.rise + self.hold)) / self.fall)
        return self.peak * (up - down)


@dataclass(frozen=True)
class Disturbance:
    """An external wrench on the block: ``direction * profile(t)``, world frame, at the block's COM.

    Attributes:
        label: Short name shown in the recording and the summary ("push", "twist", ...).
        direction: Wrench per unit of profile value, ``(fx, fy, fz, mx, my, mz)`` [N, N·m].
        profile: Scalar magnitude over time.
    """

    label: str
    direction: tuple[float, float, float, float, float, float]
    profile: Profile

    def __post_init__(self) -> None:
        d = np.asarray(self.direction, dtype=float)
        if d.shape != (6,) or not np.all(np.isfinite(d)):
            raise ScenarioError(f"Disturbance[{self.label}].direction", self.direction, "must be 6 finite numbers")

    def wrench(self, t: np.ndarray) -> np.ndarray:
        """The wrench at each time. Shape (len(t), 6) [N, N·m]."""
        return np.asarray(self.profile(np.asarray(t, dtype=float)))[:, None] * np.asarray(self.direction)


@dataclass(frozen=True)
class Scenario:
    """What happens to the grasp over time; the runner turns it into a simulation and a recording.

    Attributes:
        name: Command-line name, lower case with dashes (``paper-disturbances``).
        summary: One line for ``talon run --list``.
        duration: Recorded duration [s] (> 0).
        grip: Grip set-point over time, the thumb's joint angle [rad].
        disturbances: External wrenches on the block, summed.
        sensing: Sensing options (:class:`talon.sensing.SensorModel`, also exported as ``Sensing``).
        seed: Seed for sensor noise (and anything random in the simulator).
        settle: Unrecorded time with the initial grip set-point before t = 0 [s], so that the
            recording starts from a settled grasp; the block's pose at t = 0 is the held pose.
        analysis_period: Time between two evaluations of the measures [s]; ``None`` means
            every control step.
        stop_displacement: End the run early once the block has moved this far from its held
            pose [m] (the block is lost); ``None`` never stops early.
        description: Longer text: what to look at in the recording.
    """

    name: str
    summary: str
    duration: float
    grip: Profile
    disturbances: tuple[Disturbance, ...] = ()
    sensing: Sensing = field(default_factory=Sensing)
    seed: int = 0
    settle: float = 0.5
    analysis_period: float | None = None
    stop_displacement: float | None = None
    description: str = ""

    def __post_init__(self) -> None:
        if not (isinstance(self.duration, (int, float)) and 0 < self.duration <= MAX_DURATION):
            raise ScenarioError("duration", self.duration, f"must be a number of seconds in (0, {MAX_DURATION:g}]")
        if not (math.isfinite(self.settle) and self.settle >= 0):
            raise ScenarioError("settle", self.settle, "must be a finite number of seconds >= 0")
        if self.analysis_period is not None and not (math.isfinite(self.analysis_period) and self.analysis_period > 0):
            raise ScenarioError("analysis_period", self.analysis_period, "must be a number of seconds > 0")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ScenarioError("seed", self.seed, "must be an integer >= 0")
        if self.stop_displacement is not None and not self.stop_displacement > 0:
            raise ScenarioError("stop_displacement", self.stop_displacement, "must be > 0 m")

    def grip_at(self, t: np.ndarray) -> np.ndarray:
        """Grip set-point at each time. Shape (len(t),) [rad]."""
        return np.asarray(self.grip(np.asarray(t, dtype=float)), dtype=float)

    def disturbance_at(self, t: np.ndarray) -> np.ndarray:
        """Total external wrench on the block at each time. Shape (len(t), 6) [N, N·m]."""
        t = np.asarray(t, dtype=float)
        total = np.zeros((t.shape[0], 6))
        for d in self.disturbances:
            total += d.wrench(t)
        return total

    def with_options(self, **changes: object) -> Scenario:
        """A copy with some fields changed (validated again), e.g. ``duration=1.0``."""
        return replace(self, **changes)
