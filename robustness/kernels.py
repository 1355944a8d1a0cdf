"""Compiled per-state kernels for grasps with at most one controllable joint (numba).

The reference maps (:mod:`robustness.maps`) pay numpy's per-call cost (about a microsecond) on
arrays of a few dozen numbers, and a talon grasp is made of arrays of a few dozen numbers. These
kernels do the same algebra one state at a time in compiled loops, on one named structure per
grasp (:class:`Grasp`, its constraint rows a :class:`Rows`):

* :func:`prepare`: contact frames, ``G``, the contact-frame Jacobian and forces of a snapshot;
* :func:`state_line`: eq. 5 and 8 for one state (``G K G^T`` with the compliant joint, its
  Cholesky factor, ``t0 = -G_K^R w`` and the unit direction of ``F_a``);
* :func:`state_sigma`: eq. 12 and ``sigma_max(G_K^R diag(s))`` from the eigenvalues;
* :func:`line_max`: the exact one-dimensional inner problem (bracket, pair Newton, row peaks,
  cutting planes, with a certified gap);
* :func:`pcr_state` and :func:`pgr_chunk`: PCR, and a chunk of the PGR branch-and-bound.

With ``q <= 1`` every contact state's inner problem is one-dimensional, so PCR and PGR never
leave compiled code; grasps of two or three joints use :mod:`robustness.kernels_nd`, and of more
the reference maps and Clarabel. All paths compute the same quantities with the same tolerances;
the tests check that they agree.

Kernels are compiled on first use and cached on disk (:mod:`robustness.jit`), so
only the first run after installation pays the compilation (about 25 s for this module).
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from .jit import inline as _inline
from .jit import jit as _jit
from .tolerances import (
    BUCKETS,
    GRAM_SHIFT,
    GRAM_SHIFT_FLOOR,
    INVERSE_ITERATIONS,
    JACOBI_SWEEPS,
    LINE_BOUND_POINTS,
    LINE_ZOOM_POINTS,
    MAX_BRACKET_ITERATIONS,
    PAIR_NEWTON_STEPS,
    PAIR_NEWTON_YTOL,
    PROBE_BLOCK,
    RANK_RTOL,
    SHRINK_FOR_CUT,
)

__all__ = ["Status", "Rows", "Grasp", "prepare", "state_line", "state_sigma", "line_max", "pcr_state", "pgr_search"]


PACKED = 28
"""Entries of a packed contact table: the upper triangle of ``G K_s G^T`` (21, row by row),
``G K_s J`` (6) and ``J^T K_s J`` (1)."""


class Status(IntEnum):
    """What a kernel says of a state or of a search (the kernels return the plain ints)."""

    OK = 0
    SINGULAR = 1
    UNBOUNDED = 2
    PRUNED = 3
    UNSETTLED = 4

    @property
    def message(self) -> str:
        return _STATUS_MESSAGES[self]


_STATUS_MESSAGES = {
    Status.OK: "solved",
    Status.SINGULAR: "not immobilised: G K G^T is singular (eq. 12 fails)",
    Status.UNBOUNDED: "inner problem unbounded: no force limit bounds the internal force",
    Status.PRUNED: "cannot beat the incumbent of the search",
    Status.UNSETTLED: "the cutting planes did not settle the inner problem (only a lower bound is known)",
}

OK, SINGULAR, UNBOUNDED, PRUNED, UNSETTLED = (int(s) for s in Status)


class Rows(NamedTuple):
    """The constraint rows of :class:`robustness.distances.ConstraintRows` as the kernels take
    them: row r is ``a[r]·p + b[r] - c[r] |P p|`` on contact ``contact[r]``, of ``kind`` 0
    unilateral, 1 friction, 2 force limit, ``norm`` 0 none, 1 tangent, 2 full."""

    contact: np.ndarray  # (r,) int
    kind: np.ndarray  # (r,) int8
    a: np.ndarray  # (r, 3)
    b: np.ndarray  # (r,) [N]
    c: np.ndarray  # (r,)
    norm: np.ndarray  # (r,) int8


class Grasp(NamedTuple):
    """One grasp as every kernel takes it.

    From Python it is passed as :func:`packed` (a plain tuple): numba types a named tuple of
    arrays through a slow path (about 20 us a call on the talon, against 7 us for a plain
    tuple), and building the named tuples costs as much again; the kernel names it again with
    :func:`unpacked`, at no cost.
    """

    T: np.ndarray  # (n, 3, PACKED): per contact and state, its share of G K_s G^T, G K_s J, J^T K_s J
    TQ: np.ndarray  # (n, 3, 6q + q^2): the joints' tables of robustness.kernels_nd (q >= 2; else empty)
    G: np.ndarray  # (6, 3n)
    ks: np.ndarray  # (3n,) stick stiffness per direction [N/m]
    J: np.ndarray  # (3n, q) contact-frame hand Jacobian [m/rad]
    Rq: np.ndarray  # (q, q) joint stiffness [N m/rad] (zeros when rigid)
    rigid: bool  # rigid joints (K = K_s)
    rq: float  # the one joint's stiffness (q = 1, finite), else 0 [N m/rad]
    w: np.ndarray  # (6,) external wrench [N, N m]
    scale: np.ndarray  # (6,) wrench scale
    uniform_k: float  # the common stiffness of every direction with rigid joints, else 0 [N/m]
    rows: Rows


def packed(*, T, TQ, G, ks, J, Rq, rigid, rq, w, scale, uniform_k, rows) -> tuple:
    """A :class:`Grasp` given by its fields (``rows`` a plain tuple in the order of :class:`Rows`)
    as the kernels are called with it: a plain tuple in the order of Grasp's fields."""
    return (T, TQ, G, ks, J, Rq, rigid, rq, w, scale, uniform_k, rows)


