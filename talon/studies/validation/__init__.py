"""Do the measures predict the physics? A validation study of CR, PCR and PGR against MuJoCo.

For each grasp of the study and each direction of the scaled wrench space (seeded random ones and
adversarial ones from the linear model, :mod:`robustness.linear`), a disturbance is raised by the
quasi-static protocol until the block has no static equilibrium in the hand, and the magnitudes
at which MuJoCo shows slip, sliding, detachment, new contacts, displacement and loss are compared
with what the measures and the linear model predict. The package, one concept per module:

* :mod:`.design`: the grasps, the directions, the tasks and the study's named constants;
* :mod:`.protocol`: load stepping with continuation, holds until rest, bisection of every event;
* :mod:`.events`: what a run watches at every step (the load, the events, the rest criterion);
* :mod:`.ramp`: the continuous ramp the study used before the protocol (kept as a tool);
* :mod:`.task`: one task (settle, the measures and s_lin at s = 0, force-distribution check,
  protocol): one row;
* :mod:`.schedule`: where the tasks run (this process, or Dask);
* :mod:`.table`: the results table, whose schema is one typed row (:class:`ResultRow`);
* :mod:`.analysis`: the statistics (per-grasp findings, rank correlations, quasi-static check);
* :mod:`.figures`: the PNGs (matplotlib); :mod:`.report`: the findings as text;
* :mod:`.study`: the study end to end (:func:`run_study`, :func:`resummarise`).

Dask and matplotlib are imported only where they are used; they come with the ``study`` extra
(:mod:`talon.studies.extra`). The names below are the study's public API.
"""

from __future__ import annotations

from .analysis import quasi_static_report, summarise, worst_row
from .design import (
    ADVERSARIAL,
    ANALYSIS_PERIOD,
    BISECTION_TOL,
    CONE_RTOL,
    FRICTIONS,
    GRIP_SQUEEZES,
    LOSS_ANGLE,
    LOSS_DISTANCE,
    QUASI_STATIC_RTOL,
    RAMP_CAP,
    RAMP_RATE,
    SLIDE_SPEED,
    GraspVariant,
    StudyConfig,
    Task,
    directions,
    grasp_variants,
)
from .figures import write_figures
from .protocol import ProtocolEvents, ProtocolSettings, quasi_static_events, settle_to_rest
from .ramp import RampEvents, ramp_events
from .report import format_report
from .schedule import execute
from .study import record_ramp, resummarise, run_study
from .table import TABLE_COLUMNS, ResultRow, read_table, write_table
from .task import force_distribution_check, make_sim, run_task, settle

__all__ = [
    "ADVERSARIAL",
    "ANALYSIS_PERIOD",
    "BISECTION_TOL",
    "ProtocolEvents",
    "ProtocolSettings",
    "quasi_static_events",
    "settle_to_rest",
    "CONE_RTOL",
    "FRICTIONS",
    "GRIP_SQUEEZES",
    "GraspVariant",
    "LOSS_ANGLE",
    "LOSS_DISTANCE",
    "QUASI_STATIC_RTOL",
    "RAMP_CAP",
    "RAMP_RATE",
    "RampEvents",
    "ResultRow",
    "SLIDE_SPEED",
    "StudyConfig",
    "TABLE_COLUMNS",
    "Task",
    "directions",
    "execute",
    "force_distribution_check",
    "format_report",
    "grasp_variants",
    "make_sim",
    "quasi_static_report",
    "ramp_events",
    "read_table",
    "record_ramp",
    "resummarise",
    "run_study",
    "run_task",
    "settle",
    "summarise",
    "worst_row",
    "write_figures",
    "write_table",
]
