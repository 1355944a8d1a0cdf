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

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .distances import NORM_NONE, NORM_TANGENT, ConstraintRows
from .errors import SolverError
from .tolerances import (
    BATCH_GRID_BUDGET,
    BATCH_GRID_MAX,
    BATCH_GRID_MIN,
    BATCH_ZOOM_MAX_PROBLEMS,
    BATCH_ZOOM_POINTS,
    CONIC_KTRATIO,
    CONIC_TOL,
    INNER_ATOL,
    MAX_BRACKET_ITERATIONS,
    PAIR_NEWTON_STEPS,
    PAIR_NEWTON_YTOL,
    POLISH_ACTIVE_TOL,
    POLISH_FTOL,
    POLISH_ITERATIONS,
    SHRINK_FOR_CUT,
)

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


def _norm_terms(X: np.ndarray) -> np.ndarray:
    """Per contact, the component sums of X (S, n, 3) entering each projection: (S, n, 3) for
    (none, tangent, full)."""
    out = np.empty(X.shape)
    out[..., 0] = 0.0
    out[..., 1] = X[..., 0] + X[..., 1]
    out[..., 2] = out[..., 1] + X[..., 2]
    return out


def affine_rows(rows: ConstraintRows, applies: np.ndarray, t0: np.ndarray, e: np.ndarray) -> AffineRows:
    """Restrict every constraint row to the line ``t0 + e y`` for S states.

    Args:
        rows: The grasp's constraint rows (r of them).
        applies: Which rows apply in each state. Shape (S, r).
        t0: Forces at ``y = 0``, contact frames. Shape (S, 3n) [N].
        e: Direction of internal force (unit). Shape (S, 3n) [N per unit y].
    """
    S = t0.shape[0]
    T3 = t0.reshape(S, -1, 3)
    V3 = e.reshape(S, -1, 3)
    if rows.normal_only:  # elliptic rows: a = (0, 0, a_z)
        alpha = T3[:, rows.contact, 2] * rows.a[:, 2] + rows.b
        beta = V3[:, rows.contact, 2] * rows.a[:, 2]
    else:
        alpha = np.einsum("srk,rk->sr", T3[:, rows.contact, :], rows.a) + rows.b
        beta = np.einsum("srk,rk->sr", V3[:, rows.contact, :], rows.a)
    A = _norm_terms(V3 * V3)[:, rows.contact, rows.norm]  # (S, r)
    B = _norm_terms(T3 * V3)[:, rows.contact, rows.norm]
    C = _norm_terms(T3 * T3)[:, rows.contact, rows.norm]
    alpha = np.where(applies, alpha, np.inf)
    beta = np.where(applies, beta, 0.0)
    c = np.where(applies, rows.c, 0.0)
    return AffineRows(alpha, beta, c, A, B, C)