def named(data: tuple) -> Grasp:
    """:func:`packed` named again, in Python (for readers and tests)."""
    return Grasp(*data[:-1], Rows(*data[-1]))


@_jit
def unpacked(flat):
    """:func:`packed` named again, inside compiled code."""
    return Grasp(*flat[:11], Rows(*flat[11]))


class NormalCert(NamedTuple):
    """The rows of the normal-force certificate (:func:`normal_rows`, :func:`contact_rows`)."""

    crow: np.ndarray  # (n, 2, r) rows of each contact in stick and slip
    ccount: np.ndarray  # (n, 2)
    slope: np.ndarray  # (r,)
    off: np.ndarray  # (r,) [N]


class LineScratch(NamedTuple):
    """Scratch of one state's maps and 1-D inner problem."""

    M: np.ndarray  # (6, 6) G K G^T
    L: np.ndarray  # (6, 6) its Cholesky factor
    t0: np.ndarray  # (3n,)
    e: np.ndarray  # (3n,)
    work: np.ndarray  # (4, max(3n, PACKED)), see _factor
    coef: np.ndarray  # (r, 6), see line_rows


@_jit
def line_scratch(n3, r):
    """A :class:`LineScratch` for a grasp of ``n3 = 3n`` directions and ``r`` rows."""
    return LineScratch(
        np.empty((6, 6)), np.empty((6, 6)), np.empty(n3), np.empty(n3), np.empty((4, max(n3, PACKED))), np.empty((r, 6))
    )


# The search state of the 1-D solver, an array of 11 floats (see _grid): the bracket [LO, HI],
# the values and slopes at its ends, the rows active there, the bounds LB <= max <= UB, and Y,
# where LB is attained.
LO, HI, FLO, GLO, FHI, GHI, KLO, KHI, LB, Y, UB = range(11)


# ----------------------------------------------------------------------------- preparation
@_jit
def prepare(normals, positions, reference_point, hand_jacobian, forces, stiffness, wrench):
    """The arrays of a snapshot that every measure shares.

    The same functions of the snapshot as :func:`robustness.maps.contact_frames`,
    :func:`~robustness.maps.grasp_matrix`, :func:`~robustness.maps.contact_jacobian` and
    :func:`~robustness.maps.to_contact_frame`. ``wrench`` of shape (0,) means ``w = -G t``.

    Returns:
        Frames (n, 3, 3), ``G`` (6, 3n), contact-frame ``J`` (3n, q), forces ``t`` (3n,), the stick
        stiffness per direction ``(k_t, k_t, k_n)`` of each contact (3n,), ``w`` (6,), and the
        common stiffness of every direction if there is one (else 0).
    """
    n = normals.shape[0]
    q = hand_jacobian.shape[1]
    R = np.empty((n, 3, 3))
    G = np.empty((6, 3 * n))
    J = np.empty((3 * n, q))
    t = np.empty(3 * n)
    ks = np.empty(3 * n)
    for i in range(n):
        nz = normals[i]
        hx, hy = (1.0, 0.0) if abs(nz[0]) < 0.9 else (0.0, 1.0)
        dot = hx * nz[0] + hy * nz[1]
        x0, x1, x2 = hx - dot * nz[0], hy - dot * nz[1], -dot * nz[2]
        nrm = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        x0, x1, x2 = x0 / nrm, x1 / nrm, x2 / nrm
        y0 = nz[1] * x2 - nz[2] * x1
        y1 = nz[2] * x0 - nz[0] * x2
        y2 = nz[0] * x1 - nz[1] * x0
        R[i, 0, 0], R[i, 1, 0], R[i, 2, 0] = x0, x1, x2
        R[i, 0, 1], R[i, 1, 1], R[i, 2, 1] = y0, y1, y2
        R[i, 0, 2], R[i, 1, 2], R[i, 2, 2] = nz[0], nz[1], nz[2]
        r0 = positions[i, 0] - reference_point[0]
        r1 = positions[i, 1] - reference_point[1]
        r2 = positions[i, 2] - reference_point[2]
        ks[3 * i], ks[3 * i + 1], ks[3 * i + 2] = stiffness[i, 0], stiffness[i, 0], stiffness[i, 1]
        for k in range(3):
            c0, c1, c2 = R[i, 0, k], R[i, 1, k], R[i, 2, k]
            col = 3 * i + k
            G[0, col], G[1, col], G[2, col] = c0, c1, c2
            G[3, col] = r1 * c2 - r2 * c1
            G[4, col] = r2 * c0 - r0 * c2
            G[5, col] = r0 * c1 - r1 * c0
            t[col] = c0 * forces[i, 0] + c1 * forces[i, 1] + c2 * forces[i, 2]
            for j in range(q):
                J[col, j] = (
                    c0 * hand_jacobian[3 * i, j] + c1 * hand_jacobian[3 * i + 1, j] + c2 * hand_jacobian[3 * i + 2, j]
                )
    w = np.empty(6)
    if wrench.shape[0] == 6:
        w[:] = wrench
    else:
        for r in range(6):
            s = 0.0
            for a in range(3 * n):
                s += G[r, a] * t[a]
            w[r] = -s
    uniform = ks[0] if n > 0 else 0.0
    for a in range(3 * n):
        if ks[a] != uniform:
            uniform = 0.0
    return R, G, J, t, ks, w, uniform


