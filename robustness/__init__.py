"""Contact and grasp robustness measures (Prattichizzo, Salisbury & Bicchi).

Pure numerics: numpy, scipy and the conic solvers; never MuJoCo or Rerun. The input is a
:class:`GraspSnapshot`; the outputs are frozen result objects that explain themselves.
"""

from .errors import MissingDataError, RobustnessError, SnapshotError, SolverError
from .snapshot import FRICTION_MODELS, GraspSnapshot, load_snapshot, paper_grasp_path

__all__ = [
    "FRICTION_MODELS",
    "GraspSnapshot",
    "MissingDataError",
    "RobustnessError",
    "SnapshotError",
    "SolverError",
    "load_snapshot",
    "paper_grasp_path",
]
