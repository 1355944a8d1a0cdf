"""One contact state's evaluation, and the PGR branch-and-bound over states, for any number of joints.

A state goes through the same steps in both: its factorisation (:mod:`.factor`), ``t0`` and the
basis of ``F_a``, ``sigma``, and its inner problem: the exact line of :mod:`.line` for at most
one joint (``dim F_a <= 1``), the cutting planes of :mod:`.planes` for two or more.

The two have kernels of their own (:func:`solve_line_state` and :func:`line_search` for at most
one joint, :func:`solve_plane_state` and :func:`scan` for more), so that numba compiles the
cutting planes only for a hand that uses them: a compiled function holds the code of both sides
of every branch, whatever the shapes it is called with. Every scratch array is sized by the
hand's q at run time, so one compiled kernel serves every number of joints.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..jit import inline, jit
from ..tolerances import BASES, BUCKETS, LEAD_TOUCHING, MAX_CUTS, PROBE_BLOCK, TINY
from .bounds import gram_below, gram_test
from .certificates import line_below, normal_cert, normal_program, program_below, program_scratch
from .factor import Factor, basis, directions, factor, factor_scratch, generators, line_basis, sigma
from .grasp import OK, PRUNED, SINGULAR, UNBOUNDED, UNSETTLED, unpacked
from .line import LB, UB, Y, line_bound, line_refine, line_rows
from .planes import PlaneWork, plane_max, plane_rows, plane_work

__all__ = [
    "solve_state",
    "state_solver",
    "solve_line_state",
    "solve_plane_state",
    "visiting_order",
    "scan",
    "bucket_order",
    "line_search",
]


class StateWork(NamedTuple):
    """Scratch of one state's evaluation."""

    f: Factor
    planes: PlaneWork  # rows and program of the cutting planes (q >= 2)
    coef: np.ndarray  # (r, 6) rows of the line (q <= 1)
    st: np.ndarray  # (11,) state of the line search
    t0: np.ndarray  # (3n,) [N]
    F: np.ndarray  # (3n, max(q, 1)) generators of F_a
    E: np.ndarray  # (3n, max(q, 1)) its orthonormal basis, zero beyond m
    y: np.ndarray  # (max(q, 1),) the maximiser


@inline
def state_work(n, q, r):
    """A :class:`StateWork` for n contacts, q joints and r rows (views of one zeroed buffer; the
    basis has at least one column, which the line of a hand without joints reads as zero)."""
    u = max(q, 1)
    buf = np.zeros(6 * r + 11 + 3 * n * (1 + 2 * u) + u)
    o = 6 * r + 11
    e = o + 3 * n * (1 + u)
    return StateWork(
        factor_scratch(n, q),
        plane_work(r if q >= 2 else 0, MAX_CUTS if q >= 2 else 0, q),  # the 1-D problem of q <= 1 needs none
        buf[: 6 * r].reshape((r, 6)),
        buf[6 * r : o],
        buf[o : o + 3 * n],
        buf[o + 3 * n : e].reshape((3 * n, u)),
        buf[e : e + 3 * n * u].reshape((3 * n, u)),
        buf[e + 3 * n * u : e + 3 * n * u + u],
    )


@inline
def _line_bound_of(code, g, w, floor):
    """A first bound of a line state's inner problem (at most one joint; after :func:`_basis_of`):
    ``(status, nr)``, ``PRUNED`` if its maximum is surely at most ``floor`` [N], ``UNBOUNDED``,
    else ``OK``; the line's ``nr`` rows (in ``w.coef``), bracket and coarse grid, for :func:`_line_solve`."""
    nr = line_rows(code, g.rows, w.t0, w.E[:, 0], w.coef)
    status = line_bound(w.coef, nr, w.st)
    return (status if status != OK or w.st[UB] > floor else PRUNED), nr


@inline
def _line_solve(w, nr, floor, atol):
    """The line's inner problem after :func:`_line_bound_of` (``nr`` its rows), stopped if its
    maximum is at most ``floor``: ``(status, value)``, the maximiser in ``w.y``."""
    st = w.st
    if not st[UB] > floor:
        return PRUNED, st[LB]
    line_refine(w.coef, nr, st, atol)
    w.y[0] = st[Y]
    return OK, st[LB]


