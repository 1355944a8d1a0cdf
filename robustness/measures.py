"""CR, PCR and PGR (Prattichizzo, Salisbury & Bicchi, eq. 6, 10, 11-12).

Public entry points: :func:`contact_robustness`, :func:`potential_contact_robustness`,
:func:`potential_grasp_robustness` and :func:`analyze` (all three, sharing the work).

PGR searches the ``3^n`` contact states without solving them all: a valid upper bound on every
state's value is computed for all states at once (outer sums over contacts, no per-state linear
algebra), states are visited best bound first, and a state is discarded as soon as its bound is
below the best value found. The bound of state C is ``D(C) / sigma_lb(C)`` with

* ``D(C) = min_i beta_i(C_i) f_i`` over non-detached contacts, since each contact's own
  constraints cannot all exceed ``beta f`` (``beta = a/(1+a)`` with ``a`` the friction slope for a
  sticking contact, ``1/2`` for a slipping one);
* ``sigma_lb(C) = 1 / sigma_min(diag(s)^-1 G_C) >= 1/sqrt(v^T G_C G_C^T v)`` for any unit ``v``,
  because ``G_K(C)^R`` restricted to the active directions is a right inverse of ``G_C``.

Surviving states get their exact ``sigma_max`` (a tighter bound), then their inner problem.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from .distances import CONSTRAINT_NAMES, constraint_distances
from .engine import GraspModel, StateBatch
from .errors import MissingDataError, RobustnessError
from .inner import INNER_ATOL, _take, affine_rows, grid_points, line_bounds, refine, solve_conic, solve_lp
from .maps import (
    STATES,
    composite_stiffness,
    contact_stiffness,
    internal_force_basis,
    is_immobilising,
    sigma_max,
    state_codes,
    weighted_right_inverse,
)
from .results import Binding, CRResult, GraspAnalysis, PCRResult, PGRResult
from .snapshot import GraspSnapshot

__all__ = [
    "contact_robustness",
    "potential_contact_robustness",
    "potential_grasp_robustness",
    "analyze",
    "MAX_PGR_CONTACTS",
    "SOLVERS",
    "PGR_METHODS",
]

MAX_PGR_CONTACTS = 14
"""Largest number of contacts PGR accepts (3^14 = 4.8 million contact states) [-]."""

SOLVERS = ("auto", "socp", "lp")
"""Inner solvers: fastest exact path for the problem ("auto"), Clarabel SOCP, qpsolvers LP."""

PGR_METHODS = ("pruned", "exhaustive")

FIRST_BATCH = 16
"""States evaluated exactly in the first batch of the PGR search; later batches double [-]."""

NOT_IMMOBILISED = "not immobilised: G K G^T is singular (H1 / eq. 12 fails: rank G K G^T < 6)"


def _model(snapshot: GraspSnapshot | GraspModel) -> GraspModel:
    return snapshot if isinstance(snapshot, GraspModel) else GraspModel(snapshot)


def _check_solver(solver: str, model: GraspModel) -> None:
    if solver not in SOLVERS:
        raise RobustnessError(f"solver: got {solver!r}; allowed: {SOLVERS}")
    if solver == "lp" and model.snapshot.friction_model != "pyramidal":
        raise RobustnessError("solver: 'lp' needs friction_model 'pyramidal' (the elliptic cone is not linear)")


def _binding(d: np.ndarray) -> tuple[float, Binding | None]:
    if d.size == 0 or np.all(np.isnan(d)):
        return math.inf, None
    flat = int(np.nanargmin(d))
    i, k = divmod(flat, 3)
    return float(d[i, k]), Binding(i, CONSTRAINT_NAMES[k], float(d[i, k]))


def _empty(model: GraspModel, cls, reason: str, **extra):
    n = model.n
    return cls(
        value=None,
        immobilised=False,
        reason=reason,
        sigma_max=None,
        d_min=None,
        binding=None,
        distances=np.full((n, 3), np.nan),
        forces=model.t.reshape(n, 3).copy(),
        **extra,
    )


# ------------------------------------------------------------------------------------ CR
def contact_robustness(snapshot: GraspSnapshot | GraspModel) -> CRResult:
    """Contact robustness (eq. 6) at the measured forces, all contacts sticking.

    ``CR = d_min(t) / sigma_max(G_K^R)`` with ``d`` made of ``(d_c, d_f)`` of every contact.
    """
    model = _model(snapshot)
    feasible, batch = model.evaluate(np.zeros((1, model.n), dtype=np.int8))
    if not feasible[0]:
        return _empty(model, CRResult, NOT_IMMOBILISED)
    snap = model.snapshot
    p = model.t.reshape(model.n, 3)
    d = constraint_distances(p, snap.friction, None, None, snap.friction_model, snap.pyramid_sides)
    d_min, binding = _binding(d)
    sig = float(batch.sigma[0])
    return CRResult(
        value=d_min / sig,
        immobilised=True,
        reason=None,
        sigma_max=sig,
        d_min=d_min,
        binding=binding,
        distances=d,
        forces=p.copy(),
    )


# ------------------------------------------------------------------------- inner solves
def _solve_batch(
    model: GraspModel, batch: StateBatch, solver: str, floor: float = -math.inf
) -> tuple[np.ndarray, list, int]:
    """``max_y d_min`` of the states of a batch whose value ``d/sigma`` may exceed ``floor``.

    Returns ``(values, ys, solved)``: values (S,) [N] are exact for every state whose value can
    exceed ``floor`` and the best one found; the others get a lower bound (their certified
    upper bound is below the best value, so they cannot be the maximum). ``solved`` counts the
    inner problems attacked.
    """
    S = batch.codes.shape[0]
    values = np.full(S, -np.inf)
    ys: list = [np.zeros(0)] * S
    rows = model.rows
    applies = rows.applies(batch.codes)  # (S, r)
    m = batch.m
    solved = 0
    fast = np.flatnonzero(m <= 1) if solver == "auto" else np.empty(0, dtype=int)
    if fast.size:
        e = batch.E[fast, :, 0] if model.q else np.zeros_like(batch.t0[fast])
        e = np.where(m[fast, None] == 1, e, 0.0)
        ar = affine_rows(rows, applies[fast], batch.t0[fast], e)
        st = line_bounds(ar, grid_points(fast.size))
        sig = batch.sigma[fast]
        best = max(floor, float(np.max(st.lb / sig)))
        open_ = np.flatnonzero((st.ub / sig > best) & (st.ub - st.lb > INNER_ATOL))
        if open_.size:
            sub = refine(_take(ar, open_), st.take(open_))
            st.lb[open_], st.y[open_] = sub.lb, sub.y
        values[fast] = st.lb
        for j, k in enumerate(fast):
            if m[k] == 1:
                ys[k] = st.y[j : j + 1]
        solved += fast.size
    rest = np.setdiff1d(np.arange(S), fast)
    if rest.size:
        bound = np.array([_value_bound(model, batch.codes[k]) for k in rest]) / batch.sigma[rest]
        best = max(floor, float(np.max(values / batch.sigma)))
        for k in rest[np.argsort(-bound)]:
            if _value_bound(model, batch.codes[k]) / batch.sigma[k] <= best:
                continue
            v, y = _solve_one(model, applies[k], batch.t0[k], batch.E[k, :, : m[k]], solver)
            values[k], ys[k] = v, y
            best = max(best, v / batch.sigma[k])
            solved += 1
    return values, ys, solved


def _value_bound(model: GraspModel, codes: np.ndarray) -> float:
    """Upper bound [N] on ``max_y d_min`` of a state: each contact's own constraints (see _bounds)."""
    return float(_contact_caps(model)[np.arange(model.n), codes].min())


