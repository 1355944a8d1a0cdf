"""CR, PCR and PGR (Prattichizzo, Salisbury & Bicchi, eq. 6, 10, 11-12).

PGR searches the ``3^n`` contact states without solving them all: every state gets a valid upper
bound at once (:mod:`robustness.kernels.bounds`), states are visited best bound first, and a state
is discarded as soon as its bound cannot beat the best value found.
"""

from __future__ import annotations

import functools
import itertools
import math
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from . import kernels
from .distances import CONSTRAINT_NAMES, ball_facets, pyramid_faces
from .engine import GraspModel, as_f64
from .errors import MissingDataError, RobustnessError, SolverError
from .inner import QUIET, solve_conic, solve_lp
from .maps import STATES, state_codes
from .results import Binding, CRResult, GraspAnalysis, PCRResult, PGRResult
from .snapshot import GraspSnapshot
from .tolerances import INNER_ATOL, PARALLEL_STATES, SCAN_BLOCK

__all__ = [
    "contact_robustness",
    "potential_contact_robustness",
    "potential_grasp_robustness",
    "analyze",
    "MAX_PGR_CONTACTS",
    "SOLVERS",
    "PGR_METHODS",
    "ANCHORS",
]

MAX_PGR_CONTACTS = 14
"""Largest number of contacts PGR accepts (3^14 = 4.8 million contact states) [-]."""

SOLVERS = ("auto", "socp", "lp")
"""Inner solvers: fastest exact path for the problem ("auto"), Clarabel SOCP, qpsolvers LP."""

PGR_METHODS = ("pruned", "exhaustive")

ANCHORS = ("model", "measured")
"""Where PCR and PGR place the contact forces: "model", the paper's ``t0 = -G_K^R w + E y``
(eq. 10, 11); "measured", the measured forces plus ``E y``, their preload kept as a pre-strain of
the contact springs in every state (:mod:`robustness.anchored`, the reference tier)."""

NOT_IMMOBILISED = "not immobilised: G K G^T is singular (H1 / eq. 12 fails: rank G K G^T < 6)"


def _model(snapshot: GraspSnapshot | GraspModel) -> GraspModel:
    return snapshot if isinstance(snapshot, GraspModel) else GraspModel(snapshot)


def _in_si(measure):
    """The measure evaluated on the engine's non-dimensional grasp, its result back in SI
    (:mod:`robustness.scaling`)."""

    @functools.wraps(measure)
    def wrapper(snapshot, *args, **kwargs):
        model = _model(snapshot)
        return model.scaling.to_si(measure(model, *args, **kwargs))

    return wrapper


def _measured(anchor: str) -> bool:
    """Whether ``anchor`` (one of :data:`ANCHORS`) is "measured"."""
    if anchor not in ANCHORS:
        raise RobustnessError(f"anchor: got {anchor!r}; allowed: {ANCHORS}")
    return anchor == "measured"


def _check_solver(solver: str, model: GraspModel) -> None:
    if solver not in SOLVERS:
        raise RobustnessError(f"solver: got {solver!r}; allowed: {SOLVERS}")
    if solver == "lp" and model.snapshot.friction_model != "pyramidal":
        raise RobustnessError("solver: 'lp' needs friction_model 'pyramidal' (the elliptic cone is not linear)")


def _distances(model: GraspModel, p: np.ndarray, codes: np.ndarray, max_kind: int):
    """Distances (n, 3) of contact-frame forces p (n, 3) in state ``codes`` to the constraints
    of kinds up to ``max_kind`` (1: unilateral and friction, as CR; 2: with the force limits),
    their minimum and the binding constraint (:func:`robustness.kernels.distances`)."""
    rows = model.kernel_data[-1]
    d, d_min, flat = kernels.distances(np.ascontiguousarray(p), np.asarray(codes, dtype=np.int8), rows, max_kind)
    return d, *_binding(d_min, flat)


def _binding(d_min: float, flat: int) -> tuple[float, Binding | None]:
    """``(d_min, binding)`` from the smallest distance and its flat index ``3 i + k`` of the
    kernels (``-1``: no constraint applies, ``d_min = inf``)."""
    if flat < 0:
        return math.inf, None
    i, k = divmod(flat, 3)
    return d_min, Binding(i, CONSTRAINT_NAMES[k], d_min)


