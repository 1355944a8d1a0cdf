"""The exact one-dimensional inner problem: ``max_y min_k d_k(t0 + e y)`` over the line of a
state with ``dim F_a <= 1`` (every state of a hand of at most one joint).

Every row is ``alpha + beta y - c sqrt(A y^2 + 2 B y + C)`` (:func:`line_rows`), concave in y.
:func:`line_bound` brackets the maximiser (:func:`_limits`) and bounds the maximum on a coarse
grid; :func:`line_refine` shrinks the bracket (a finer grid, Newton on the crossing of the two
active rows, the closed-form peaks of those rows, then cutting planes with bisection as a
fallback) until the certified gap between the bounds is at most ``atol``.

The search state is an array of 11 floats: the bracket [LO, HI], the values and slopes at its
ends, the rows active there, the bounds LB <= max <= UB, and Y, where LB is attained.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import jit
from ..tolerances import (
    LINE_BOUND_POINTS,
    LINE_ZOOM_POINTS,
    MAX_BRACKET_ITERATIONS,
    PAIR_NEWTON_STEPS,
    PAIR_NEWTON_YTOL,
    SHRINK_FOR_CUT,
)
from .grasp import OK, UNBOUNDED, applies

__all__ = ["line_rows", "line_bound", "line_refine", "LO", "HI", "LB", "Y", "UB"]

LO, HI, FLO, GLO, FHI, GHI, KLO, KHI, LB, Y, UB = range(11)


@jit
def line_rows(code, rows, t0, e, coef):
    """The rows that apply in state ``code`` on the line ``t0 + e y``: row k of ``coef`` (r, 6)
    receives ``(alpha, beta, c, A, B, C)`` of the module's form; returns how many rows apply."""
    contact, kind, ra, rb, rc, rnorm = rows
    nr = 0
    for r in range(contact.shape[0]):
        if not applies(code, contact, kind, r):
            continue
        i = contact[r]
        T0, T1, T2 = t0[3 * i], t0[3 * i + 1], t0[3 * i + 2]
        V0, V1, V2 = e[3 * i], e[3 * i + 1], e[3 * i + 2]
        coef[nr, 0] = ra[r, 0] * T0 + ra[r, 1] * T1 + ra[r, 2] * T2 + rb[r]
        coef[nr, 1] = ra[r, 0] * V0 + ra[r, 1] * V1 + ra[r, 2] * V2
        coef[nr, 2] = rc[r]
        if rnorm[r] == 0:
            A = B = C = 0.0
        else:
            A = V0 * V0 + V1 * V1
            B = T0 * V0 + T1 * V1
            C = T0 * T0 + T1 * T1
            if rnorm[r] == 2:
                A += V2 * V2
                B += T2 * V2
                C += T2 * T2
        coef[nr, 3], coef[nr, 4], coef[nr, 5] = A, B, C
        nr += 1
    return nr


@jit
def _row(coef, k, y):
    """Value and slope of row k at y."""
    root = math.sqrt(max((coef[k, 3] * y + 2.0 * coef[k, 4]) * y + coef[k, 5], 0.0))
    v = coef[k, 0] + coef[k, 1] * y - coef[k, 2] * root
    g = coef[k, 1] - (coef[k, 2] * (coef[k, 3] * y + coef[k, 4]) / root if root > 0.0 else 0.0)
    return v, g


@jit
def _f(coef, nr, y):
    """``min_k d_k(y)``, a supergradient (the active row's slope) and the active row."""
    best = np.inf
    kb = 0
    for k in range(nr):
        root = math.sqrt(max((coef[k, 3] * y + 2.0 * coef[k, 4]) * y + coef[k, 5], 0.0))
        v = coef[k, 0] + coef[k, 1] * y - coef[k, 2] * root
        if v < best:
            best = v
            kb = k
    _, g = _row(coef, kb, y)
    return best, g, kb


