"""Do the measures predict the physics? A validation study of CR, PCR and PGR against MuJoCo.

For each grasp of the study and each seeded direction of the scaled wrench space, a disturbance
is ramped quasi-statically until the block is lost, and the magnitudes at which MuJoCo shows
slip, sliding, detachment and loss are compared with what the measures predict (the events and
their definitions: :mod:`.ramp`). The package, one concept per module:

* :mod:`.design`: the grasps, the directions, the tasks and the study's named constants;
* :mod:`.ramp`: one ramp on the run loop and the events it detects;
* :mod:`.task`: one task (settle, the measures at s = 0, force-distribution check, ramp): one row;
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
    ANALYSIS_PERIOD,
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
from .ramp import RampEvents, ramp_events
from .report import format_report
from .schedule import execute
from .study import record_ramp, resummarise, run_study
from .table import TABLE_COLUMNS, ResultRow, read_table, write_table
from .task import force_distribution_check, make_sim, run_task, settle

__all__ = [
    "ANALYSIS_PERIOD",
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