def _result(cls, value, reason, sigma, d_min, binding, d, p, **extra):
    """A result object: ``reason`` None for an immobilised grasp, else why it is not."""
    return cls(
        value=value,
        immobilised=reason is None,
        reason=reason,
        sigma_max=sigma,
        d_min=d_min,
        binding=binding,
        distances=d,
        forces=p,
        **extra,
    )


def _empty(model: GraspModel, cls, reason: str, **extra):
    n = model.n
    return _result(cls, None, reason, None, None, None, np.full((n, 3), np.nan), model.t.reshape(n, 3).copy(), **extra)


@_in_si
def contact_robustness(snapshot: GraspSnapshot | GraspModel) -> CRResult:
    """Contact robustness (eq. 6) at the measured forces, all contacts sticking.

    ``CR = d_min(t) / sigma_max(G_K^R)`` with ``d`` made of ``(d_c, d_f)`` of every contact.
    """
    model = _model(snapshot)
    if model.n == 0:
        return _empty(model, CRResult, NOT_IMMOBILISED)
    if model.compiled:  # the compiled all-stick state, without the batch around it
        status, sig, *_ = model.stick_solution
        if status == kernels.SINGULAR:
            return _empty(model, CRResult, NOT_IMMOBILISED)
    else:
        ref = model.reference_state(np.zeros(model.n, dtype=np.int8))
        if ref is None:
            return _empty(model, CRResult, NOT_IMMOBILISED)
        sig = ref[0]
    sig = float(sig)
    p = model.t.reshape(model.n, 3)
    d, d_min, binding = _distances(model, p, np.zeros(model.n, dtype=np.int8), max_kind=1)
    return _result(CRResult, d_min / sig, None, sig, d_min, binding, d, p.copy())


# ------------------------------------------------------------------------- inner solves
def _solve_one(model: GraspModel, applies: np.ndarray, t0: np.ndarray, E: np.ndarray, solver: str):
    if solver == "lp" or (solver == "auto" and model.snapshot.friction_model == "pyramidal"):
        return solve_lp(model.rows, applies, t0, E)
    return solve_conic(model.rows, applies, t0, E)


def _result_for_state(
    model: GraspModel, codes: np.ndarray, sigma: float, t0: np.ndarray, E: np.ndarray, y: np.ndarray, cls, **extra
):
    y = np.ascontiguousarray(y, dtype=np.float64)
    p, world, d, d_min, flat = kernels.state_forces(
        as_f64(t0), as_f64(E), y, model.frames, np.ascontiguousarray(codes, dtype=np.int8), model.kernel_data[-1], 2
    )
    d_min, binding = _binding(d_min, flat)
    extra.update(y_star=y, forces_star_world=world, internal_dim=int(E.shape[1]))
    return _result(cls, d_min / sigma, None, float(sigma), d_min, binding, d, p, **extra)


def _check_bounded(status: int) -> None:
    if status == kernels.UNBOUNDED:
        raise SolverError(f"contacts[*].max_force: {kernels.Status.UNBOUNDED.message}")


def _need_max_force(model: GraspModel, who: str) -> None:
    if model.rows is None:
        raise MissingDataError("contacts[*].max_force", who)


@_in_si
def potential_contact_robustness(
    snapshot: GraspSnapshot | GraspModel, *, solver: str = "auto", anchor: str = "model"
) -> PCRResult:
    """Potential contact robustness (eq. 10): CR at the best controllable internal forces.

    ``PCR = max_y d_min(t(y)) / sigma_max(G_K^R)``, ``t(y) = -G_K^R w + E y``, with ``d`` made of
    ``(d_c, d_f, d_max)`` of every contact (all sticking).

    Args:
        snapshot: The grasp (needs ``max_force``).
        solver: "auto" (closed form for dim F_a = 0, exact 1-D method for 1, SOCP/LP beyond),
            "socp" (Clarabel for every case) or "lp" (pyramidal friction model only).
        anchor: One of :data:`ANCHORS`: "model" (the paper's ``t(y)``) or "measured"
            (``t(y) = t0 + p + E y``, ``p = (I - G_K^R G) t`` the preload of the measured forces).
    """
    model = _model(snapshot)
    _need_max_force(model, "PCR")
    _check_solver(solver, model)
    measured = _measured(anchor)
    if measured and model.prestrain is None:  # the all-stick state fails eq. 12
        return _empty(model, PCRResult, NOT_IMMOBILISED)
    if model.n and solver == "auto" and model.compiled:
        stick = model.measured_stick_solution if measured else model.stick_solution
        if stick[0] != kernels.UNSETTLED:
            status, sigma, _, _, y, t0, E = stick  # without the batch around it
            if status == kernels.SINGULAR:
                return _empty(model, PCRResult, NOT_IMMOBILISED)
            _check_bounded(status)
            return _result_for_state(model, np.zeros(model.n, dtype=np.int8), sigma, t0, E, y, PCRResult)
    codes = np.zeros(model.n, dtype=np.int8)
    ref = model.reference_state(codes, measured=measured)
    if ref is None:
        return _empty(model, PCRResult, NOT_IMMOBILISED)
    sigma, t0, E = ref
    _, y = _solve_one(model, model.rows.applies(codes), t0, E, solver)
    return _result_for_state(model, codes, sigma, t0, E, y, PCRResult)


