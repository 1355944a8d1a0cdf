"""The compiled tier (numba): the measures' per-state algebra and the PGR search for hands of at
most :data:`QMAX` joints, one concept per module.

========================  ===================================================================
module                    concept
========================  ===================================================================
:mod:`.grasp`             the grasp as one named structure (:class:`Grasp`, :class:`Rows`),
                          its packing, the status codes (:class:`Status`)
:mod:`.prepare`           a snapshot's frames, ``G``, ``J``, forces; per-contact tables;
                          distances of given forces
:mod:`.factor`            eq. 5, 8, 12 of one state: factorisation, ``t0``, basis of ``F_a``,
                          ``sigma``
:mod:`.line`              the exact 1-D inner problem (at most one joint)
:mod:`.planes`            the inner problem in R^m by cutting planes and a vertex simplex
:mod:`.certificates`      the normal-force certificate that a state cannot win
:mod:`.bounds`            the bounds of every state at once
:mod:`.search`            one state's evaluation and the branch-and-bound over states
========================  ===================================================================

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
