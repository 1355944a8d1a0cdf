"""Result objects of the measures: the value and its explanation."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from .distances import CONSTRAINT_NAMES


@dataclass(frozen=True)
class Binding:
    """The constraint closest to violation: contact index, constraint name, its distance [N]."""

    contact: int
    constraint: str  # "unilateral" | "friction" | "max_force"
    distance: float

    def __str__(self) -> str:
        return f"contact {self.contact} {self.constraint} ({self.distance:.4g} N)"


def _plain(value: Any) -> Any:
    """A result field as JSON: arrays as lists with NaN as null, a Binding as a dict, tuples as lists."""
    if isinstance(value, np.ndarray):
        return np.where(np.isnan(value), None, value).tolist() if value.dtype.kind == "f" else value.tolist()
    if isinstance(value, Binding):
        return vars(value).copy()
    return list(value) if isinstance(value, tuple) else value


@dataclass(frozen=True, eq=False)
class CRResult:
    """Contact robustness (eq. 6): ``CR = d_min(t) / sigma_max(G_K^R)`` at the measured forces.

    Attributes:
        value: CR [scaled wrench units; N per unit of sigma], or ``None`` if not immobilised.
        immobilised: Whether H1 / eq. 12 hold for the all-stick state.
        reason: Why there is no value (``None`` when there is one).
        sigma_max: ``sigma_max(G_K^R diag(s))``.
        d_min: Smallest constraint distance [N] (negative: a constraint is violated).
        binding: The constraint that gives ``d_min``.
        distances: ``(d_c, d_f, d_max)`` per contact, NaN where not applicable. Shape (n, 3) [N].
        forces: Contact-frame forces the distances are taken at. Shape (n, 3) [N].
    """

    value: float | None
    immobilised: bool
    reason: str | None
    sigma_max: float | None
    d_min: float | None
    binding: Binding | None
    distances: np.ndarray
    forces: np.ndarray

    name = "CR"

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dictionary of every attribute (also those of PCR and PGR)."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}

    def __str__(self) -> str:
        if self.value is None:
            return f"{self.name}: not immobilised ({self.reason})"
        return (
            f"{self.name} = {self.value:.6g} (d_min {self.d_min:.4g} N at {self.binding}, "
            f"sigma_max {self.sigma_max:.4g})"
        )


@dataclass(frozen=True, eq=False)
class PCRResult(CRResult):
    """Potential contact robustness (eq. 10): the best CR over controllable internal forces.

    ``PCR = max_y d_min(-G_K^R w + E y) / sigma_max(G_K^R)`` with the force limits included.

    Additional attributes:
        y_star: Maximiser (the internal-force setting to command). Shape (m,) [N].
        forces_star_world: Optimised forces ``t(y*)`` in world coordinates. Shape (n, 3) [N].
        internal_dim: ``m = dim F_a``.
    """

    y_star: np.ndarray | None = None
    forces_star_world: np.ndarray | None = None
    internal_dim: int = 0

    name = "PCR"


@dataclass(frozen=True, eq=False)
class PGRResult(PCRResult):
    """Potential grasp robustness (eq. 11-12): the best PCR over contact states.

    Additional attributes:
        states: Arg-max contact state per contact ("stick" / "slip" / "detach").
        states_total: ``3^n``.
        states_checked: States whose eq. 12 was actually tested (the rest were pruned by bounds).
        states_feasible: States found to pass eq. 12 among those checked (all of them with
            ``method="exhaustive"``).
        states_solved: Inner problems actually solved.
        states_factored: States whose ``G K G^T`` was formed and factored (at least
            ``states_checked``; the cost a bound that needs no factorisation saves).
    """

    states: tuple[str, ...] = ()
    states_total: int = 0
    states_checked: int = 0
    states_feasible: int = 0
    states_solved: int = 0
    states_factored: int = 0

    name = "PGR"


@dataclass(frozen=True, eq=False)
class GraspAnalysis:
    """CR, PCR and PGR of one snapshot. PCR/PGR are ``None`` when ``max_force`` is missing."""

    cr: CRResult
    pcr: PCRResult | None
    pgr: PGRResult | None
    n_contacts: int
    note: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """The analysis command's JSON object (see README)."""
        reason = self.cr.reason or self.note
        return {
            "cr": self.cr.value,
            "pcr": None if self.pcr is None else self.pcr.value,
            "pgr": None if self.pgr is None else self.pgr.value,
            "pgr_states": None if self.pgr is None or self.pgr.value is None else list(self.pgr.states),
            "sigma_max": self.cr.sigma_max,
            "internal_dim": None if self.pcr is None or self.pcr.value is None else self.pcr.internal_dim,
            "d_min": self.cr.d_min,
            "reason": reason,
            "n_contacts": self.n_contacts,
            "constraint_names": list(CONSTRAINT_NAMES),
            "details": {
                "cr": self.cr.to_dict(),
                "pcr": None if self.pcr is None else self.pcr.to_dict(),
                "pgr": None if self.pgr is None else self.pgr.to_dict(),
            },
        }