@inline
def _plane_bound_of(code, g, w, m, floor, atol):
    """A first bound of the inner problem of a state of two joints or more, as
    :func:`_line_bound_of`: a few rounds of planes (friction rows also along the tangents)."""
    if floor == -np.inf:
        return OK, 0
    nr = plane_rows(code, g.rows, w.t0, w.E, m, w.planes.rows)
    status, _, _ = plane_max(w.planes, nr, m, floor, atol, w.y, True)
    return (PRUNED if status == PRUNED else OK), nr


@inline
def _plane_solve(code, g, w, m, floor, atol):
    """The inner problem of a state of two joints or more, stopped if its maximum is at most
    ``floor``: ``(status, value)``, the maximiser in ``w.y`` (UNSETTLED: a lower bound)."""
    nr = plane_rows(code, g.rows, w.t0, w.E, m, w.planes.rows)
    status, lb, _ = plane_max(w.planes, nr, m, floor, atol, w.y, False)
    return status, lb


@inline
def _basis_of(code, g, w, d):
    """``t0`` and the basis of ``F_a`` of a factored state (``d``: its Directions); ``m = dim F_a``."""
    generators(code, d, w.t0, w.F, False)
    return basis(g, w.f, w.E, w.F)


@inline
def _line_basis_of(code, g, w, d):
    """:func:`_basis_of` of a hand of at most one joint (:func:`robustness.kernels.factor.line_basis`)."""
    generators(code, d, w.t0, w.F, False)
    return line_basis(g, w.f, w.E, w.F)


@inline
def _decode(s, code):
    """``code`` (n,) := the base-3 digits of state ``s`` (last contact least significant); returns
    the first contact whose state changed (n if none did)."""
    n = code.shape[0]
    level = n
    for i in range(n - 1, -1, -1):
        c = s % 3
        if c != code[i]:
            code[i] = c
            level = i
        s //= 3
    return level


def solve_state(code, grasp, atol):
    """One state's maps and inner problem (``grasp``: :func:`robustness.kernels.grasp.packed`):
    ``(status, sigma, m, value, y, t0, E)``, y (max(q, 1),) and E (3n, max(q, 1)) zero beyond
    ``m = dim F_a``.
    ``status``: ``SINGULAR`` (eq. 12 fails; sigma NaN), ``OK``, ``UNBOUNDED`` (no constraint
    bounds the internal force) or ``UNSETTLED`` (value is then only a lower bound).

    The kernel of the grasp's number of joints (:func:`state_solver`), so that a hand of one joint
    never compiles the cutting planes; from compiled code, call that kernel."""
    return (solve_line_state if grasp[3].shape[1] <= 1 else solve_plane_state)(code, grasp, atol)


def state_solver(q):
    """The compiled :func:`solve_state` of a hand of ``q`` joints: :func:`solve_line_state` for
    at most one, else :func:`solve_plane_state`."""
    return solve_line_state if q <= 1 else solve_plane_state


@jit
def _state_maps(code, level, g, w):
    """Eq. 5 of the state ``code`` (factored from contact ``level`` on, :func:`factor`), then ``t0``
    and the basis of ``F_a`` into ``w``: ``(ok, m)``, ``ok`` False when ``G K G^T`` has no
    Cholesky factor (``m = 0`` then).

    Compiled once and called by the kernels that evaluate a few states (:func:`solve_line_state`,
    :func:`solve_plane_state`, :func:`_line_exact`); the searches inline the same helpers in their
    per-state loops, where a call would reference-count the arrays of the grasp and the Factor."""
    if not factor(code, level, g, w.f):
        return False, 0
    return True, _basis_of(code, g, w, directions(g, w.f))


@jit
def _state_sigma(g, f):
    """:func:`robustness.kernels.factor.sigma` compiled once, for the kernels of :func:`_state_maps`."""
    return sigma(g, f)


@inline
def _factored_state(code, g, w):
    """:func:`solve_state` up to the inner problem: ``(ok, sigma, m)``, ``ok`` False when eq. 12
    fails (sigma NaN, or the state has no Cholesky factor: then also ``m = 0``)."""
    ok, m = _state_maps(code, np.int64(0), g, w)  # not the literal 0: one compiled _state_maps, not two
    if not ok:
        return False, np.nan, 0
    s = _state_sigma(g, w.f)
    return math.isfinite(s), s, m