# ---------------------------------------------------------------------------- state maps


@_jit
def contact_tables(G, ks, J):
    """Per contact i and state c, its share of ``G K_s G^T``, ``G K_s J`` and ``J^T K_s J``,
    packed (n, 3, :data:`PACKED`). A state's sum over its contacts gives eq. 5."""
    n = G.shape[1] // 3
    q = J.shape[1]
    T = np.zeros((n, 3, PACKED))
    for i in range(n):
        for c in range(2):  # stick: all three directions; slip: the normal only; detach: nothing
            for k in range(0 if c == 0 else 2, 3):
                a = 3 * i + k
                wa = ks[a]
                p = 0
                for r in range(6):
                    for s in range(r, 6):
                        T[i, c, p] += wa * G[r, a] * G[s, a]
                        p += 1
                if q == 1:
                    for r in range(6):
                        T[i, c, 21 + r] += wa * G[r, a] * J[a, 0]
                    T[i, c, 27] += wa * J[a, 0] * J[a, 0]
    return T


@_jit
def _weights(code, ks, wts):
    """Diagonal of ``K_s(C)`` into ``wts`` (3n,)."""
    for i in range(code.shape[0]):
        for k in range(3):
            wts[3 * i + k] = ks[3 * i + k]
        if code[i] == 1:
            wts[3 * i] = 0.0
            wts[3 * i + 1] = 0.0
        elif code[i] == 2:
            wts[3 * i] = 0.0
            wts[3 * i + 1] = 0.0
            wts[3 * i + 2] = 0.0


@_jit
def _cholesky(M, L):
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


@_jit
def _cho_solve(L, b, x):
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


@_jit
def _cho_solve2(L, b1, b2, x1, x2):
    """Solve ``L L^T x = b`` for two right-hand sides at once (6,): two independent chains of
    substitutions interleave, which halves their latency."""
    for i in range(6):
        s1 = b1[i]
        s2 = b2[i]
        for k in range(i):
            s1 -= L[i, k] * x1[k]
            s2 -= L[i, k] * x2[k]
        d = 1.0 / L[i, i]
        x1[i] = s1 * d
        x2[i] = s2 * d
    for i in range(5, -1, -1):
        s1 = x1[i]
        s2 = x2[i]
        for k in range(i + 1, 6):
            s1 -= L[k, i] * x1[k]
            s2 -= L[k, i] * x2[k]
        d = 1.0 / L[i, i]
        x1[i] = s1 * d
        x2[i] = s2 * d


@_jit
def _kgt_times(G, wts, kj0, gkj, inv_n, v, out):
    """``out = K G^T v`` (3n,) with ``K G^T = W G^T - kj0 (G kj0)^T / N`` kept factored."""
    n3 = G.shape[1]
    gv = 0.0
    for i in range(6):
        gv += gkj[i] * v[i]
    gv *= inv_n
    for a in range(n3):
        s = 0.0
        for i in range(6):
            s += G[i, a] * v[i]
        out[a] = wts[a] * s - kj0[a] * gv


@_inline
def _factor(code, g, M, L, work):
    """Eq. 5 of one state, up to the solves: ``G K G^T`` into M (6, 6), its Cholesky factor
    into L, and into ``work`` (4, max(3n, PACKED)): the stiffness diagonal, ``K_s J``, ``G K_s J``,
    ``x1 = M^-1 w``, ``x2 = M^-1 G K_s J`` and ``(1/N, (G K_s J)·x1 / N, (G K_s J)·x2 / N)``.

    ``rq <= 0`` means rigid joints (``K = K_s``); otherwise one joint of stiffness ``rq``:
    ``K = K_s - K_s J N^-1 J^T K_s`` with ``N = J^T K_s J + rq``. ``J`` has 0 or 1 column.
    Returns False when ``G K G^T`` has no Cholesky factor (eq. 12 then surely fails).
    """
    T, J, rq, ks, w = g.T, g.J, g.rq, g.ks, g.w
    n = code.shape[0]
    n3 = 3 * n
    q = J.shape[1]
    wts = work[0, :n3]
    kj0 = work[1, :n3]
    gkj = work[2, :6]
    x1 = work[2, 6:12]
    x2 = work[2, 12:18]
    _weights(code, ks, wts)
    acc = work[3, :PACKED]
    acc[:] = 0.0
    for i in range(n):
        c = code[i]
        if c == 2:
            continue
        for p in range(PACKED):  # contiguous: vectorised
            acc[p] += T[i, c, p]
    p = 0
    for r in range(6):
        for s in range(r, 6):
            M[r, s] = acc[p]
            p += 1
        gkj[r] = acc[21 + r]
    jkj = acc[27]
    for a in range(n3):
        kj0[a] = wts[a] * J[a, 0] if q == 1 else 0.0
    inv_n = 0.0
    if q == 1 and rq > 0.0:
        inv_n = 1.0 / (jkj + rq)
        for r in range(6):
            for s in range(r, 6):
                M[r, s] -= gkj[r] * gkj[s] * inv_n
    for r in range(6):
        for s in range(r):
            M[r, s] = M[s, r]
    if not _cholesky(M, L):
        return False
    _cho_solve2(L, w, gkj, x1, x2)
    gx1 = gx2 = 0.0
    for i in range(6):
        gx1 += gkj[i] * x1[i]
        gx2 += gkj[i] * x2[i]
    work[2, 18] = inv_n
    work[2, 19] = gx1 * inv_n
    work[2, 20] = gx2 * inv_n
    return True


