"""Timing a call like :mod:`timeit`, each sample paired with one of the unit
(:class:`~talon.bench.clock.MjStepClock`)."""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .clock import MjStepClock

MIN_SAMPLE_NS = 2_000_000
"""Calls are grouped so that one timing sample lasts at least this long [ns]."""

MAX_NUMBER = 1000
"""Most calls grouped in one timing sample [-]."""


@dataclass(frozen=True)
class Timing:
    """Per-call wall times of a function [µs]: median, min and max over ``repeat`` samples; with
    a clock, each sample's ratio to the ``mj_step`` sample timed just before it, in physics steps."""

    median_us: float
    min_us: float
    max_us: float
    repeat: int
    number: int  # calls per sample
    steps: float | None = None  # median of the per-sample ratios [physics steps]
    unit_us: float | None = None  # median of the paired mj_step samples [µs]
    samples_us: tuple[float, ...] = ()
    unit_samples_us: tuple[float, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def timeit(
    fn: Callable[[], Any],
    *,
    repeat: int,
    warmup: int = 1,
    min_sample_ns: int = MIN_SAMPLE_NS,
    clock: MjStepClock | None = None,
) -> Timing:
    """Time ``fn()`` like :mod:`timeit`: ``warmup`` calls, then ``repeat`` samples, each of
    ``number`` calls (chosen so that a sample lasts ``min_sample_ns``); per-call statistics.

    With a ``clock``, one sample of the unit is timed just before each sample of ``fn``, and the
    figure in physics steps is the median of the per-sample ratios: the speed of this machine
    drifts (twofold within seconds, see the module docstring), so a unit timed minutes apart
    from the figure would divide it by a speed it did not run at."""
    if repeat < 1:
        raise ValueError(f"repeat must be >= 1, got {repeat}")
    for _ in range(warmup):
        fn()
    t0 = time.perf_counter_ns()
    fn()
    once = max(time.perf_counter_ns() - t0, 1)
    number = max(1, min(MAX_NUMBER, math.ceil(min_sample_ns / once))) if once < min_sample_ns else 1
    samples, units = [], []
    for _ in range(repeat):
        if clock is not None:
            units += clock.sample(1)
        t0 = time.perf_counter_ns()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter_ns() - t0) / number / 1e3)
    paired = clock is not None
    return Timing(
        statistics.median(samples),
        min(samples),
        max(samples),
        repeat,
        number,
        statistics.median(t / u for t, u in zip(samples, units, strict=True)) if paired else None,
        statistics.median(units) if paired else None,
        tuple(samples),
        tuple(units),
    )