@jit
def _limits(coef, nr):
    """A bracket [lo, hi] containing every maximiser: beyond ``reach`` every row that grows
    like ``(c sqrt(A) - |beta|) |y|`` is below ``f(0)``, and a linear row of negative (positive)
    slope caps y above (below); ``ok`` is False when no row bounds ``|y|``."""
    f0 = np.inf
    for k in range(nr):
        f0 = min(f0, coef[k, 0] - coef[k, 2] * math.sqrt(coef[k, 5]))
    reach, up, down = np.inf, np.inf, -np.inf
    constant = True
    for k in range(nr):
        al, be, c, A = coef[k, 0], coef[k, 1], coef[k, 2], coef[k, 3]
        rootC = math.sqrt(coef[k, 5])
        if A != 0.0 or be != 0.0:
            constant = False
        grow = c * math.sqrt(A) - abs(be)
        if grow > 0.0:
            reach = min(reach, (al + c * rootC - f0) / grow)
        if c == 0.0 or A == 0.0:
            slack = al - c * rootC - f0
            if be < 0.0:
                up = min(up, slack / -be)
            elif be > 0.0:
                down = max(down, -slack / be)
    if constant:
        return 0.0, 0.0, True
    hi = min(reach, up)
    lo = max(-reach, down)
    if not (math.isfinite(hi) and math.isfinite(lo)):
        return 0.0, 0.0, False
    return min(lo, 0.0), max(hi, 0.0), True


@jit
def _grid(coef, nr, lo, hi, points, st):
    """Evaluate f on ``points`` points of [lo, hi]: the bracket of the maximiser and the bounds
    into the search state ``st`` (11,). (Its callers pass ``np.int64(points)``: numba compiles a
    function anew for each literal constant it is called with.)"""
    P = max(points, 2)
    j = P
    fl = gl = fh = gh = 0.0
    kl = kh = 0
    yl = yh = lo
    lb, yb = -np.inf, lo
    fprev, gprev, kprev, yprev = 0.0, 0.0, 0, lo
    f0 = flast = 0.0
    for p in range(P):
        y = lo + (hi - lo) * (p / (P - 1))
        f, g, k = _f(coef, nr, y)
        if p == 0:
            f0 = f
        flast = f
        if f > lb:
            lb, yb = f, y
        if j == P and g <= 0.0:
            j = p
            yh, fh, gh, kh = y, f, g, k
            if p > 0:
                yl, fl, gl, kl = yprev, fprev, gprev, kprev
            else:
                yl, fl, gl, kl = y, f, g, k
        fprev, gprev, kprev, yprev = f, g, k, y
    if j == P:
        yl, fl, gl, kl = yprev, fprev, gprev, kprev
        yh, fh, gh, kh = yprev, fprev, gprev, kprev
    st[LO], st[HI], st[FLO], st[GLO], st[FHI], st[GHI] = yl, yh, fl, gl, fh, gh
    st[KLO], st[KHI], st[LB], st[Y] = kl, kh, lb, yb
    if j == 0:
        st[UB] = f0
    elif j == P:
        st[UB] = flast
    else:
        yx = (fh - fl + gl * yl - gh * yh) / (gl - gh)
        ux = fl + gl * (yx - yl)
        st[UB] = max(ux, lb) if math.isfinite(ux) else np.inf


@jit
def _pair_newton(coef, nr, st):
    """Newton on the crossing of the rows active at both ends of the bracket (the maximiser of
    two crossing concave rows); updates the bounds in ``st``."""
    lo, hi = st[LO], st[HI]
    k0, k1 = int(st[KLO]), int(st[KHI])
    y = (st[FHI] - st[FLO] + st[GLO] * lo - st[GHI] * hi) / (st[GLO] - st[GHI])
    if not math.isfinite(y):
        y = 0.5 * (lo + hi)
    y = min(max(y, lo), hi)
    for _ in range(PAIR_NEWTON_STEPS):
        v0, g0 = _row(coef, k0, y)
        v1, g1 = _row(coef, k1, y)
        if g1 == g0:
            break
        step = (v0 - v1) / (g1 - g0)
        if not math.isfinite(step):
            break
        y = min(max(y + step, lo), hi)
        if abs(step) <= PAIR_NEWTON_YTOL * (1.0 + abs(y)):
            break
    v0, g0 = _row(coef, k0, y)
    v1, g1 = _row(coef, k1, y)
    f, _, _ = _f(coef, nr, y)
    if f > st[LB]:
        st[LB], st[Y] = f, y
    if g0 >= 0.0 and g1 <= 0.0 and g0 > g1:
        ub = v0 + g0 * (v1 - v0) / (g0 - g1)
        if math.isfinite(ub):
            st[UB] = min(st[UB], max(ub, st[LB]))


