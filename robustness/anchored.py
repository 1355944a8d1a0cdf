"""PCR and PGR anchored at the measured contact forces: the preload the paper's model leaves out.

The paper's PCR (eq. 10) and PGR (eq. 11) place the contact forces at ``t0 = -G_K^R w + E y``:
the stiffness model's forces plus a controllable internal force. Its model has "no preload or
jamming force". A real grasp (and a simulated one) holds internal forces the motors cannot change:
squeezed pads, a jammed object. Measured forces ``t`` then differ from every ``t0 + E y`` by an
internal force outside ``F_a``, and the paper's PCR can fall below CR (CR is evaluated at ``t``).

Anchored at the measured forces, the preload is kept as a pre-strain of the contact springs:

* ``p = (I - G_K^R G) t``, the internal part of the measured forces (all contacts sticking;
  ``t0 + p = t`` when ``t`` balances ``w``, and ``t`` corrected to balance ``w`` when it does not);
* the pre-strain that produces it, ``e0 = K^-1 p`` (``K`` the composite stiffness of eq. 5, all
  sticking), and, in contact state ``C``, the internal force it produces there,
  ``p_C = (I - G_K^R(C) G) K(C) e0`` (a detached contact carries none of it, a slipping one none
  tangentially);
* ``anchored PCR = max_y d_min(t0 + p + E y) / sigma_max(G_K^R)``, i.e. ``max_y d_min(t + E y)``
  for a balanced ``t``, and ``anchored PGR = max_C max_y d_min(t0(C) + p_C + E(C) y) / sigma(C)``
  over the states of eq. 12, as PGR.

Where the preload lies in ``F_a`` (it is what a set-point change makes), ``p_C`` lies in
``F_a(C)`` and both anchored measures equal the paper's: anchoring changes only what the motors
cannot. y = 0 is the measured forces, so anchored PCR is never below CR.

This module is the reference (numpy maps and Clarabel, every state solved, in SI units): exact,
for any grasp, at a cost of one conic program per immobilising state. The compiled tier computes
the same measures with ``anchor="measured"`` (:data:`robustness.measures.ANCHORS`) of
:func:`robustness.potential_contact_robustness`, :func:`robustness.potential_grasp_robustness`
and :func:`robustness.analyze`, its PGR pruned by the same bounds as the paper's.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .distances import constraint_rows
from .errors import MissingDataError, RobustnessError
from .inner import solve_conic, solve_lp
from .maps import (
    STATES,
    composite_stiffness,
    contact_frames,
    contact_jacobian,
    contact_stiffness,
    grasp_matrix,
    internal_force_basis,
    is_immobilising,
    sigma_max,
    to_contact_frame,
    weighted_right_inverse,
)
from .measures import ANCHORS  # the names of the anchors, kept importable from here
from .snapshot import GraspSnapshot

__all__ = [
    "ANCHORS",
    "AnchoredResult",
    "anchored_pcr",
    "anchored_pgr",
    "preload",
    "preload_outside_fa",
    "MAX_ANCHORED_PGR_CONTACTS",
]

MAX_ANCHORED_PGR_CONTACTS = 8
"""Most contacts :func:`anchored_pgr` takes: it solves every one of the ``3^n`` states (6561) [-]."""


@dataclass(frozen=True)
class AnchoredResult:
    """An anchored measure.

    Attributes:
        value: The measure [in wrench-scale units, as PCR], or ``None`` when no state immobilises.
        states: The contact states of the maximum (all ``stick`` for PCR).
        y_star: The internal force of the maximum, in the state's basis of ``F_a``. Shape (m,) [N].
        forces: Contact-frame forces at the maximum. Shape (n, 3) [N].
        sigma_max: ``sigma_max(G_K^R)`` of that state [N per unit of scaled wrench].
        d_min: The smallest distance there [N].
        preload: ``p``, the internal part of the measured forces (contact frames). Shape (n, 3) [N].
        preload_outside_fa: ``|p - E E^T p|``, the preload no motor can change [N].
    """

    value: float | None
    states: tuple[str, ...]
    y_star: np.ndarray
    forces: np.ndarray
    sigma_max: float | None
    d_min: float | None
    preload: np.ndarray
    preload_outside_fa: float


class _Grasp:
    """The snapshot's maps in SI (contact frames), shared by every state."""

    def __init__(self, snapshot: GraspSnapshot, solver: str) -> None:
        if snapshot.max_force is None:
            raise MissingDataError("contacts[*].max_force", "anchored PCR/PGR")
        if solver not in ("socp", "lp"):
            raise RobustnessError(f"solver: got {solver!r}; allowed: ('socp', 'lp')")
        if solver == "lp" and snapshot.friction_model != "pyramidal":
            raise RobustnessError("solver: 'lp' needs friction_model 'pyramidal' (the elliptic cone is not linear)")
        self.snapshot, self.solver = snapshot, solver
        self.n = snapshot.n_contacts
        frames = contact_frames(np.asarray(snapshot.normals, dtype=float))
        self.G = grasp_matrix(np.asarray(snapshot.positions, dtype=float), frames, np.asarray(snapshot.reference_point))
        self.J = contact_jacobian(np.asarray(snapshot.hand_jacobian, dtype=float), frames)
        self.t = to_contact_frame(np.asarray(snapshot.forces, dtype=float), frames).reshape(-1)
        # The wrench given, or the one the measured forces balance (as the engine takes it).
        self.w = -self.G @ self.t if snapshot.wrench is None else np.asarray(snapshot.wrench, dtype=float)
        self.rows = constraint_rows(
            snapshot.friction, snapshot.max_force, snapshot.friction_model, snapshot.pyramid_sides
        )
        stick = np.zeros(self.n, dtype=np.int8)
        K = self.stiffness(stick)
        if not is_immobilising(self.G, K):
            self.p = self.e0 = None
            return
        GKR = weighted_right_inverse(self.G, K)
        self.p = self.t - GKR @ (self.G @ self.t)  # (I - G_K^R G) t
        self.e0 = np.linalg.lstsq(K, self.p, rcond=None)[0]  # pre-strain: K e0 = p
        E = internal_force_basis(self.G, K, self.J, GKR)
        self.p_outside = float(np.linalg.norm(self.p - E @ (E.T @ self.p)))

    def stiffness(self, codes: np.ndarray) -> np.ndarray:
        return composite_stiffness(
            contact_stiffness(self.snapshot.stiffness, codes), self.J, self.snapshot.joint_stiffness
        )

    def solve(self, codes: np.ndarray) -> tuple[float, float, np.ndarray, np.ndarray] | None:
        """State ``codes``: ``(value, sigma, y, t)`` of its inner problem at ``t0(C) + p_C + E(C) y``,
        or ``None`` when eq. 12 fails there."""
        K = self.stiffness(codes)
        if not is_immobilising(self.G, K):
            return None
        GKR = weighted_right_inverse(self.G, K)
        Ke = K @ self.e0
        t0 = -GKR @ self.w + Ke - GKR @ (self.G @ Ke)  # -G_K^R w + (I - G_K^R G) K e0
        E = internal_force_basis(self.G, K, self.J, GKR)
        applies = self.rows.applies(codes)
        solve = solve_lp if self.solver == "lp" else solve_conic
        d_min, y = solve(self.rows, applies, t0, E)
        sigma = sigma_max(GKR, self.snapshot.wrench_scale)
        return d_min / sigma, sigma, y, t0 + E @ y

    def result(self, best, codes: np.ndarray) -> AnchoredResult:
        empty = best is None
        value, sigma, y, t = (None, None, np.zeros(0), self.t) if empty else best
        return AnchoredResult(
            value=None if empty else float(value),
            states=tuple(STATES[c] for c in codes),
            y_star=np.asarray(y, dtype=float),
            forces=np.asarray(t, dtype=float).reshape(self.n, 3),
            sigma_max=None if empty else float(sigma),
            d_min=None if empty else float(value * sigma),
            preload=(np.zeros(3 * self.n) if self.p is None else self.p).reshape(self.n, 3),
            preload_outside_fa=0.0 if self.p is None else self.p_outside,
        )


