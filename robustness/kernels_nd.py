"""Compiled kernels for hands with two or three controllable joints (numba).

With ``q >= 2`` joints a contact state's controllable internal forces ``F_a`` have up to ``q``
dimensions, so its inner problem ``max_y d_min(t0 + E y)`` is no longer a line search
(:func:`robustness.kernels.line_max`). Here it is solved exactly by cutting planes:

* the distances that are linear in ``t`` (``d_c``, pyramidal faces) are kept as they are, and
  every distance with a norm (the elliptic cone's ``d_f``, the force limit ``d_max``) is replaced
  by tangent planes, ``||p|| >= u . p`` for unit ``u``, which over-estimate it;
* the resulting linear program in ``(y, s)`` (at most four unknowns) is solved by a primal
  simplex on its vertices (:func:`_lp`), whose value bounds the state's ``max_y d_min`` above;
* the true ``d_min`` at the program's maximiser bounds it below; new tangent planes at that point
  are added until the two bounds meet within ``atol`` (Kelley's method), or until the upper bound
  cannot beat the incumbent of the search, which then discards the state.

Before any of that, the search (:func:`scan`, over the order of :func:`visiting_order`)
discards most states with the same kind of program on the normal components alone (every
distance bounded through ``p_z``: no norms), which needs neither ``E`` nor ``sigma``, and then
with one on every constraint linearised. The maps (eq. 5, 8, 12) follow
:mod:`robustness.kernels` with ``q`` columns; states that the cutting planes cannot settle are
handed back for Clarabel (:func:`robustness.measures._scan_nd` runs the scan, in threads for
large grasps).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .jit import inline as _inline
from .jit import jit as _jit
from .kernels import (
    OK,
    PRUNED,
    SINGULAR,
    UNBOUNDED,
    UNSETTLED,
    _cho_solve,
    _cholesky,
    _weights,
    applies,
    largest_singular,
    normal_cert,
    sigma_shortcut,
    unpacked,
)
from .tolerances import (
    BASES,
    COND_MAX,
    KELLEY_ROUNDS,
    LEAD_TOUCHING,
    LP_MAX_PIVOTS,
    LP_TOL,
    MAX_CUTS,
    PRE_ROUNDS,
    RANK_RTOL,
)

__all__ = ["QMAX", "joint_tables", "state_nd", "visiting_order", "scan"]

QMAX = 3
"""Most controllable joints these kernels take (the linear programs have ``q + 1 <= 4`` unknowns) [-]."""

# Status of the linear program.
_LP_OPT, _LP_ABOVE, _LP_RAY, _LP_STALL = 0, 1, 2, 3


class LPScratch(NamedTuple):
    """Scratch of the vertex simplex (:func:`_lp`) and of the dual simplex (:func:`_dual_run`)."""

    W: np.ndarray  # (4, 5) of _inverse
    B: np.ndarray  # (4, 4) the basis rows
    Bt: np.ndarray  # (4, 4) their inverse
    lam: np.ndarray  # (4,)
    rhs: np.ndarray  # (4,)


class NormalProgram(NamedTuple):
    """The normal-component program of a state (:func:`_normal_program`): rows
    ``s <= An_j . y + bn_j``, the constraint row of each (``rowid``) and the inverse map (``pos``)."""

    An: np.ndarray  # (r, 3)
    bn: np.ndarray  # (r,) [N]
    rowid: np.ndarray  # (r,)
    pos: np.ndarray  # (r,), -1 where a constraint row does not apply


class Vertex(NamedTuple):
    """A vertex of a linear program in (y, s): the point, its active rows, a direction."""

    x: np.ndarray  # (4,)
    act: np.ndarray  # (4,) int
    d: np.ndarray  # (4,)


class Factor(NamedTuple):
    """What :func:`_factor_arrays` computes of one state, with q joints (scratch of the search)."""

    wts: np.ndarray  # (3n,) the stiffness diagonal of K_s(C) [N/m]
    M: np.ndarray  # (6, 6) G K G^T
    L: np.ndarray  # (6, 6) its Cholesky factor
    GKJ: np.ndarray  # (6, q) G K_s J
    P: np.ndarray  # (6, q) G K_s J N^-1 (zero with rigid joints)
    x1: np.ndarray  # (6,) M^-1 w
    X: np.ndarray  # (q, 6) M^-1 G K_s J, by columns
    PX: np.ndarray  # (q, q) P^T X
    px1: np.ndarray  # (q,) P^T x1
    N: np.ndarray  # (q, q) J^T K_s J + R_q
    Ninv: np.ndarray  # (q, q) its inverse
    rhs: np.ndarray  # (6,) scratch
    W: np.ndarray  # (4, 5) scratch of _inverse
    C: np.ndarray  # (q, q) N^-1 R_q (in _basis)


# ----------------------------------------------------------------------------- state maps
@_jit
def joint_tables(G, ks, J):
    """Per contact i and state c, its share of ``G K_s J`` (6q, column by column) and of
    ``J^T K_s J`` (q x q, row by row), packed (n, 3, 6q + q^2)."""
    n = G.shape[1] // 3
    q = J.shape[1]
    TQ = np.zeros((n, 3, 6 * q + q * q))
    for i in range(n):
        for c in range(2):
            for k in range(0 if c == 0 else 2, 3):
                a = 3 * i + k
                wa = ks[a]
                for j in range(q):
                    for r in range(6):
                        TQ[i, c, 6 * j + r] += wa * G[r, a] * J[a, j]
                    for m in range(q):
                        TQ[i, c, 6 * q + q * j + m] += wa * J[a, j] * J[a, m]
    return TQ


@_jit
def _factor_nd(code, g, f):
    """:func:`_factor_arrays` of one state into the :class:`Factor` f, from scratch."""
    TT = state_tables(g.T, g.TQ)
    partial = np.zeros((code.shape[0] + 1, TT.shape[2]))
    return _factor_arrays(code, TT, 0, partial, g, f)


@_jit
def state_tables(T, TQ):
    """Per contact and state, ``G K_s G^T`` (upper triangle, 21) then ``G K_s J`` and ``J^T K_s J``
    (:func:`joint_tables`), in one contiguous table (n, 3, 21 + 6q + q^2)."""
    n = T.shape[0]
    TT = np.zeros((n, 3, 21 + TQ.shape[2]))
    TT[:, :, :21] = T[:, :, :21]
    TT[:, :, 21:] = TQ
    return TT


@_inline
def _factor_arrays(code, TT, level, partial, g, f):
    """Eq. 5 of one state up to the solves, with ``q`` joints (see :func:`robustness.kernels._factor`).

    Into the :class:`Factor` f: the stiffness diagonal ``wts``, ``G K G^T`` (M) and its Cholesky
    factor (L), ``G K_s J`` (GKJ, 6 x q), ``P = G K_s J N^-1`` (zero with rigid joints), ``x1 =
    M^-1 w``, ``X = M^-1 G K_s J`` (q x 6), ``P^T x1`` and ``P^T X``, so that for every
    direction a (``g_a`` the column of G, ``J_a`` the row of J)

    * ``t0[a] = -wts[a] (g_a . x1 - J_a . P^T x1)``,
    * column j of the ``F_a`` generator: ``wts[a] (J_aj - g_a . X_j + J_a . (P^T X)_j)``.

    ``K = K_s - K_s J N^-1 J^T K_s`` with ``N = J^T K_s J + R_q`` (``K = K_s`` when ``rigid``).
    The sums over contacts of :func:`state_tables` are kept per contact in ``partial`` (n + 1,
    21 + 6q + q^2): only those from contact ``level`` on are recomputed (the earlier contacts'
    states are those of the previous call).

    Returns False when ``G K G^T`` has no Cholesky factor (eq. 12 then surely fails).
    """
    Rq, rigid, ks, w = g.Rq, g.rigid, g.ks, g.w
    wts, M, L, GKJ, P, x1 = f.wts, f.M, f.L, f.GKJ, f.P, f.x1
    X, PX, px1, Nm, Ninv, rhs, Wsm = f.X, f.PX, f.px1, f.N, f.Ninv, f.rhs, f.W
    n = code.shape[0]
    q = GKJ.shape[1]
    PT = TT.shape[2]
    _weights(code, ks, wts)
    for i in range(level, n):
        c = code[i]
        if c == 2:
            for p in range(PT):
                partial[i + 1, p] = partial[i, p]
        else:
            for p in range(PT):
                partial[i + 1, p] = partial[i, p] + TT[i, c, p]
    acc = partial[n]
    p = 0
    for r in range(6):
        for s in range(r, 6):
            M[r, s] = acc[p]
            p += 1
    for j in range(q):
        for r in range(6):
            GKJ[r, j] = acc[21 + 6 * j + r]
    if rigid:
        P[:, :] = 0.0
    else:
        for j in range(q):
            for m in range(q):
                Nm[j, m] = acc[21 + 6 * q + q * j + m] + Rq[j, m]
        if not _inverse(Nm, q, Ninv, Wsm):  # N is symmetric positive definite
            return False
        for r in range(6):
            for j in range(q):
                s = 0.0
                for m in range(q):
                    s += GKJ[r, m] * Ninv[m, j]
                P[r, j] = s
        for r in range(6):
            for s in range(r, 6):
                v = 0.0
                for j in range(q):
                    v += P[r, j] * GKJ[s, j]
                M[r, s] -= v
    for r in range(6):
        for s in range(r):
            M[r, s] = M[s, r]
    if not _cholesky(M, L):
        return False
    _cho_solve(L, w, x1)
    for j in range(q):
        for r in range(6):
            rhs[r] = GKJ[r, j]
        _cho_solve(L, rhs[:6], X[j])
    for m in range(q):
        s = 0.0
        for r in range(6):
            s += P[r, m] * x1[r]
        px1[m] = s
        for j in range(q):
            s = 0.0
            for r in range(6):
                s += P[r, m] * X[j, r]
            PX[m, j] = s
    return True


@_inline
def _direction(G, J, a, wa, f, out):
    """``t0[a]`` and row a of the generators of ``F_a`` (into ``out[:q]``) for direction a of
    stiffness ``wa``, from the arrays of the :class:`Factor` f (``g_a`` the column of G, ``J_a``
    the row of J): ``t0[a] = -wa (g_a . x1 - J_a . P^T x1)`` and
    ``out[j] = wa (J_aj - g_a . X_j + J_a . (P^T X)_j)``."""
    x1, X, PX, px1 = f.x1, f.X, f.PX, f.px1
    q = J.shape[1]
    gx = 0.0
    for r in range(6):
        gx += G[r, a] * x1[r]
    jp = 0.0
    for m in range(q):
        jp += J[a, m] * px1[m]
    for j in range(q):
        v = J[a, j]
        for r in range(6):
            v -= G[r, a] * X[j, r]
        for m in range(q):
            v += J[a, m] * PX[m, j]
        out[j] = wa * v
    return -wa * (gx - jp)


@_inline
def _generators(code, g, f, t0, F):
    """After :func:`_factor_nd`: ``t0`` (3n,) and the generators F (3n, q) of ``F_a`` (only the
    first q columns of F are written), from the arrays :func:`_factor_arrays` filled:
    ``t0[a] = -wts[a] (g_a . x1 - J_a . P^T x1)`` and
    ``F[a, j] = wts[a] (J_aj - g_a . X_j + J_a . (P^T X)_j)``; zero for detached contacts."""
    G, J, wts = g.G, g.J, f.wts
    q = J.shape[1]
    for i in range(code.shape[0]):
        for k in range(3):
            a = 3 * i + k
            wa = wts[a]
            if wa == 0.0:
                t0[a] = 0.0
                for j in range(q):
                    F[a, j] = 0.0
                continue
            t0[a] = _direction(G, J, a, wa, f, F[a])


@_inline
def _orthonormalise(V, k):
    """Row k of V made orthogonal to rows 0..k-1 (orthonormal already) and of unit norm:
    Gram-Schmidt, twice for accuracy."""
    for _twice in range(2):
        for i in range(k):
            dot = 0.0
            for c in range(V.shape[1]):
                dot += V[k, c] * V[i, c]
            for c in range(V.shape[1]):
                V[k, c] -= dot * V[i, c]
        nrm = 0.0
        for c in range(V.shape[1]):
            nrm += V[k, c] * V[k, c]
        nrm = math.sqrt(nrm)
        for c in range(V.shape[1]):
            V[k, c] /= nrm


@_inline
def _basis(g, f, E, F, tmp):
    """An orthonormal basis E (3n, q) of ``F_a`` from the generators F of :func:`_generators`
    (overwritten); returns ``m = dim F_a``.

    The generators are ``(I - G_K^R G) K_s J``, whose image is that of eq. 8's ``(I - G_K^R G) K J``
    (``K J = K_s J N^-1 R_q``). Columns are taken greedily by largest remaining norm (Gram-Schmidt
    with column pivoting, orthogonalised twice) while that norm exceeds :data:`RANK_RTOL` times the
    Frobenius norm of ``K J``, scaled back to ``K J``'s columns.
    """
    J, Rq, rigid = g.J, g.Rq, g.rigid
    wts, GKJ, Ninv = f.wts, f.GKJ, f.Ninv
    n3 = E.shape[0]
    q = GKJ.shape[1]
    ref = 0.0
    # to the columns of eq. 8: F C and K J = K_s J C, C = N^-1 R_q (identity with rigid joints)
    if not rigid:
        Cq = f.C
        for j in range(q):
            for m in range(q):
                s = 0.0
                for k in range(q):
                    s += Ninv[j, k] * Rq[k, m]
                Cq[j, m] = s
        for a in range(n3):
            for j in range(q):
                tmp[j] = F[a, j]
            for j in range(q):
                s = 0.0
                kj = 0.0
                for m in range(q):
                    s += tmp[m] * Cq[m, j]
                    kj += J[a, m] * Cq[m, j]
                F[a, j] = s
                ref += (wts[a] * kj) ** 2
    else:
        for a in range(n3):
            for j in range(q):
                ref += (wts[a] * J[a, j]) ** 2
    ref = math.sqrt(ref)
    m = 0
    used = np.zeros(q, dtype=np.bool_)
    for _ in range(q):
        kb, nb = -1, -1.0
        for j in range(q):
            if used[j]:
                continue
            s = 0.0
            for a in range(n3):
                s += F[a, j] * F[a, j]
            if s > nb:
                kb, nb = j, s
        if kb < 0 or not math.sqrt(nb) > RANK_RTOL * ref:
            break
        used[kb] = True
        inv = 1.0 / math.sqrt(nb)
        for a in range(n3):
            E[a, m] = F[a, kb] * inv
        _orthonormalise(E.T, m)
        for j in range(q):  # the remaining generators lose their component along E[:, m]
            if used[j]:
                continue
            s = 0.0
            for a in range(n3):
                s += E[a, m] * F[a, j]
            for a in range(n3):
                F[a, j] -= s * E[a, m]
        m += 1
    for j in range(m, q):
        for a in range(n3):
            E[a, j] = 0.0
    return m


@_inline
def _sigma_nd(g, f):
    """Eq. 12 and ``sigma_max(G_K^R diag(s))`` after :func:`_factor_nd` (as
    :func:`robustness.kernels.state_sigma`); NaN where eq. 12 fails."""
    G, J, scale = g.G, g.J, g.scale
    wts, M, L, GKJ, P = f.wts, f.M, f.L, f.GKJ, f.P
    q = GKJ.shape[1]
    a6 = np.empty((6, 6))
    done, sigma = sigma_shortcut(M, scale, g.uniform_k, a6)
    if done:
        return sigma
    n3 = G.shape[1]
    cols = np.empty((6, n3))
    e = np.zeros(6)
    x = np.empty(6)
    px = np.empty(q)
    for j in range(6):
        e[:] = 0.0
        e[j] = scale[j]
        _cho_solve(L, e, x)
        for m in range(q):
            s = 0.0
            for r in range(6):
                s += P[r, m] * x[r]
            px[m] = s
        for a in range(n3):  # K G^T x = W (G^T x - J P^T x)
            s = 0.0
            for r in range(6):
                s += G[r, a] * x[r]
            for m in range(q):
                s -= J[a, m] * px[m]
            cols[j, a] = wts[a] * s
    return largest_singular(cols, a6)


def _scratch_nd(n3, q):
    """A :class:`Factor` for 3n = ``n3`` directions and q joints."""
    return Factor(
        np.empty(n3),
        np.empty((6, 6)),
        np.empty((6, 6)),
        np.empty((6, q)),
        np.empty((6, q)),
        np.empty(6),
        np.empty((q, 6)),
        np.empty((q, q)),
        np.empty(q),
        np.empty((q, q)),
        np.empty((q, q)),
        np.empty(6),
        np.empty((4, 5)),
        np.empty((q, q)),
    )


_scratch_nd = _jit(_scratch_nd)


# ------------------------------------------------------------------- the linear program
@_jit
def _inverse(A, D, Ainv, W):
    """``Ainv = A^-1`` of the D x D matrix A (Gauss-Jordan with partial pivoting in the scratch
    W (4, 5)); False if A is numerically singular."""
    for i in range(D):
        for j in range(D):
            W[i, j] = A[i, j]
            Ainv[i, j] = 1.0 if i == j else 0.0
    for col in range(D):
        piv = col
        big = abs(W[col, col])
        for r in range(col + 1, D):
            if abs(W[r, col]) > big:
                big, piv = abs(W[r, col]), r
        if not big > 0.0:
            return False
        if piv != col:
            for j in range(D):
                W[col, j], W[piv, j] = W[piv, j], W[col, j]
                Ainv[col, j], Ainv[piv, j] = Ainv[piv, j], Ainv[col, j]
        inv = 1.0 / W[col, col]
        for j in range(D):
            W[col, j] *= inv
            Ainv[col, j] *= inv
        for r in range(D):
            if r != col:
                f = W[r, col]
                if f != 0.0:
                    for j in range(D):
                        W[r, j] -= f * W[col, j]
                        Ainv[r, j] -= f * Ainv[col, j]
    return True


@_inline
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


@_jit
def _lp(A, b, nc, m, x, act, floor, d, lp):
    """``max s`` subject to ``s <= A_j . y + b_j`` (j < nc, y in R^m), from the point whose y is
    ``x[:m]`` (x (4,) receives ``(y, s)``): a move to a vertex, then the primal simplex over
    vertices (Bland's rule: it cannot cycle).

    Returns ``_LP_OPT`` (x optimal), ``_LP_ABOVE`` (x feasible with ``s > floor``: stopped early),
    ``_LP_RAY`` (the objective grows without bound along d, or some direction changes nothing
    while no row bounds it; d (4,) holds it) or ``_LP_STALL`` (pivot cap). ``lp``: an :class:`LPScratch`.
    """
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
        return _LP_RAY
    x[m] = s
    act[0] = j0
    na = 1
    if s > floor:
        return _LP_ABOVE
    # to a vertex: along the steepest ascent that keeps the active rows tight
    done = 0  # rows of B already orthonormal (the active rows only grow during this phase)
    while na < D:
        for k in range(done, na):  # orthonormal rows of the active constraints (g_j = (-A_j, 1))
            for c in range(D):
                B[k, c] = -A[act[k], c] if c < m else 1.0
            _orthonormalise(B[:, :D], k)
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
            return _LP_RAY
        for c in range(D):
            x[c] += t * d[c]
        act[na] = jb
        na += 1
        if x[m] > floor:
            return _LP_ABOVE
    # B^-1 of the vertex's rows (Gauss-Jordan), then pivots with rank-one updates of it:
    # lam = B^-T e_s is row m of B^-1, the edge leaving row k is -B^-1 e_k.
    for k in range(D):
        for c in range(D):
            B[k, c] = -A[act[k], c] if c < m else 1.0
    if not _inverse(B, D, Bt, Ws):
        return _LP_STALL
    g = rhs
    for _ in range(LP_MAX_PIVOTS):
        leave = -1
        for k in range(D):
            if Bt[m, k] < -LP_TOL and (leave < 0 or act[k] < act[leave]):
                leave = k
        if leave < 0:
            return _LP_OPT
        nrm = 0.0
        for c in range(D):
            d[c] = -Bt[c, leave]
            nrm += d[c] * d[c]
        nrm = math.sqrt(nrm)
        for c in range(D):
            d[c] /= nrm
        jb, t = _ratio(A, b, nc, m, x, act, D, d)
        if jb < 0:
            return _LP_RAY
        for c in range(D):
            x[c] += t * d[c]
            g[c] = -A[jb, c] if c < m else 1.0
        for c in range(D):  # v = g^T B^-1
            v = 0.0
            for r in range(D):
                v += g[r] * Bt[r, c]
            lam[c] = v
        piv = lam[leave]
        for c in range(D):
            f = (lam[c] - (1.0 if c == leave else 0.0)) / piv
            if f != 0.0:
                for r in range(D):
                    Bt[r, c] -= Bt[r, leave] * f if c != leave else 0.0
        for r in range(D):
            Bt[r, leave] /= piv
        act[leave] = jb
        if x[m] > floor:
            return _LP_ABOVE
    return _LP_STALL


def _lp_scratch():
    """An :class:`LPScratch`."""
    return LPScratch(np.empty((4, 5)), np.empty((4, 4)), np.empty((4, 4)), np.empty(4), np.empty(4))


_lp_scratch = _jit(_lp_scratch)


# --------------------------------------------------------------- the inner problem in R^m
@_jit
def plane_rows(code, constraints, t0, E, m, rows):
    """The rows that apply in state ``code`` as functions of ``y`` (m,): row k's distance is
    ``al + be . y - c ||T0 + TE y||`` (``c = 0``: linear). ``rows = (al, be, c, T0, TE)`` of
    shapes (r,), (r, 3), (r,), (r, 3), (r, 3, 3); the norm's unused components are zero.
    ``constraints`` are the grasp's :class:`robustness.kernels.Rows`. Returns how many rows apply."""
    contact, _, ra, rb, rc, rnorm = constraints
    al, be, cc, T0, TE = rows
    nr = 0
    for r in range(contact.shape[0]):
        if not applies(code, constraints, r):
            continue
        i = contact[r]
        al[nr] = rb[r]
        for k in range(3):
            al[nr] += ra[r, k] * t0[3 * i + k]
        for j in range(3):
            v = 0.0
            if j < m:
                for k in range(3):
                    v += ra[r, k] * E[3 * i + k, j]
            be[nr, j] = v
        cc[nr] = rc[r] if rnorm[r] != 0 else 0.0
        for k in range(3):
            on = rnorm[r] == 2 or (rnorm[r] == 1 and k < 2)
            T0[nr, k] = t0[3 * i + k] if on else 0.0
            for j in range(3):
                TE[nr, k, j] = E[3 * i + k, j] if (on and j < m) else 0.0
        nr += 1
    return nr


@_inline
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


@_inline
def _cut(rows, k, u, m, A, b, nc):
    """Row nc of the program: row k with its norm replaced by ``u . (T0 + TE y)`` (u unit)."""
    al, be, cc, T0, TE = rows
    c = cc[k]
    v = al[k]
    for t in range(3):
        v -= c * u[t] * T0[k, t]
    b[nc] = v
    for j in range(3):
        s = be[k, j] if j < m else 0.0
        if j < m:
            for t in range(3):
                s -= c * u[t] * TE[k, t, j]
        A[nc, j] = s


@_jit
def plane_max(rows, nr, m, floor, atol, y, work, axes=False, rounds=KELLEY_ROUNDS):
    """``max_y min_k d_k(y)`` over y in R^m by tangent planes (Kelley's method); see the module.

    Args:
        rows, nr: From :func:`plane_rows`.
        m: Dimension of y (0 to 3).
        floor: Stop as soon as the upper bound is at most this [N] (``-inf``: never).
        atol: Gap between the bounds at which the value is exact [N].
        y: (3,) receives the maximiser found.
        work: ``(A, b, lp)``: rows of the program (MAX_CUTS, 3), (MAX_CUTS,) and :func:`_lp`'s scratch.
        axes: Also start with the planes of every friction row along the tangent axes.
        rounds: Most rounds of planes.

    Returns:
        ``(status, lb, ub)``: ``OK`` (``ub - lb <= atol``), ``PRUNED`` (``ub <= floor``),
        ``UNBOUNDED`` (no row bounds some direction of y) or ``UNSETTLED`` (a cap was reached);
        ``lb`` is ``d_min`` at y and ``ub`` a bound on the maximum.
    """
    A, b, lp = work
    x = np.zeros(4)
    d = np.zeros(4)
    act = np.zeros(4, dtype=np.int64)
    p = np.zeros(3)
    u = np.zeros(3)
    yk = np.zeros(3)
    nc = 0
    for k in range(nr):  # linear rows as they are, normed ones tangent at y = 0
        _row_value(rows, k, yk, m, p)
        _unit(p, u)
        _cut(rows, k, u, m, A, b, nc)
        nc += 1
        if not axes or rows[2][k] == 0.0 or nc + 4 > A.shape[0]:
            continue
        if rows[3][k, 2] != 0.0 or rows[4][k, 2, 0] != 0.0 or rows[4][k, 2, 1] != 0.0 or rows[4][k, 2, 2] != 0.0:
            continue  # a full norm (force limit): its tangent at y = 0 is kept alone
        for axis in range(2):
            for sign in (-1.0, 1.0):
                u[0], u[1], u[2] = 0.0, 0.0, 0.0
                u[axis] = sign
                _cut(rows, k, u, m, A, b, nc)
                nc += 1
    lb, ub = -np.inf, np.inf
    for j in range(3):
        y[j] = 0.0
    for _ in range(rounds):
        for j in range(m):
            x[j] = yk[j]
        status = _lp(A, b, nc, m, x, act, np.inf, d, lp)
        if status == _LP_STALL:
            return UNSETTLED, lb, ub
        if status == _LP_RAY:  # planes along the ray bound it (a force limit grows along any ray)
            added = 0
            for k in range(nr):
                if rows[2][k] == 0.0 or nc >= A.shape[0]:
                    continue
                nrm = 0.0
                for c in range(3):
                    s = 0.0
                    for j in range(m):
                        s += rows[4][k, c, j] * d[j]
                    p[c] = s
                    nrm += s * s
                if nrm > LP_TOL * LP_TOL:
                    _unit(p, u)
                    _cut(rows, k, u, m, A, b, nc)
                    nc += 1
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
            if rows[2][k] == 0.0:
                continue
            if _row_value(rows, k, yk, m, p) < x[m] - 0.5 * atol:
                if nc >= A.shape[0]:
                    return UNSETTLED, lb, ub
                _unit(p, u)
                _cut(rows, k, u, m, A, b, nc)
                nc += 1
    return UNSETTLED, lb, ub


@_inline
def _unit(p, u):
    """``u = p / ||p||`` (the normal axis when p = 0: any unit vector gives a valid plane)."""
    nrm = math.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
    if nrm > 0.0:
        for c in range(3):
            u[c] = p[c] / nrm
    else:
        u[0], u[1], u[2] = 0.0, 0.0, 1.0


# --------------------------------------------------------------------------- PCR and PGR
def _state_scratch(n3, q, R):
    """Scratch of one state's maps and inner problem."""
    rows = (np.empty(R), np.empty((R, 3)), np.empty(R), np.empty((R, 3)), np.empty((R, 3, 3)))
    work = (np.empty((MAX_CUTS, 3)), np.empty(MAX_CUTS), _lp_scratch())
    return rows, work, np.empty((n3, q)), np.empty(max(q, 1))


_state_scratch = _jit(_state_scratch)


@_jit
def state_nd(code, grasp, atol):
    """One state's maps and inner problem (``grasp``: :func:`robustness.kernels.packed`):
    ``(status, sigma, m, value, y, t0, E)``, y (3,) and E (3n, 3) padded with zeros beyond m.
    ``status``: ``SINGULAR`` (eq. 12 fails), ``OK``, ``UNBOUNDED`` or ``UNSETTLED`` (value is
    then only a lower bound)."""
    g = unpacked(grasp)
    n3 = g.G.shape[1]
    q = g.J.shape[1]
    f = _scratch_nd(n3, q)
    rows, work, F, tmp = _state_scratch(n3, q, g.rows.contact.shape[0])
    t0 = np.zeros(n3)
    E = np.zeros((n3, 3))
    y = np.zeros(3)
    if not _factor_nd(code, g, f):
        return SINGULAR, np.nan, 0, np.nan, y, t0, E
    _generators(code, g, f, t0, F)
    m = _basis(g, f, E, F, tmp)
    sigma = _sigma_nd(g, f)
    if not math.isfinite(sigma):
        return SINGULAR, sigma, m, np.nan, y, t0, E
    nr = plane_rows(code, g.rows, t0, E, m, rows)
    status, lb, _ = plane_max(rows, nr, m, -np.inf, atol, y, work)
    return status, sigma, m, lb, y, t0, E


@_inline
def _normal_program(code, Gn, Jn, f, cert, prog):
    """After :func:`_factor_nd`: the rows ``s <= An_j . y + bn_j`` of the normal-component
    program of :func:`_normals_below_nd` (``rowid``: their constraint rows; ``pos``: the inverse
    map, -1 for rows that do not apply), from the normal columns ``Gn`` (n, 6) of G and rows
    ``Jn`` (n, q) of J, contiguous copies (the algebra of :func:`_direction`), and the rows of
    :func:`contact_rows`. Returns how many rows (``f`` the state's :class:`Factor`, ``cert`` the grasp's
    :class:`robustness.kernels.NormalCert`)."""
    wts, x1, X, PX, px1 = f.wts, f.x1, f.X, f.PX, f.px1
    crow, ccount, slope, off = cert
    An, bn, rowid, pos = prog
    q = Jn.shape[1]
    pos[:] = -1
    g0 = g1 = g2 = 0.0
    nn = 0
    for i in range(code.shape[0]):
        c = code[i]
        if c == 2:
            continue
        wa = wts[3 * i + 2]
        gx = 0.0
        for r in range(6):
            gx += Gn[i, r] * x1[r]
        jp = 0.0
        for m in range(q):
            jp += Jn[i, m] * px1[m]
        t = -wa * (gx - jp)
        for j in range(q):
            v = Jn[i, j]
            for r in range(6):
                v -= Gn[i, r] * X[j, r]
            for m in range(q):
                v += Jn[i, m] * PX[m, j]
            if j == 0:
                g0 = wa * v
            elif j == 1:
                g1 = wa * v
            else:
                g2 = wa * v
        for h in range(ccount[i, c]):
            r = crow[i, c, h]
            k = slope[r]
            bn[nn] = k * t + off[r]
            An[nn, 0] = k * g0
            An[nn, 1] = k * g1
            An[nn, 2] = k * g2
            rowid[nn] = r
            pos[r] = nn
            nn += 1
    return nn


@_jit
def _dual_below(prog, nn, m, basis, tau, x, act, lp):
    """Dual simplex on the program ``max s, s <= An_j . y + bn_j`` from the constraint rows
    ``basis`` (an optimal basis of an earlier state's program): +1 if a dual-feasible basis
    proves ``max s <= tau``, 0 if an optimal vertex has ``s > tau``, -1 if the start is not
    dual feasible (or a cap is hit): decide otherwise. ``act`` receives the final basis.

    Every dual-feasible basis bounds the maximum above by its vertex's ``s`` (weak duality), and
    the dual simplex lowers that bound at every pivot, so it stops as soon as it is below tau.
    """
    pos = prog.pos
    D = m + 1
    for k in range(D):
        r = basis[k]
        if r < 0 or pos[r] < 0:
            return -1
        act[k] = pos[r]
    return _dual_run(prog.An, prog.bn, nn, m, tau, x, act, lp)


@_jit
def _dual_start(prog, nn, m, contact, slope, act):
    """A dual-feasible basis of the normal-component program without history, into ``act``:
    a contact's ``s <= k z + o`` row (k > 0) with its force-limit row (k < 0, the same normal
    force z, so that the multipliers ``(-k_-, k_+) / (k_+ - k_-)`` cancel the slopes), the pair
    with the lowest vertex value, and one row of each of the next m - 1 other contacts (zero
    multipliers; they only make the basis a vertex). Returns False if none is found."""
    An, bn, rowid = prog.An, prog.bn, prog.rowid
    best, bp, bq = np.inf, -1, -1
    for p_ in range(nn):
        kp = slope[rowid[p_]]
        if not kp > 0.0:
            continue
        i = contact[rowid[p_]]
        for q_ in range(nn):
            kq = slope[rowid[q_]]
            if not kq < 0.0 or contact[rowid[q_]] != i:
                continue
            v = (-kq * bn[p_] + kp * bn[q_]) / (kp - kq)
            if v < best:
                best, bp, bq = v, p_, q_
    if bp < 0:
        return False
    act[0], act[1] = bp, bq
    # then, greedily, the row of another contact whose slope is farthest from the span of the
    # slopes taken (Gram-Schmidt in R^m): a well-conditioned vertex
    Q = np.zeros((3, 3))
    nq = 0
    for c in range(m):
        Q[0, c] = An[bp, c]
    nrm = math.sqrt(Q[0, 0] ** 2 + Q[0, 1] ** 2 + Q[0, 2] ** 2)
    if not nrm > 0.0:
        return False
    for c in range(m):
        Q[0, c] /= nrm
    nq = 1
    used = 2
    while used < m + 1:
        jb, far = -1, 0.0
        for j in range(nn):
            i = contact[rowid[j]]
            skip = False
            for k in range(used):
                if contact[rowid[act[k]]] == i:
                    skip = True
            if skip:
                continue
            r0, r1, r2 = An[j, 0], An[j, 1] if m > 1 else 0.0, An[j, 2] if m > 2 else 0.0
            for k in range(nq):
                dot = r0 * Q[k, 0] + r1 * Q[k, 1] + r2 * Q[k, 2]
                r0 -= dot * Q[k, 0]
                r1 -= dot * Q[k, 1]
                r2 -= dot * Q[k, 2]
            v = r0 * r0 + r1 * r1 + r2 * r2
            if v > far:
                jb, far = j, v
        if jb < 0:
            return False
        r0, r1, r2 = An[jb, 0], An[jb, 1] if m > 1 else 0.0, An[jb, 2] if m > 2 else 0.0
        for k in range(nq):
            dot = r0 * Q[k, 0] + r1 * Q[k, 1] + r2 * Q[k, 2]
            r0 -= dot * Q[k, 0]
            r1 -= dot * Q[k, 1]
            r2 -= dot * Q[k, 2]
        nrm = math.sqrt(far)
        Q[nq, 0], Q[nq, 1], Q[nq, 2] = r0 / nrm, r1 / nrm, r2 / nrm
        nq += 1
        act[used] = jb
        used += 1
    return used >= m + 1


@_jit
def _verified(An, bn, m, act, tau, lp):
    """Whether the rows ``act`` (m + 1) of the program certify ``max s <= tau`` [N]: their basis
    is inverted afresh, is well conditioned (:data:`COND_MAX`), has non-negative multipliers
    ``lam = B^-T e_s`` and ``lam . b <= tau`` (weak duality)."""
    Ws, B, Bt = lp.W, lp.B, lp.Bt
    D = m + 1
    for k in range(D):
        for c in range(D):
            B[k, c] = -An[act[k], c] if c < m else 1.0
    if not _inverse(B, D, Bt, Ws):
        return False
    nb = ni = 0.0
    for r in range(D):
        sb = si = 0.0
        for c in range(D):
            sb += abs(B[r, c])
            si += abs(Bt[r, c])
        nb = max(nb, sb)
        ni = max(ni, si)
    if not nb * ni <= COND_MAX:
        return False
    v = 0.0
    for k in range(D):
        if Bt[m, k] < -LP_TOL:
            return False
        v += max(Bt[m, k], 0.0) * bn[act[k]]
    return v <= tau


@_jit
def _dual_run(An, bn, nn, m, tau, x, act, lp):
    """The dual simplex of :func:`_dual_below` from the program rows ``act`` (m + 1)."""
    Ws, B, Bt, lam, rhs = lp
    D = m + 1
    for k in range(D):
        for c in range(D):
            B[k, c] = -An[act[k], c] if c < m else 1.0
    if not _inverse(B, D, Bt, Ws):
        return -1
    for k in range(D):
        if Bt[m, k] < -LP_TOL:
            return -1
    for _ in range(LP_MAX_PIVOTS):
        for c in range(D):  # the vertex: B x = b_B
            v = 0.0
            for k in range(D):
                v += Bt[c, k] * bn[act[k]]
            x[c] = v
        if x[m] <= tau:
            return 1 if _verified(An, bn, m, act, tau, lp) else -1
        jb, worst = -1, LP_TOL
        for j in range(nn):  # the most violated row enters
            v = x[m] - bn[j]
            for c in range(m):
                v -= An[j, c] * x[c]
            if v > worst:
                jb, worst = j, v
        if jb < 0:
            return 0
        for c in range(D):
            rhs[c] = -An[jb, c] if c < m else 1.0
        for c in range(D):  # beta = g^T B^-1
            v = 0.0
            for r in range(D):
                v += rhs[r] * Bt[r, c]
            lam[c] = v
        leave, ratio = -1, np.inf
        for k in range(D):  # the dual ratio test keeps the multipliers non-negative
            if lam[k] > LP_TOL:
                t = max(Bt[m, k], 0.0) / lam[k]
                if t < ratio:
                    leave, ratio = k, t
        if leave < 0:
            return -1
        piv = lam[leave]
        for c in range(D):
            if c != leave:
                f = lam[c] / piv
                if f != 0.0:
                    for r in range(D):
                        Bt[r, c] -= Bt[r, leave] * f
        for r in range(D):
            Bt[r, leave] /= piv
        act[leave] = jb
    return -1


@_jit
def _normals_below_nd(prog, nn, q, bases, contact, slope, tau, vx, lp):
    """True if no force of the state's affine set ``t0 + span(F_a)`` has every distance of its
    touching contacts above ``tau`` [N], judged on the normal components alone through
    :func:`normal_rows` (``d_c = p_z``, ``d_f <= mu' p_z``, ``d_max <= f - p_z``), from the rows
    of :func:`_normal_program`: a linear program in the ``q`` generators (which need not be
    independent). The same certificate as :func:`robustness.kernels.normals_below`, with the
    force limits added.

    The dual simplex starts from the rows ``bases`` (BASES, 4) of the last optimal bases, most
    recent first (updated here); where none applies, the primal simplex :func:`_lp` decides.
    ``prog``: a :class:`NormalProgram` of ``nn`` rows; ``vx`` a :class:`Vertex` and ``lp`` an
    :class:`LPScratch` (scratch).
    """
    An, bn, rowid = prog.An, prog.bn, prog.rowid
    x, act, d = vx
    nb = bases.shape[0]
    verdict = -1
    h = 0
    while h < nb and verdict < 0:
        verdict = _dual_below(prog, nn, q, bases[h], tau, x, act, lp)
        h += 1
    if verdict < 0 and _dual_start(prog, nn, q, contact, slope, act):
        verdict = _dual_run(An, bn, nn, q, tau, x, act, lp)
        h = nb
    if verdict < 0:
        for j in range(4):
            x[j] = 0.0
        status = _lp(An, bn, nn, q, x, act, tau, d, lp)
        if status != _LP_OPT:
            return False
        verdict = 1 if x[q] <= tau and _verified(An, bn, q, act, tau, lp) else 0
        h = nb
    for g in range(h - 1, 0, -1):  # the basis that worked (or the new one) first
        for k in range(4):
            bases[g, k] = bases[g - 1, k]
    for k in range(4):
        bases[0, k] = rowid[act[k]] if k <= q else -1
    return verdict == 1


@_jit
def visiting_order(ub, best_in, n):
    """The states whose bound beats ``best_in``: those with at most :data:`LEAD_TOUCHING`
    touching contacts first (by number of touching contacts, then bound, best first), then the
    others in index order. Returns the order and how many lead."""
    cand = np.flatnonzero(ub > best_in)
    S = cand.shape[0]
    touching = np.empty(S, dtype=np.int64)
    for j in range(S):
        v = cand[j]
        t = 0
        for _ in range(n):
            if v % 3 != 2:
                t += 1
            v //= 3
        touching[j] = t
    lead = np.flatnonzero(touching <= LEAD_TOUCHING)
    key = touching[lead] * 4.0 - np.arctan(ub[cand[lead]]) * (2.0 / np.pi)  # touching, then -ub
    lead = lead[np.argsort(key)]
    order = np.empty(S, dtype=np.int64)
    k = 0
    for j in lead:
        order[k] = cand[j]
        k += 1
    nl = k
    for j in range(S):
        if touching[j] > LEAD_TOUCHING:
            order[k] = cand[j]
            k += 1
    return order, nl


@_jit
def scan(order, ranges, shared, ub, rmin, tiny, grasp, atol):
    """The PGR branch-and-bound of a grasp with 2 or 3 joints after
    :func:`robustness.kernels.state_bounds`, over the states ``order[lo:hi]`` for each row
    ``(lo, hi)`` of ``ranges`` (``order`` from :func:`visiting_order`; ``grasp``:
    :func:`robustness.kernels.packed`).

    ``shared[0]`` is the incumbent: read at the start of every range and raised whenever this
    scan beats it, so that scans of other ranges running at the same time (the kernel releases
    the GIL) prune with each other's finds. Any value it holds was reached by some state, so a
    stale read only prunes less.

    A state whose bound beats the incumbent is factored; if the incumbent is not negative,
    :func:`_normals_below_nd` may discard it; else its ``E`` and ``sigma`` are formed, the caps
    bound is retried with the exact sigma, and :func:`plane_max` solves its inner problem or
    proves that it cannot beat the incumbent.

    Returns ``(status, best, code, checked, feasible, solved, unsettled, factored)``: the best
    state (n,) if one beats ``best_in`` (else an empty array) and its value; counters as
    :func:`robustness.kernels.pgr_chunk`; the codes (u, n) of the states whose inner problem
    the planes did not settle (the caller must solve them otherwise); the states factored.
    """
    g = unpacked(grasp)
    G, J, contact = g.G, g.J, g.rows.contact
    n3 = G.shape[1]
    n = n3 // 3
    q = J.shape[1]
    S = order.shape[0]
    f = _scratch_nd(n3, q)
    rows, work, _, tmp = _state_scratch(n3, q, contact.shape[0])
    Gn = np.ascontiguousarray(G[:, 2::3].T)
    Jn = np.ascontiguousarray(J[2::3, :])
    TT = state_tables(g.T, g.TQ)
    partial = np.zeros((n + 1, TT.shape[2]))
    R = contact.shape[0]
    cert = normal_cert(g.rows, n)
    slope = cert.slope
    prog = NormalProgram(np.zeros((R, 3)), np.zeros(R), np.zeros(R, dtype=np.int64), np.full(R, -1, dtype=np.int64))
    bases = np.full((BASES, 4), -1, dtype=np.int64)
    vx = Vertex(np.zeros(4), np.zeros(4, dtype=np.int64), np.zeros(4))
    t0 = np.zeros(n3)
    E = np.zeros((n3, 3))
    Fp = np.zeros((n3, 3))
    y = np.zeros(3)
    code = np.zeros(n, dtype=np.int8)
    stale = 0  # partial sums from this contact on are not those of ``code``
    best_code = np.zeros(n, dtype=np.int8)
    unsettled = np.zeros(S, dtype=np.bool_)
    best_in = shared[0]
    best, own, found = best_in, -np.inf, False  # best: to beat (own or shared); own: found here
    checked = feasible = solved = factored = 0
    for rg in range(ranges.shape[0]):
        best = max(best, shared[0])
        for k in range(ranges[rg, 0], ranges[rg, 1]):
            s = order[k]
            if not ub[s] > best:
                continue
            v = s
            level = n
            for i in range(n - 1, -1, -1):
                c = v % 3
                if c != code[i]:
                    code[i] = c
                    level = i
                v //= 3
            level = min(level, stale)
            stale = n
            factored += 1
            if not _factor_arrays(code, TT, level, partial, g, f):
                checked += 1  # no Cholesky factor: eq. 12 fails
                continue
            sig_lb = 1.0 / math.sqrt(max(rmin[s], tiny))
            if best >= 0.0:  # can its value beat the incumbent (d_min > best sigma_lb)?
                nn = _normal_program(code, Gn, Jn, f, cert, prog)
                if _normals_below_nd(prog, nn, q, bases, contact, slope, best * sig_lb, vx, work[2]):
                    continue
            _generators(code, g, f, t0, Fp)
            if best >= 0.0:  # every constraint, linearised along the axes, on t0 + span of the generators
                nr = plane_rows(code, g.rows, t0, Fp, q, rows)
                status, _, _ = plane_max(rows, nr, q, best * sig_lb, atol, y, work, True, PRE_ROUNDS)
                if status == PRUNED:
                    continue
            m = _basis(g, f, E, Fp, tmp)
            sigma = _sigma_nd(g, f)
            checked += 1
            if not math.isfinite(sigma):
                continue
            feasible += 1
            if not ub[s] * sig_lb / sigma > best:
                continue  # the caps bound D(C) / sigma with the exact sigma
            nr = plane_rows(code, g.rows, t0, E, m, rows)
            floor = best * sigma if best > -np.inf else -np.inf
            status, lb, _ = plane_max(rows, nr, m, floor, atol, y, work)
            solved += 1
            if status == UNBOUNDED:
                return (
                    UNBOUNDED,
                    best_in,
                    np.empty(0, dtype=np.int8),
                    checked,
                    feasible,
                    solved,
                    np.empty((0, n), np.int8),
                    factored,
                )
            if status == PRUNED:
                continue
            if status == UNSETTLED:
                unsettled[k] = True
            if lb / sigma > best:  # a value the state reaches (exact when OK)
                best = own = lb / sigma
                found = True
                best_code[:] = code
                if best > shared[0]:
                    shared[0] = best
    left = np.flatnonzero(unsettled)
    out = np.empty((left.shape[0], n), dtype=np.int8)
    for j in range(left.shape[0]):
        v = order[left[j]]
        for i in range(n - 1, -1, -1):
            out[j, i] = v % 3
            v //= 3
    return OK, own, best_code if found else np.empty(0, dtype=np.int8), checked, feasible, solved, out, factored
