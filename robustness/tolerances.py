"""Every tolerance and tuning constant of the engine, in one place, with its unit.

Both tiers import them from here, the reference one (maps, inner solvers, search) and the compiled
kernels. A tolerance changes results; a tuning constant changes only speed (the tests check that
the answer does not depend on it). Numba freezes these values into the compiled kernels;
the kernel cache notices a change of this file (see :mod:`robustness.jit`).
"""

from __future__ import annotations

import numpy as np

# ------------------------------------------------------------------ rank and linear algebra
RANK_RTOL = 1e-9
"""Relative tolerance on singular values (ratio to the largest) below which a matrix is taken as
rank deficient: used for H1 / eq. 12 and for dim F_a [-]."""

QL_ITERATIONS = 30
"""Safety cap on the QL steps per eigenvalue of the 6x6 symmetric eigenvalue method (about two
suffice) [-]."""

INVERSE_ITERATIONS = 6
"""Inverse-iteration steps for the candidate directions of the Rayleigh bounds of sigma [-]. Any
unit vector gives a valid bound; these only make the bounds tight."""

GRAM_SHIFT, GRAM_SHIFT_FLOOR = 1e-12, 1e-300
"""Shift of the Gram matrices before their Cholesky factor (singular ones exist): relative to
the trace [-], and at least the floor [same unit as the Gram matrix]."""

GRAM_TEST_RTOL = 1e-12
"""Margin of the Gram test of :func:`robustness.kernels.bounds.gram_below`, relative to the trace
of the Gram matrix: a failed Cholesky factor of ``Gram - (tau - GRAM_TEST_RTOL trace) I`` proves
``lambda_min <= tau`` despite its rounding (about ``36 eps trace``) [-]."""

TINY = float(np.finfo(float).tiny)
"""Floor of the Rayleigh sums before ``sigma_lb = 1 / sqrt(rmin)`` [unit of G G^T]."""

# ---------------------------------------------------------------------------- inner problem
INNER_ATOL = 1e-11
"""Certified absolute gap of the exact inner solvers (1-D and cutting planes) on ``d_min`` [N]."""

CONIC_TOL = 1e-11
"""Clarabel's gap and feasibility tolerances for the conic and LP paths [N, relative]."""

CONIC_KTRATIO = 1e-9
"""Clarabel's tolerance on the ratio kappa/tau of its homogeneous embedding [-]."""

POLISH_FTOL = 1e-15
"""Newton polishing stops when every active row equals the optimum to this relative size [-]."""

POLISH_ACTIVE_TOL = 1e-6
"""Rows within this distance of the smallest one count as active when polishing [N]."""

POLISH_ITERATIONS = 8
"""Newton steps of the polishing of a conic solution at most [-]."""

MAX_BRACKET_ITERATIONS = 200
"""Safety cap on the cutting-plane iterations of the 1-D solver (it converges in ~10) [-]."""

PAIR_NEWTON_STEPS = 8
"""Newton steps on the crossing of the two active rows of the 1-D solver at most [-]."""

PAIR_NEWTON_YTOL = 1e-15
"""Relative step size at which the pair Newton iteration stops [-]."""

SHRINK_FOR_CUT = 0.5
"""A cutting-plane step of the 1-D solver is kept only if the previous one shrank the bracket
below this ratio; otherwise the next step bisects [-]."""

LINE_BOUND_POINTS = 3
"""Grid points per line of the 1-D solver's first stage, whose bound the PGR search tries first [-]."""

LINE_ZOOM_POINTS = 9
"""Grid points of the 1-D solver inside the bracket before Newton on the active pair [-]."""

LP_TOL = 1e-12
"""Pivot and dual-sign tolerance of the vertex simplex, on unit-norm directions [-]."""

LP_MAX_PIVOTS = 500
"""Safety cap on the pivots of one linear program (a few are the rule) [-]."""

COND_MAX = 1e8
"""Largest condition estimate ``||B||_inf ||B^-1||_inf`` of a basis whose multipliers certify a
bound [-]: a nearly singular basis (two rows of almost parallel slopes) gives multipliers that
satisfy nothing, and its certificate is not used."""

KELLEY_ROUNDS = 300
"""Safety cap on the rounds of tangent planes of one inner problem [-]."""

MAX_CUTS = 4096
"""Room for tangent planes of one inner problem (rows of the linear program) [-]."""

# ---------------------------------------------------------------------------- the PGR search
BASES = 4
"""Optimal bases of earlier normal-component programs kept as starts for the dual simplex [-]."""

PRE_ROUNDS = 2
"""Rounds of planes of the search's second certificate (every constraint, before E and sigma) [-]."""

LEAD_TOUCHING = 4
"""States with at most this many touching (non-detached) contacts are searched first, fewest
contacts first and best bound first among equals: the best states of a grasp rarely need more
than three or four contacts (every touching contact adds constraints to the minimum), so they
set a strong incumbent early. The others follow in index order, where consecutive states share
most contacts and the last optimal basis of the normal-component program is a good start [-]."""

PROBE_BLOCK = 32
"""In the one-joint search's grading pass, after every PROBE_BLOCK graded states the best of them
(by its grid value) is evaluated exactly, to raise the incumbent that ends the pass [-]."""

BUCKETS = 64
"""The one-joint search grades the states by buckets of their bounds (best bucket first, index
order within one, so that consecutive states share most contacts' sums) and stops at the first
bucket whose upper edge cannot beat the incumbent [-]."""

PARALLEL_STATES = 65536
"""Searches of two- and three-joint grasps with more candidate states than this run on every
available core (threads of the GIL-free kernel sharing one incumbent) [-]."""

SCAN_BLOCK = 8192
"""States per range of a threaded search; the ranges are dealt to the threads in turn [-]."""
