"""The reference inner problem of PCR/PGR: ``max_y min_k d_k(t0 + E y)`` for one contact state.

For any ``m = dim F_a`` (0 included) and either friction model: :func:`solve_conic` solves it as
an SOCP in ``(y, s)`` with Clarabel; for the pyramidal model every constraint is linear and
:func:`solve_lp` solves the LP through qpsolvers. Both polish the interior-point solution by
Newton's method on its active rows (:func:`polish`). The compiled kernels solve the same problem
exactly by other means (a certified 1-D method for ``m <= 1``, cutting planes for larger ``m``);
the tests check that both agree.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .distances import NORM_NONE, NORM_TANGENT, ConstraintRows
from .errors import SolverError
from .tolerances import CONIC_KTRATIO, CONIC_TOL, POLISH_ACTIVE_TOL, POLISH_FTOL, POLISH_ITERATIONS

QUIET = np.errstate(divide="ignore", invalid="ignore", over="ignore")
"""Divisions by zero and infinities are part of the vectorised algebra (masked afterwards)."""


def _conic_data(rows: ConstraintRows, applies: np.ndarray, t0: np.ndarray, E: np.ndarray):
    """Clarabel data for max s s.t. d_k(t0 + E y) >= s, ``A x + slack = b`` with x = (y, s): the
    linear block (A_lin, b_lin) and a list of second-order cone blocks."""
    m = E.shape[1]
    T = t0.reshape(-1, 3)
    V = E.reshape(T.shape[0], 3, m)
    lin_A, lin_b, soc = [], [], []
    for r in np.flatnonzero(applies):
        i = rows.contact[r]
        a = rows.a[r]
        row0 = np.concatenate([-(a @ V[i]), [1.0]])
        b0 = float(a @ T[i] + rows.b[r])
        if rows.norm[r] == NORM_NONE or rows.c[r] == 0.0:
            lin_A.append(row0)
            lin_b.append(b0)
            continue
        comp = [0, 1] if rows.norm[r] == NORM_TANGENT else [0, 1, 2]
        c = rows.c[r]
        blockA = [row0] + [np.concatenate([-c * V[i][k], [0.0]]) for k in comp]
        blockb = [b0] + [c * T[i][k] for k in comp]
        soc.append((np.array(blockA), np.array(blockb)))
    return np.array(lin_A).reshape(-1, m + 1), np.array(lin_b), soc


def solve_conic(
    rows: ConstraintRows, applies: np.ndarray, t0: np.ndarray, E: np.ndarray, tol: float = CONIC_TOL
) -> tuple[float, np.ndarray]:
    """Solve the inner problem as an SOCP with Clarabel (any ``m``, any friction model), on the
    grasp's ``rows`` that ``applies`` (r,) says apply, ``t0`` the contact-frame forces at ``y = 0``
    (3n,) [N] and ``E`` (3n, m) the basis of ``F_a``: ``(value, y)``, the maximum of ``d_min`` [N]
    and a maximiser (m,)."""
    import clarabel

    m = E.shape[1]
    lin_A, lin_b, soc = _conic_data(rows, applies, t0, E)
    A = sp.csc_matrix(np.vstack([lin_A] + [blk[0] for blk in soc]))
    b = np.concatenate([lin_b] + [blk[1] for blk in soc])
    cones = []
    if lin_A.shape[0]:
        cones.append(clarabel.NonnegativeConeT(lin_A.shape[0]))
    cones += [clarabel.SecondOrderConeT(blk[0].shape[0]) for blk in soc]
    P = sp.csc_matrix((m + 1, m + 1))
    q = np.concatenate([np.zeros(m), [-1.0]])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = tol
    settings.tol_ktratio = CONIC_KTRATIO
    sol = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
    status = str(sol.status)
    if status not in ("Solved", "AlmostSolved"):
        raise SolverError(f"solver: Clarabel did not solve the inner SOCP ({status})")
    return polish(rows, applies, t0, E, np.asarray(sol.x)[:m])


def _rows_at(rows: ConstraintRows, idx: np.ndarray, t0: np.ndarray, E: np.ndarray, y: np.ndarray):
    """Values (k,) and gradients in y (k, m) of rows ``idx`` at ``y``."""
    m = E.shape[1]
    T = t0.reshape(-1, 3)[rows.contact[idx]]  # (k, 3)
    V = E.reshape(t0.size // 3, 3, m)[rows.contact[idx]]  # (k, 3, m)
    p = T + V @ y  # (k, 3)
    proj = np.ones((idx.size, 3))
    proj[rows.norm[idx] == NORM_TANGENT, 2] = 0.0
    proj[rows.norm[idx] == NORM_NONE] = 0.0
    pp = p * proj
    norm = np.sqrt(np.einsum("kj,kj->k", pp, pp))
    c = rows.c[idx]
    val = np.einsum("kj,kj->k", rows.a[idx], p) + rows.b[idx] - c * norm
    unit = np.where(norm[:, None] > 0.0, pp / norm[:, None], 0.0)
    grad = np.einsum("kj,kjm->km", rows.a[idx] - c[:, None] * unit, V)
    return val, grad


@QUIET
def polish(
    rows: ConstraintRows,
    applies: np.ndarray,
    t0: np.ndarray,
    E: np.ndarray,
    y: np.ndarray,
    active_tol: float = POLISH_ACTIVE_TOL,
) -> tuple[float, np.ndarray]:
    """Refine an interior-point solution by Newton's method on its active constraints: ``(d_min, y)``
    at the better of the two points.

    At a vertex of the max-min, ``m + 1`` rows are equal to the optimum ``s``: Newton on
    ``d_k(y) = s`` for those rows converges quadratically from the solver's point. The polished
    point is kept only if its ``d_min`` is higher (every point's ``d_min`` is attained, so this
    can only move the value towards the true maximum).
    """
    m = E.shape[1]
    idx = np.flatnonzero(applies)
    val, _ = _rows_at(rows, idx, t0, E, y)
    best_v, best_y = float(val.min()), y
    if m == 0:
        return best_v, y
    order = np.argsort(val)
    act = idx[order[: m + 1]]
    if val[order[m]] - val[order[0]] > active_tol:
        return best_v, y  # fewer than m + 1 active rows: a smooth peak, keep the solver's point
    x = np.concatenate([y, [best_v]])
    for _ in range(POLISH_ITERATIONS):
        v, g = _rows_at(rows, act, t0, E, x[:m])
        F = v - x[m]
        Jac = np.hstack([g, -np.ones((m + 1, 1))])
        try:
            x = x - np.linalg.solve(Jac, F)
        except np.linalg.LinAlgError:
            break
        if np.max(np.abs(F)) <= POLISH_FTOL * (1.0 + abs(x[m])):
            break
    val2, _ = _rows_at(rows, idx, t0, E, x[:m])
    if np.all(np.isfinite(val2)) and val2.min() > best_v:
        return float(val2.min()), x[:m]
    return best_v, best_y


def solve_lp(
    rows: ConstraintRows, applies: np.ndarray, t0: np.ndarray, E: np.ndarray, tol: float = CONIC_TOL
) -> tuple[float, np.ndarray]:
    """Solve the inner problem of the pyramidal friction model as an LP through qpsolvers.

    Same arguments and result as :func:`solve_conic`; every applicable row must be linear.
    """
    import qpsolvers

    m = E.shape[1]
    lin_A, lin_b, soc = _conic_data(rows, applies, t0, E)
    if soc:
        raise SolverError("friction_model: the LP path needs the pyramidal friction model (all constraints linear)")
    problem = qpsolvers.Problem(
        P=sp.csc_matrix((m + 1, m + 1)),
        q=np.concatenate([np.zeros(m), [-1.0]]),
        G=sp.csc_matrix(lin_A),
        h=lin_b,
    )
    solution = qpsolvers.solve_problem(problem, solver="clarabel", tol_gap_abs=tol, tol_gap_rel=tol, tol_feas=tol)
    if not solution.found:
        raise SolverError("solver: qpsolvers/clarabel did not solve the inner LP")
    return polish(rows, applies, t0, E, np.asarray(solution.x)[:m])
