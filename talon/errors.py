"""The one root error of the MuJoCo bridge and its specific subclasses.

Every error keeps its data as attributes (``field``, ``value``, ``allowed``) as well as in its
message, so that a caller can react to it without parsing text, and the command line can print
it as one line.
"""

from __future__ import annotations

from robustness.errors import FieldError

__all__ = ["TalonError", "ModelError", "ConfigError", "GraspLostError", "OutputError", "SimulationError"]


class TalonError(FieldError):
    """Root of every error raised by :mod:`talon`.

    Attributes:
        field: What was wrong: an argument, a model element or a simulated quantity
            (``model_path``, ``geom 'thumb_inner_pad'``, ``block displacement``).
        value: The offending value (as given, possibly abbreviated in the message).
        allowed: What would have been accepted.
    """


class ModelError(TalonError):
    """The MJCF file is missing, invalid, or lacks an element the bridge needs."""


class ConfigError(TalonError, ValueError):
    """An argument of the bridge (sensor option, stiffness, set-point, duration) is invalid."""


class GraspLostError(TalonError):
    """The block is no longer held: it moved away from the grasp pose or lost its contacts."""


class SimulationError(TalonError):
    """The simulation diverged (non-finite state)."""


class OutputError(TalonError):
    """An output file could not be written during a run (a full disk, a removed device)."""
