"""The inner problem of PCR/PGR: ``max_y min_k d_k(t0 + E y)`` for one contact state.

Three exact solvers, chosen by ``m = dim F_a``:

* ``m = 0``: nothing to optimise, the value is ``d_min(t0)`` (closed form);
* ``m = 1``: :func:`maximise_1d` — every distance is ``alpha + beta y - c sqrt(A y^2 + 2 B y + C)``,
  a concave function of the scalar ``y``. The maximum of their minimum is either the peak of
  one of them (closed form, certified when that distance is the smallest there) or a kink
  between two, found by a bracketing cutting-plane method whose upper bound (the tangents at
  both ends of the bracket) certifies the gap. Vectorised over many states at once;
* ``m >= 2``: :func:`solve_conic` — an SOCP in ``(y, s)`` solved by Clarabel; for the pyramidal
  friction model every constraint is linear and :func:`solve_lp` solves the LP through qpsolvers.

All three agree where they overlap (the tests check it to 1e-8 relative).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .distances import NORM_FULL, NORM_NONE, NORM_TANGENT, ConstraintRows
from .errors import SolverError

__all__ = [
    "INNER_ATOL",
    "CONIC_TOL",
    "MAX_BRACKET_ITERATIONS",
    "AffineRows",
    "affine_rows",
    "maximise_1d",
    "solve_conic",
    "solve_lp",
]

INNER_ATOL = 1e-11
"""Certified absolute gap of the one-dimensional solver on ``d_min`` [N]."""

CONIC_TOL = 1e-11
"""Clarabel's gap and feasibility tolerances for the conic and LP paths [N, relative]."""

MAX_BRACKET_ITERATIONS = 200
"""Safety cap on the cutting-plane iterations of :func:`maximise_1d` (it converges in ~10) [-]."""

SHRINK_FOR_CUT = 0.5
"""A cutting-plane step is kept only if the previous one shrank the bracket below this ratio;
otherwise the next step bisects [-]."""


@dataclass(frozen=True)
class AffineRows:
    """Constraints restricted to a line ``t = t0 + e y``, each ``alpha + beta y - c sqrt(A y^2 +
    2 B y + C)``. Every array has shape (S, r): S states, r constraint rows. Rows that do not
    apply in a state have ``alpha = +inf`` and ``beta = c = 0``."""

    alpha: np.ndarray
    beta: np.ndarray
    c: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray

    def values(self, y: np.ndarray) -> np.ndarray:
        """Distances at ``y``; ``y`` shape (S,) -> (S, r), or (S, P) -> (S, P, r)."""
        if y.ndim == 1:
            yy = y[:, None]
            return self.alpha + self.beta * yy - self.c * _sqrt_quad(self.A, self.B, self.C, yy)
        yy = y[:, :, None]
        al, be, c = self.alpha[:, None], self.beta[:, None], self.c[:, None]
        q = _sqrt_quad(self.A[:, None], self.B[:, None], self.C[:, None], yy)
        return al + be * yy - c * q


def _sqrt_quad(A, B, C, y):
    return np.sqrt(np.maximum(A * y * y + 2.0 * B * y + C, 0.0))