@_jit
def _component(a, G, work):
    """Component ``a`` of ``t0 = -K G^T x1`` and of ``K J - K G^T x2`` (``F_a`` before its
    normalisation) after :func:`_factor`. With the compliant joint both terms of the latter carry
    the same factor ``1 - J^T K_s J / N > 0``, which the normalisation removes."""
    s1 = 0.0
    s2 = 0.0
    for i in range(6):
        s1 += G[i, a] * work[2, 6 + i]
        s2 += G[i, a] * work[2, 12 + i]
    wa, ka = work[0, a], work[1, a]
    return ka * work[2, 19] - wa * s1, ka - (wa * s2 - ka * work[2, 20])


@_inline
def state_line(code, g, M, L, t0, e, work):
    """Eq. 5 and 8 of one state (see :func:`_factor`): ``t0 = -G_K^R w`` into t0 (3n,) and the
    unit direction of ``F_a`` into e (3n,); ``work`` is scratch of shape (4, max(3n, PACKED)).

    Returns ``(status, m)``: ``SINGULAR`` when ``G K G^T`` has no Cholesky factor (eq. 12 then
    surely fails), and ``m = dim F_a`` (0 or 1).
    """
    G = g.G
    n3 = G.shape[1]
    if not _factor(code, g, M, L, work):
        return SINGULAR, 0
    nrm = 0.0
    ref = 0.0
    for a in range(n3):
        t0[a], e[a] = _component(a, G, work)
        nrm += e[a] * e[a]
        ref += work[1, a] * work[1, a]
    nrm = math.sqrt(nrm)
    if not nrm > RANK_RTOL * math.sqrt(ref):
        for a in range(n3):
            e[a] = 0.0
        return OK, 0
    inv = 1.0 / nrm
    for a in range(n3):
        e[a] *= inv
    return OK, 1


@_jit
def normal_rows(rows):
    """Per constraint row, an upper bound of its distance by the normal component alone:
    ``d <= slope p_z + off`` (``||p|| >= p_z``, ``||p_t|| >= 0``). Rows whose linear part has
    tangential components get no bound (``usable`` False)."""
    _, kind, ra, rb, rc, rnorm = rows
    R = kind.shape[0]
    slope = np.zeros(R)
    off = np.zeros(R)
    usable = np.zeros(R, dtype=np.bool_)
    for r in range(R):
        if ra[r, 0] != 0.0 or ra[r, 1] != 0.0:
            continue
        usable[r] = True
        slope[r] = ra[r, 2] - (rc[r] if rnorm[r] == 2 else 0.0)
        off[r] = rb[r]
    return slope, off, usable


@_jit
def contact_rows(contact, kind, usable, n):
    """Per contact and state (stick, slip), the constraint rows that :func:`normal_rows` bounds
    and that apply: indices (n, 2, r) and counts (n, 2)."""
    R = contact.shape[0]
    crow = np.zeros((n, 2, R), dtype=np.int64)
    ccount = np.zeros((n, 2), dtype=np.int64)
    for r in range(R):
        if not usable[r]:
            continue
        i = contact[r]
        for c in range(2):
            if c == 0 or kind[r] != 1:
                crow[i, c, ccount[i, c]] = r
                ccount[i, c] += 1
    return crow, ccount


@_jit
def normals_below(code, G, work, tau, cert):
    """After :func:`_factor`: True if no point of the state's line has every distance of its
    touching contacts above ``tau`` [N], judged on the normal components alone through
    :func:`normal_rows` (``d_c = p_z``, ``d_f <= mu' p_z``, ``d_max <= f - p_z``; rows of
    :func:`contact_rows`): each row keeps ``y`` on one side of a point, and the sides must meet.

    Then ``max_y d_min <= tau``: a certificate, without square roots and from the normal
    components alone, that the state cannot beat an incumbent of ``tau / sigma_lb``. The
    direction need not be normalised, nor be judged of rank 1: a line through ``t0`` contains
    the point ``t0`` of a state with ``dim F_a = 0``.
    """
    crow, ccount, slope, off = cert
    lo, hi = -np.inf, np.inf
    for i in range(code.shape[0]):
        c = code[i]
        if c == 2:
            continue
        t, v = _component(3 * i + 2, G, work)
        for h in range(ccount[i, c]):
            r = crow[i, c, h]
            a = slope[r] * v  # the row needs a y > b
            b = tau - off[r] - slope[r] * t
            if a > 0.0:
                lo = max(lo, b / a)
            elif a < 0.0:
                hi = min(hi, b / a)
            elif not b < 0.0:
                return True
    return not lo < hi


