"""The compiled tier (numba): the measures' per-state algebra and the PGR search for hands of any
number of joints, one concept per module (the README's table lists them; caching:
:mod:`robustness.jit`).
"""

from .bounds import grasp_bounds, rayleigh_tables, state_bounds
from .grasp import (
    NO_PRESTRAIN,
    OK,
    SINGULAR,
    UNBOUNDED,
    UNSETTLED,
    Rows,
    Status,
    named,
    packed,
    table_width,
    with_prestrain,
)
from .prepare import contact_tables, distances, prepare, state_forces
from .search import (
    line_search,
    scan,
    solve_line_state,
    solve_plane_state,
    solve_state,
    state_solver,
    visiting_order,
)

__all__ = [
    "NO_PRESTRAIN",
    "OK",
    "SINGULAR",
    "UNBOUNDED",
    "UNSETTLED",
    "Rows",
    "Status",
    "contact_tables",
    "distances",
    "grasp_bounds",
    "line_search",
    "named",
    "packed",
    "prepare",
    "rayleigh_tables",
    "scan",
    "solve_line_state",
    "solve_plane_state",
    "solve_state",
    "state_bounds",
    "state_forces",
    "state_solver",
    "table_width",
    "visiting_order",
    "with_prestrain",
]
