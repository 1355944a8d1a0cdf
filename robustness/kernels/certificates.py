"""The search's certificate that a state cannot beat the incumbent, from its normal forces alone.

Every constraint row whose linear part has no tangential component is bounded above by the
normal component of the contact force: ``d_c = p_z``, ``d_f <= mu' p_z`` (``||p_t|| >= 0``),
``d_max <= f - p_z`` (``||p|| >= p_z``) (:func:`normal_cert`). Over the state's affine set
``t0 + span(F_a)`` these bounds are affine in the generators' coordinates, so ``max d_min <= tau``
follows from a linear program without square roots, ``E`` or ``sigma``: an interval test for one
joint (:func:`line_below`), for more a dual simplex warm-started from the last optimal bases,
and the primal simplex where no start applies (:func:`program_below`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..jit import inline, jit
from ..tolerances import COND_MAX, LP_MAX_PIVOTS, LP_TOL
from .factor import inverse, project_out
from .planes import LP_OPT, entering, exchange, lp_max


class NormalCert(NamedTuple):
    """The rows of the normal-force certificate of a grasp (:func:`normal_cert`)."""

    crow: np.ndarray  # (n, 2, r) rows of each contact in stick and slip
    ccount: np.ndarray  # (n, 2)
    slope: np.ndarray  # (r,)
    off: np.ndarray  # (r,) [N]
    contact: np.ndarray  # (r,) the contact of each row


class NormalProgram(NamedTuple):
    """The normal-component program of a state (:func:`normal_program`): rows
    ``s <= An_j . y + bn_j``, the constraint row of each (``rowid``) and the inverse map (``pos``)."""

    An: np.ndarray  # (r, q)
    bn: np.ndarray  # (r,) [N]
    rowid: np.ndarray  # (r,)
    pos: np.ndarray  # (r,), -1 where a constraint row does not apply


@jit
def program_scratch(r, q=3):
    """A :class:`NormalProgram` for a grasp of ``r`` constraint rows and ``q`` joints."""
    return NormalProgram(np.zeros((r, q)), np.zeros(r), np.zeros(r, dtype=np.int64), np.full(r, -1, dtype=np.int64))


@jit
def normal_cert(rows, n):
    """The :class:`NormalCert` of a grasp of ``n`` contacts and constraint rows ``rows``: per row
    the bound ``d <= slope p_z + off`` of the module (none where the row's linear part has
    tangential components), per contact and state (stick, slip) the rows that have one and apply."""
    contact, kind, ra, rb, rc, rnorm = rows
    R = kind.shape[0]
    slope = np.zeros(R)
    off = np.zeros(R)
    crow = np.zeros((n, 2, R), dtype=np.int64)
    ccount = np.zeros((n, 2), dtype=np.int64)
    for r in range(R):
        if ra[r, 0] != 0.0 or ra[r, 1] != 0.0:
            continue
        slope[r] = ra[r, 2] - (rc[r] if rnorm[r] == 2 else 0.0)
        off[r] = rb[r]
        i = contact[r]
        for c in range(2):
            if c == 0 or kind[r] != 1:
                crow[i, c, ccount[i, c]] = r
                ccount[i, c] += 1
    return NormalCert(crow, ccount, slope, off, contact)


@inline
def normal_program(code, t0, F, cert, prog):
    """The rows of the normal-component program into the :class:`NormalProgram` ``prog``, from the
    normal directions of ``t0`` and of the generators F (:func:`robustness.kernels.factor.generators`)
    of every touching contact and the grasp's :class:`NormalCert` ``cert`` (``prog.An`` has at least
    as many columns as F). Returns how many rows."""
    crow, ccount, slope, off, _ = cert
    An, bn, rowid, pos = prog
    pos[:] = -1
    nn = 0
    for i in range(code.shape[0]):
        c = code[i]
        if c == 2:
            continue
        a = 3 * i + 2
        t = t0[a]
        for h in range(ccount[i, c]):
            r = crow[i, c, h]
            k = slope[r]
            bn[nn] = k * t + off[r]
            for j in range(F.shape[1]):
                An[nn, j] = k * F[a, j]
            rowid[nn] = r
            pos[r] = nn
            nn += 1
    return nn


@inline
def _restart(basis, m, pos, act):
    """The program rows of the constraint rows ``basis`` (m + 1) into ``act``; False if one of
    them does not apply in this state."""
    for k in range(m + 1):
        r = basis[k]
        if r < 0 or pos[r] < 0:
            return False
        act[k] = pos[r]
    return True


@jit
def _dual_start(prog, nn, m, cert, act):
    """A dual-feasible basis of the normal-component program without history, into ``act``:
    a contact's ``s <= k z + o`` row (k > 0) with its force-limit row (k < 0, the same normal
    force z, so that the multipliers ``(-k_-, k_+) / (k_+ - k_-)`` cancel the slopes), the pair
    with the lowest vertex value, and one row of each of the next m - 1 other contacts (zero
    multipliers; they only make the basis a vertex). Returns False if none is found."""
    An, bn, rowid = prog.An, prog.bn, prog.rowid
    slope, contact = cert.slope, cert.contact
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
    # slopes taken (Gram-Schmidt in R^m, their orthonormal basis in Q): a well-conditioned vertex
    Q = np.zeros((m + 1, m))
    jb = bp
    for used in range(2, m + 2):
        nq = used - 2  # rows of Q done; row nq is the slope of act[0] (nq = 0) or of jb
        for c in range(m):
            Q[nq, c] = An[jb, c]
        nrm = math.sqrt(project_out(Q, nq, m))
        if not nrm > 0.0:
            return False
        for c in range(m):
            Q[nq, c] /= nrm
        if used > m:
            break
        jb, far = -1, 0.0
        for j in range(nn):
            i = contact[rowid[j]]
            skip = False
            for k in range(used):
                if contact[rowid[act[k]]] == i:
                    skip = True
            if skip:
                continue
            for c in range(m):
                Q[nq + 1, c] = An[j, c]
            v = project_out(Q, nq + 1, m)
            if v > far:
                jb, far = j, v
        if jb < 0:
            return False
        act[used] = jb
    return True


@jit
def _verified(An, bn, m, act, tau, lp):
    """Whether the rows ``act`` (m + 1) of the program certify ``max s <= tau`` [N]: their basis
    is inverted afresh, is well conditioned (:data:`COND_MAX`), has non-negative multipliers
    ``lam = B^-T e_s`` and ``lam . b <= tau`` (weak duality)."""
    Ws, B, Bt = lp.W, lp.B, lp.Bt
    D = m + 1
    for k in range(D):
        for c in range(D):
            B[k, c] = -An[act[k], c] if c < m else 1.0
    if not inverse(B, D, Bt, Ws):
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


@jit
def _dual_run(An, bn, nn, m, tau, x, act, lp):
    """Dual simplex on the program ``max s, s <= An_j . y + bn_j`` from the program rows ``act``
    (m + 1; receives the final basis): +1 if a dual-feasible basis proves ``max s <= tau``, 0 if
    an optimal vertex has ``s > tau``, -1 if the start is not dual feasible (or a cap is hit).
    Every dual-feasible basis bounds the maximum by its vertex's ``s`` (weak duality), and each
    pivot lowers that bound, so it stops as soon as it is below tau."""
    Ws, B, Bt, lam, rhs = lp
    D = m + 1
    for k in range(D):
        for c in range(D):
            B[k, c] = -An[act[k], c] if c < m else 1.0
    if not inverse(B, D, Bt, Ws):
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
        entering(An, jb, m, Bt, rhs, lam)
        leave, ratio = -1, np.inf
        for k in range(D):  # the dual ratio test keeps the multipliers non-negative
            if lam[k] > LP_TOL:
                t = max(Bt[m, k], 0.0) / lam[k]
                if t < ratio:
                    leave, ratio = k, t
        if leave < 0:
            return -1
        exchange(Bt, D, lam, leave)
        act[leave] = jb
    return -1


@jit
def program_below(prog, nn, q, bases, cert, tau, vx, lp):
    """True if no force of the state's affine set ``t0 + span(F_a)`` has every distance of its
    touching contacts above ``tau`` [N], judged on the normal components alone (see the module),
    from the ``nn`` rows of :func:`normal_program`: a linear program in the ``q`` generators
    (which need not be independent).

    The dual simplex starts from the rows ``bases`` (BASES, q + 1 or more) of the last optimal bases, most
    recent first (updated here); where none applies, the primal simplex :func:`.planes.lp_max`
    decides (``vx``, ``lp``: its scratch). With one generator :func:`line_below` is faster.
    """
    An, bn, rowid = prog.An, prog.bn, prog.rowid
    x, act, _ = vx
    nb = bases.shape[0]
    verdict = -1
    h = 0
    while h < nb and verdict < 0:
        if _restart(bases[h], q, prog.pos, act):
            verdict = _dual_run(An, bn, nn, q, tau, x, act, lp)
        h += 1
    if verdict < 0 and _dual_start(prog, nn, q, cert, act):
        verdict = _dual_run(An, bn, nn, q, tau, x, act, lp)
        h = nb
    if verdict < 0:
        x[:] = 0.0
        if lp_max(An, bn, nn, q, vx, tau, lp) != LP_OPT:
            return False
        verdict = 1 if x[q] <= tau and _verified(An, bn, q, act, tau, lp) else 0
        h = nb
    for g in range(h - 1, 0, -1):  # the basis that worked (or the new one) first
        bases[g] = bases[g - 1]
    for k in range(bases.shape[1]):
        bases[0, k] = rowid[act[k]] if k <= q else -1
    return verdict == 1


@inline
def line_below(code, d, cert, tau):
    """:func:`program_below` with at most one joint, straight from the state's Directions ``d``
    (:func:`robustness.kernels.factor.directions`, after ``factor``) without forming the program:
    row j needs ``An_j0 y > tau - bn_j``, so each row keeps ``y`` on one side of a point, and the
    sides must meet."""
    crow, ccount, slope, off, _ = cert
    Gt, J, wts, x1, X, PX, px1, e0 = d
    prestrained = e0.shape[0] > 0
    one = J.shape[1] == 1
    lo, hi = -np.inf, np.inf
    for i in range(code.shape[0]):
        c = code[i]
        if c == 2:
            continue
        a = 3 * i + 2  # t0 and the generator at the normal (factor.t0_at, generator_at), in line
        gx = 0.0
        for r in range(6):
            gx += Gt[a, r] * x1[r]
        t = -wts[a] * gx
        if prestrained:
            t += wts[a] * e0[a]
        v = 0.0
        if one:
            gv = 0.0
            for r in range(6):
                gv += Gt[a, r] * X[0, r]
            t += wts[a] * J[a, 0] * px1[0]
            v = wts[a] * (J[a, 0] - gv + J[a, 0] * PX[0, 0])
        for h in range(ccount[i, c]):
            k = slope[crow[i, c, h]]
            a = k * v
            b = tau - k * t - off[crow[i, c, h]]
            if a > 0.0:
                lo = max(lo, b / a)
            elif a < 0.0:
                hi = min(hi, b / a)
            elif not b < 0.0:
                return True
    return not lo < hi