def _solve_one(model: GraspModel, applies: np.ndarray, t0: np.ndarray, E: np.ndarray, solver: str):
    if solver == "lp" or (solver == "auto" and model.snapshot.friction_model == "pyramidal"):
        return solve_lp(model.rows, applies, t0, E)
    return solve_conic(model.rows, applies, t0, E)


def _result_for_state(
    model: GraspModel, codes: np.ndarray, sigma: float, t0: np.ndarray, E: np.ndarray, y: np.ndarray, cls, **extra
):
    snap = model.snapshot
    t = t0 + (E @ y if E.shape[1] else 0.0)
    p = t.reshape(model.n, 3)
    d = constraint_distances(p, snap.friction, snap.max_force, codes, snap.friction_model, snap.pyramid_sides)
    d_min, binding = _binding(d)
    world = np.einsum("nij,nj->ni", model.frames, p)
    return cls(
        value=d_min / sigma,
        immobilised=True,
        reason=None,
        sigma_max=float(sigma),
        d_min=d_min,
        binding=binding,
        distances=d,
        forces=p.copy(),
        y_star=np.asarray(y, dtype=float),
        forces_star_world=world,
        internal_dim=int(E.shape[1]),
        **extra,
    )


def _need_max_force(model: GraspModel, who: str) -> None:
    if model.rows is None:
        raise MissingDataError("contacts[*].max_force", who)