@jit
def solve_line_state(code, grasp, atol):
    """:func:`solve_state` of a hand of at most one joint (its inner problem a line, :mod:`.line`)."""
    g = unpacked(grasp)
    w = state_work(code.shape[0], g.J.shape[1], g.rows.contact.shape[0])
    ok, s, m = _factored_state(code, g, w)
    if not ok:
        return SINGULAR, s, m, np.nan, w.y, w.t0, w.E
    status, nr = _line_bound_of(code, g, w, -np.inf)
    if status != OK:
        return status, s, m, np.nan, w.y, w.t0, w.E
    status, value = _line_solve(w, nr, -np.inf, atol)
    return status, s, m, value, w.y, w.t0, w.E


@jit
def solve_plane_state(code, grasp, atol):
    """:func:`solve_state` of a hand of two joints or more (cutting planes, :mod:`.planes`)."""
    g = unpacked(grasp)
    w = state_work(code.shape[0], g.J.shape[1], g.rows.contact.shape[0])
    ok, s, m = _factored_state(code, g, w)
    if not ok:
        return SINGULAR, s, m, np.nan, w.y, w.t0, w.E
    status, _ = _plane_bound_of(code, g, w, m, -np.inf, atol)
    if status != OK:
        return status, s, m, np.nan, w.y, w.t0, w.E
    status, value = _plane_solve(code, g, w, m, -np.inf, atol)
    return status, s, m, value, w.y, w.t0, w.E


@jit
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
    return np.concatenate((cand[lead], cand[touching > LEAD_TOUCHING])), lead.shape[0]


@jit
def scan(order, ranges, shared, ub, rmin, dmin, grasp, atol):
    """The PGR branch-and-bound of a hand of two joints or more (:func:`line_search` takes
    fewer) after :func:`robustness.kernels.bounds.state_bounds`, over the states ``order[lo:hi]``
    for each row ``(lo, hi)`` of ``ranges`` (``order`` from :func:`visiting_order`; ``grasp``:
    :func:`robustness.kernels.grasp.packed`), with ``sigma >= 1 / sqrt(max(rmin, TINY))`` and the
    caps ``dmin`` of ``state_bounds``.

    ``shared[0]`` is the incumbent: read at the start of every range and raised whenever this
    scan beats it, so that scans of other ranges running at the same time (the kernel releases
    the GIL) prune with each other's finds. Any value it holds was reached by some state, so a
    stale read only prunes less.

    A state whose bound beats the incumbent meets, in order of cost, the reasons it cannot beat
    it: (with a non-negative incumbent) the Gram test (:func:`robustness.kernels.bounds.gram_below`,
    before the state is factored), the normal-force certificate (:mod:`.certificates`) and
    :func:`_plane_bound_of` with ``sigma_lb``; the caps bound with the exact ``sigma``; and its
    inner problem (:func:`_plane_solve`), stopped at the incumbent. Factorisations keep the sums of the
    contacts whose state did not change since the previous state.

    Returns ``(status, best, code, checked, feasible, solved, unsettled, factored)``: the best
    state (n,) if one beats ``shared[0]`` as given (else an empty array) and its value; the
    counts of states whose eq. 12 was decided, that passed it, and whose inner problem was
    solved; the codes (u, n) of the states the planes did not settle (to be solved otherwise);
    the states factored.
    """
    g = unpacked(grasp)
    n = g.Gt.shape[0] // 3
    q = g.J.shape[1]
    S = order.shape[0]
    w = state_work(n, q, g.rows.contact.shape[0])
    gt = gram_test(g.Gt, g.scale)
    cert = normal_cert(g.rows, n)
    prog = program_scratch(g.rows.contact.shape[0], q)
    bases = np.full((BASES, q + 1), -1, dtype=np.int64)
    vx, lp = w.planes.vx, w.planes.lp
    d = directions(g, w.f)
    code = np.full(n, -1, dtype=np.int8)  # no state yet: the first is factored from contact 0
    best_code = np.zeros(n, dtype=np.int8)
    unsettled = np.zeros(S, dtype=np.bool_)
    no_code, no_codes = np.empty(0, dtype=np.int8), np.empty((0, n), dtype=np.int8)
    best_in = shared[0]
    best, own, found = best_in, -np.inf, False  # best: to beat (own or shared); own: found here
    checked = feasible = solved = factored = 0
    for rg in range(ranges.shape[0]):
        best = max(best, shared[0])
        for k in range(ranges[rg, 0], ranges[rg, 1]):
            s = order[k]
            if not ub[s] > best:
                continue
            # The Gram test keeps its own code and sums: the factor's follow only the states factored.
            if best >= 0.0 and gram_below(gt, _decode(s, gt.code), (best / dmin[s]) ** 2):
                continue  # D(C) sqrt(lambda_min) <= best
            factored += 1
            if not factor(code, _decode(s, code), g, w.f):
                checked += 1  # no Cholesky factor: eq. 12 fails
                continue
            sig_lb = 1.0 / math.sqrt(max(rmin[s], TINY))
            if best >= 0.0:  # can its value beat the incumbent (d_min > best sigma_lb)?
                generators(code, d, w.t0, w.F, True)
                nn = normal_program(code, w.t0, w.F, cert, prog)
                tau = best * sig_lb
                if program_below(prog, nn, q, bases, cert, tau, vx, lp):
                    continue
            m = _basis_of(code, g, w, d)
            status, _ = _plane_bound_of(code, g, w, m, best * sig_lb if best >= 0.0 else -np.inf, atol)
            if status == UNBOUNDED:
                return UNBOUNDED, best_in, no_code, checked, feasible, solved, no_codes, factored
            if status == PRUNED:
                continue
            sig = sigma(g, w.f)
            checked += 1
            if not math.isfinite(sig):
                continue
            feasible += 1
            if not ub[s] * sig_lb / sig > best:
                continue  # the caps bound D(C) / sigma with the exact sigma
            status, lb = _plane_solve(code, g, w, m, best * sig if best > -np.inf else -np.inf, atol)
            solved += 1
            if status == UNBOUNDED:
                return UNBOUNDED, best_in, no_code, checked, feasible, solved, no_codes, factored
            if status == PRUNED:
                continue
            if status == UNSETTLED:
                unsettled[k] = True
            if lb / sig > best:  # a value the state reaches (exact when OK)
                best = own = lb / sig
                found = True
                best_code[:] = code
                if best > shared[0]:
                    shared[0] = best
    left = np.flatnonzero(unsettled)
    out = np.zeros((left.shape[0], n), dtype=np.int8)
    for j in range(left.shape[0]):
        _decode(order[left[j]], out[j])
    return OK, own, best_code if found else no_code, checked, feasible, solved, out, factored


