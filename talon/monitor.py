"""The online monitor: CR, PCR and PGR of the grasp at every analysed control step.

The monitor is the bridge between a stream of grasp snapshots and the robustness engine. At
each analysed step it evaluates the three measures, passes the previous PGR arg-max contact
state to the next PGR call as a warm start (when the same pads are in contact), and scatters the
per-contact results onto the hand's fixed list of pads so that a recorder can keep one column
per pad even while contacts come and go.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "STATE_CODES",
    "STATE_DETACH",
    "STATE_DTYPE",
    "STATE_NONE",
    "STATE_SLIP",
    "STATE_STICK",
    "STATE_UNKNOWN",
    "Monitor",
    "MonitorSample",
    "period_steps",
]

STATE_DTYPE = np.int8
"""The one form of a pad's PGR state from the monitor to the recording's force arrows: a code
``STATE_*`` of this dtype (:attr:`MonitorSample.pad_state`, the recorder's buffers and the
arrows' colour lookup all hold it so). The engine's names (``"stick"``, ...) become codes once,
here (:data:`STATE_CODES`)."""

STATE_NONE = -1
"""Pad code: the pad is not in contact with the block."""
STATE_STICK = 0
"""Pad code: sticking contact in PGR's arg-max state."""
STATE_SLIP = 1
"""Pad code: slipping contact in PGR's arg-max state."""
STATE_DETACH = 2
"""Pad code: detached contact in PGR's arg-max state."""
STATE_UNKNOWN = 3
"""Pad code: in contact, but PGR has no arg-max state (grasp not immobilised, or not analysed)."""

STATE_CODES = {"stick": STATE_STICK, "slip": STATE_SLIP, "detach": STATE_DETACH}
"""PGR contact state name -> pad code."""

STATE_CACHE_SIZE = 4096
"""Arg-max states whose pad codes the monitor keeps (the cache is emptied when full) [-]."""

PERIOD_RTOL = 1e-9
"""Relative tolerance when converting an analysis period to a whole number of steps [-]."""


def period_steps(analysis_period: float | None, dt: float) -> int:
    """Whole number of control steps between two analyses (>= 1); ``None`` means every step.

    Args:
        analysis_period: Time between analyses [s], or ``None``.
        dt: Control step [s].
    """
    if analysis_period is None:
        return 1
    return max(1, int(math.floor(analysis_period / dt * (1.0 + PERIOD_RTOL))))


def _value(result: Any) -> float:
    v = getattr(result, "value", None)
    return float("nan") if v is None else float(v)


@dataclass(frozen=True, eq=False)
class MonitorSample:
    """The measures of one analysed step, with per-pad data on the hand's fixed pad list.

    Attributes:
        step: Control step index [-].
        t: Simulated time [s].
        cr, pcr, pgr: The measures, NaN when the grasp is not immobilised (or no contact).
        pad_index: Pad index of each snapshot contact. Shape (k,).
        pgr_states: PGR arg-max state of each snapshot contact ("stick"/"slip"/"detach"),
            empty when PGR has no value.
        pad_state: Code of each pad (``STATE_*``, :data:`STATE_DTYPE`), read-only. Shape (n_pads,).
        pad_normal_force: Sensed normal force of each pad, NaN when not in contact. Shape
            (n_pads,) [N].
        pad_distance: Distance to the nearest violated constraint (min of d_c, d_f) at the sensed
            force, NaN when not in contact. Shape (n_pads,) [N].
        pad_force_star: PGR's optimised force of each pad in the world frame, NaN where none.
            Shape (n_pads, 3) [N].
        y_star: PGR's maximiser (internal-force coordinates), empty when none. Shape (m,) [N].
        cr_result, pcr_result, pgr_result: The engine's full results (``None`` without contacts).
        reason: Why the measures are NaN, ``None`` when they are not.
        analysis_time: Wall time spent in the three measures [s].
        model: The :class:`robustness.GraspModel` the measures were evaluated on (``None`` with
            custom measures), for consumers that need the same maps (the grip controller).
    """

    step: int
    t: float
    cr: float
    pcr: float
    pgr: float
    pad_index: np.ndarray
    pgr_states: tuple[str, ...]
    pad_state: np.ndarray
    pad_normal_force: np.ndarray
    pad_distance: np.ndarray
    pad_force_star: np.ndarray
    y_star: np.ndarray
    cr_result: Any = None
    pcr_result: Any = None
    pgr_result: Any = None
    reason: str | None = None
    analysis_time: float = 0.0
    model: Any = None


class Monitor:
    """Evaluates CR, PCR and PGR on a stream of snapshots.

    Args:
        pad_names: The hand's pads, in a fixed order; a snapshot's contacts are mapped onto it.
        analysis_every: Analyse one step in this many (>= 1; 1 = every control step).
        measures: ``(cr, pcr, pgr)`` functions to use instead of the engine's (tests, studies).
            ``pgr`` must accept ``warm_start=``.
        anchor: Where the engine's PCR and PGR place the forces (:data:`robustness.ANCHORS`):
            ``model``, the paper's ``-G_K^R w + E y``; ``measured``, the measured forces plus
            ``E y`` (the preload kept; docs/measures.md). Not with ``measures``.
    """

    def __init__(
        self,
        pad_names: Sequence[str],
        *,
        analysis_every: int = 1,
        measures: tuple[Callable, Callable, Callable] | None = None,
        anchor: str = "model",
    ) -> None:
        from robustness import ANCHORS

        if anchor not in ANCHORS:
            raise ValueError(f"anchor: got {anchor!r}; allowed: {ANCHORS}")
        if measures is not None and anchor != "model":
            raise ValueError("anchor: only the engine's measures are anchored (measures= was given)")
        self.anchor = anchor
        if isinstance(analysis_every, bool) or int(analysis_every) != analysis_every or analysis_every < 1:
            raise ValueError(f"analysis_every: got {analysis_every!r}; must be an integer >= 1")
        self.pad_names = tuple(pad_names)
        self.analysis_every = int(analysis_every)
        self._prepare = None
        if measures is None:
            from robustness import (
                GraspModel,
                contact_robustness,
                potential_contact_robustness,
                potential_grasp_robustness,
            )

            measures = (contact_robustness, potential_contact_robustness, potential_grasp_robustness)
            if anchor != "model":
                import functools

                pcr, pgr = (functools.partial(f, anchor=anchor) for f in measures[1:])
                measures = (contact_robustness, pcr, pgr)
            self._prepare = GraspModel  # the three measures share one preparation per step
        self._cr, self._pcr, self._pgr = measures
        self._prev_pads: tuple[int, ...] | None = None
        self._prev_states: tuple[str, ...] | None = None
        self.previous_pgr: Any = None
        """The last analysed step's PGR result and its pads (``(pads, result)``), ``None`` after
        a step without contact or a :meth:`reset`: what a warm start of the next call can reuse."""
        self.n_analysed = 0
        self.n_warm = 0
        self.analysis_time = 0.0
        n = len(self.pad_names)
        self._none_state = np.full(n, STATE_NONE, dtype=STATE_DTYPE)
        self._none_state.flags.writeable = False  # the pad codes of a sample are read-only, whatever the case
        self._nan_pad = np.full(n, np.nan)
        self._nan_pad3 = np.full((n, 3), np.nan)
        self._all_pads = tuple(range(n))  # the common case: every pad touches, in pad order
        self._unknown_state = np.full(n, STATE_UNKNOWN, dtype=STATE_DTYPE)
        self._unknown_state.flags.writeable = False
        self._state_codes: dict[tuple[str, ...], np.ndarray] = {}  # arg-max states -> pad codes

    @property
    def n_pads(self) -> int:
        """Number of pads of the hand."""
        return len(self.pad_names)

    def due(self, step: int) -> bool:
        """True when ``step`` is an analysed step."""
        return step % self.analysis_every == 0

    def reset(self) -> None:
        """Forget the warm start (e.g. after a simulator reset)."""
        self._prev_pads = None
        self._prev_states = None
        self.previous_pgr = None

    def analyse(self, snap: Any, pad_index: Sequence[int], *, step: int, t: float) -> MonitorSample:
        """Evaluate the three measures on one snapshot.

        Args:
            snap: The step's :class:`robustness.GraspSnapshot` (``None`` when no pad touches).
            pad_index: Pad index of each snapshot contact, in snapshot order. Shape (k,).
            step: Control step index.
            t: Simulated time [s].
        """
        pads = pad_index
        if not (isinstance(pads, np.ndarray) and pads.dtype == np.int64 and pads.ndim == 1):
            pads = np.asarray(pad_index, dtype=np.int64).reshape(-1)
        nan = float("nan")
        if snap is None or snap.n_contacts == 0:
            self.reset()
            return MonitorSample(
                step,
                t,
                nan,
                nan,
                nan,
                pads,
                (),
                self._none_state,
                self._nan_pad.copy(),
                self._nan_pad.copy(),
                self._nan_pad3.copy(),
                np.zeros(0),
                reason="no contact",
            )
        k = pads.shape[0]
        if k != snap.n_contacts:
            raise ValueError(f"pad_index: got {k} pads for {snap.n_contacts} contacts")

        key = tuple(pads.tolist())
        warm = self._prev_states if key == self._prev_pads else None
        t0 = time.perf_counter()
        grasp = snap if self._prepare is None else self._prepare(snap)
        cr = self._cr(grasp)
        pcr = self._pcr(grasp)
        pgr = self._pgr(grasp, warm_start=warm)
        elapsed = time.perf_counter() - t0
        self.analysis_time += elapsed
        self.n_analysed += 1
        self.n_warm += warm is not None

        valued = pgr.value is not None
        states = tuple(pgr.states) if valued and pgr.states else ()
        self._prev_pads, self._prev_states = (key, states) if states else (None, None)
        self.previous_pgr = (key, pgr)

        # Per-contact data, then onto the pads: written in place when every pad touches in pad order.
        fn = np.einsum("ij,ij->i", snap.forces, snap.normals)
        dist = np.asarray(cr.distances, dtype=float)  # (k, 3): d_c, d_f, d_max
        d = np.fmin(dist[:, 0], dist[:, 1]) if dist.shape == (k, 3) else None  # fmin ignores a NaN
        code = self._codes(states) if states else None
        star = getattr(pgr, "forces_star_world", None)
        star = star if valued and star is not None and np.shape(star) == (k, 3) else None
        if key == self._all_pads:
            pad_fn = fn
            pad_d = self._nan_pad.copy() if d is None else d
            pad_state = self._unknown_state if code is None else code  # both read-only
            pad_star = self._nan_pad3.copy() if star is None else np.array(star, dtype=float)
        else:
            pad_fn = self._nan_pad.copy()
            pad_fn[pads] = fn
            pad_d = self._nan_pad.copy()
            if d is not None:
                pad_d[pads] = d
            pad_state = self._none_state.copy()
            pad_state[pads] = STATE_UNKNOWN if code is None else code
            pad_state.flags.writeable = False
            pad_star = self._nan_pad3.copy()
            if star is not None:
                pad_star[pads] = star
        y = getattr(pgr, "y_star", None)
        y_star = np.zeros(0) if (y is None or not valued) else np.asarray(y, dtype=float)
        reason = None if valued else (pgr.reason or "not immobilised")
        return MonitorSample(
            step,
            t,
            _value(cr),
            _value(pcr),
            _value(pgr),
            pads,
            states,
            pad_state,
            pad_fn,
            pad_d,
            pad_star,
            y_star,
            cr,
            pcr,
            pgr,
            reason,
            elapsed,
            None if self._prepare is None else grasp,
        )

    def _codes(self, states: tuple[str, ...]) -> np.ndarray:
        """Pad codes (``STATE_*``, :data:`STATE_DTYPE`) of an arg-max state; cached (a grasp has few arg-max states)."""
        code = self._state_codes.get(states)
        if code is None:
            if len(self._state_codes) >= STATE_CACHE_SIZE:
                self._state_codes.clear()
            code = np.array([STATE_CODES[s] for s in states], dtype=STATE_DTYPE)
            code.flags.writeable = False
            self._state_codes[states] = code
        return code
