"""The bounds of every contact state at once, before any state is factored.

The bound of state C is ``D(C) / sigma_lb(C)``: ``D(C)`` the smallest per-contact cap over the
touching contacts (no contact's own constraints can all exceed it, see
:func:`robustness.measures.pgr_bounds`), and ``sigma_lb(C) = 1 / sqrt(min_v v^T S^-1 G_C G_C^T
S^-1 v)`` over a few unit directions v, since ``G_K(C)^R`` restricted to the active directions
is a right inverse of ``G_C``. The tables of :func:`rayleigh_tables` make both outer sums over
contacts, so :func:`state_bounds` costs no linear algebra per state.

The scan of two joints or more then tightens the bound of each state it is about to factor
(its states cost most after their factorisation): with the exact ``lambda_min`` of the scaled
``G_C G_C^T`` in place of the few directions v, ``D(C) sqrt(lambda_min)`` still bounds the value,
and whether it beats the incumbent takes one 6x6 Cholesky factor of the Gram matrix, summed per
contact like ``G K G^T`` (:func:`gram_below`) but with no solve after it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..jit import inline, jit
from ..tolerances import GRAM_SHIFT, GRAM_SHIFT_FLOOR, GRAM_TEST_RTOL, INVERSE_ITERATIONS
from .factor import accumulate, cho_solve, cholesky


@jit
def state_bounds(D, T):
    """Bounds of every state, C order (contact 0 slowest), as :func:`robustness.measures.pgr_bounds`,
    from the caps ``D`` (n, 3) [N] of each contact and state and the tables ``T`` (V, n, 3) of
    :func:`rayleigh_tables`: ``(ub, dmin, rmin)``, each (3^n,), ``D(C) sqrt(rmin)`` (``-inf`` where
    eq. 12 surely fails), ``D(C)`` and ``min_v`` of the Rayleigh sums. Partial sums over the first
    contacts are kept per level of an odometer, so each state costs about ``1.5 V`` additions.
    """
    V, n, _ = T.shape
    S = 3**n
    ub = np.empty(S)
    dmin = np.empty(S)
    rmin = np.empty(S)
    partial = np.zeros((n + 1, V))
    pd = np.full(n + 1, np.inf)
    pc = np.zeros(n + 1, dtype=np.int64)  # resisting directions
    ph = np.zeros(n + 1, dtype=np.int64)  # non-detached contacts
    code = np.zeros(n, dtype=np.int64)
    level = 0
    for s in range(S):
        for i in range(level, n):
            c = code[i]
            for v in range(V):
                partial[i + 1, v] = partial[i, v] + T[v, i, c]
            pd[i + 1] = min(pd[i], D[i, c])
            pc[i + 1] = pc[i] + (3 if c == 0 else (1 if c == 1 else 0))
            ph[i + 1] = ph[i] + (1 if c < 2 else 0)
        r = np.inf
        for v in range(V):
            r = min(r, partial[n, v])
        r = max(r, 0.0)
        dmin[s] = pd[n]
        rmin[s] = r
        # Singular: fewer than 6 directions, or than 3 contacts (forces through two points cannot
        # resist a moment about the line joining them), or a wrench direction none resists.
        ub[s] = pd[n] * math.sqrt(r) if (pc[n] >= 6 and ph[n] >= 3 and r > 0.0) else -np.inf
        i = n - 1
        while i >= 0 and code[i] == 2:
            code[i] = 0
            i -= 1
        if i < 0:
            break
        code[i] += 1
        level = i
    return ub, dmin, rmin


@jit
def grasp_bounds(G, scale, mu, cap):
    """:func:`state_bounds` of the grasp ``G`` (6, 3n) in wrench coordinates scaled by ``scale``
    (6,), from the friction coefficients ``mu`` (n,) and force limits ``cap`` (n,) [N] of its
    contacts: the caps of :func:`robustness.measures.pgr_bounds` (stick ``cap a / (1 + a)`` with
    ``a = mu / sqrt(1 + mu^2)``, slip ``cap / 2``, detach ``inf``) and the tables of
    :func:`rayleigh_tables` of ``diag(scale)^-1 G``, in one call."""
    n = G.shape[1] // 3
    D = np.empty((n, 3))
    for i in range(n):
        a = mu[i] / math.sqrt(1.0 + mu[i] * mu[i])
        D[i, 0] = cap[i] * a / (1.0 + a)
        D[i, 1] = 0.5 * cap[i]
        D[i, 2] = np.inf
    Gs = np.empty((6, G.shape[1]))
    for r in range(6):
        for col in range(G.shape[1]):
            Gs[r, col] = G[r, col] / scale[r]
    return state_bounds(D, rayleigh_tables(Gs))


@jit
def rayleigh_tables(Gs):
    """Per candidate direction v, contact i and state c, ``|v^T S^-1 G_i|^2`` summed over the
    directions contact i resists in state c (3 when sticking, the normal when slipping, none
    when detached). Shape (V, n, 3), input for :func:`state_bounds`.

    Directions: the coordinate axes (an exact zero reveals a state that misses a whole wrench
    component), and the eigenvector of the smallest eigenvalue (by inverse iteration) of the
    scaled ``G_C G_C^T`` of the all-stick and all-slip states and of the states with one
    contact detached. On the talon, the other eigenvectors of these states, or those of the
    states with one contact slipping, bound no more states.
    """
    n3 = Gs.shape[1]
    n = n3 // 3
    A = 2 + n
    V = 6 + A
    dirs = np.zeros((V, 6))
    for i in range(6):
        dirs[i, i] = 1.0
    gram = np.empty((6, 6))
    L = np.empty((6, 6))
    v = np.empty(6)
    x = np.empty(6)
    for g in range(A):
        gram[:] = 0.0
        for a in range(n3):
            if g == 1 and a % 3 != 2:
                continue  # all slip: normals only
            if g >= 2 and a // 3 == g - 2:
                continue  # contact g - 2 detached
            for r in range(6):
                for s in range(6):
                    gram[r, s] += Gs[r, a] * Gs[s, a]
        trace = 0.0
        for r in range(6):
            trace += gram[r, r]
        shift = GRAM_SHIFT * trace + GRAM_SHIFT_FLOOR
        ok = False
        for _ in range(8):
            for r in range(6):
                gram[r, r] += shift
            if cholesky(gram, L):
                ok = True
                break
            shift *= 1e3
        if not ok:
            continue  # leave the zero direction: it bounds nothing (the axes still do)
        for r in range(6):
            v[r] = 1.0 + 0.1 * r  # not orthogonal to any eigenvector in practice
        for _ in range(INVERSE_ITERATIONS):
            cho_solve(L, v, x)
            nrm = 0.0
            for r in range(6):
                nrm += x[r] * x[r]
            nrm = math.sqrt(nrm)
            for r in range(6):
                v[r] = x[r] / nrm
        dirs[6 + g, :] = v
    T = np.zeros((V, n, 3))
    for k in range(V):
        for a in range(n3):
            s = 0.0
            for r in range(6):
                s += dirs[k, r] * Gs[r, a]
            p = s * s
            T[k, a // 3, 0] += p
            if a % 3 == 2:
                T[k, a // 3, 1] += p
    return T


class GramTest(NamedTuple):
    """The state of :func:`gram_below` along a search: per contact and state its scaled Gram
    matrix (upper triangle), their sums over the first contacts for the state last tested,
    that state and a 6x6 scratch."""

    Q: np.ndarray  # (n, 3, 21): the scaled G_i G_i^T of the directions contact i resists in state c
    partial: np.ndarray  # (n + 1, 21)
    code: np.ndarray  # (n,) int8, -1 before the first state
    M: np.ndarray  # (6, 6)


@inline
def gram_test(Gt, scale):
    """A :class:`GramTest` of the grasp ``Gt`` (3n, 6) with wrench scale ``scale`` (6,), from the
    columns of ``diag(s)^-1 G`` each contact resists: three when sticking, the normal when
    slipping (as :func:`rayleigh_tables`), none when detached."""
    n3 = Gt.shape[0]
    n = n3 // 3
    Q = np.zeros((n, 3, 21))
    for a in range(n3):
        p = 0
        for r in range(6):
            for c in range(r, 6):
                v = (Gt[a, r] / scale[r]) * (Gt[a, c] / scale[c])
                Q[a // 3, 0, p] += v
                if a % 3 == 2:
                    Q[a // 3, 1, p] += v
                p += 1
    return GramTest(Q, np.zeros((n + 1, 21)), np.full(n, -1, dtype=np.int8), np.empty((6, 6)))


@inline
def gram_below(gt, level, tau):
    """Whether ``lambda_min`` of the scaled ``G_C G_C^T`` of the state ``gt.code`` is surely at
    most ``tau`` (>= 0): the Cholesky factor of ``Gram - (tau - GRAM_TEST_RTOL trace) I`` fails.
    ``level``: the first contact whose state changed since the last call (:func:`accumulate`)."""
    Q, partial, code, M = gt
    accumulate(code, level, Q, partial)
    acc = partial[code.shape[0]]
    p = 0
    trace = 0.0
    for r in range(6):
        for c in range(r, 6):
            M[c, r] = acc[p]  # the lower triangle, all that cholesky reads
            p += 1
        trace += M[r, r]
    shift = tau - GRAM_TEST_RTOL * trace
    for r in range(6):
        M[r, r] -= shift
    return not cholesky(M, M)  # in place: column j reads only entries not yet overwritten