# ----------------------------------------------------------------------------------- PCR
def potential_contact_robustness(snapshot: GraspSnapshot | GraspModel, *, solver: str = "auto") -> PCRResult:
    """Potential contact robustness (eq. 10): CR at the best controllable internal forces.

    ``PCR = max_y d_min(t(y)) / sigma_max(G_K^R)``, ``t(y) = -G_K^R w + E y``, with ``d`` made of
    ``(d_c, d_f, d_max)`` of every contact (all sticking).

    Args:
        snapshot: The grasp (needs ``max_force``).
        solver: "auto" (closed form for dim F_a = 0, exact 1-D method for 1, SOCP/LP beyond),
            "socp" (Clarabel for every case) or "lp" (pyramidal friction model only).
    """
    model = _model(snapshot)
    _need_max_force(model, "PCR")
    _check_solver(solver, model)
    feasible, batch = model.evaluate(np.zeros((1, model.n), dtype=np.int8))
    if not feasible[0]:
        return _empty(model, PCRResult, NOT_IMMOBILISED)
    _, ys, _ = _solve_batch(model, batch, solver)
    m = int(batch.m[0])
    return _result_for_state(model, batch.codes[0], batch.sigma[0], batch.t0[0], batch.E[0, :, :m], ys[0], PCRResult)


