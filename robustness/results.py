"""Result objects of the measures: the value and its explanation.

``print(result)`` shows the short table ``talon analyze`` prints (:func:`format_analysis`, one
table for both); ``repr(result)`` is one line with the values.
"""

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


@dataclass(frozen=True, eq=False, repr=False)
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
        """The measure's rows of the ``talon analyze`` table (:func:`format_result`)."""
        return format_result(self)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(self._repr_items())})"

    def _repr_items(self) -> list[str]:
        if self.value is None:
            return ["value=None", f"reason={_short(self.reason)!r}"]
        b = "None" if self.binding is None else f"'contact {self.binding.contact} {self.binding.constraint}'"
        return [
            f"value={_g(self.value)}",
            f"d_min={_g(self.d_min)} N",
            f"binding={b}",
            f"sigma_max={_g(self.sigma_max)}",
        ]


@dataclass(frozen=True, eq=False, repr=False)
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

    def _repr_items(self) -> list[str]:
        items = super()._repr_items()
        return items if self.value is None else [*items, f"internal_dim={self.internal_dim}"]


@dataclass(frozen=True, eq=False, repr=False)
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

    def _repr_items(self) -> list[str]:
        items = super()._repr_items()
        if self.value is None:
            return items
        return [*items, f"states={_states(self.states)}", f"checked={self.states_checked}/{self.states_total}"]


@dataclass(frozen=True, eq=False, repr=False)
class GraspAnalysis:
    """CR, PCR and PGR of one snapshot. PCR/PGR are ``None`` when ``max_force`` is missing."""

    cr: CRResult
    pcr: PCRResult | None
    pgr: PGRResult | None
    n_contacts: int
    note: str | None = None

    def __str__(self) -> str:
        """The ``talon analyze`` table (:func:`format_analysis`)."""
        return format_analysis(self)

    def __repr__(self) -> str:
        items = [f"{r.name.lower()}={_g(r.value)}" for r in (self.cr, self.pcr, self.pgr) if r is not None]
        items.append(f"n={self.n_contacts} contacts")
        if self.pgr is not None and self.pgr.value is not None:
            items.append(f"states={_states(self.pgr.states)}")
        reason = self.cr.reason or self.note
        if reason:
            items.append(f"reason={_short(reason)!r}")
        return f"GraspAnalysis({', '.join(items)})"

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


# ---------------------------------------------------------------------- the table
_REPR_TEXT_CHARS = 60
"""Longest text (a reason, the list of states) a one-line repr shows before abbreviating [characters]."""

_TABLE_HEADER = f"{'measure':<8}{'value':>14}{'d_min [N]':>12}{'sigma_max':>12}  binding constraint"


def _fmt(x: float | None, spec: str = ".6g") -> str:
    return "—" if x is None or x != x else format(x, spec)


def _g(x: float | None) -> str:
    """A value in a repr: 4 significant digits, ``None`` for no value."""
    return "None" if x is None else format(x, ".4g")


def _short(text: str | None) -> str | None:
    if text is None or len(text) <= _REPR_TEXT_CHARS:
        return text
    return text[: _REPR_TEXT_CHARS - 3] + "..."


def _states(states: tuple[str, ...]) -> str:
    """The arg-max states in a repr: in contact order, or counted when the list is long."""
    listed = ",".join(states)
    if len(listed) <= _REPR_TEXT_CHARS:
        return listed
    return "/".join(f"{states.count(s)} {s}" for s in ("stick", "slip", "detach") if s in states)


def _measure_row(res: CRResult) -> str:
    b = "—" if res.binding is None else f"contact {res.binding.contact} {res.binding.constraint}"
    return f"{res.name:<8}{_fmt(res.value):>14}{_fmt(res.d_min, '.4g'):>12}{_fmt(res.sigma_max, '.4g'):>12}  {b}"


def _internal_line(pcr: PCRResult) -> str:
    y = [] if pcr.y_star is None else [round(float(v), 6) for v in pcr.y_star]
    return f"Controllable internal forces: dim F_a = {pcr.internal_dim}; {pcr.name} maximiser y* = {y}"


def _search_line(pgr: PGRResult) -> str:
    return (
        f"PGR search: {pgr.states_total} states, {pgr.states_checked} checked (eq. 12), "
        f"{pgr.states_feasible} feasible, {pgr.states_solved} inner problems solved"
    )


def _contact_rows(res: CRResult, states: tuple[str, ...] | None, forces: str) -> list[str]:
    """Per contact: the PGR state (when given), ``d_c``, ``d_f`` and ``|p|`` at ``res``'s forces
    (``forces`` names them)."""
    state_head = f"{'PGR state':>10}" if states is not None else ""
    lines = [f"{'contact':<8}{state_head}{'d_c':>10}{'d_f':>10}{'|p| [N]':>10}   ({forces})"]
    for i in range(res.forces.shape[0]):
        d = res.distances[i]
        norm = float((res.forces[i] ** 2).sum() ** 0.5)
        state = f"{states[i]:>10}" if states is not None else ""
        lines.append(f"{i:<8}{state}{_fmt(d[0], '.4g'):>10}{_fmt(d[1], '.4g'):>10}{norm:>10.4g}")
    return lines


def format_result(res: CRResult) -> str:
    """One measure as the ``talon analyze`` table shows it (``str(res)``).

    The table's heading and the measure's row; PCR and PGR add the internal-force line (their
    ``y*``), PGR the state search and the per-contact table of its arg-max states. A grasp that
    is not immobilised is one line naming why.
    """
    if res.value is None:
        return f"{res.name}: {res.reason}"
    lines = [_TABLE_HEADER, _measure_row(res)]
    if isinstance(res, PCRResult):
        lines += ["", _internal_line(res)]
    if isinstance(res, PGRResult):
        lines += [_search_line(res), "", *_contact_rows(res, res.states, "forces at PGR's y*")]
    elif not isinstance(res, PCRResult):
        lines += ["", *_contact_rows(res, None, "measured forces")]
    return "\n".join(lines)


def format_analysis(analysis: GraspAnalysis) -> str:
    """The ``talon analyze`` table of an analysis (``str(analysis)``; the command prints a line
    about the grasp before it and the classical metrics after it).

    The measures with their smallest constraint distance ``d_min`` [N], ``sigma_max`` and binding
    constraint; PCR's internal-force dimension and maximiser ``y*`` [N]; PGR's state search; per
    contact the PGR state and the distances ``d_c``, ``d_f`` [N] and force magnitude [N] at the
    measured forces. A grasp that is not immobilised is one line naming why.
    """
    cr, pcr, pgr = analysis.cr, analysis.pcr, analysis.pgr
    if not cr.immobilised:
        return f"Result: {cr.reason}"
    lines = [_TABLE_HEADER]
    lines += [_measure_row(res) for res in (cr, pcr, pgr) if res is not None]
    if analysis.note:
        lines.append(analysis.note)
    if pcr is not None:
        lines += ["", _internal_line(pcr)]
    if pgr is not None:
        lines += [_search_line(pgr), "", *_contact_rows(cr, pgr.states, "measured forces")]
    return "\n".join(lines)
