"""The sensor model: what the talon's instrument reports about each pad contact.

The default :class:`SensorModel` is ground truth: the per-pad contacts exactly as MuJoCo
computes them. Each option imitates one property of the paper's Instrumented Talon (section 4)
and can be combined with the others:

``in_plane_only``
    The talon's strain-gauge force sensors "are only able to sense forces in the finger plane":
    the reported force is the true force projected on the finger plane (the plane orthogonal to
    ``plane_normal``, the hand frame's z axis by default); the out-of-plane component reads 0.
``force_noise`` [N]
    Electrical noise of the force sensors: independent zero-mean Gaussian noise with this
    standard deviation on each force component (before the in-plane projection, so an in-plane
    sensor is noisy in the plane only).
``position_noise`` [m]
    Localisation error of the tactile pads: zero-mean Gaussian noise with this standard
    deviation along each of the two directions tangent to the pad (orthogonal to the contact
    normal), so the reported point stays on the pad's surface.
``moving_average`` [steps]
    The paper's measures are "obtained through averaging because of sensor noise": the reported
    force and position of each pad are the mean of its last ``moving_average`` samples, one
    sample per simulation step (a pad's mean is over the steps it was touching in the window;
    a pad is reported only while it touches). 1 means no averaging.
``estimate_wrench``
    The paper "processed [sensor measurements] at a faster rate to estimate the external
    wrench": the wrench the measures see is ``w = -G t`` of the *sensed* contacts (the
    simulator's ``wrench_source = "estimated"``), not the known gravity plus disturbance.
``seed``
    Seed of the noise generator, for reproducible runs (``None``: the simulator's seed).

:meth:`SensorModel.paper` combines them as the paper's instrument: in-plane forces, noise,
averaging and the estimated wrench. The paper gives neither the noise level nor the averaging
window; :data:`PAPER_FORCE_NOISE` and :data:`PAPER_MOVING_AVERAGE` are this project's
assumptions (stated where they are defined).

Normals, friction and stiffness are reported as simulated: the pad's orientation is known to
the instrument from its kinematics.

:class:`SensorModel` is the one definition of these options: a scenario's ``sensing`` is one
(``scenarios.Sensing`` is this class), handed to the simulator unchanged.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from .errors import ConfigError

if TYPE_CHECKING:
    from .contacts import PadContact

__all__ = ["PAPER_FORCE_NOISE", "PAPER_MOVING_AVERAGE", "SensorModel", "Sensor"]

PAPER_FORCE_NOISE = 0.05
"""Noise of each force component of :meth:`SensorModel.paper` [N]: 1 % of the largest pad force of
the paper's grasp, about 5 N (an assumption: the paper gives no figure)."""

PAPER_MOVING_AVERAGE = 50
"""Steps averaged by :meth:`SensorModel.paper` [steps]: 50 ms at the 1 ms step, short beside the
0.4 s rise of a disturbance (an assumption: the paper says only that its measures were "obtained
through averaging because of sensor noise")."""