def affine_rows(rows: ConstraintRows, applies: np.ndarray, t0: np.ndarray, e: np.ndarray) -> AffineRows:
    """Restrict every constraint row to the line ``t0 + e y`` for S states.

    Args:
        rows: The grasp's constraint rows (r of them).
        applies: Which rows apply in each state. Shape (S, r).
        t0: Forces at ``y = 0``, contact frames. Shape (S, 3n) [N].
        e: Direction of internal force (unit). Shape (S, 3n) [N per unit y].
    """
    S = t0.shape[0]
    T = t0.reshape(S, -1, 3)[:, rows.contact, :]  # (S, r, 3)
    V = e.reshape(S, -1, 3)[:, rows.contact, :]  # (S, r, 3)
    alpha = np.einsum("srk,rk->sr", T, rows.a) + rows.b
    beta = np.einsum("srk,rk->sr", V, rows.a)
    tangent = rows.norm == NORM_TANGENT
    full = rows.norm == NORM_FULL
    TV = T * V
    A = np.where(tangent, V[..., 0] ** 2 + V[..., 1] ** 2, np.where(full, np.sum(V * V, axis=2), 0.0))
    B = np.where(tangent, TV[..., 0] + TV[..., 1], np.where(full, np.sum(TV, axis=2), 0.0))
    C = np.where(tangent, T[..., 0] ** 2 + T[..., 1] ** 2, np.where(full, np.sum(T * T, axis=2), 0.0))
    c = np.broadcast_to(rows.c, alpha.shape)
    alpha = np.where(applies, alpha, np.inf)
    beta = np.where(applies, beta, 0.0)
    c = np.where(applies, c, 0.0)
    return AffineRows(alpha, beta, c, A, B, C)


