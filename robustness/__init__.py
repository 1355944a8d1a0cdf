"""Contact and grasp robustness measures (Prattichizzo, Salisbury & Bicchi).

Pure numerics: numpy, scipy and the conic solvers; never MuJoCo or Rerun. The input is a
:class:`GraspSnapshot`; the outputs are frozen result objects that explain themselves.
"""

from .anchored import AnchoredResult, anchored_pcr, anchored_pgr
from .classical import ClassicalMetrics, classical_metrics
from .distances import CONSTRAINT_NAMES, constraint_distances
from .engine import GraspModel
from .errors import MissingDataError, RobustnessError, SnapshotError, SolverError
from .maps import (
    STATES,
    composite_stiffness,
    contact_frames,
    contact_jacobian,
    contact_stiffness,
    grasp_matrix,
    internal_force_basis,
    is_immobilising,
    sigma_max,
    to_contact_frame,
    weighted_right_inverse,
)
from .measures import (
    ANCHORS,
    analyze,
    contact_robustness,
    potential_contact_robustness,
    potential_grasp_robustness,
)
from .results import Binding, CRResult, GraspAnalysis, PCRResult, PGRResult
from .runtime import single_threaded_blas
from .snapshot import FRICTION_MODELS, GraspSnapshot
from .snapshot_file import load_snapshot, paper_grasp_path

__all__ = [
    "ANCHORS",
    "AnchoredResult",
    "anchored_pcr",
    "anchored_pgr",
    "Binding",
    "CONSTRAINT_NAMES",
    "CRResult",
    "ClassicalMetrics",
    "GraspAnalysis",
    "GraspModel",
    "PCRResult",
    "PGRResult",
    "STATES",
    "analyze",
    "classical_metrics",
    "composite_stiffness",
    "constraint_distances",
    "contact_frames",
    "contact_jacobian",
    "contact_robustness",
    "contact_stiffness",
    "grasp_matrix",
    "internal_force_basis",
    "is_immobilising",
    "potential_contact_robustness",
    "potential_grasp_robustness",
    "sigma_max",
    "single_threaded_blas",
    "to_contact_frame",
    "weighted_right_inverse",
    "FRICTION_MODELS",
    "GraspSnapshot",
    "MissingDataError",
    "RobustnessError",
    "SnapshotError",
    "SolverError",
    "load_snapshot",
    "paper_grasp_path",
]