@jit
def bucket_order(ub, best_in):
    """The states whose bound ``ub`` beats ``best_in`` by :data:`BUCKETS` buckets of ``ub`` (best
    first, index order within one), and the upper edge of each one's bucket (non-increasing)."""
    cand = np.flatnonzero(ub > best_in)
    S = cand.shape[0]
    order = np.empty(S, dtype=np.int64)
    edge = np.empty(S)
    if S == 0:
        return order, edge
    top = ub[cand].max()
    width = (top - max(ub[cand].min(), best_in)) / BUCKETS
    bucket = np.zeros(S, dtype=np.int64)
    start = np.zeros(BUCKETS + 1, dtype=np.int64)
    for j in range(S):
        b = min(max(int((top - ub[cand[j]]) / width) if width > 0.0 else 0, 0), BUCKETS - 1)
        bucket[j] = b
        start[b + 1] += 1
    for b in range(BUCKETS):
        start[b + 1] += start[b]
    for j in range(S):
        b = bucket[j]
        order[start[b]] = cand[j]
        edge[start[b]] = top - b * width if b > 0 else top
        start[b] += 1
    return order, edge


@jit
def _line_exact(code, level, g, w, best, atol, counts):
    """Eq. 12, sigma and (if the grid bound ``UB / sigma`` of its line beats ``best``) the exact
    line of the state ``code`` (factored from contact ``level`` on): its value, or ``-inf``.
    Counts into ``counts`` as :func:`line_search` does.

    A compiled call, not inlined: :func:`line_search` calls it from two places for the few states
    it solves, and a copy of the factorisation, the basis and sigma inlined at each tripled the
    code numba compiles for the search (most of a first run's compile time)."""
    counts[0] += 1
    ok, _ = _state_maps(code, level, g, w)
    if not ok:
        return -np.inf
    nr = line_rows(code, g.rows, w.t0, w.E[:, 0], w.coef)
    line_bound(w.coef, nr, w.st)  # bounded: the grading pass bracketed this line
    sig = _state_sigma(g, w.f)
    if not math.isfinite(sig):
        return -np.inf
    counts[1] += 1
    if not w.st[UB] / sig > best:
        return -np.inf
    counts[2] += 1
    line_refine(w.coef, nr, w.st, atol)
    return w.st[LB] / sig