# ----------------------------------------------------------------------------------- PGR
@_in_si
def potential_grasp_robustness(
    snapshot: GraspSnapshot | GraspModel,
    *,
    method: str = "pruned",
    solver: str = "auto",
    warm_start: Sequence[str] | None = None,
    anchor: str = "model",
) -> PGRResult:
    """Potential grasp robustness (eq. 11-12): the best PCR over all ``3^n`` contact states.

    Args:
        snapshot: The grasp (needs ``max_force``).
        method: "pruned" (bounds and a branch-and-bound search; exact) or "exhaustive" (every state
            solved independently with the general conic path, as GraspIt! does — a baseline).
        solver: Inner solver, as for :func:`potential_contact_robustness`.
        warm_start: Contact states to try first (e.g. the previous step's arg-max): one per
            contact, as names ("stick", "slip", "detach") or codes 0, 1, 2 (anything else is a
            ``RobustnessError`` naming ``warm_start``); only affects speed.
        anchor: One of :data:`ANCHORS`, as for :func:`potential_contact_robustness`: "measured"
            keeps the preload of the measured forces as a pre-strain of the springs in every state.
    """
    model = _model(snapshot)
    _need_max_force(model, "PGR")
    _check_solver(solver, model)
    if method not in PGR_METHODS:
        raise RobustnessError(f"method: got {method!r}; allowed: {PGR_METHODS}")
    if model.n > MAX_PGR_CONTACTS:
        raise RobustnessError(
            f"contacts: got {model.n}; PGR searches 3^n states and accepts at most {MAX_PGR_CONTACTS} contacts"
        )
    measured = _measured(anchor)
    if model.n == 0:
        return _empty(model, PGRResult, NOT_IMMOBILISED, states_total=1)
    if measured and model.prestrain is None:  # the all-stick state fails eq. 12, so every state does
        return _empty(model, PGRResult, NOT_IMMOBILISED, states_total=3**model.n)
    if method == "exhaustive":
        return _pgr_exhaustive(model, measured)
    return _pgr_pruned(model, solver, warm_start, measured)


def _pgr_exhaustive(model: GraspModel, measured: bool) -> PGRResult:
    """Every state solved on its own with the single-state maps and Clarabel (the baseline)."""
    search = _Search(model, "socp", measured)
    search.reference(np.array(list(itertools.product(range(3), repeat=model.n)), dtype=np.int8))
    return search.result(3**model.n)


