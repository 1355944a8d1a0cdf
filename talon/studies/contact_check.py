"""Does the simulated contact physics obey the paper's stiffness model? The force-distribution check.

Every measure rests on one model (Prattichizzo, Salisbury & Bicchi, eq. 5): elasticity lumped in
springs at hard-finger point contacts with static friction, in series with the servo stiffness
of the joints, so that a disturbance ``δw`` on the object changes the contact forces by

    δt = -G_K^R δw,   G_K^R = K G^T (G K G^T)^-1,   K = K_s - K_s J (J^T K_s J + R_q)^-1 J^T K_s.

:func:`check_contacts` tests a contact model of the talon against it: for each disturbance (by
default ±2 N along and ±0.02 N·m about each world axis) it settles the grasp, takes the
snapshot (G, J, K_s and R_q as the bridge reports them), applies the disturbance as a constant
wrench at the block's centre of mass, and after each duration compares the change of the
per-pad forces, in the reference snapshot's contact frames, with ``-G_K^R δw``:

* ``error = ||δt - (-G_K^R δw)|| / ||G_K^R δw||``, over all pads' components;
* ``residual = ||G δt + δw|| / ||δw||``: how far the block is from rest (the measured change of
  the contact forces must balance the disturbance);
* the pads that touched at the reference and no longer do (a lost pad's force counts as zero).

The reference frames are the linearisation's: the measured change is ``R_i^T (f_i(t) - f_i(0))``
with ``R_i`` the frame of pad ``i`` at the snapshot, so that a contact frame turning with the
pad is not counted as a change of force.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from robustness import maps

from .. import loop
from ..errors import ConfigError
from ..model import DEFAULT_CONTACT_MODEL

if TYPE_CHECKING:
    from robustness.snapshot import GraspSnapshot

    from ..simulator import Simulator

__all__ = [
    "DEFAULT_FORCE",
    "DEFAULT_MOMENT",
    "DEFAULT_DURATIONS",
    "DEFAULT_SETTLE",
    "ERROR_TOL",
    "RESIDUAL_TOL",
    "CheckRow",
    "ContactCheck",
    "axis_disturbances",
    "predicted_force_change",
    "check_disturbance",
    "check_contacts",
]

DEFAULT_FORCE = 2.0
"""Magnitude of the force disturbances, along each axis [N] (a fifth of the block's weight)."""

DEFAULT_MOMENT = 0.02
"""Magnitude of the moment disturbances, about each axis [N·m]."""

DEFAULT_DURATIONS = (0.5, 5.0)
"""Times after the disturbance is applied at which the forces are compared [s]."""

DEFAULT_SETTLE = 1.0
"""Undisturbed settling before the reference snapshot [s]."""

ERROR_TOL = 0.10
"""Largest relative error of the force change for a row to pass [-] (issue 13's criterion)."""

RESIDUAL_TOL = 0.01
"""Largest equilibrium residual ``||G δt + δw|| / ||δw||`` for a row to pass [-]."""

_AXES = ("x", "y", "z")


def axis_disturbances(force: float = DEFAULT_FORCE, moment: float = DEFAULT_MOMENT) -> list[tuple[str, np.ndarray]]:
    """The twelve axis disturbances: ``(label, wrench)``, ``+Fx, -Fx, ..., +Mz, -Mz``.

    Args:
        force: Magnitude of the forces [N].
        moment: Magnitude of the moments [N·m].

    Returns:
        Labels and world-frame wrenches ``[fx, fy, fz, mx, my, mz]`` at the block's centre of mass.
    """
    out = []
    for k in range(6):
        for sign in (1.0, -1.0):
            w = np.zeros(6)
            w[k] = sign * (force if k < 3 else moment)
            out.append((f"{'+' if sign > 0 else '-'}{'FM'[k // 3]}{_AXES[k % 3]}", w))
    return out


def predicted_force_change(snapshot: GraspSnapshot, wrench: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``-G_K^R δw`` of a snapshot (the paper's eq. 5 with its own G, J, K_s and R_q), all sticking.

    Args:
        snapshot: A :class:`robustness.GraspSnapshot`.
        wrench: The disturbance ``δw`` about the snapshot's reference point. Shape (6,).

    Returns:
        ``(δt, G, frames)``: the predicted change of the contact-frame forces, shape (3n,) [N];
        the grasp matrix, shape (6, 3n); the contact frames, shape (n, 3, 3).
    """
    frames = maps.contact_frames(snapshot.normals)
    G = maps.grasp_matrix(snapshot.positions, frames, snapshot.reference_point)
    J = maps.contact_jacobian(snapshot.hand_jacobian, frames)
    K = maps.composite_stiffness(maps.contact_stiffness(snapshot.stiffness), J, snapshot.joint_stiffness)
    return -maps.weighted_right_inverse(G, K) @ np.asarray(wrench, dtype=float), G, frames


@dataclass(frozen=True)
class CheckRow:
    """One disturbance after one duration.

    Attributes:
        label: The disturbance, e.g. ``"+Fx"``.
        wrench: The disturbance ``δw``, world frame, at the block's centre. Shape (6,) [N, N·m].
        duration: Time since the disturbance was applied [s].
        error: ``||δt - δt_pred|| / ||δt_pred||`` [-].
        residual: ``||G δt + δw|| / ||δw||`` [-].
        lost: Names of the pads that touched at the reference and no longer do.
        measured: The measured change ``δt`` of the contact-frame forces. Shape (3n,) [N].
        predicted: ``-G_K^R δw``. Shape (3n,) [N].
    """

    label: str
    wrench: np.ndarray
    duration: float
    error: float
    residual: float
    lost: tuple[str, ...]
    measured: np.ndarray = field(repr=False)
    predicted: np.ndarray = field(repr=False)

    def passed(self, error_tol: float = ERROR_TOL, residual_tol: float = RESIDUAL_TOL) -> bool:
        """Within both tolerances and no pad lost."""
        return self.error <= error_tol and self.residual <= residual_tol and not self.lost


@dataclass(frozen=True)
class ContactCheck:
    """The check of one contact model: one :class:`CheckRow` per disturbance and duration."""

    contact_model: str
    settle: float
    durations: tuple[float, ...]
    rows: tuple[CheckRow, ...]

    @property
    def labels(self) -> list[str]:
        """The disturbances in the order checked."""
        return list(dict.fromkeys(r.label for r in self.rows))

    def row(self, label: str, duration: float) -> CheckRow:
        """The row of disturbance ``label`` after ``duration`` (one of :attr:`durations`)."""
        for r in self.rows:
            if r.label == label and r.duration == duration:
                return r
        raise KeyError((label, duration))

    def passed(self, error_tol: float = ERROR_TOL, residual_tol: float = RESIDUAL_TOL) -> bool:
        """Every row within the tolerances, no pad lost."""
        return all(r.passed(error_tol, residual_tol) for r in self.rows)

    def table(self) -> str:
        """The result as a text table: per disturbance, the error and residual at each duration."""
        heads = [f"error {d:g} s" for d in self.durations] + [f"residual {d:g} s" for d in self.durations]
        width = max(len(h) for h in heads)
        lines = [
            f"contact model '{self.contact_model}': settled {self.settle:g} s, then each disturbance held; "
            "error = |dt - (-G_K^R dw)| / |G_K^R dw|, residual = |G dt + dw| / |dw|",
            f"{'disturbance':<16}" + "".join(f"  {h:>{width}}" for h in heads) + "  lost pads",
        ]
        for label in self.labels:
            rows = [self.row(label, d) for d in self.durations]
            w = rows[0].wrench
            k = int(np.flatnonzero(w)[0]) if np.count_nonzero(w) == 1 else -1
            size = f"{abs(w[k]):g} {'N' if k < 3 else 'N·m'}" if k >= 0 else f"|w| {np.linalg.norm(w):g}"
            lost = sorted({name for r in rows for name in r.lost})
            cells = [f"{100 * r.error:.1f} %" for r in rows] + [f"{100 * r.residual:.2f} %" for r in rows]
            lines.append(
                f"{label + ' ' + size:<16}" + "".join(f"  {c:>{width}}" for c in cells) + f"  {', '.join(lost) or '-'}"
            )
        worst = max(self.rows, key=lambda r: r.error)
        verdict = "every row passes" if self.passed() else "NOT every row passes"
        lines.append(
            f"worst error {100 * worst.error:.1f} % ({worst.label} after {worst.duration:g} s); worst residual "
            f"{100 * max(r.residual for r in self.rows):.2f} %; {verdict} "
            f"(error <= {100 * ERROR_TOL:g} %, residual <= {100 * RESIDUAL_TOL:g} %, no pad lost)"
        )
        return "\n".join(lines)


def _durations(durations: Sequence[float]) -> tuple[float, ...]:
    try:
        out = tuple(float(d) for d in durations)
    except (TypeError, ValueError):
        raise ConfigError("durations", durations, "must be numbers of seconds > 0") from None
    if not out or not all(np.isfinite(d) and d > 0 for d in out):
        raise ConfigError("durations", list(durations), "must be one or more numbers of seconds > 0")
    return tuple(sorted(set(out)))


def check_disturbance(
    sim: Simulator,
    label: str,
    wrench: np.ndarray,
    durations: Sequence[float] = DEFAULT_DURATIONS,
    settle: float = DEFAULT_SETTLE,
) -> list[CheckRow]:
    """Settle ``sim``, apply ``wrench`` and compare the force change with ``-G_K^R δw`` after each duration.

    Args:
        sim: A freshly reset :class:`~talon.sim.TalonSim` (ground-truth sensor: the snapshot and
            the measured forces are the simulation's own).
        label: Name of the disturbance in the rows.
        wrench: The disturbance, world frame, at the block's centre of mass. Shape (6,) [N, N·m].
        durations: Times after the disturbance is applied [s].
        settle: Undisturbed settling before the reference snapshot [s].

    Returns:
        One :class:`CheckRow` per duration, in increasing duration.

    Raises:
        GraspLostError: the block fell out of the hand while settling or disturbed.
    """
    durations = _durations(durations)
    w = np.asarray(wrench, dtype=float)
    if w.shape != (6,) or not np.isfinite(w).all() or not np.any(w):
        raise ConfigError("wrench", wrench, "must be 6 finite numbers, not all zero [fx, fy, fz, mx, my, mz]")
    loop.settle(sim, settle)
    snap = sim.snapshot()
    predicted, G, frames = predicted_force_change(snap, w)
    reference = {c.index: c.force for c in sim.pad_contacts()}
    pads = list(reference)
    f0 = np.array([reference[i] for i in pads]).reshape(len(pads), 3)
    sim.set_disturbance(w)
    start = sim.time
    rows = []
    for duration in durations:
        loop.settle(sim, max(0.0, start + duration - sim.time))
        now = {c.index: c.force for c in sim.pad_contacts()}
        f = np.array([now.get(i, np.zeros(3)) for i in pads]).reshape(len(pads), 3)
        measured = maps.to_contact_frame(f - f0, frames).reshape(-1)
        rows.append(
            CheckRow(
                label=label,
                wrench=w.copy(),
                duration=duration,
                error=float(np.linalg.norm(measured - predicted) / np.linalg.norm(predicted)),
                residual=float(np.linalg.norm(G @ measured + w) / np.linalg.norm(w)),
                lost=tuple(sim.pad_names[i] for i in pads if i not in now),
                measured=measured,
                predicted=predicted,
            )
        )
    return rows


def check_contacts(
    contact_model: str = DEFAULT_CONTACT_MODEL,
    durations: Sequence[float] = DEFAULT_DURATIONS,
    *,
    force: float = DEFAULT_FORCE,
    moment: float = DEFAULT_MOMENT,
    settle: float = DEFAULT_SETTLE,
    disturbances: Sequence[tuple[str, np.ndarray]] | None = None,
    sim_factory: Callable[[], Simulator] | None = None,
    progress: Callable[[str], None] | None = None,
) -> ContactCheck:
    """The force-distribution check of a contact model (see the module docstring).

    Each disturbance runs on a fresh simulation (``sim_factory()``, by default
    ``TalonSim(contact_model=contact_model)``), so that the rows are independent.

    Args:
        contact_model: Name of the model (a key of :data:`talon.model.CONTACT_MODELS`); with
            ``sim_factory`` only the name reported.
        durations: Times after the disturbance is applied [s].
        force: Magnitude of the axis force disturbances [N].
        moment: Magnitude of the axis moment disturbances [N·m].
        settle: Undisturbed settling before each reference snapshot [s].
        disturbances: ``(label, wrench)`` pairs instead of the twelve axis ones.
        sim_factory: ``f() -> TalonSim``-like simulation with a ground-truth sensor.
        progress: Called with each disturbance's label before it runs.

    Returns:
        The :class:`ContactCheck`.

    Raises:
        ConfigError: an unknown model name or an invalid duration, magnitude or settle time.
        GraspLostError: the block fell out of the hand.
    """
    from ..model import CONTACT_MODELS

    if sim_factory is None and contact_model not in CONTACT_MODELS:
        raise ConfigError("contact_model", contact_model, f"must be one of: {', '.join(CONTACT_MODELS)}")
    for name, value, unit in (("force", force, "N"), ("moment", moment, "N·m"), ("settle", settle, "s")):
        if not (np.isfinite(value) and value > 0):
            raise ConfigError(name, value, f"must be a finite number > 0 {unit}")
    durations = _durations(durations)
    if sim_factory is None:
        from ..sim import TalonSim

        def sim_factory() -> Simulator:
            return TalonSim(contact_model=contact_model)

    items = list(disturbances) if disturbances is not None else axis_disturbances(force, moment)
    rows: list[CheckRow] = []
    for label, w in items:
        if progress is not None:
            progress(label)
        rows += check_disturbance(sim_factory(), label, w, durations, settle)
    return ContactCheck(contact_model=contact_model, settle=float(settle), durations=durations, rows=tuple(rows))
