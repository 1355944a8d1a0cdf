"""The compiled tier (numba): the measures' per-state algebra and the PGR search for hands of at
most :data:`QMAX` joints, one concept per module (the README's table lists them).

Kernels are compiled on first use and cached on disk (:mod:`robustness.jit`), so only the first
run after installation pays the compilation.
"""

from .bounds import rayleigh_tables, state_bounds
from .grasp import OK, PRUNED, SINGULAR, UNBOUNDED, UNSETTLED, Grasp, Rows, Status, named, packed, table_width
from .prepare import contact_tables, distances, prepare
from .search import QMAX, bucket_order, line_search, scan, solve_state, visiting_order

__all__ = [
    "OK",
    "PRUNED",
    "QMAX",
    "SINGULAR",
    "UNBOUNDED",
    "UNSETTLED",
    "Grasp",
    "Rows",
    "Status",
    "bucket_order",
    "contact_tables",
    "distances",
    "line_search",
    "named",
    "packed",
    "prepare",
    "rayleigh_tables",
    "scan",
    "solve_state",
    "state_bounds",
    "table_width",
    "visiting_order",
]
