"""The inner problem in R^m by cutting planes: ``max_y min_k d_k(t0 + E y)`` for the states of
hands of two joints or more (any number: every array is sized by the hand's joints q, m <= q).

* The distances that are linear in ``t`` (``d_c``, pyramidal faces) are kept as they are, and
  every distance with a norm (the elliptic cone's ``d_f``, the force limit ``d_max``) is replaced
  by tangent planes, ``||p|| >= u . p`` for unit ``u``, which over-estimate it;
* the resulting linear program in ``(y, s)`` (at most four unknowns) is solved by a primal
  simplex on its vertices (:func:`lp_max`), whose value bounds the state's ``max_y d_min`` above;
* the true ``d_min`` at the program's maximiser bounds it below; new tangent planes at that point
  are added until the two bounds meet within ``atol`` (Kelley's method), or until the upper bound
  cannot beat the floor the search gives, which then discards the state.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..jit import inline, jit
from ..tolerances import KELLEY_ROUNDS, LP_MAX_PIVOTS, LP_TOL, PRE_ROUNDS
from .factor import inverse, orthonormalise
from .grasp import OK, PRUNED, UNBOUNDED, UNSETTLED, applies

__all__ = ["LPScratch", "Vertex", "PlaneWork", "plane_work", "plane_rows", "plane_max", "lp_max"]

# Status of the linear program.
LP_OPT, LP_ABOVE, LP_RAY, LP_STALL = 0, 1, 2, 3


class LPScratch(NamedTuple):
    """Scratch of the vertex simplex (:func:`lp_max`) and of the dual simplex of the certificates."""

    W: np.ndarray  # (D, D + 1) of inverse, D = q + 1
    B: np.ndarray  # (D, D) the basis rows
    Bt: np.ndarray  # (D, D) their inverse
    lam: np.ndarray  # (D,)
    rhs: np.ndarray  # (D,)


class Vertex(NamedTuple):
    """A vertex of a linear program in (y, s): the point, its active rows, a direction."""

    x: np.ndarray  # (q + 1,)
    act: np.ndarray  # (q + 1,) int
    d: np.ndarray  # (q + 1,)


class PlaneRows(NamedTuple):
    """The rows of a state as functions of y (:func:`plane_rows`): row k's distance is
    ``al + be . y - c ||T0 + TE y||`` (``c = 0``: linear); the norm's unused components are zero."""

    al: np.ndarray  # (r,) [N]
    be: np.ndarray  # (r, q)
    c: np.ndarray  # (r,)
    T0: np.ndarray  # (r, 3) [N]
    TE: np.ndarray  # (r, 3, q)


class PlaneWork(NamedTuple):
    """Scratch of :func:`plane_max`: the rows of the state and of its linear program."""

    rows: PlaneRows
    A: np.ndarray  # (MAX_CUTS, q) slopes of the program's rows
    b: np.ndarray  # (MAX_CUTS,) their offsets [N]
    lp: LPScratch
    vx: Vertex


@inline
def plane_work(r, cuts, q=3):
    """A :class:`PlaneWork` for a grasp of ``r`` constraint rows and ``q`` joints (inner problems
    of at most q dimensions), room for ``cuts`` planes: the float arrays are views of one zeroed
    buffer (two allocations instead of fifteen)."""
    D = q + 1
    buf = np.zeros(r * (5 + 4 * q) + cuts * (q + 1) + D * (D + 1) + 2 * D * D + 4 * D)
    rows = PlaneRows(
        buf[:r],
        buf[r : r + r * q].reshape((r, q)),
        buf[r + r * q : 2 * r + r * q],
        buf[2 * r + r * q : 5 * r + r * q].reshape((r, 3)),
        buf[5 * r + r * q : 5 * r + 4 * r * q].reshape((r, 3, q)),
    )
    o = r * (5 + 4 * q)
    A = buf[o : o + q * cuts].reshape((cuts, q))
    b = buf[o + q * cuts : o + (q + 1) * cuts]
    o += (q + 1) * cuts
    W = buf[o : o + D * (D + 1)].reshape((D, D + 1))
    o += D * (D + 1)
    B = buf[o : o + D * D].reshape((D, D))
    Bt = buf[o + D * D : o + 2 * D * D].reshape((D, D))
    o += 2 * D * D
    lp = LPScratch(W, B, Bt, buf[o : o + D], buf[o + D : o + 2 * D])
    vx = Vertex(buf[o + 2 * D : o + 3 * D], np.zeros(D, dtype=np.int64), buf[o + 3 * D : o + 4 * D])
    return PlaneWork(rows, A, b, lp, vx)


