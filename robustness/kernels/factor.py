"""Factorisation and sigma: eq. 5, 8 and 12 of one contact state, in compiled code.

``G K G^T`` of a state is the sum of its contacts' tables (:func:`robustness.kernels.prepare.contact_tables`)
with the compliant joints' correction, factored by Cholesky (:func:`factor`); ``t0 = -G_K^R w``
(with a pre-strain ``e0`` of the contact springs, the anchor "measured" of
:mod:`robustness.anchored`, ``t0 = -G_K^R (w + G K e0) + K e0``) and the generators of ``F_a``
follow from two solves per column (:func:`generators`), an orthonormal basis of ``F_a`` from
Gram-Schmidt with column pivoting (:func:`basis`), and eq. 12 with ``sigma_max(G_K^R diag(s))``
from the eigenvalues of 6x6 matrices (:func:`sigma`). The same quantities as
:mod:`robustness.maps` (the tests check that they agree), for any number of joints.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..jit import inline, jit
from ..tolerances import QL_ITERATIONS, RANK_RTOL
from .grasp import weights


class Factor(NamedTuple):
    """What :func:`factor` computes of one state, with q joints (scratch of the search)."""

    wts: np.ndarray  # (3n,) the stiffness diagonal of K_s(C) [N/m]
    M: np.ndarray  # (6, 6) G K G^T
    L: np.ndarray  # (6, 6) its Cholesky factor
    GKJ: np.ndarray  # (q, 6) G K_s J, by columns
    P: np.ndarray  # (6, q) G K_s J N^-1 (zero with rigid joints)
    x1: np.ndarray  # (6,) M^-1 w (M^-1 (w + G K e0) with a pre-strain e0)
    X: np.ndarray  # (q, 6) M^-1 G K_s J, by columns
    PX: np.ndarray  # (q, q) P^T X
    px1: np.ndarray  # (q,) P^T x1 (minus N^-1 J^T K_s e0 with a pre-strain e0)
    N: np.ndarray  # (q, q) J^T K_s J + R_q
    Ninv: np.ndarray  # (q, q) its inverse
    C: np.ndarray  # (q, q) N^-1 R_q (in basis)
    W: np.ndarray  # (q, q + 1) scratch of inverse (of N)
    row: np.ndarray  # (q,) scratch of factor (with a pre-strain) and of basis
    partial: np.ndarray  # (n + 1, table width) sums of the tables over the first contacts


@inline
def cholesky(M, L):
    """Cholesky factor of the 6x6 M into L; False if M is not numerically positive definite."""
    for j in range(6):
        s = M[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, 6):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
        for i in range(j):
            L[i, j] = 0.0
    return True


@inline
def cho_solve(L, b, x):
    """Solve ``L L^T x = b`` (6,)."""
    for i in range(6):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(5, -1, -1):
        s = x[i]
        for k in range(i + 1, 6):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]


# ------------------------------------------------------------------- the linear program
@jit
def inverse(A, D, Ainv, W):
    """``Ainv = A^-1`` of the D x D matrix A (Gauss-Jordan with partial pivoting in the scratch
    W, at least D x D); False if A is numerically singular."""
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


@inline
def project_out(V, k, D):
    """Row k of V (its first D columns) minus its projection on the rows 0..k-1 (orthonormal
    already): one pass of Gram-Schmidt. Returns its squared norm."""
    for i in range(k):
        dot = 0.0
        for c in range(D):
            dot += V[k, c] * V[i, c]
        for c in range(D):
            V[k, c] -= dot * V[i, c]
    nrm = 0.0
    for c in range(D):
        nrm += V[k, c] * V[k, c]
    return nrm


@inline
def orthonormalise(V, k):
    """Row k of V made orthogonal to rows 0..k-1 (orthonormal already) and of unit norm:
    :func:`project_out` twice for accuracy."""
    for _twice in range(2):
        nrm = math.sqrt(project_out(V, k, V.shape[1]))
        for c in range(V.shape[1]):
            V[k, c] /= nrm


@jit
def eigvalsh6(A, a):
    """Eigenvalues of the symmetric 6x6 A, ascending (``a``: 6x6 scratch): Householder's
    reduction to a tridiagonal matrix, then implicit QL steps with Wilkinson's shift until every
    off-diagonal entry is negligible against its neighbours on the diagonal. Backward stable,
    like the SVD of :func:`robustness.maps.is_immobilising`: errors of order ``eps ||A||``."""
    a[:, :] = A
    d = np.empty(6)
    e = np.zeros(6)  # e[i] couples d[i] and d[i + 1]
    v = np.empty(6)
    p = np.empty(6)
    for k in range(4):  # the reflection that zeroes column k below its subdiagonal
        d[k] = a[k, k]
        x0 = a[k + 1, k]
        ss = 0.0
        for i in range(k + 1, 6):
            ss += a[i, k] * a[i, k]
        if ss == x0 * x0:
            e[k] = x0
            continue
        alpha = -math.copysign(math.sqrt(ss), x0)
        e[k] = alpha
        for i in range(k + 1, 6):
            v[i] = a[i, k]
        v[k + 1] -= alpha
        beta = 1.0 / (ss - x0 * alpha)  # 2 / ||v||^2
        vp = 0.0
        for i in range(k + 1, 6):
            t = 0.0
            for j in range(k + 1, 6):
                t += a[i, j] * v[j]
            p[i] = beta * t
            vp += v[i] * p[i]
        for i in range(k + 1, 6):
            p[i] -= 0.5 * beta * vp * v[i]
        for i in range(k + 1, 6):
            for j in range(k + 1, i + 1):
                a[i, j] -= v[i] * p[j] + p[i] * v[j]
                a[j, i] = a[i, j]
    d[4], d[5], e[4] = a[4, 4], a[5, 5], a[5, 4]
    for lo in range(6):
        for _ in range(QL_ITERATIONS):
            m = lo
            while m < 5 and abs(e[m]) + (abs(d[m]) + abs(d[m + 1])) != abs(d[m]) + abs(d[m + 1]):
                m += 1
            if m == lo:
                break
            g = (d[lo + 1] - d[lo]) / (2.0 * e[lo])
            g = d[m] - d[lo] + e[lo] / (g + math.copysign(math.sqrt(g * g + 1.0), g))
            s = c = 1.0
            shift = 0.0
            i = m - 1
            while i >= lo:  # the rotations chasing the bulge from m up to lo
                f, b = s * e[i], c * e[i]
                r = math.sqrt(f * f + g * g)
                e[i + 1] = r
                if r == 0.0:  # underflow: d splits here
                    d[i + 1] -= shift
                    e[m] = 0.0
                    break
                s, c = f / r, g / r
                g = d[i + 1] - shift
                r = (d[i] - g) * s + 2.0 * c * b
                shift = s * r
                d[i + 1] = g + shift
                g = c * r - b
                i -= 1
            if i < lo:
                d[lo] -= shift
                e[lo] = g
                e[m] = 0.0
    d.sort()
    return d


@jit
def immobilising(M, a):
    """Eq. 12 for ``M = G K G^T``: ``lambda_min > RANK_RTOL lambda_max`` (``a``: 6x6 scratch).
    Sure when ``M - RANK_RTOL trace(M) I`` has a Cholesky factor (``lambda_max <= trace``): one
    factorisation; the eigenvalues only where it fails (singular states, those near the threshold)."""
    tau = 0.0
    for i in range(6):
        tau += M[i, i]
    a[:, :] = M
    for i in range(6):
        a[i, i] -= RANK_RTOL * tau
    if cholesky(a, a):  # in place: column j reads only entries not yet overwritten
        return True
    lam = eigvalsh6(M, a)
    return lam[5] > 0.0 and lam[0] > RANK_RTOL * lam[5]


class Directions(NamedTuple):
    """What :func:`generators` reads: G's columns, J and the arrays of a :class:`Factor` (the
    same arrays, bundled apart so that the per-state helpers do not carry the whole Factor)."""

    Gt: np.ndarray  # (3n, 6) G^T
    J: np.ndarray  # (3n, q)
    wts: np.ndarray  # (3n,)
    x1: np.ndarray  # (6,)
    X: np.ndarray  # (q, 6)
    PX: np.ndarray  # (q, q)
    px1: np.ndarray  # (q,)
    e0: np.ndarray  # (3n,) or (0,): the grasp's pre-strain


@inline
def directions(g, f):
    """The :class:`Directions` of grasp g and Factor f."""
    return Directions(g.Gt, g.J, f.wts, f.x1, f.X, f.PX, f.px1, g.e0)


@inline
def factor_scratch(n, q):
    """A :class:`Factor` for n contacts and q joints: views of one zeroed buffer (one
    allocation instead of fifteen, which :func:`robustness.kernels.search.solve_state` pays per call)."""
    pt = 21 + 6 * q + q * q
    buf = np.zeros(3 * n + 78 + 21 * q + 5 * q * q + (n + 1) * pt)
    o = 3 * n
    wts = buf[:o]
    M = buf[o : o + 36].reshape((6, 6))
    L = buf[o + 36 : o + 72].reshape((6, 6))
    x1 = buf[o + 72 : o + 78]
    o += 78
    W = buf[o : o + q * (q + 1)].reshape((q, q + 1))
    o += q * (q + 1)
    GKJ = buf[o : o + 6 * q].reshape((q, 6))
    P = buf[o + 6 * q : o + 12 * q].reshape((6, q))
    X = buf[o + 12 * q : o + 18 * q].reshape((q, 6))
    o += 18 * q
    PX = buf[o : o + q * q].reshape((q, q))
    Nm = buf[o + q * q : o + 2 * q * q].reshape((q, q))
    Ninv = buf[o + 2 * q * q : o + 3 * q * q].reshape((q, q))
    C = buf[o + 3 * q * q : o + 4 * q * q].reshape((q, q))
    o += 4 * q * q
    px1 = buf[o : o + q]
    row = buf[o + q : o + 2 * q]
    o += 2 * q
    partial = buf[o : o + (n + 1) * pt].reshape((n + 1, pt))
    return Factor(wts, M, L, GKJ, P, x1, X, PX, px1, Nm, Ninv, C, W, row, partial)


@inline
def accumulate(code, level, T, partial):
    """``partial[i + 1] = partial[i] + T[i, code[i]]`` (nothing for a detached contact) for the
    contacts i from ``level`` on: the sums of per-contact tables T (n, 3, width) over the first
    contacts, those before ``level`` kept from the previous state (``level = 0`` computes all)."""
    for i in range(level, code.shape[0]):
        c = code[i]
        if c == 2:
            for p in range(T.shape[2]):
                partial[i + 1, p] = partial[i, p]
        else:
            for p in range(T.shape[2]):
                partial[i + 1, p] = partial[i, p] + T[i, c, p]


@inline
def factor(code, level, g, f):
    """Eq. 5 of one state up to the solves, with any number q of joints: the fields of the
    :class:`Factor` f, what ``t0`` and the generators of ``F_a`` need (:func:`generators`).
    ``K = K_s - K_s J N^-1 J^T K_s`` with ``N = J^T K_s J + R_q`` (``K = K_s`` when ``rigid``).

    The sums of the contacts' tables are kept per contact in ``f.partial``: only those from
    contact ``level`` on are recomputed (:func:`accumulate`; the earlier contacts' states are
    those of the previous call).

    Returns False when ``G K G^T`` has no Cholesky factor (eq. 12 then surely fails). Inlined
    into the search, like every helper of its per-state path: a compiled call taking the grasp
    and the Factor would reference-count each of their arrays per call.
    """
    Rq, rigid, ks, w = g.Rq, g.rigid, g.ks, g.w
    wts, M, L, GKJ, P, x1 = f.wts, f.M, f.L, f.GKJ, f.P, f.x1
    X, PX, px1, Nm, Ninv, Wsm, partial, TT = f.X, f.PX, f.px1, f.N, f.Ninv, f.W, f.partial, g.T
    n = code.shape[0]
    q = GKJ.shape[0]
    weights(code, ks, wts)
    accumulate(code, level, TT, partial)
    acc = partial[n]
    p = 0
    for r in range(6):
        for s in range(r, 6):
            M[r, s] = acc[p]
            p += 1
    for j in range(q):
        for r in range(6):
            GKJ[j, r] = acc[21 + 6 * j + r]
    if rigid:
        P[:, :] = 0.0
    else:
        for j in range(q):
            for m in range(q):
                Nm[j, m] = acc[21 + 6 * q + q * j + m] + Rq[j, m]
        if q == 1:  # the common hand of one joint: no elimination
            if not Nm[0, 0] > 0.0:
                return False
            Ninv[0, 0] = 1.0 / Nm[0, 0]
        elif not inverse(Nm, q, Ninv, Wsm):  # N is symmetric positive definite
            return False
        for r in range(6):
            for j in range(q):
                s = 0.0
                for m in range(q):
                    s += GKJ[m, r] * Ninv[m, j]
                P[r, j] = s
        for r in range(6):
            for s in range(r, 6):
                v = 0.0
                for j in range(q):
                    v += P[r, j] * GKJ[j, s]
                M[r, s] -= v
    for r in range(6):
        for s in range(r):
            M[r, s] = M[s, r]
    if not cholesky(M, L):
        return False
    prestrained = g.e0.shape[0] > 0
    if prestrained:  # x1 = M^-1 (w + G K e0), with v = N^-1 J^T K_s e0 in f.row
        _prestrain_wrench(g, f)
        cho_solve(L, x1, x1)  # in place: each pass reads an entry before it writes it
    else:
        cho_solve(L, w, x1)
    for j in range(q):
        cho_solve(L, GKJ[j], X[j])
    for m in range(q):
        px1[m] = _ptx(P, m, x1)
        if prestrained:
            px1[m] -= f.row[m]
        for j in range(q):
            PX[m, j] = _ptx(P, m, X[j])
    return True


@inline
def _prestrain_wrench(g, f):
    """``f.x1 = w + G K e0`` and ``f.row = v = N^-1 J^T K_s e0`` (zero with rigid joints), for
    :func:`factor` of a grasp with a pre-strain ``e0``: ``K e0 = K_s (e0 - J v)`` (eq. 5), so
    ``G K e0 = G K_s e0 - (G K_s J) v``."""
    Gt, J, wts, e0, v, we = g.Gt, g.J, f.wts, g.e0, f.row, f.x1
    q = J.shape[1]
    v[:] = 0.0
    if not g.rigid:
        for j in range(q):  # u = J^T K_s e0 into the first row of W (the scratch of inverse, free now)
            s = 0.0
            for a in range(Gt.shape[0]):
                s += J[a, j] * wts[a] * e0[a]
            f.W[0, j] = s
        for j in range(q):
            s = 0.0
            for k in range(q):
                s += f.Ninv[j, k] * f.W[0, k]
            v[j] = s
    for r in range(6):
        s = g.w[r]
        for a in range(Gt.shape[0]):
            s += Gt[a, r] * wts[a] * e0[a]
        for j in range(q):
            s -= f.GKJ[j, r] * v[j]
        we[r] = s


@inline
def _ptx(P, m, x):
    """Component m of ``P^T x`` (P (6, q), x (6,))."""
    s = 0.0
    for r in range(6):
        s += P[r, m] * x[r]
    return s


@inline
def generators(code, d, t0, F, normals):
    """After :func:`factor`: ``t0`` (3n,) and the generators F (3n, q) at least of ``F_a`` (zero
    beyond q, and for detached contacts), from the state's :class:`Directions` d: for direction a of
    stiffness ``w_a`` (``g_a`` the column of G, a row of ``Gt``; ``J_a`` the row of J)
    ``t0[a] = -w_a (g_a . x1 - J_a . P^T x1)`` and ``F[a, j] = w_a (J_aj - g_a . X_j + J_a . (P^T X)_j)``.
    ``normals``: only the normal directions (3i + 2), which the certificates read."""
    q = d.J.shape[1]
    for a in range(2 if normals else 0, 3 * code.shape[0], 3 if normals else 1):
        if normals and code[a // 3] == 2:
            continue  # a detached contact's normal: no certificate row reads it
        t0[a] = t0_at(d, a)
        for j in range(q):  # columns q.. stay zero (scratch zeroed when made, never written)
            F[a, j] = generator_at(d, a, j)
    if d.e0.shape[0] > 0:  # the pre-strain's own forces K_s e0, outside the loop above (its hot path)
        for a in range(2 if normals else 0, 3 * code.shape[0], 3 if normals else 1):
            if not (normals and code[a // 3] == 2):
                t0[a] += d.wts[a] * d.e0[a]


@inline
def _kgt_at(Gt, J, wts, x, px, a):
    """Direction ``a`` of ``K G^T x = W (G^T x - J P^T x)`` (``px = P^T x``; see :func:`generators`)."""
    gx = 0.0
    for r in range(6):
        gx += Gt[a, r] * x[r]
    jp = 0.0
    for m in range(J.shape[1]):
        jp += J[a, m] * px[m]
    return wts[a] * (gx - jp)


@inline
def t0_at(d, a):
    """Direction ``a`` of ``t0 = -K G^T x1`` (``d`` the state's Directions). With a pre-strain
    ``e0``, ``t0 = -G_K^R (w + G K e0) + K e0`` (:func:`factor`: ``K e0 = K_s e0 - K_s J v``, whose
    second part ``px1`` holds): this is all of it but ``K_s e0``, which :func:`generators` adds."""
    return -_kgt_at(d.Gt, d.J, d.wts, d.x1, d.px1, a)


@inline
def generator_at(d, a, j):
    """Direction ``a`` of column ``j`` of the generators of ``F_a`` (see :func:`generators`)."""
    Gt, J, wts, _, X, PX, _, _ = d
    v = J[a, j]
    for r in range(6):
        v -= Gt[a, r] * X[j, r]
    for m in range(J.shape[1]):
        v += J[a, m] * PX[m, j]
    return wts[a] * v


@inline
def _unit_column(F, E, wts, J, c):
    """:func:`basis` of one joint: ``E[:, 0] = F[:, 0] / ||F[:, 0]||`` if ``||c F|| >`` :data:`RANK_RTOL`
    ``||c K_s J||`` (``c >= 0``, the scale of eq. 8's column), else zero; returns ``dim F_a``."""
    n3 = E.shape[0]
    nb = 0.0
    ref = 0.0
    for a in range(n3):
        nb += F[a, 0] * F[a, 0]
        ref += (wts[a] * J[a, 0]) ** 2
    nb = math.sqrt(nb)
    if not c * nb > RANK_RTOL * c * math.sqrt(ref):
        for a in range(n3):
            E[a, 0] = 0.0
        return 0
    inv = 1.0 / nb
    for a in range(n3):
        E[a, 0] = F[a, 0] * inv
    return 1


@inline
def line_basis(g, f, E, F):
    """:func:`basis` of a hand of at most one joint, without the code of the general case: the
    same values (with no joint, ``F_a = {0}`` and nothing is written)."""
    if g.J.shape[1] == 1:
        return _unit_column(F, E, f.wts, g.J, 1.0 if g.rigid else abs(f.Ninv[0, 0] * g.Rq[0, 0]))
    return 0


@inline
def basis(g, f, E, F):
    """An orthonormal basis E (3n, q) at least of ``F_a`` from the generators F of :func:`generators`
    (overwritten); returns ``m = dim F_a``.

    The generators are ``(I - G_K^R G) K_s J``, whose image is that of eq. 8's ``(I - G_K^R G) K J``
    (``K J = K_s J N^-1 R_q``). Columns are taken greedily by largest remaining norm (Gram-Schmidt
    with column pivoting, orthogonalised twice) while that norm exceeds :data:`RANK_RTOL` times the
    Frobenius norm of ``K J``, scaled back to ``K J``'s columns.
    """
    J, Rq, rigid = g.J, g.Rq, g.rigid
    wts, Ninv, tmp = f.wts, f.Ninv, f.row
    n3 = E.shape[0]
    q = g.J.shape[1]
    if q == 1:  # one column, scaled by C = R_q / N (1 with rigid joints): the same test, unit norm
        return _unit_column(F, E, wts, J, 1.0 if rigid else abs(Ninv[0, 0] * Rq[0, 0]))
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
        orthonormalise(E.T, m)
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


@inline
def sigma(g, f):
    """Eq. 12 and ``sigma_max(G_K^R S)`` (``S = diag(scale)``) after :func:`factor`, NaN where
    eq. 12 fails (:func:`immobilising`): the largest eigenvalue of ``H H^T`` for the columns
    ``H = K G^T M^-1 S``, or with ``uniform_k = k > 0`` (rigid joints, one stiffness for every
    direction, ``M = k G G^T``) ``sigma^2 = k lambda_max(S M^-1 S)``. Only largest eigenvalues,
    which are accurate relative to themselves however graded ``S`` is (a far reference point)."""
    Gt, J, scale = g.Gt, g.J, g.scale
    q = g.J.shape[1]
    a6 = np.empty((6, 6))
    if not immobilising(f.M, a6):
        return np.nan
    n3 = Gt.shape[0]
    uniform = g.uniform_k > 0.0
    cols = np.empty((6, 6 if uniform else n3))
    e = np.zeros(6)
    x = np.empty(6)
    px = np.empty(q)
    for j in range(6):
        e[:] = 0.0
        e[j] = scale[j]
        cho_solve(f.L, e, x)
        if uniform:  # column j of S M^-1 S
            for i in range(6):
                cols[j, i] = scale[i] * x[i]
            continue
        for m in range(q):
            px[m] = _ptx(f.P, m, x)
        for i in range(n3):
            cols[j, i] = _kgt_at(Gt, J, f.wts, x, px, i)
    if uniform:
        return math.sqrt(g.uniform_k * eigvalsh6(cols, a6)[5])
    for i in range(6):  # H H^T
        for j in range(i, 6):
            v = 0.0
            for c in range(n3):
                v += cols[i, c] * cols[j, c]
            a6[i, j] = a6[j, i] = v
    return math.sqrt(eigvalsh6(a6, a6)[5])