@_jit
def _eigvalsh6(A, a):
    """Eigenvalues of the symmetric 6x6 A, ascending (cyclic Jacobi; ``a`` is 6x6 scratch)."""
    for i in range(6):
        for j in range(6):
            a[i, j] = A[i, j]
    for sweep in range(JACOBI_SWEEPS):
        off = 0.0
        for p in range(5):
            for q in range(p + 1, 6):
                off += abs(a[p, q])
        if off == 0.0:
            break
        for p in range(5):
            for q in range(p + 1, 6):
                apq = a[p, q]
                g = 100.0 * abs(apq)
                if sweep > 3 and abs(a[p, p]) + g == abs(a[p, p]) and abs(a[q, q]) + g == abs(a[q, q]):
                    a[p, q] = 0.0
                    a[q, p] = 0.0
                    continue
                if apq == 0.0:
                    continue
                h = a[q, q] - a[p, p]
                if abs(h) + g == abs(h):
                    t = apq / h
                else:
                    theta = 0.5 * h / apq
                    t = 1.0 / (abs(theta) + math.sqrt(1.0 + theta * theta))
                    if theta < 0.0:
                        t = -t
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = t * c
                tau = s / (1.0 + c)
                a[p, p] -= t * apq
                a[q, q] += t * apq
                a[p, q] = 0.0
                a[q, p] = 0.0
                for r in range(6):
                    if r == p or r == q:
                        continue
                    arp, arq = a[r, p], a[r, q]
                    a[r, p] = arp - s * (arq + tau * arp)
                    a[r, q] = arq + s * (arp - tau * arq)
                    a[p, r] = a[r, p]
                    a[q, r] = a[r, q]
    lam = np.empty(6)
    for i in range(6):
        lam[i] = a[i, i]
    lam.sort()
    return lam


@_jit
def sigma_shortcut(M, scale, uniform_k, a):
    """The part of ``sigma_max(G_K^R diag(s))`` that needs only ``M = G K G^T``: eq. 12 (NaN
    where ``lambda_min <= RANK_RTOL lambda_max``) and, with ``uniform_k > 0`` (rigid joints, one
    stiffness for every direction), ``sigma = sqrt(k / lambda_min(S^-1 M S^-1))``. Returns
    ``(done, sigma)``: ``done`` False when sigma needs ``K G^T`` (``a``: 6x6 scratch)."""
    lam = _eigvalsh6(M, a)
    if not (lam[5] > 0.0 and lam[0] > RANK_RTOL * lam[5]):
        return True, np.nan
    if uniform_k > 0.0:
        unit = True
        for i in range(6):
            if scale[i] != 1.0:
                unit = False
        if unit:
            return True, math.sqrt(uniform_k / lam[0])
        Ms = np.empty((6, 6))
        for i in range(6):
            for j in range(6):
                Ms[i, j] = M[i, j] / (scale[i] * scale[j])
        return True, math.sqrt(uniform_k / _eigvalsh6(Ms, a)[0])
    return False, 0.0


@_jit
def largest_singular(cols, a):
    """The largest singular value of ``cols`` (6, k), ``sqrt(lambda_max(cols cols^T))`` (``a``:
    6x6 scratch): sigma from the columns of ``K G^T M^-1 S``."""
    H = np.empty((6, 6))
    for i in range(6):
        for j in range(i, 6):
            s = 0.0
            for c in range(cols.shape[1]):
                s += cols[i, c] * cols[j, c]
            H[i, j] = s
            H[j, i] = s
    return math.sqrt(_eigvalsh6(H, a)[5])


@_inline
def state_sigma(g, M, L, work):
    """Eq. 12 and ``sigma_max(G_K^R diag(s))`` of a state after :func:`_factor` (which filled
    ``M``, ``L`` and ``work``). ``uniform_k > 0``: rigid joints and one stiffness for every
    direction, so that ``sigma = sqrt(k / lambda_min(S^-1 M S^-1))``. Returns NaN where eq. 12
    fails (``lambda_min <= RANK_RTOL lambda_max``)."""
    G, scale = g.G, g.scale
    a = np.empty((6, 6))
    done, sigma = sigma_shortcut(M, scale, g.uniform_k, a)
    if done:
        return sigma
    # sigma^2 = lambda_max(S M^-1 (K G^T)^T (K G^T) M^-1 S): the columns of K G^T M^-1 S.
    n3 = G.shape[1]
    wts = work[0, :n3]
    kj0 = work[1, :n3]
    gkj = work[2, :6]
    inv_n = work[2, 18]
    cols = np.empty((6, n3))
    unit_v = np.zeros(6)
    x = np.empty(6)
    for j in range(6):
        unit_v[:] = 0.0
        unit_v[j] = scale[j]
        _cho_solve(L, unit_v, x)
        _kgt_times(G, wts, kj0, gkj, inv_n, x, cols[j])
    return largest_singular(cols, a)