@inline
def entering(A, jb, m, Bt, g, lam):
    """The row ``g = (-A_jb, 1)`` of the constraint ``s <= A_jb . y + b_jb`` entering a basis
    whose inverse is ``Bt``, and ``lam = g^T B^-1``."""
    D = m + 1
    for c in range(D):
        g[c] = -A[jb, c] if c < m else 1.0
    for c in range(D):
        v = 0.0
        for r in range(D):
            v += g[r] * Bt[r, c]
        lam[c] = v


@inline
def exchange(Bt, D, lam, leave):
    """``Bt = B^-1`` updated in place (rank one) when row ``leave`` of the basis is replaced by
    the row of :func:`entering` (``lam`` its product with B^-1)."""
    piv = lam[leave]
    for c in range(D):
        if c != leave:
            f = lam[c] / piv
            if f != 0.0:
                for r in range(D):
                    Bt[r, c] -= Bt[r, leave] * f
    for r in range(D):
        Bt[r, leave] /= piv


@inline
def _ratio(A, b, nc, m, x, act, na, d):
    """Ratio test along d (m + 1,) from x: the first row ``s <= A_j . y + b_j`` that stops the
    move (smallest index on ties) and the step; ``(-1, inf)`` if none does."""
    best_t, best_j = np.inf, -1
    for j in range(nc):
        skip = False
        for k in range(na):
            if act[k] == j:
                skip = True
        if skip:
            continue
        gd = d[m]
        gx = x[m]
        for k in range(m):
            gd -= A[j, k] * d[k]
            gx -= A[j, k] * x[k]
        if gd > LP_TOL:
            t = max(b[j] - gx, 0.0) / gd
            if t < best_t:
                best_t, best_j = t, j
    return best_j, best_t


@jit
def lp_max(A, b, nc, m, vx, floor, lp):
    """``max s`` subject to ``s <= A_j . y + b_j`` (j < nc, y in R^m), from the point whose y is
    ``x[:m]`` of the :class:`Vertex` vx (x (m + 1,) at least, receives ``(y, s)``, act its active rows): a move
    to a vertex, then the primal simplex over vertices (Bland's rule: it cannot cycle).

    Returns ``LP_OPT`` (x optimal), ``LP_ABOVE`` (x feasible with ``s > floor``: stopped early),
    ``LP_RAY`` (the objective grows without bound along d, or some direction changes nothing
    while no row bounds it; d holds it) or ``LP_STALL`` (pivot cap). ``lp``: an :class:`LPScratch`.
    """
    x, act, d = vx
    Ws, B, Bt, lam, rhs = lp
    D = m + 1
    s = np.inf
    j0 = -1
    for j in range(nc):
        v = b[j]
        for k in range(m):
            v += A[j, k] * x[k]
        if v < s:
            s, j0 = v, j
    if j0 < 0:
        for k in range(D):
            d[k] = 1.0 if k == m else 0.0
        return LP_RAY
    x[m] = s
    act[0] = j0
    na = 1
    if s > floor:
        return LP_ABOVE
    # to a vertex: along the steepest ascent that keeps the active rows tight
    done = 0  # rows of B already orthonormal (the active rows only grow during this phase)
    while na < D:
        for k in range(done, na):  # orthonormal rows of the active constraints (g_j = (-A_j, 1))
            for c in range(D):
                B[k, c] = -A[act[k], c] if c < m else 1.0
            orthonormalise(B[:, :D], k)
        done = na
        two_sided = False
        best_norm = -1.0
        for trial in range(D + 1):  # the objective first, then the axes of y
            for c in range(D):
                rhs[c] = 0.0
            rhs[m if trial == 0 else trial - 1] = 1.0
            for k in range(na):
                dot = 0.0
                for c in range(D):
                    dot += B[k, c] * rhs[c]
                for c in range(D):
                    rhs[c] -= dot * B[k, c]
            nrm = 0.0
            for c in range(D):
                nrm += rhs[c] * rhs[c]
            nrm = math.sqrt(nrm)
            if trial == 0 and nrm > math.sqrt(LP_TOL):
                for c in range(D):
                    d[c] = rhs[c] / nrm
                break
            if trial > 0 and nrm > best_norm:
                best_norm = nrm
                two_sided = True
                for c in range(D):
                    d[c] = rhs[c] / nrm
        jb, t = _ratio(A, b, nc, m, x, act, na, d)
        if jb < 0 and two_sided:
            for c in range(D):
                d[c] = -d[c]
            jb, t = _ratio(A, b, nc, m, x, act, na, d)
        if jb < 0:
            return LP_RAY
        for c in range(D):
            x[c] += t * d[c]
        act[na] = jb
        na += 1
        if x[m] > floor:
            return LP_ABOVE
    # B^-1 of the vertex's rows (Gauss-Jordan), then pivots with rank-one updates of it:
    # lam = B^-T e_s is row m of B^-1, the edge leaving row k is -B^-1 e_k.
    for k in range(D):
        for c in range(D):
            B[k, c] = -A[act[k], c] if c < m else 1.0
    if not inverse(B, D, Bt, Ws):
        return LP_STALL
    g = rhs
    for _ in range(LP_MAX_PIVOTS):
        leave = -1
        for k in range(D):
            if Bt[m, k] < -LP_TOL and (leave < 0 or act[k] < act[leave]):
                leave = k
        if leave < 0:
            return LP_OPT
        nrm = 0.0
        for c in range(D):
            d[c] = -Bt[c, leave]
            nrm += d[c] * d[c]
        nrm = math.sqrt(nrm)
        for c in range(D):
            d[c] /= nrm
        jb, t = _ratio(A, b, nc, m, x, act, D, d)
        if jb < 0:
            return LP_RAY
        for c in range(D):
            x[c] += t * d[c]
        entering(A, jb, m, Bt, g, lam)
        exchange(Bt, D, lam, leave)
        act[leave] = jb
        if x[m] > floor:
            return LP_ABOVE
    return LP_STALL