def pgr_bounds(model: GraspModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bounds for every state, C order (contact 0 slowest), shapes (3^n,): ``(ub, dmin, rmin)``,
    an upper bound on the state's PGR value (``-inf`` where eq. 12 surely fails), the caps
    ``D(C)`` [N] and ``rmin`` with ``sigma(C) >= 1 / sqrt(rmin)`` (:mod:`robustness.kernels.bounds`).

    The caps per contact and state bound its own smallest distance [N]: a sticking contact cannot
    have ``d_f`` and ``d_max`` both above ``cap a / (1 + a)`` (``a`` the friction slope, ``cap``
    the force limit), a slipping one ``d_c`` and ``d_max`` above ``cap / 2``; a detached contact
    has no constraint (``inf``).
    """
    snap = model.snapshot
    mu, cap = snap.friction, snap.max_force
    if snap.friction_model == "pyramidal":
        mu, cap = mu * pyramid_faces(snap.pyramid_sides)[1], cap * ball_facets(snap.pyramid_sides)[1]
    return kernels.grasp_bounds(model.G, model.scale, as_f64(mu), as_f64(cap))  # in diag(s)^-1 G's wrench space


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _scan(model: GraspModel, ub: np.ndarray, rmin: np.ndarray, dmin: np.ndarray, floor: float, measured: bool) -> tuple:
    """The compiled search over every state whose bound beats ``floor``: with at most one joint
    :func:`robustness.kernels.search.line_search`; with more, :func:`robustness.kernels.search.scan`
    over the leading states (best bounds) first, then the rest, split over the cores when there
    are more than :data:`PARALLEL_STATES` of them; ``measured``: anchored at the measured forces
    (the bounds ``ub``, ``dmin``, ``rmin`` hold for any ``t0``). Returns what ``scan`` returns, merged."""
    data = model.grasp_data(measured=measured)
    if model.q <= 1:  # lines: graded first, then solved (one call, no threads)
        return kernels.line_search(ub, rmin, floor, data, INNER_ATOL)
    order, lead = kernels.visiting_order(ub, floor, model.n)
    S = order.shape[0]
    shared = np.array([floor])
    args = (ub, rmin, dmin, data, INNER_ATOL)
    workers = min(_cores(), -(-(S - lead) // SCAN_BLOCK)) if S - lead > PARALLEL_STATES else 1
    if workers <= 1:  # one call: the leading states, then the rest
        parts = [kernels.scan(order, np.array([[0, lead], [lead, S]], dtype=np.int64), shared, *args)]
    else:
        parts = [kernels.scan(order, np.array([[0, lead]], dtype=np.int64), shared, *args)]
        starts = np.arange(lead, S, SCAN_BLOCK, dtype=np.int64)
        ranges = np.stack([starts, np.minimum(starts + SCAN_BLOCK, S)], axis=1)
        with ThreadPoolExecutor(workers) as pool:  # the kernel releases the GIL
            parts += pool.map(
                lambda k: kernels.scan(order, np.ascontiguousarray(ranges[k::workers]), shared, *args), range(workers)
            )
    status = max(p[0] for p in parts)  # OK = 0 < UNBOUNDED
    found = [p for p in parts if p[2].size]
    best, code = (max(((p[1], p[2]) for p in found), key=lambda bc: bc[0])) if found else (floor, np.empty(0, np.int8))
    counts = [sum(p[i] for p in parts) for i in (3, 4, 5)]
    unsettled = np.concatenate([p[6] for p in parts], axis=0)
    return status, best, code, *counts, unsettled, sum(p[7] for p in parts)


class _Search:
    """Branch-and-bound over contact states: the incumbent and the counters."""

    def __init__(self, model: GraspModel, solver: str, measured: bool = False) -> None:
        self.model = model
        self.solver = solver
        self.measured = measured  # anchored at the measured forces
        self.best_val = -math.inf
        self.best = None
        self.checked = self.feasible = self.solved = self.factored = 0

    def compiled_state(self, code: np.ndarray) -> None:
        """Evaluate one state fully in compiled code (``model.compiled``)."""
        status, sigma, m, value, y, t0, e = self.model.solve_state(code, measured=self.measured)
        self.factored += 1
        if status == kernels.UNSETTLED:
            self.reference(code[None])
            return
        self.checked += 1
        if status == kernels.SINGULAR:
            return
        _check_bounded(status)
        self.feasible += 1
        self.solved += 1
        if value / sigma > self.best_val:
            self.best_val = value / sigma
            self.best = (code, sigma, t0, e, y)  # its maps: result() need not solve it again

    def compiled_search(self, ub: np.ndarray, rmin: np.ndarray, dmin: np.ndarray) -> None:
        """Every state whose bound ``ub`` beats the incumbent, through :func:`_scan` (``model.compiled``).

        Without a positive incumbent the search first looks for a state of positive value only:
        the cheap certificates need a non-negative floor, and a grasp worth measuring has one.
        Only if no state beats zero is the search repeated from the actual incumbent.
        """
        floors = [self.best_val] if self.best_val >= 0.0 else [0.0, self.best_val]
        for floor in floors:
            status, best, code, checked, feasible, solved, unsettled, factored = _scan(
                self.model, ub, rmin, dmin, floor, self.measured
            )
            _check_bounded(status)
            u = unsettled.shape[0]  # what the cutting planes left: counted (and factored) again by reference()
            self.checked += checked - u
            self.feasible += feasible - u
            self.solved += solved - u
            self.factored += factored - u
            if code.size and best > self.best_val:
                self.best_val = best
                self.best = (code, None, None, None, None)
            if u:  # Clarabel
                self.reference(unsettled)
            if self.best_val > floor:
                return

    @QUIET
    def reference(self, codes: np.ndarray, dmin: np.ndarray | None = None) -> None:
        """States (S, n) one by one with the reference maps and the conic or LP solver (as
        :func:`_solve_one` picks it); a state whose caps bound ``dmin / sigma`` (dmin (S,) [N],
        see :func:`pgr_bounds`) cannot beat the incumbent is not solved."""
        model = self.model
        for k, code in enumerate(codes):
            ref = model.reference_state(code, measured=self.measured)
            self.checked += 1
            self.factored += 1
            if ref is None:
                continue
            self.feasible += 1
            sigma, t0, E = ref
            if dmin is not None and not dmin[k] / sigma > self.best_val:
                continue
            value, y = _solve_one(model, model.rows.applies(code), t0, E, self.solver)
            self.solved += 1
            if value / sigma > self.best_val:
                self.best_val = value / sigma
                self.best = (code, sigma, t0, E, y)

    def result(self, total: int) -> PGRResult:
        counts = dict(
            states_total=total,
            states_checked=self.checked,
            states_feasible=self.feasible,
            states_solved=self.solved,
            states_factored=self.factored,
        )
        if self.best is None:
            return _empty(self.model, PGRResult, NOT_IMMOBILISED, **counts)
        codes, sig, t0, E, y = self.best
        if t0 is None:  # found by the compiled kernels: the state's maps and maximiser again
            _, sig, _, _, y, t0, E = self.model.solve_state(codes, measured=self.measured)
        return _result_for_state(
            self.model, codes, sig, t0, E, y, PGRResult, states=tuple(STATES[c] for c in codes), **counts
        )


def _pgr_pruned(model: GraspModel, solver: str, warm_start, measured: bool) -> PGRResult:
    n = model.n
    total = 3**n
    ub, dmin, rmin = pgr_bounds(model)  # independent of t0: valid for either anchor
    search = _Search(model, solver, measured)
    if warm_start is not None:  # its exact value is the first incumbent
        try:
            code = state_codes(warm_start, n)
        except ValueError as exn:
            raise RobustnessError(f"warm_start: {exn}") from None
        warm = int(code.astype(np.int64) @ (3 ** np.arange(n - 1, -1, -1)))
        if ub[warm] > -math.inf:
            if model.compiled and solver == "auto":
                search.compiled_state(code)
            else:
                search.reference(code[None])
            ub[warm] = -math.inf
    if solver == "auto" and model.compiled:
        search.compiled_search(ub, rmin, dmin)
        return search.result(total)
    candidates = np.flatnonzero(ub > search.best_val)
    for s in candidates[np.argsort(-ub[candidates], kind="stable")]:  # best bound first
        if not ub[s] > search.best_val:
            break
        code = np.array(np.unravel_index(s, (3,) * n), dtype=np.int8)
        search.reference(code[None], dmin[s : s + 1])
    return search.result(total)


def analyze(
    snapshot: GraspSnapshot,
    *,
    warm_start: Sequence[str] | None = None,
    solver: str = "auto",
    anchor: str = "model",
) -> GraspAnalysis:
    """CR, PCR and PGR of one snapshot, sharing the preparation.

    PCR and PGR are ``None`` (with a ``note``) when the snapshot has no ``max_force``; ``anchor``
    (one of :data:`ANCHORS`) places their forces as :func:`potential_contact_robustness` says.
    """
    _measured(anchor)  # a bad anchor is an error even without max_force
    model = GraspModel(snapshot)
    cr = contact_robustness(model)
    if model.rows is None:
        return GraspAnalysis(
            cr, None, None, model.n, note="PCR and PGR need contacts[*].max_force, which the snapshot does not give"
        )
    pcr = potential_contact_robustness(model, solver=solver, anchor=anchor)
    pgr = potential_grasp_robustness(model, solver=solver, warm_start=warm_start, anchor=anchor)
    return GraspAnalysis(cr, pcr, pgr, model.n)