# --------------------------------------------------------------------- the 1-D inner problem
@_inline
def applies(code, rows, r):
    """Whether constraint row r applies in state ``code``: every row of a sticking contact, the
    rows but friction of a slipping one, none of a detached one."""
    st = code[rows[0][r]]
    return st == 0 or (st == 1 and rows[1][r] != 1)


@_jit
def line_rows(code, rows, t0, e, coef):
    """The rows that apply in state ``code``, restricted to the line ``t0 + e y``.

    Row k of ``coef`` (r, 6) receives ``(alpha, beta, c, A, B, C)`` with the row's distance
    ``alpha + beta y - c sqrt(A y^2 + 2 B y + C)``. Returns how many rows apply.
    """
    contact, _, ra, rb, rc, rnorm = rows
    nr = 0
    for r in range(contact.shape[0]):
        if not applies(code, rows, r):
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


@_jit
def _row(coef, k, y):
    """Value and slope of row k at y."""
    root = math.sqrt(max((coef[k, 3] * y + 2.0 * coef[k, 4]) * y + coef[k, 5], 0.0))
    v = coef[k, 0] + coef[k, 1] * y - coef[k, 2] * root
    g = coef[k, 1] - (coef[k, 2] * (coef[k, 3] * y + coef[k, 4]) / root if root > 0.0 else 0.0)
    return v, g


@_jit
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


@_jit
def _limits(coef, nr):
    """A bracket [lo, hi] containing every maximiser (see :func:`robustness.inner._limits`);
    ``ok`` is False when no row bounds ``|y|``."""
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


@_jit
def _grid(coef, nr, lo, hi, points, st):
    """Evaluate f on ``points`` points of [lo, hi]; the bracket of the maximiser and bounds.

    ``st`` (11,) receives the search state (indices :data:`LO` ... :data:`UB`).
    """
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


@_jit
def _pair_newton(coef, nr, st):
    """Newton on the crossing of the rows active at both ends of the bracket (see
    :func:`robustness.inner._pair_newton`); updates the bounds in ``st``."""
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


@_jit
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


@_jit
def _refine(coef, nr, st, atol):
    """Shrink the bracket until ``ub - lb <= atol`` (see :func:`robustness.inner.refine`)."""
    if st[UB] - st[LB] <= atol:
        return
    if st[HI] > st[LO]:
        lb, yb, ub = st[LB], st[Y], st[UB]
        _grid(coef, nr, st[LO], st[HI], LINE_ZOOM_POINTS, st)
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


@_jit
def line_max(coef, nr, atol):
    """Exact ``max_y min_k d_k(y)`` of the ``nr`` rows of ``coef`` (see :func:`line_rows`).

    Returns ``(status, value, y, gap)``: ``UNBOUNDED`` if no row bounds ``|y|``; else the best
    value [N], its maximiser, and the certified gap to the true maximum (<= ``atol``).
    """
    lo, hi, ok = _limits(coef, nr)
    if not ok:
        return UNBOUNDED, np.nan, 0.0, np.inf
    st = np.empty(11)
    _grid(coef, nr, lo, hi, LINE_BOUND_POINTS, st)
    _refine(coef, nr, st, atol)
    return OK, st[LB], st[Y], max(st[UB] - st[LB], 0.0)


# --------------------------------------------------------------------------- PCR and PGR
@_jit
def pcr_state(code, grasp, atol):
    """One state's maps and inner problem: ``(status, sigma, m, value, y, t0, e)``.

    ``grasp`` is :func:`packed`; ``status`` is ``SINGULAR`` when eq. 12 fails (then sigma is
    NaN), ``UNBOUNDED`` when no constraint bounds the internal force.
    """
    g = unpacked(grasp)
    sc = line_scratch(g.G.shape[1], g.rows.contact.shape[0])
    status, m = state_line(code, g, sc.M, sc.L, sc.t0, sc.e, sc.work)
    if status != OK:
        return SINGULAR, np.nan, 0, np.nan, 0.0, sc.t0, sc.e
    sigma = state_sigma(g, sc.M, sc.L, sc.work)
    if not math.isfinite(sigma):
        return SINGULAR, sigma, m, np.nan, 0.0, sc.t0, sc.e
    nr = line_rows(code, g.rows, sc.t0, sc.e, sc.coef)
    status, value, y, _ = line_max(sc.coef, nr, atol)
    return status, sigma, m, value, y, sc.t0, sc.e


@_inline
def _exact(code, g, atol, ub, best, sc, counts):
    """Eq. 12, sigma and (if the bound ``ub / sigma`` can beat ``best``) the inner problem of
    one state (``sc`` a :class:`LineScratch`): its value ``d / sigma`` (``-inf`` if infeasible
    or pruned). Adds 1 to ``counts[0]`` (eq. 12 decided), to ``counts[1]`` if it passes eq. 12
    and to ``counts[2]`` if its inner problem is solved."""
    counts[0] += 1
    state_line(code, g, sc.M, sc.L, sc.t0, sc.e, sc.work)
    sigma = state_sigma(g, sc.M, sc.L, sc.work)
    if not math.isfinite(sigma):
        return -np.inf
    counts[1] += 1
    if not ub / sigma > best:
        return -np.inf
    counts[2] += 1
    nr = line_rows(code, g.rows, sc.t0, sc.e, sc.coef)
    _, value, _, _ = line_max(sc.coef, nr, atol)
    return value / sigma