@jit
def _peak(coef, nr, k, st):
    """The closed-form peak of row k bounds the maximum; it is attained if the row is active."""
    al, be, c, A, B, C = coef[k, 0], coef[k, 1], coef[k, 2], coef[k, 3], coef[k, 4], coef[k, 5]
    grow2 = c * c * A - be * be
    if not (c > 0.0 and A > 0.0 and grow2 > 0.0):
        return
    D = max(C - B * B / A, 0.0)
    yp = be * math.sqrt(D) / (math.sqrt(A) * math.sqrt(grow2)) - B / A
    val = al + be * yp - c * math.sqrt(max(A * yp * yp + 2.0 * B * yp + C, 0.0))
    st[UB] = min(st[UB], max(val, st[LB]))
    yc = min(max(yp, st[LO]), st[HI])
    f, _, _ = _f(coef, nr, yc)
    if f > st[LB]:
        st[LB], st[Y] = f, yc


@jit
def line_refine(coef, nr, st, atol):
    """After :func:`line_bound`: shrink the bracket in ``st`` until ``ub - lb <= atol``."""
    if st[UB] - st[LB] <= atol:
        return
    if st[HI] > st[LO]:
        lb, yb, ub = st[LB], st[Y], st[UB]
        _grid(coef, nr, st[LO], st[HI], np.int64(LINE_ZOOM_POINTS), st)
        if lb > st[LB]:
            st[LB], st[Y] = lb, yb
        st[UB] = max(min(st[UB], ub), st[LB])
    _pair_newton(coef, nr, st)
    if st[UB] - st[LB] <= atol:
        return
    _peak(coef, nr, int(st[KLO]), st)
    _peak(coef, nr, int(st[KHI]), st)
    width = st[HI] - st[LO]
    cut_ok = True
    for _ in range(MAX_BRACKET_ITERATIONS):
        if st[UB] - st[LB] <= atol:
            return
        lo, hi, flo, glo, fhi, ghi = st[LO], st[HI], st[FLO], st[GLO], st[FHI], st[GHI]
        yx = (fhi - flo + glo * lo - ghi * hi) / (glo - ghi)
        y = yx if (cut_ok and math.isfinite(yx) and lo < yx < hi) else 0.5 * (lo + hi)
        f, g, k = _f(coef, nr, y)
        if f > st[LB]:
            st[LB], st[Y] = f, y
        if g > 0.0:
            st[LO], st[FLO], st[GLO], st[KLO] = y, f, g, k
        else:
            st[HI], st[FHI], st[GHI], st[KHI] = y, f, g, k
        lo, hi, flo, glo, fhi, ghi = st[LO], st[HI], st[FLO], st[GLO], st[FHI], st[GHI]
        yx = (fhi - flo + glo * lo - ghi * hi) / (glo - ghi)
        ux = flo + glo * (yx - lo)
        ux = max(ux, st[LB]) if math.isfinite(ux) else np.inf
        st[UB] = f if g == 0.0 else min(st[UB], ux)
        new_width = hi - lo
        cut_ok = new_width <= SHRINK_FOR_CUT * width
        width = new_width


@jit
def line_bound(coef, nr, st):
    """The bracket and first bounds of the ``nr`` rows of ``coef`` into ``st``: ``UNBOUNDED`` if no
    row bounds ``|y|``, else ``OK``."""
    lo, hi, ok = _limits(coef, nr)
    if not ok:
        return UNBOUNDED
    _grid(coef, nr, lo, hi, np.int64(LINE_BOUND_POINTS), st)
    return OK