def _value_and_slope(ar: AffineRows, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``f(y) = min_k d_k(y)`` and a supergradient (the slope of an active row), shapes (S,)."""
    yy = y[:, None]
    root = _sqrt_quad(ar.A, ar.B, ar.C, yy)
    d = ar.alpha + ar.beta * yy - ar.c * root
    k = np.argmin(d, axis=1)[:, None]
    f = np.take_along_axis(d, k, 1)[:, 0]
    rk = np.take_along_axis(root, k, 1)[:, 0]
    Ak = np.take_along_axis(ar.A, k, 1)[:, 0]
    Bk = np.take_along_axis(ar.B, k, 1)[:, 0]
    ck = np.take_along_axis(ar.c, k, 1)[:, 0]
    bk = np.take_along_axis(ar.beta, k, 1)[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        dnorm = np.where(rk > 0.0, (Ak * y + Bk) / rk, 0.0)
    return f, bk - ck * dnorm


def maximise_1d(ar: AffineRows, atol: float = INNER_ATOL) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact ``max_y min_k d_k(y)`` for S one-dimensional problems at once.

    Returns:
        ``(value, y, gap)``, each shape (S,): the best value found [N], its maximiser, and the
        certified bound on how far the true maximum can be above ``value`` [N] (<= ``atol``).

    Raises:
        SolverError: a problem is unbounded (no constraint limits ``|y|``).
    """
    S = ar.alpha.shape[0]
    zero = np.zeros(S)
    f0 = np.min(ar.alpha - ar.c * np.sqrt(ar.C), axis=1)  # f(0), (S,)
    # Bracket: at the maximiser every row is >= f(0). A row whose norm term grows faster than
    # its linear part bounds |y| (the force limits always do); a linear row bounds one side.
    sA = np.sqrt(ar.A)
    grow = ar.c * sA - np.abs(ar.beta)
    linear = (ar.c == 0.0) | (ar.A == 0.0)
    slack = ar.alpha + ar.c * np.sqrt(ar.C) - f0[:, None]  # >= 0
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = np.where(grow > 0.0, slack / grow, np.inf)
        lin_slack = ar.alpha - ar.c * np.sqrt(ar.C) - f0[:, None]
        up = np.where(linear & (ar.beta < 0.0), lin_slack / -ar.beta, np.inf)
        down = np.where(linear & (ar.beta > 0.0), -lin_slack / ar.beta, -np.inf)
    hi = np.minimum(np.min(reach, axis=1), np.min(up, axis=1))
    lo = np.maximum(-np.min(reach, axis=1), np.max(down, axis=1))
    constant = np.all((ar.A == 0.0) & (ar.beta == 0.0), axis=1)  # e = 0 (dim F_a = 0)
    hi[constant] = 0.0
    lo[constant] = 0.0
    if not (np.all(np.isfinite(hi)) and np.all(np.isfinite(lo))):
        raise SolverError("inner problem unbounded: no force limit bounds the internal force")
    hi = np.maximum(hi, 0.0)
    lo = np.minimum(lo, 0.0)

    # 1. Peaks of the individual rows, in closed form; certified when the row is active there.
    with np.errstate(divide="ignore", invalid="ignore"):
        safeA = np.where(ar.A > 0.0, ar.A, 1.0)
        D = np.maximum(ar.C - ar.B**2 / safeA, 0.0)
        den = np.sqrt(safeA) * np.sqrt(np.maximum(ar.c**2 * ar.A - ar.beta**2, 0.0))
        has_peak = (ar.c > 0.0) & (ar.A > 0.0) & (grow > 0.0)
        ypk = np.where(has_peak, ar.beta * np.sqrt(D) / den - ar.B / safeA, 0.0)
    ypk = np.nan_to_num(ypk)
    inside = (ypk >= lo[:, None]) & (ypk <= hi[:, None])
    ypk = np.clip(ypk, lo[:, None], hi[:, None])  # (S, r)
    F = ar.values(ypk)  # (S, r, r)
    fpk = F.min(axis=2)  # f at each candidate
    own = np.take_along_axis(F, np.arange(F.shape[1])[None, :, None], 2)[:, :, 0]  # d_k(y_k)
    certified = has_peak & inside & np.isfinite(own) & (own - fpk <= atol)
    best_k = np.argmax(fpk, axis=1)
    best = fpk[np.arange(S), best_k]
    y_best = ypk[np.arange(S), best_k]
    gap = np.where(certified.any(axis=1), 0.0, np.inf)
    # With a certified peak the maximum is that row's own peak value.
    cert_val = np.where(certified, own, -np.inf).max(axis=1)
    gap = np.where(np.isfinite(cert_val), np.maximum(cert_val - best, 0.0), gap)

    todo = np.flatnonzero(gap > atol)
    if todo.size:
        v, y, g = _bracket(_take(ar, todo), lo[todo], hi[todo], f0[todo], zero[todo], atol)
        better = v > best[todo]
        best[todo] = np.where(better, v, best[todo])
        y_best[todo] = np.where(better, y, y_best[todo])
        gap[todo] = g
    return best, y_best, gap


def _take(ar: AffineRows, idx: np.ndarray) -> AffineRows:
    return AffineRows(*(getattr(ar, f)[idx] for f in ("alpha", "beta", "c", "A", "B", "C")))


def _bracket(ar, lo, hi, f_mid, y_mid, atol):
    """Cutting-plane search on [lo, hi] for concave f; returns (value, y, certified gap)."""
    flo, glo = _value_and_slope(ar, lo)
    fhi, ghi = _value_and_slope(ar, hi)
    lb = np.maximum(np.maximum(flo, fhi), f_mid)
    yb = np.where(flo >= fhi, lo, hi)
    yb = np.where(f_mid >= lb, y_mid, yb)
    # If f already decreases at lo (or increases at hi) the maximum is that end.
    at_lo = glo <= 0.0
    at_hi = ghi >= 0.0
    ub = np.where(at_lo, flo, np.where(at_hi, fhi, np.inf))
    active = ~(at_lo | at_hi)
    width = hi - lo
    cut_ok = np.ones_like(lo, dtype=bool)
    for _ in range(MAX_BRACKET_ITERATIONS):
        with np.errstate(divide="ignore", invalid="ignore"):
            yx = (fhi - flo + glo * lo - ghi * hi) / (glo - ghi)
            ux = flo + glo * (yx - lo)
        ub = np.where(active, np.minimum(ub, np.where(np.isfinite(ux), ux, np.inf)), ub)
        active &= (ub - lb) > atol
        if not active.any():
            break
        mid = 0.5 * (lo + hi)
        ok = np.isfinite(yx) & (yx > lo) & (yx < hi)
        y = np.where(cut_ok & ok, yx, mid)
        f, g = _value_and_slope(ar, y)
        improve = f > lb
        lb = np.where(active & improve, f, lb)
        yb = np.where(active & improve, y, yb)
        go_right = g > 0.0
        new_lo = np.where(active & go_right, y, lo)
        new_hi = np.where(active & ~go_right, y, hi)
        flo = np.where(active & go_right, f, flo)
        glo = np.where(active & go_right, g, glo)
        fhi = np.where(active & ~go_right, f, fhi)
        ghi = np.where(active & ~go_right, g, ghi)
        new_width = new_hi - new_lo
        cut_ok = new_width <= SHRINK_FOR_CUT * width
        lo, hi, width = new_lo, new_hi, new_width
        # A zero slope is a certified maximum.
        flat = active & (g == 0.0)
        ub = np.where(flat, f, ub)
    return lb, yb, np.maximum(ub - lb, 0.0)


# ---------------------------------------------------------------------------------- conic
def _conic_data(rows: ConstraintRows, applies: np.ndarray, t0: np.ndarray, E: np.ndarray):
    """Clarabel data for max s s.t. d_k(t0 + E y) >= s: ``A x + slack = b``, x = (y, s).

    Returns the linear block (A_lin, b_lin) and a list of second-order cone blocks.
    """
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


def solve_conic(rows: ConstraintRows, applies: np.ndarray, t0: np.ndarray, E: np.ndarray,
                tol: float = CONIC_TOL) -> tuple[float, np.ndarray]:
    """Solve the inner problem as an SOCP with Clarabel (any ``m``, any friction model).

    Args:
        rows: Constraint rows of the grasp.
        applies: Which rows apply in this state. Shape (r,).
        t0: Forces at ``y = 0``, contact frames. Shape (3n,) [N].
        E: Basis of controllable internal forces. Shape (3n, m).

    Returns:
        ``(value, y)``: the maximum of ``d_min`` [N] and a maximiser (m,).
    """
    import clarabel

    m = E.shape[1]
    lin_A, lin_b, soc = _conic_data(rows, applies, t0, E)
    blocks_A = [lin_A] + [blk[0] for blk in soc]
    blocks_b = [lin_b] + [blk[1] for blk in soc]
    A = sp.csc_matrix(np.vstack(blocks_A))
    b = np.concatenate(blocks_b)
    cones = []
    if lin_A.shape[0]:
        cones.append(clarabel.NonnegativeConeT(lin_A.shape[0]))
    cones += [clarabel.SecondOrderConeT(blk[0].shape[0]) for blk in soc]
    P = sp.csc_matrix((m + 1, m + 1))
    q = np.zeros(m + 1)
    q[-1] = -1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = tol
    settings.tol_feas = tol
    settings.tol_ktratio = 1e-9
    solver = clarabel.DefaultSolver(P, q, A, b, cones, settings)
    sol = solver.solve()
    status = str(sol.status)
    if status not in ("Solved", "AlmostSolved"):
        raise SolverError(f"Clarabel did not solve the inner SOCP: {status}")
    x = np.asarray(sol.x)
    return float(x[-1]), x[:m]


def solve_lp(rows: ConstraintRows, applies: np.ndarray, t0: np.ndarray, E: np.ndarray,
             tol: float = CONIC_TOL) -> tuple[float, np.ndarray]:
    """Solve the inner problem of the pyramidal friction model as an LP through qpsolvers.

    Same arguments and result as :func:`solve_conic`; every applicable row must be linear.
    """
    import qpsolvers

    m = E.shape[1]
    lin_A, lin_b, soc = _conic_data(rows, applies, t0, E)
    if soc:
        raise SolverError("the LP path needs the pyramidal friction model (all constraints linear)")
    problem = qpsolvers.Problem(
        P=sp.csc_matrix((m + 1, m + 1)), q=np.concatenate([np.zeros(m), [-1.0]]),
        G=sp.csc_matrix(lin_A), h=lin_b,
    )
    solution = qpsolvers.solve_problem(
        problem, solver="clarabel", tol_gap_abs=tol, tol_gap_rel=tol, tol_feas=tol
    )
    if not solution.found:
        raise SolverError("qpsolvers/clarabel did not solve the inner LP")
    x = np.asarray(solution.x)
    return float(x[-1]), x[:m]