@_jit
def pgr_chunk(codes, ub_state, ub_edge, sig_lb, best_in, g, atol, cert):
    """The PGR branch-and-bound over states (rows of ``codes``) with bounds ``ub_state``, in an
    order in which ``ub_edge >= ub_state`` does not increase (buckets of bounds); ``g`` a
    :class:`Grasp`, ``cert`` its :class:`NormalCert`.

    Bounding stage: while ``ub_edge`` beats the incumbent, every state whose ``ub_state`` does
    is tested by :func:`normals_below`, and if it passes its line is bounded on a grid (with
    ``sigma >= sig_lb``); after every :data:`PROBE_BLOCK` bounded states the most promising one
    is evaluated exactly to raise the incumbent. Exact stage: the bounded states in decreasing
    order of their grid bound, until none can beat the incumbent.

    Returns ``(status, best, index, checked, feasible, solved, factored)``: ``index`` of the best
    state if it beats ``best_in`` (else -1) and its value ``best``; counters of states whose eq. 12
    was decided, that passed it, whose inner problem was solved, and whose ``G K G^T`` was factored.
    """
    S = codes.shape[0]
    sc = line_scratch(g.G.shape[1], g.rows.contact.shape[0])
    st = np.empty(11)
    ratio_lb = np.full(S, -np.inf)
    ratio_ub = np.full(S, -np.inf)
    ubs = np.full(S, -np.inf)
    done = np.zeros(S, dtype=np.bool_)
    best, best_idx = best_in, -1
    counts = np.zeros(3, dtype=np.int64)  # states whose eq. 12 was decided, that passed it, solved
    factored = 0
    count = graded = 0
    block_best, block_idx = -np.inf, -1
    for s in range(S):
        if not ub_edge[s] > best:
            break
        count = s + 1
        if not ub_state[s] > best:
            continue
        factored += 1
        if not _factor(codes[s], g, sc.M, sc.L, sc.work):
            done[s] = True  # no Cholesky factor: eq. 12 fails
            counts[0] += 1
            continue
        if best >= 0.0 and normals_below(codes[s], g.G, sc.work, best * sig_lb[s], cert):
            done[s] = True  # its value cannot beat the incumbent (d_min <= best sigma_lb)
            continue
        state_line(codes[s], g, sc.M, sc.L, sc.t0, sc.e, sc.work)
        nr = line_rows(codes[s], g.rows, sc.t0, sc.e, sc.coef)
        lo, hi, ok = _limits(sc.coef, nr)
        if not ok:
            return UNBOUNDED, best_in, -1, 0, 0, 0, factored
        _grid(sc.coef, nr, lo, hi, LINE_BOUND_POINTS, st)
        ubs[s] = st[UB]
        ratio_lb[s] = st[LB] / sig_lb[s]
        # sigma >= sig_lb bounds the ratio above only for a non-negative numerator.
        ratio_ub[s] = min(st[UB] / sig_lb[s] if st[UB] >= 0.0 else 0.0, ub_state[s])
        if ratio_lb[s] > block_best:
            block_best, block_idx = ratio_lb[s], s
        graded += 1
        if graded % PROBE_BLOCK == 0 and block_idx >= 0:
            k = block_idx
            block_best, block_idx = -np.inf, -1
            if ratio_ub[k] > best and not done[k]:
                done[k] = True
                value = _exact(codes[k], g, atol, ubs[k], best, sc, counts)
                if value > best:
                    best, best_idx = value, k
    graded_idx = np.flatnonzero(ratio_ub[:count] > best)
    order = graded_idx[np.argsort(-ratio_ub[graded_idx])]
    for k in order:
        if not ratio_ub[k] > best:
            break
        if done[k]:
            continue
        done[k] = True
        value = _exact(codes[k], g, atol, ubs[k], best, sc, counts)
        if value > best:
            best, best_idx = value, k
    return OK, best, best_idx, counts[0], counts[1], counts[2], factored


