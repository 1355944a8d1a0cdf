"""What the benchmark measures and how hard: the scenario, the settings of a run (:class:`Config`)
and the helpers every part of it shares (progress lines, relative differences)."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
"""The checkout the benchmark runs in (its git state is in the report; the children run here)."""

SCENARIO = "paper-disturbances"
"""Scenario of the real-time measurement (the paper's experiment)."""

TALON_SETTLE = 1.0
"""Simulated time the talon holds the block before its snapshot is taken [s]."""

RSS_SCENARIO = "hold"
"""Scenario of the memory measurement (issue 9)."""
RSS_DURATION = 600.0
"""Simulated duration of the memory measurement [s]."""
RSS_ANALYSIS_PERIOD = 0.01
"""Time between two analyses in the memory measurement [s]."""
RSS_WARMUP = 60.0
"""The memory growth is taken after this much simulated time [s]."""
RSS_SAMPLE_EVERY = 1.0
"""Simulated time between two samples of the resident set size [s]."""

QUICK_DURATION = 2.0
"""Simulated duration of the real-time run with ``--quick`` [s] (the full run: the scenario's)."""

AGREE_RTOL = 1e-8
"""Pruned and exhaustive PGR must agree to this relative difference [-]."""

REL_FLOOR = 1e-12
"""Denominator floor of the relative difference, so that two zeros agree [N / unit of sigma]."""

SCALING_CONTACTS = (4, 6, 8, 10, 12)
SCALING_JOINTS = (1, 2, 3)
EXACT_CHECK_CONTACTS = (4, 6)
"""Contact counts on which every random grasp's pruned PGR is checked against exhaustive."""


@dataclass(frozen=True)
class Config:
    """How hard to measure."""

    quick: bool
    repeat: int  # samples of the fast measures
    warmup: int
    naive_repeat: int
    seeds: int  # random grasps per (n, q)
    contacts: tuple[int, ...]
    scaling_repeat: dict[int, int]  # n -> samples
    exact_contacts: tuple[int, ...]
    realtime_duration: float | None  # None: the scenario's own
    mj_step_samples: int = 51  # timing samples of mj_step (each MJSTEP_PER_SAMPLE calls), at start and at end
    rss_duration: float | None = None  # simulated time of the memory run; None: not measured
    rss_warmup: float = RSS_WARMUP
    rss_sample_every: float = RSS_SAMPLE_EVERY

    @classmethod
    def make(cls, quick: bool) -> Config:
        if quick:
            return cls(True, 11, 2, 1, 1, (4, 6, 8, 10), {4: 5, 6: 5, 8: 3, 10: 3}, (4, 6), QUICK_DURATION, 21)
        return cls(
            False,
            51,
            3,
            3,
            3,
            SCALING_CONTACTS,
            {4: 9, 6: 9, 8: 7, 10: 5, 12: 3},
            EXACT_CHECK_CONTACTS,
            None,
            51,
            RSS_DURATION,
        )


def rel_diff(a: float | None, b: float | None) -> float | None:
    """``|a - b| / max(|a|, |b|, REL_FLOOR)``; 0 when both are ``None``, ``None`` when one is."""
    if a is None and b is None:
        return 0.0
    if a is None or b is None:
        return None
    return abs(a - b) / max(abs(a), abs(b), REL_FLOOR)


def progress(msg: str) -> None:
    print(f"[bench] {msg}", file=sys.stderr, flush=True)