@dataclass(frozen=True)
class SensorModel:
    """Options of the sensor model; the default is ground truth (see the module docstring).

    Attributes:
        in_plane_only: Report only the force component in the finger plane, as the real talon.
        plane_normal: Normal of the finger plane, world frame. Shape (3,) [-].
        force_noise: Standard deviation of the noise on each force component [N].
        position_noise: Standard deviation of the noise along each pad tangent [m].
        moving_average: Number of simulation steps averaged [steps], >= 1.
        estimate_wrench: The measures' wrench is ``-G t`` of the sensed contacts instead of the
            known gravity plus disturbance (see :attr:`wrench_source`).
        seed: Seed of the noise generator, or ``None`` (the simulator's: a scenario's seed).
    """

    in_plane_only: bool = False
    plane_normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    force_noise: float = 0.0
    position_noise: float = 0.0
    moving_average: int = 1
    estimate_wrench: bool = False
    seed: int | None = None

    @classmethod
    def paper(cls, **changes: object) -> SensorModel:
        """The paper's instrument (section 4): forces in the finger plane only, with noise
        (:data:`PAPER_FORCE_NOISE`), averaged (:data:`PAPER_MOVING_AVERAGE`), and the wrench
        estimated from them; ``changes`` override any option."""
        options: dict[str, object] = dict(
            in_plane_only=True,
            force_noise=PAPER_FORCE_NOISE,
            moving_average=PAPER_MOVING_AVERAGE,
            estimate_wrench=True,
        )
        return cls(**{**options, **changes})

    def __post_init__(self) -> None:
        for name in ("force_noise", "position_noise"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                unit = "N" if name == "force_noise" else "m"
                raise ConfigError(f"sensor.{name}", value, f"must be a finite number >= 0 {unit}")
        avg = self.moving_average
        if isinstance(avg, bool) or not isinstance(avg, (int, np.integer)) or avg < 1:
            raise ConfigError("sensor.moving_average", avg, "must be an integer >= 1 (steps)")
        if not isinstance(self.estimate_wrench, bool):
            raise ConfigError("sensor.estimate_wrench", self.estimate_wrench, "must be true or false")
        normal = np.asarray(self.plane_normal, dtype=float)
        if normal.shape != (3,) or not np.all(np.isfinite(normal)) or np.linalg.norm(normal) == 0:
            raise ConfigError("sensor.plane_normal", self.plane_normal, "must be 3 finite numbers, not all 0")

    @property
    def wrench_source(self) -> str:
        """The simulator's ``wrench_source`` for this sensor: ``"estimated"`` or ``"known"``."""
        return "estimated" if self.estimate_wrench else "known"

    @property
    def ground_truth(self) -> bool:
        """True when the sensor reports the simulated contacts unchanged (the wrench may still
        be estimated from them: :attr:`wrench_source`)."""
        return (
            not self.in_plane_only
            and self.force_noise == 0.0
            and self.position_noise == 0.0
            and self.moving_average == 1
        )

    @property
    def ideal(self) -> bool:
        """The same as :attr:`ground_truth` (the scenarios' word for it)."""
        return self.ground_truth


class Sensor:
    """A running instance of a :class:`SensorModel`: its noise generator and averaging window."""

    def __init__(self, model: SensorModel | None = None, seed: int | None = None) -> None:
        self.model = model if model is not None else SensorModel()
        self._seed = self.model.seed if self.model.seed is not None else seed
        n = np.asarray(self.model.plane_normal, dtype=float)
        self._plane_normal = n / np.linalg.norm(n)
        self.reset()

    def reset(self) -> None:
        """Restart the noise sequence from the seed and empty the averaging window."""
        self._rng = np.random.default_rng(self._seed)
        self._window: deque[dict[int, PadContact]] = deque(maxlen=self.model.moving_average)

    @property
    def needs_every_step(self) -> bool:
        """True when the sensor must sample every simulation step (moving average)."""
        return self.model.moving_average > 1

    def sample(self, contacts: list[PadContact]) -> None:
        """Take one sample of the true contacts (noise, projection) into the window."""
        self._window.append({c.index: self._corrupt(c) for c in contacts})

    def reading(self, contacts: list[PadContact]) -> list[PadContact]:
        """The sensed contacts for the pads in ``contacts`` (the true contacts now).

        Without averaging this takes a fresh sample; with averaging the window must have been
        fed by :meth:`sample` every step (the current step included).
        """
        if self.model.ground_truth:
            return list(contacts)
        if not self.needs_every_step or not self._window:
            self.sample(contacts)
        out = []
        for c in contacts:
            samples = [w[c.index] for w in self._window if c.index in w]
            if not samples:
                continue
            out.append(
                replace(
                    c,
                    force=np.mean([s.force for s in samples], axis=0),
                    position=np.mean([s.position for s in samples], axis=0),
                )
            )
        return out

    def _corrupt(self, c: PadContact) -> PadContact:
        m = self.model
        force = c.force
        position = c.position
        if m.force_noise > 0.0:
            force = force + self._rng.normal(0.0, m.force_noise, 3)
        if m.in_plane_only:
            force = force - (force @ self._plane_normal) * self._plane_normal
        if m.position_noise > 0.0:
            t1, t2 = _tangents(c.normal)
            e = self._rng.normal(0.0, m.position_noise, 2)
            position = position + e[0] * t1 + e[1] * t2
        return replace(c, force=np.array(force, dtype=float), position=np.array(position, dtype=float))


def _tangents(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors orthogonal to ``normal`` and to each other."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(normal, helper)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(normal, t1)