@_jit
def state_bounds(D, T):
    """Bounds of every state, C order (contact 0 slowest), as :func:`robustness.measures._bounds`.

    Args:
        D: Per contact and state, the cap on its own distances [N]. Shape (n, 3).
        T: Per candidate direction v, contact and state, ``|v^T S^-1 G_i|^2`` of the directions
            the contact resists. Shape (V, n, 3).

    Returns:
        ``(ub, dmin, rmin)``, each of shape (3^n,): ``D(C) sqrt(rmin)`` (``-inf`` where eq. 12
        surely fails), ``D(C)`` and ``min_v`` of the Rayleigh sums. Partial sums over the first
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


@_jit
def distances(p, code, rows, max_kind):
    """Distances of contact-frame forces ``p`` (n, 3) to their constraints, from the rows.

    Entry (i, k) of the result (n, 3) is the smallest row of kind ``k <= max_kind`` of contact
    i that applies in state ``code`` (NaN if none), as
    :func:`robustness.distances.constraint_distances` gives it. Also returns the smallest
    entry and its flat index ``3 i + k`` (the first one on ties; ``(inf, -1)`` if none).
    """
    contact, kind, ra, rb, rc, rnorm = rows
    n = p.shape[0]
    d = np.full((n, 3), np.nan)
    for r in range(contact.shape[0]):
        k = kind[r]
        i = contact[r]
        if k > max_kind or not applies(code, rows, r):
            continue
        p0, p1, p2 = p[i, 0], p[i, 1], p[i, 2]
        if rnorm[r] == 0:
            nrm = 0.0
        elif rnorm[r] == 1:
            nrm = math.sqrt(p0 * p0 + p1 * p1)
        else:
            nrm = math.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
        v = ra[r, 0] * p0 + ra[r, 1] * p1 + ra[r, 2] * p2 + rb[r] - rc[r] * nrm
        if not v >= d[i, k]:  # NaN (first row) or smaller
            d[i, k] = v
    best, flat = np.inf, -1
    for i in range(n):
        for k in range(3):
            if d[i, k] < best:
                best, flat = d[i, k], 3 * i + k
    return d, best, flat


@_jit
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
        for r in range(6):
            for s in range(6):
                gram[r, s] = 0.0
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
            if _cholesky(gram, L):
                ok = True
                break
            shift *= 1e3
        if not ok:
            continue  # leave the zero direction: it bounds nothing (the axes still do)
        for r in range(6):
            v[r] = 1.0 + 0.1 * r  # not orthogonal to any eigenvector in practice
        for _ in range(INVERSE_ITERATIONS):
            _cho_solve(L, v, x)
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


@_jit
def bucket_order(ub, rmin, best_in, tiny, n):
    """The states whose bound ``ub`` beats ``best_in``, by buckets of ``ub`` (best first, index
    order within one): their codes (S, n), bounds, the upper edge of their bucket (which does
    not increase along the order) and ``sigma_lb = 1 / sqrt(max(rmin, tiny))``."""
    cand = np.flatnonzero(ub > best_in)
    S = cand.shape[0]
    codes = np.empty((S, n), dtype=np.int8)
    ubs = np.empty(S)
    edge = np.empty(S)
    sig_lb = np.empty(S)
    if S == 0:
        return codes, ubs, edge, sig_lb
    top = -np.inf
    low = np.inf
    for s in cand:
        top = max(top, ub[s])
        low = min(low, ub[s])
    low = max(low, best_in)
    width = (top - low) / BUCKETS
    bucket = np.zeros(S, dtype=np.int64)
    counts = np.zeros(BUCKETS + 1, dtype=np.int64)
    for j in range(S):
        b = int((top - ub[cand[j]]) / width) if width > 0.0 else 0
        b = min(max(b, 0), BUCKETS - 1)
        bucket[j] = b
        counts[b + 1] += 1
    for b in range(BUCKETS):
        counts[b + 1] += counts[b]
    for j in range(S):
        b = bucket[j]
        k = counts[b]
        counts[b] += 1
        s = cand[j]
        ubs[k] = ub[s]
        edge[k] = top - b * width if b > 0 else top  # the bucket's upper edge
        sig_lb[k] = 1.0 / math.sqrt(max(rmin[s], tiny))
        for i in range(n - 1, -1, -1):
            codes[k, i] = s % 3
            s //= 3
    return codes, ubs, edge, sig_lb


@_jit
def normal_cert(rows, n):
    """The :class:`NormalCert` of a grasp of ``n`` contacts and constraint rows ``rows``."""
    slope, off, usable = normal_rows(rows)
    crow, ccount = contact_rows(rows[0], rows[1], usable, n)
    return NormalCert(crow, ccount, slope, off)


@_jit
def pgr_search(ub, rmin, best_in, tiny, grasp, atol):
    """The whole PGR branch-and-bound of a compiled grasp (``grasp`` is :func:`packed`) after
    :func:`state_bounds`.

    The states whose bound ``ub`` beats ``best_in`` go through :func:`pgr_chunk` by buckets of
    ``ub`` (best first, :func:`bucket_order`), with ``sigma >= 1 / sqrt(max(rmin, tiny))``.

    Returns ``(status, best, code, checked, feasible, solved, factored)``: the best state (n,) if
    one beats ``best_in`` (else an empty array) and its value, and the counters of
    :func:`pgr_chunk`.
    """
    g = unpacked(grasp)
    n = g.G.shape[1] // 3
    codes, ubs, edge, sig_lb = bucket_order(ub, rmin, best_in, tiny, n)
    if codes.shape[0] == 0:
        return OK, best_in, np.empty(0, dtype=np.int8), 0, 0, 0, 0
    cert = normal_cert(g.rows, n)
    status, best, idx, checked, feasible, solved, factored = pgr_chunk(codes, ubs, edge, sig_lb, best_in, g, atol, cert)
    code = codes[idx].copy() if idx >= 0 else np.empty(0, dtype=np.int8)
    return status, best, code, checked, feasible, solved, factored