def preload(snapshot: GraspSnapshot) -> np.ndarray | None:
    """``p = (I - G_K^R G) t``: the internal part of the measured forces, in contact frames
    (all sticking). Shape (n, 3) [N]; ``None`` when the grasp does not immobilise the object."""
    g = _Grasp(snapshot, "socp")
    return None if g.p is None else g.p.reshape(g.n, 3)


def preload_outside_fa(snapshot: GraspSnapshot) -> float | None:
    """``|p - E E^T p|``: the part of the preload no motor can change [N] (all sticking); ``None``
    when the grasp does not immobilise the object. No inner problem is solved."""
    g = _Grasp(snapshot, "socp")
    return None if g.p is None else g.p_outside


def anchored_pcr(snapshot: GraspSnapshot, *, solver: str = "socp") -> AnchoredResult:
    """PCR anchored at the measured forces: ``max_y d_min(t0 + p + E y) / sigma_max(G_K^R)``.

    Args:
        snapshot: The grasp (needs ``max_force``; without a ``wrench``, the one ``t`` balances).
        solver: "socp" (Clarabel, any friction model) or "lp" (pyramidal friction only).
    """
    g = _Grasp(snapshot, solver)
    codes = np.zeros(g.n, dtype=np.int8)
    return g.result(None if g.p is None else g.solve(codes), codes)


def anchored_pgr(snapshot: GraspSnapshot, *, solver: str = "socp") -> AnchoredResult:
    """PGR anchored at the measured forces: the best anchored PCR over the contact states of eq. 12.

    Every one of the ``3^n`` states is solved (at most :data:`MAX_ANCHORED_PGR_CONTACTS` contacts).
    """
    g = _Grasp(snapshot, solver)
    if g.n > MAX_ANCHORED_PGR_CONTACTS:
        raise RobustnessError(
            f"contacts: got {g.n}; anchored PGR solves every one of the 3^n states and accepts at most "
            f"{MAX_ANCHORED_PGR_CONTACTS} contacts"
        )
    best, best_codes = None, np.zeros(g.n, dtype=np.int8)
    if g.p is None:
        return g.result(None, best_codes)
    for state in itertools.product(range(3), repeat=g.n):
        codes = np.array(state, dtype=np.int8)
        r = g.solve(codes)
        if r is not None and (best is None or r[0] > best[0]):
            best, best_codes = r, codes
    return g.result(best, best_codes)