# --------------------------------------------------------------- the inner problem in R^m
@jit
def plane_rows(code, constraints, t0, E, m, rows):
    """The grasp's rows ``constraints`` that apply in state ``code``, as functions of ``y`` (m,), into
    the :class:`PlaneRows` ``rows``; returns how many apply."""
    contact, kind, ra, rb, rc, rnorm = constraints
    al, be, cc, T0, TE = rows
    nr = 0
    for r in range(contact.shape[0]):
        if not applies(code, contact, kind, r):
            continue
        i = contact[r]
        al[nr] = rb[r]
        for k in range(3):
            al[nr] += ra[r, k] * t0[3 * i + k]
        for j in range(m):  # the program reads no slope beyond m
            v = 0.0
            for k in range(3):
                v += ra[r, k] * E[3 * i + k, j]
            be[nr, j] = v
        cc[nr] = rc[r] if rnorm[r] != 0 else 0.0
        for k in range(3):
            on = rnorm[r] == 2 or (rnorm[r] == 1 and k < 2)
            T0[nr, k] = t0[3 * i + k] if on else 0.0
            for j in range(m):
                TE[nr, k, j] = E[3 * i + k, j] if on else 0.0
        nr += 1
    return nr


@inline
def _row_value(rows, k, y, m, p):
    """Distance of row k at y, with the normed part ``T0 + TE y`` into p (3,)."""
    al, be, cc, T0, TE = rows
    v = al[k]
    for j in range(m):
        v += be[k, j] * y[j]
    if cc[k] == 0.0:
        return v
    nrm = 0.0
    for c in range(3):
        s = T0[k, c]
        for j in range(m):
            s += TE[k, c, j] * y[j]
        p[c] = s
        nrm += s * s
    return v - cc[k] * math.sqrt(nrm)


@inline
def _cut(rows, k, p, u, m, A, b, nc):
    """Row nc of the program: row k with its norm replaced by ``u . (T0 + TE y)``, ``u = p / ||p||``
    (into u) for p (3,) a value of ``T0 + TE y``; returns nc + 1."""
    _unit(p, u)
    al, be, cc, T0, TE = rows
    c = cc[k]
    v = al[k]
    for t in range(3):
        v -= c * u[t] * T0[k, t]
    b[nc] = v
    for j in range(m):  # the program reads no slope beyond m
        s = be[k, j]
        for t in range(3):
            s -= c * u[t] * TE[k, t, j]
        A[nc, j] = s
    return nc + 1