# ----------------------------------------------------------------------------------- PGR
def potential_grasp_robustness(
    snapshot: GraspSnapshot | GraspModel,
    *,
    method: str = "pruned",
    solver: str = "auto",
    warm_start: Sequence[str] | None = None,
) -> PGRResult:
    """Potential grasp robustness (eq. 11-12): the best PCR over all ``3^n`` contact states.

    Args:
        snapshot: The grasp (needs ``max_force``).
        method: "pruned" (bounds and vectorised evaluation; exact) or "exhaustive" (every state
            solved independently with the general conic path, as GraspIt! does — a baseline).
        solver: Inner solver, as for :func:`potential_contact_robustness`.
        warm_start: Contact states to try first (e.g. the previous step's arg-max); only
            affects speed.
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
    if model.n == 0:
        return _empty(model, PGRResult, NOT_IMMOBILISED, states_total=1)
    if method == "exhaustive":
        return _pgr_exhaustive(model)
    return _pgr_pruned(model, solver, warm_start)


def _all_codes(n: int) -> np.ndarray:
    return np.array(list(itertools.product(range(3), repeat=n)), dtype=np.int8).reshape(-1, n)


def _pgr_exhaustive(model: GraspModel) -> PGRResult:
    """Every state solved on its own with the single-state maps and Clarabel (the baseline)."""
    snap = model.snapshot
    best = None
    feasible = solved = 0
    codes_all = _all_codes(model.n)
    for codes in codes_all:
        K = composite_stiffness(contact_stiffness(snap.stiffness, codes), model.J, snap.joint_stiffness)
        if not is_immobilising(model.G, K):
            continue
        feasible += 1
        GKR = weighted_right_inverse(model.G, K)
        sig = sigma_max(GKR, model.scale)
        E = internal_force_basis(model.G, K, model.J, GKR)
        t0 = -GKR @ model.w
        applies = model.rows.applies(codes[None])[0]
        v, y = solve_conic(model.rows, applies, t0, E)
        solved += 1
        if best is None or v / sig > best[0]:
            best = (v / sig, codes, sig, t0, E, y)
    counts = dict(
        states_total=3**model.n, states_checked=len(codes_all), states_feasible=feasible, states_solved=solved
    )
    if best is None:
        return _empty(model, PGRResult, NOT_IMMOBILISED, **counts)
    _, codes, sig, t0, E, y = best
    return _result_for_state(model, codes, sig, t0, E, y, PGRResult, states=tuple(STATES[c] for c in codes), **counts)


def _outer(tables: np.ndarray, op) -> np.ndarray:
    """Combine per-contact tables (n, 3) over all 3^n states (C order: contact 0 slowest)."""
    out = tables[0]
    for row in tables[1:]:
        out = op.outer(out, row).reshape(-1)
    return out


def _contact_caps(model: GraspModel) -> np.ndarray:
    """Per contact and state, a bound [N] on the smallest of its own distances, shape (n, 3).

    A sticking contact cannot have ``d_f`` and ``d_max`` both above ``cap a / (1 + a)`` (``a`` the
    friction slope, ``cap`` the force limit), a slipping one ``d_c`` and ``d_max`` above
    ``cap / 2``; a detached contact has no constraint (``inf``).
    """
    snap = model.snapshot
    mu = snap.friction
    if snap.friction_model == "pyramidal":
        from .distances import _ball_facets, _pyramid_faces

        mu_eff = mu * _pyramid_faces(snap.pyramid_sides)[1]
        cap = snap.max_force * _ball_facets(snap.pyramid_sides)[1]
    else:
        mu_eff = mu
        cap = snap.max_force
    a = mu_eff / np.sqrt(1.0 + mu_eff**2)
    return np.stack([cap * a / (1.0 + a), 0.5 * cap, np.full(model.n, np.inf)], axis=1)


def _bounds(model: GraspModel) -> np.ndarray:
    """Upper bound on the PGR value of every state (3^n,), ``-inf`` where eq. 12 surely fails."""
    n = model.n
    D = _contact_caps(model)  # (n, 3) [N]
    dmin = _outer(D, np.minimum)
    count = _outer(np.tile(np.array([3.0, 1.0, 0.0]), (n, 1)), np.add)
    # Rayleigh quotients of G_C G_C^T along candidate directions: the eigenvectors of the
    # all-stick and the all-slip Gram matrices.
    Gs = model.Gs  # (6, 3n)
    normal_cols = Gs[:, 2::3]
    _, V1 = np.linalg.eigh(Gs @ Gs.T)
    _, V2 = np.linalg.eigh(normal_cols @ normal_cols.T)
    V = np.concatenate([V1, V2], axis=1).T  # (12, 6)
    proj = (V @ Gs) ** 2  # (12, 3n)
    per_contact = proj.reshape(len(V), n, 3)
    rmin = None
    for v in range(len(V)):
        T = np.stack([per_contact[v].sum(axis=1), per_contact[v, :, 2], np.zeros(n)], axis=1)
        r = _outer(T, np.add)
        rmin = r if rmin is None else np.minimum(rmin, r)
    ub = np.full(dmin.shape, -np.inf)
    ok = (count >= 6) & np.isfinite(dmin)  # fewer than 6 directions, or all detached: singular
    ub[ok] = dmin[ok] * np.sqrt(np.maximum(rmin[ok], 0.0))
    return ub, dmin


def _pgr_pruned(model: GraspModel, solver: str, warm_start) -> PGRResult:
    n = model.n
    total = 3**n
    ub, dmin = _bounds(model)
    radix = 3 ** np.arange(n - 1, -1, -1)
    first = [0]  # all stick: its value is PCR
    if warm_start is not None:
        first.append(int(state_codes(warm_start, n) @ radix))
    best_val, best = -math.inf, None
    checked = feasible_count = solved = 0

    seen = np.zeros(total, dtype=bool)

    def visit(indices: np.ndarray) -> None:
        nonlocal best_val, best, checked, feasible_count, solved
        indices = indices[(ub[indices] > best_val) & ~seen[indices]]
        seen[indices] = True
        if indices.size == 0:
            return
        codes = np.stack(np.unravel_index(indices, (3,) * n), axis=1).astype(np.int8)
        feasible, batch = model.evaluate(codes)
        checked += indices.size
        feasible_count += int(feasible.sum())
        keep = dmin[indices[feasible]] / batch.sigma > best_val
        if not keep.any():
            return
        sub = StateBatch(batch.codes[keep], batch.sigma[keep], batch.t0[keep], batch.E[keep], batch.m[keep])
        values, ys, n_solved = _solve_batch(model, sub, solver, best_val)
        solved += n_solved
        ratio = values / sub.sigma
        k = int(np.argmax(ratio))
        if ratio[k] > best_val:
            best_val = float(ratio[k])
            m = int(sub.m[k])
            best = (sub.codes[k], sub.sigma[k], sub.t0[k], sub.E[k, :, :m], ys[k])

    if ub[0] > -math.inf:
        visit(np.unique(np.array(first)))
    # The all-stick state has the most active directions: if it fails eq. 12, every state does.
    if best is not None:
        candidates = np.flatnonzero(ub > best_val)
        order = candidates[np.argsort(-ub[candidates], kind="stable")]
        start, size = 0, FIRST_BATCH
        while start < order.size and ub[order[start]] > best_val:
            visit(order[start : start + size])
            start += size
            size *= 2
    counts = dict(states_total=total, states_checked=checked, states_feasible=feasible_count, states_solved=solved)
    if best is None:
        return _empty(model, PGRResult, NOT_IMMOBILISED, **counts)
    codes, sig, t0, E, y = best
    return _result_for_state(model, codes, sig, t0, E, y, PGRResult, states=tuple(STATES[c] for c in codes), **counts)


# ------------------------------------------------------------------------------- analyze
def analyze(snapshot: GraspSnapshot, *, warm_start: Sequence[str] | None = None, solver: str = "auto") -> GraspAnalysis:
    """CR, PCR and PGR of one snapshot, sharing the preparation.

    PCR and PGR are ``None`` (with a ``note``) when the snapshot has no ``max_force``.
    """
    model = GraspModel(snapshot)
    cr = contact_robustness(model)
    if model.rows is None:
        return GraspAnalysis(
            cr, None, None, model.n, note="PCR and PGR need contacts[*].max_force, which the snapshot does not give"
        )
    pcr = potential_contact_robustness(model, solver=solver)
    pgr = potential_grasp_robustness(model, solver=solver, warm_start=warm_start)
    return GraspAnalysis(cr, pcr, pgr, model.n)