def _eval(ar: AffineRows, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``f(y) = min_k d_k(y)`` and a supergradient (the slope of an active row) at points
    ``y`` of shape (S, P); both results have shape (S, P)."""
    S, P = y.shape
    r = ar.alpha.shape[1]
    Y = y[:, :, None]
    root = np.sqrt(np.maximum((ar.A[:, None] * Y + 2.0 * ar.B[:, None]) * Y + ar.C[:, None], 0.0))
    d = ar.alpha[:, None] + ar.beta[:, None] * Y - ar.c[:, None] * root  # (S, P, r)
    k = d.argmin(axis=2)  # (S, P)
    flat = k.ravel() + r * np.arange(S * P)
    f = d.ravel()[flat].reshape(S, P)
    rk = root.ravel()[flat].reshape(S, P)
    si = np.arange(S)[:, None]
    dnorm = np.where(rk > 0.0, (ar.A[si, k] * y + ar.B[si, k]) / rk, 0.0)
    return f, ar.beta[si, k] - ar.c[si, k] * dnorm, k


def _limits(ar: AffineRows) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A bracket [lo, hi] (S,) that contains every maximiser, and f(0) (S,).

    At a maximiser every row is >= f(0). A row whose norm term grows faster than its linear
    part bounds |y| (the force limits always do); a linear row bounds one side.
    """
    rootC = np.sqrt(ar.C)
    f0 = np.min(ar.alpha - ar.c * rootC, axis=1)
    grow = ar.c * np.sqrt(ar.A) - np.abs(ar.beta)
    linear = (ar.c == 0.0) | (ar.A == 0.0)
    reach = np.where(grow > 0.0, (ar.alpha + ar.c * rootC - f0[:, None]) / grow, np.inf).min(axis=1)
    lin_slack = ar.alpha - ar.c * rootC - f0[:, None]
    up = np.where(linear & (ar.beta < 0.0), lin_slack / -ar.beta, np.inf).min(axis=1)
    down = np.where(linear & (ar.beta > 0.0), -lin_slack / ar.beta, -np.inf).max(axis=1)
    hi = np.minimum(reach, up)
    lo = np.maximum(-reach, down)
    constant = np.all((ar.A == 0.0) & (ar.beta == 0.0), axis=1)  # e = 0 (dim F_a = 0)
    hi[constant] = 0.0
    lo[constant] = 0.0
    if not (np.all(np.isfinite(hi)) and np.all(np.isfinite(lo))):
        raise SolverError("inner problem unbounded: no force limit bounds the internal force")
    return np.minimum(lo, 0.0), np.maximum(hi, 0.0), f0


@dataclass
class LineSearch:
    """State of S one-dimensional searches: a bracket with values and slopes at both ends, and
    certified bounds ``lb <= max f <= ub`` (``lb`` attained at ``y``). Arrays of shape (S,)."""

    lo: np.ndarray
    hi: np.ndarray
    flo: np.ndarray
    glo: np.ndarray
    fhi: np.ndarray
    ghi: np.ndarray
    klo: np.ndarray
    khi: np.ndarray
    lb: np.ndarray
    y: np.ndarray
    ub: np.ndarray

    def take(self, idx: np.ndarray) -> LineSearch:
        return LineSearch(*(getattr(self, f)[idx] for f in self.__dataclass_fields__))


_QUIET = np.errstate(divide="ignore", invalid="ignore", over="ignore")
"""Divisions by zero and infinities are part of the vectorised algebra (masked afterwards)."""


@_QUIET
def line_bounds(ar: AffineRows, points: int) -> LineSearch:
    """Evaluate f on a grid of ``points`` per problem: certified bounds and a narrow bracket.

    For concave f, the maximiser lies between the last grid point with a positive slope and the
    first with a non-positive one, and the tangents there bound the maximum from above.
    """
    lo, hi, _ = _limits(ar)
    return _grid(ar, lo, hi, points)


def _grid(ar: AffineRows, lo: np.ndarray, hi: np.ndarray, points: int) -> LineSearch:
    """:func:`line_bounds` on given brackets [lo, hi] that contain the maximisers."""
    S = lo.shape[0]
    u = np.linspace(0.0, 1.0, max(points, 2))
    ys = lo[:, None] + (hi - lo)[:, None] * u[None, :]  # (S, P)
    f, g, k = _eval(ar, ys)
    P = ys.shape[1]
    down = g <= 0.0
    j = np.where(down.any(axis=1), down.argmax(axis=1), P)  # first non-increasing point
    left = np.clip(j - 1, 0, P - 1)
    right = np.clip(j, 0, P - 1)
    s = np.arange(S)
    best = f.argmax(axis=1)
    st = LineSearch(
        lo=ys[s, left],
        hi=ys[s, right],
        flo=f[s, left],
        glo=g[s, left],
        fhi=f[s, right],
        ghi=g[s, right],
        klo=k[s, left],
        khi=k[s, right],
        lb=f[s, best],
        y=ys[s, best],
        ub=np.full(S, np.inf),
    )
    yx = (st.fhi - st.flo + st.glo * st.lo - st.ghi * st.hi) / (st.glo - st.ghi)
    ux = st.flo + st.glo * (yx - st.lo)
    ux = np.where(np.isfinite(ux), ux, np.inf)
    # Maximum at an end of the first bracket (f monotone there), or between left and right.
    st.ub = np.where(j == 0, f[:, 0], np.where(j == P, f[:, -1], np.maximum(ux, st.lb)))
    return st


def _zoom(ar: AffineRows, st: LineSearch, points: int) -> LineSearch:
    """A finer grid inside every bracket; bounds are merged with what ``st`` already knew."""
    new = _grid(ar, st.lo, st.hi, points)
    better = st.lb > new.lb
    new.lb = np.where(better, st.lb, new.lb)
    new.y = np.where(better, st.y, new.y)
    new.ub = np.maximum(np.minimum(new.ub, st.ub), new.lb)
    return new


def _peaks(ar: AffineRows, k: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed-form peak of row ``k[s]`` of each problem: (has_peak, y_peak, peak value)."""
    s = np.arange(k.shape[0])
    al, be, c, A, B, C = (getattr(ar, f)[s, k] for f in ("alpha", "beta", "c", "A", "B", "C"))
    safeA = np.where(A > 0.0, A, 1.0)
    D = np.maximum(C - B * B / safeA, 0.0)
    grow2 = c * c * A - be * be
    has = (c > 0.0) & (A > 0.0) & (grow2 > 0.0)
    yp = np.where(has, be * np.sqrt(D) / (np.sqrt(safeA) * np.sqrt(np.where(has, grow2, 1.0))) - B / safeA, 0.0)
    val = al + be * yp - c * np.sqrt(np.maximum(A * yp * yp + 2.0 * B * yp + C, 0.0))
    return has, yp, val


def _newton_scalar(coef: list, y: float, lo: float, hi: float) -> float:
    """:func:`_pair_newton`'s iteration for one problem; ``coef`` = (alpha, beta, c, A, B, C),
    each a pair (row at lo, row at hi)."""
    (a0, a1), (b0, b1), (c0, c1), (A0, A1), (B0, B1), (C0, C1) = coef
    for _ in range(PAIR_NEWTON_STEPS):
        r0 = math.sqrt(max((A0 * y + 2.0 * B0) * y + C0, 0.0))
        r1 = math.sqrt(max((A1 * y + 2.0 * B1) * y + C1, 0.0))
        g0 = b0 - (c0 * (A0 * y + B0) / r0 if r0 > 0.0 else 0.0)
        g1 = b1 - (c1 * (A1 * y + B1) / r1 if r1 > 0.0 else 0.0)
        if g1 == g0:
            break
        step = ((a0 + b0 * y - c0 * r0) - (a1 + b1 * y - c1 * r1)) / (g1 - g0)
        if not math.isfinite(step):
            break
        y = min(max(y + step, lo), hi)
        if abs(step) <= PAIR_NEWTON_YTOL * (1.0 + abs(y)):
            break
    return y


def _pair_newton(ar: AffineRows, st: LineSearch, idx: np.ndarray) -> None:
    """Newton's method on the crossing of the rows active at both ends of each bracket.

    At a kink the maximum is where the increasing row active at ``lo`` meets the decreasing
    row active at ``hi``; their tangents at the Newton point bound the maximum from above
    (each row is concave), and f there bounds it from below: a certificate when they meet.
    Updates ``st`` for the problems ``idx`` (``ar`` holds those problems only).
    """
    S = idx.size
    s = np.arange(S)[:, None]
    k = np.stack([st.klo[idx], st.khi[idx]], axis=1)  # (S, 2)
    al, be, c, A, B, C = (getattr(ar, f)[s, k] for f in ("alpha", "beta", "c", "A", "B", "C"))
    lo, hi = st.lo[idx], st.hi[idx]
    y = (st.fhi[idx] - st.flo[idx] + st.glo[idx] * lo - st.ghi[idx] * hi) / (st.glo[idx] - st.ghi[idx])
    y = np.clip(np.where(np.isfinite(y), y, 0.5 * (lo + hi)), lo, hi)
    if S == 1:  # one problem: the same iteration on Python floats, without numpy's per-call cost
        y = np.array(
            [_newton_scalar([a.tolist()[0] for a in (al, be, c, A, B, C)], float(y[0]), float(lo[0]), float(hi[0]))]
        )
    else:
        for _ in range(PAIR_NEWTON_STEPS):
            yy = y[:, None]
            root = np.sqrt(np.maximum((A * yy + 2.0 * B) * yy + C, 0.0))
            v = al + be * yy - c * root
            g = be - c * np.where(root > 0.0, (A * yy + B) / root, 0.0)
            step = (v[:, 0] - v[:, 1]) / (g[:, 1] - g[:, 0])
            step = np.where(np.isfinite(step), step, 0.0)
            y = np.clip(y + step, lo, hi)
            if np.max(np.abs(step)) <= PAIR_NEWTON_YTOL * (1.0 + np.max(np.abs(y))):
                break
    yy = y[:, None]
    root = np.sqrt(np.maximum((A * yy + 2.0 * B) * yy + C, 0.0))
    v = al + be * yy - c * root
    g = be - c * np.where(root > 0.0, (A * yy + B) / root, 0.0)
    # Tangent of the increasing row meets the tangent of the decreasing one at y + delta.
    delta = (v[:, 1] - v[:, 0]) / (g[:, 0] - g[:, 1])
    ub = np.where((g[:, 0] >= 0.0) & (g[:, 1] <= 0.0) & (g[:, 0] > g[:, 1]), v[:, 0] + g[:, 0] * delta, np.inf)
    f, _, _ = _eval(ar, y[:, None])
    f = f[:, 0]
    better = f > st.lb[idx]
    st.lb[idx] = np.where(better, f, st.lb[idx])
    st.y[idx] = np.where(better, y, st.y[idx])
    st.ub[idx] = np.minimum(st.ub[idx], np.where(np.isfinite(ub), np.maximum(ub, st.lb[idx]), np.inf))


@_QUIET
def refine(ar: AffineRows, st: LineSearch, atol: float = INNER_ATOL) -> LineSearch:
    """Shrink the brackets until ``ub - lb <= atol`` for every problem; returns the search.

    A kink is tried first: Newton's method on the crossing of the rows active at both ends,
    certified by their tangents. Where that fails, the peaks of those rows (each row's peak
    value bounds the maximum from above, and is attained when the row is active there); then a
    cutting-plane step (the tangents' intersection) alternates with bisection when it stalls.
    """
    if 1 < st.lb.shape[0] <= BATCH_ZOOM_MAX_PROBLEMS:  # a single problem already has a fine grid
        st = _zoom(ar, st, BATCH_ZOOM_POINTS)
    _pair_newton(ar, st, np.arange(st.lb.shape[0]))
    active = (st.ub - st.lb) > atol
    if active.any():
        idx = np.flatnonzero(active)
        sub = _take(ar, idx)
        for k in (st.klo[idx], st.khi[idx]):
            has, yp, val = _peaks(sub, k)
            st.ub[idx] = np.where(has, np.minimum(st.ub[idx], np.maximum(val, st.lb[idx])), st.ub[idx])
            yc = np.clip(yp, st.lo[idx], st.hi[idx])
            fc, _, _ = _eval(sub, yc[:, None])
            better = has & (fc[:, 0] > st.lb[idx])
            st.lb[idx] = np.where(better, fc[:, 0], st.lb[idx])
            st.y[idx] = np.where(better, yc, st.y[idx])
        active = (st.ub - st.lb) > atol
    width = st.hi - st.lo
    cut_ok = np.ones(active.shape, dtype=bool)
    for _ in range(MAX_BRACKET_ITERATIONS):
        if not active.any():
            break
        idx = np.flatnonzero(active)
        lo, hi = st.lo[idx], st.hi[idx]
        flo, glo, fhi, ghi = st.flo[idx], st.glo[idx], st.fhi[idx], st.ghi[idx]
        yx = (fhi - flo + glo * lo - ghi * hi) / (glo - ghi)
        ok = cut_ok[idx] & np.isfinite(yx) & (yx > lo) & (yx < hi)
        y = np.where(ok, yx, 0.5 * (lo + hi))
        f, g, _ = _eval(_take(ar, idx), y[:, None])
        f, g = f[:, 0], g[:, 0]
        better = f > st.lb[idx]
        st.lb[idx] = np.where(better, f, st.lb[idx])
        st.y[idx] = np.where(better, y, st.y[idx])
        right = g > 0.0
        st.lo[idx] = np.where(right, y, lo)
        st.flo[idx] = np.where(right, f, flo)
        st.glo[idx] = np.where(right, g, glo)
        st.hi[idx] = np.where(right, hi, y)
        st.fhi[idx] = np.where(right, fhi, f)
        st.ghi[idx] = np.where(right, ghi, g)
        lo, hi = st.lo[idx], st.hi[idx]
        flo, glo, fhi, ghi = st.flo[idx], st.glo[idx], st.fhi[idx], st.ghi[idx]
        yx = (fhi - flo + glo * lo - ghi * hi) / (glo - ghi)
        ux = flo + glo * (yx - lo)
        ux = np.where(np.isfinite(ux), np.maximum(ux, st.lb[idx]), np.inf)
        ub = np.minimum(st.ub[idx], ux)
        st.ub[idx] = np.where(g == 0.0, f, ub)  # a zero slope is a certified maximum
        new_width = hi - lo
        cut_ok[idx] = new_width <= SHRINK_FOR_CUT * width[idx]
        width[idx] = new_width
        active[idx] = (st.ub[idx] - st.lb[idx]) > atol
    return st


def grid_points(problems: int) -> int:
    """Grid points per problem for a batch of ``problems`` (see BATCH_GRID_BUDGET)."""
    return int(np.clip(BATCH_GRID_BUDGET // max(problems, 1), BATCH_GRID_MIN, BATCH_GRID_MAX))


@_QUIET
def maximise_1d(
    ar: AffineRows, atol: float = INNER_ATOL, points: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact ``max_y min_k d_k(y)`` for S one-dimensional problems at once.

    Returns:
        ``(value, y, gap)``, each shape (S,): the best value found [N], its maximiser, and the
        certified bound on how far the true maximum can be above ``value`` [N] (<= ``atol``).

    Raises:
        SolverError: a problem is unbounded (no constraint limits ``|y|``).
    """
    if points is None:
        points = grid_points(ar.alpha.shape[0])
    st = refine(ar, line_bounds(ar, points), atol)
    return st.lb, st.y, np.maximum(st.ub - st.lb, 0.0)


def _take(ar: AffineRows, idx: np.ndarray) -> AffineRows:
    return AffineRows(*(getattr(ar, f)[idx] for f in ("alpha", "beta", "c", "A", "B", "C")))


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


def solve_conic(
    rows: ConstraintRows, applies: np.ndarray, t0: np.ndarray, E: np.ndarray, tol: float = CONIC_TOL
) -> tuple[float, np.ndarray]:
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
    settings.tol_ktratio = CONIC_KTRATIO
    solver = clarabel.DefaultSolver(P, q, A, b, cones, settings)
    sol = solver.solve()
    status = str(sol.status)
    if status not in ("Solved", "AlmostSolved"):
        raise SolverError(f"Clarabel did not solve the inner SOCP: {status}")
    x = np.asarray(sol.x)
    return polish(rows, applies, t0, E, x[:m])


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


@_QUIET
def polish(
    rows: ConstraintRows,
    applies: np.ndarray,
    t0: np.ndarray,
    E: np.ndarray,
    y: np.ndarray,
    active_tol: float = POLISH_ACTIVE_TOL,
) -> tuple[float, np.ndarray]:
    """Refine an interior-point solution by Newton's method on its active constraints.

    At a vertex of the max-min, ``m + 1`` rows are equal to the optimum ``s``: Newton on
    ``d_k(y) = s`` for those rows converges quadratically from the solver's point. The polished
    point is kept only if its ``d_min`` is higher (every point's ``d_min`` is attained, so this
    can only move the value towards the true maximum).

    Returns:
        ``(d_min, y)`` at the better of the two points.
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
        raise SolverError("the LP path needs the pyramidal friction model (all constraints linear)")
    problem = qpsolvers.Problem(
        P=sp.csc_matrix((m + 1, m + 1)),
        q=np.concatenate([np.zeros(m), [-1.0]]),
        G=sp.csc_matrix(lin_A),
        h=lin_b,
    )
    solution = qpsolvers.solve_problem(problem, solver="clarabel", tol_gap_abs=tol, tol_gap_rel=tol, tol_feas=tol)
    if not solution.found:
        raise SolverError("qpsolvers/clarabel did not solve the inner LP")
    x = np.asarray(solution.x)
    return polish(rows, applies, t0, E, x[:m])