@jit
def plane_max(work, nr, m, floor, atol, y, pre):
    """``max_y min_k d_k(y)`` over y in R^m by tangent planes (Kelley's method; see the
    module) on the ``nr`` rows :func:`plane_rows` filled into the :class:`PlaneWork` ``work``,
    stopped as soon as the upper bound is at most ``floor`` [N] (``-inf``: never); exact when the
    bounds are within ``atol`` [N]. ``y`` (m,) at least receives the maximiser found. ``pre``: the search's
    cheap certificate, which also starts with the planes of every friction row along the tangent
    axes and stops after :data:`PRE_ROUNDS` rounds.

    Returns ``(status, lb, ub)``: ``OK`` (``ub - lb <= atol``), ``PRUNED`` (``ub <= floor``),
    ``UNBOUNDED`` (no row bounds some direction of y) or ``UNSETTLED`` (a cap was reached); ``lb``
    is ``d_min`` at y and ``ub`` a bound on the maximum.
    """
    rows, A, b, lp, vx = work
    cc, T0, TE = rows.c, rows.T0, rows.TE
    rounds = PRE_ROUNDS if pre else KELLEY_ROUNDS
    x, d = vx.x, vx.d
    p, u, yk = np.zeros(3), np.zeros(3), np.zeros(max(m, 1))
    nc = 0
    for k in range(nr):  # linear rows as they are, normed ones tangent at y = 0
        _row_value(rows, k, yk, m, p)
        nc = _cut(rows, k, p, u, m, A, b, nc)
        if not pre or cc[k] == 0.0 or nc + 4 > A.shape[0]:
            continue
        if _full_norm(TE, T0, k, m):
            continue  # a full norm (force limit): its tangent at y = 0 is kept alone
        for axis in range(2):
            for sign in (-1.0, 1.0):
                p[0], p[1], p[2] = 0.0, 0.0, 0.0
                p[axis] = sign
                nc = _cut(rows, k, p, u, m, A, b, nc)
    lb, ub = -np.inf, np.inf
    y[:] = 0.0
    for _ in range(rounds):
        for j in range(m):
            x[j] = yk[j]
        status = lp_max(A, b, nc, m, vx, np.inf, lp)
        if status == LP_STALL:
            return UNSETTLED, lb, ub
        if status == LP_RAY:  # planes along the ray bound it (a force limit grows along any ray)
            added = 0
            for k in range(nr):
                if cc[k] == 0.0 or nc >= A.shape[0]:
                    continue
                nrm = 0.0
                for c in range(3):
                    s = 0.0
                    for j in range(m):
                        s += TE[k, c, j] * d[j]
                    p[c] = s
                    nrm += s * s
                if nrm > LP_TOL * LP_TOL:
                    nc = _cut(rows, k, p, u, m, A, b, nc)
                    added += 1
            if added == 0:
                return UNBOUNDED, lb, ub
            continue
        ub = min(ub, x[m])
        if ub <= floor:
            return PRUNED, lb, ub
        for j in range(m):
            yk[j] = x[j]
        v = np.inf
        for k in range(nr):
            v = min(v, _row_value(rows, k, yk, m, p))
        if v > lb:
            lb = v
            for j in range(m):
                y[j] = yk[j]
        if ub - lb <= atol:
            return OK, lb, ub
        for k in range(nr):  # a plane at y for every normed row that the program over-estimates there
            if cc[k] == 0.0:
                continue
            if _row_value(rows, k, yk, m, p) < x[m] - 0.5 * atol:
                if nc >= A.shape[0]:
                    return UNSETTLED, lb, ub
                nc = _cut(rows, k, p, u, m, A, b, nc)
    return UNSETTLED, lb, ub


@inline
def _full_norm(TE, T0, k, m):
    """Whether the norm of row k has a normal component (a force limit, not a friction row)."""
    if T0[k, 2] != 0.0:
        return True
    for j in range(m):
        if TE[k, 2, j] != 0.0:
            return True
    return False


@inline
def _unit(p, u):
    """``u = p / ||p||`` (the normal axis when p = 0: any unit vector gives a valid plane)."""
    nrm = math.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
    if nrm > 0.0:
        for c in range(3):
            u[c] = p[c] / nrm
    else:
        u[0], u[1], u[2] = 0.0, 0.0, 1.0