@jit
def line_search(ub, rmin, best_in, grasp, atol):
    """The PGR branch-and-bound of a hand of at most one joint, whose inner problems are lines
    (:mod:`.line`), after :func:`robustness.kernels.bounds.state_bounds`, with
    ``sigma >= sig_lb = 1 / sqrt(max(rmin, TINY))``.

    A line's grid bound costs little beside sigma, so the states are graded first and solved
    after, best grade first. Grading, in :func:`bucket_order` while a bucket's edge beats the
    incumbent: a state whose bound beats it is factored (the contacts' sums kept from the
    previous state where their states did not change), tested by the normal-force certificate
    against ``incumbent * sig_lb`` when the incumbent is not negative, and its line bracketed and
    bounded on a coarse grid: ``min(UB / sig_lb, ub)`` (0 for ``UB < 0``) bounds its value.
    After every :data:`PROBE_BLOCK` graded states the best of them by grid value is solved
    (:func:`_line_exact`) to raise the incumbent. Then the graded states in decreasing order of
    their grade, until none can beat the incumbent.

    Returns what :func:`scan` returns (no state is ever unsettled: the line search is exact).
    """
    g = unpacked(grasp)
    n = g.Gt.shape[0] // 3
    q = g.J.shape[1]
    order, edge = bucket_order(ub, best_in)
    S = order.shape[0]
    w = state_work(n, q, g.rows.contact.shape[0])
    cert = normal_cert(g.rows, n)
    d = directions(g, w.f)
    code = np.full(n, -1, dtype=np.int8)  # no state yet: the first is factored from contact 0
    best_code = np.zeros(n, dtype=np.int8)
    grade = np.full(S, -np.inf)
    done = np.zeros(S, dtype=np.bool_)
    counts = np.zeros(3, dtype=np.int64)  # eq. 12 decided, passed, inner problem solved
    best, found = best_in, False
    factored = graded = count = 0
    probe_val, probe = -np.inf, -1
    for k in range(S):
        if not edge[k] > best:
            break
        count = k + 1
        s = order[k]
        if not ub[s] > best:
            continue
        factored += 1
        if not factor(code, _decode(s, code), g, w.f):
            counts[0] += 1  # no Cholesky factor: eq. 12 fails
            done[k] = True
            continue
        sig_lb = 1.0 / math.sqrt(max(rmin[s], TINY))
        if best >= 0.0 and line_below(code, d, cert, best * sig_lb):  # value <= best sigma_lb
            done[k] = True
            continue
        _line_basis_of(code, g, w, d)
        nr = line_rows(code, g.rows, w.t0, w.E[:, 0], w.coef)
        if line_bound(w.coef, nr, w.st) == UNBOUNDED:
            return UNBOUNDED, best_in, np.empty(0, dtype=np.int8), 0, 0, 0, np.empty((0, n), dtype=np.int8), factored
        # sigma >= sig_lb bounds the value above only for a non-negative numerator
        grade[k] = min(w.st[UB] / sig_lb if w.st[UB] >= 0.0 else 0.0, ub[s])
        if w.st[LB] / sig_lb > probe_val:
            probe_val, probe = w.st[LB] / sig_lb, k
        graded += 1
        if graded % PROBE_BLOCK == 0 and probe >= 0:
            j, probe_val, probe = probe, -np.inf, -1
            if grade[j] > best and not done[j]:
                done[j] = True
                value = _line_exact(code, _decode(order[j], code), g, w, best, atol, counts)
                if value > best:
                    best, found = value, True
                    best_code[:] = code
    graded_k = np.flatnonzero(grade[:count] > best)
    for j in graded_k[np.argsort(-grade[graded_k])]:
        if not grade[j] > best:
            break
        if done[j]:
            continue
        done[j] = True
        value = _line_exact(code, _decode(order[j], code), g, w, best, atol, counts)
        if value > best:
            best, found = value, True
            best_code[:] = code
    own, won = (best, best_code) if found else (-np.inf, np.empty(0, dtype=np.int8))
    return OK, own, won, counts[0], counts[1], counts[2], np.empty((0, n), dtype=np.int8), factored
