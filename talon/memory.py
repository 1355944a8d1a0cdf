"""How a run's memory grows with simulated time: a sink that samples the resident set size.

A run's memory should be flat once it has warmed up: everything that grows with simulated time
goes to a file. :class:`RssSampler` checks it. Give it to :func:`talon.runner.run_scenario` as an
extra sink; it reads the process's resident set size (RSS) every ``period`` of simulated time,
and :meth:`RssSampler.growth_per_minute` fits a straight line to the samples taken after the
warm-up: MiB gained per simulated minute.
"""

from __future__ import annotations

import resource
import sys

import numpy as np

from .step_record import StepRecord

__all__ = ["DEFAULT_WARMUP", "RssSampler", "rss_mib"]

MIB = 2**20
"""Bytes in a mebibyte."""

DEFAULT_WARMUP = 60.0
"""Simulated time before which the samples do not count towards the growth [s] (imports, first
allocations, the first recording batches)."""


def rss_mib() -> float:
    """The process's resident set size now [MiB] (its peak where ``/proc`` is missing)."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024 / MIB
    except OSError:
        pass
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux, bytes on macOS
    return peak / MIB if sys.platform == "darwin" else peak * 1024 / MIB


class RssSampler:
    """A run's sink that samples the RSS every ``period`` of simulated time.

    Args:
        period: Simulated time between two samples [s].

    Attributes:
        times: Simulated time of each sample [s].
        rss: RSS at each sample [MiB].
    """

    def __init__(self, period: float = 5.0) -> None:
        if not period > 0:
            raise ValueError(f"period: got {period!r}; must be > 0 s")
        self.period = float(period)
        self.times: list[float] = []
        self.rss: list[float] = []
        self._next = 0.0

    def write(self, record: StepRecord) -> None:
        if record.t >= self._next:
            self.times.append(float(record.t))
            self.rss.append(rss_mib())
            self._next = record.t + self.period

    def close(self) -> None:
        pass

    def growth_per_minute(self, warmup: float = DEFAULT_WARMUP) -> float:
        """Least-squares slope of RSS against simulated time after ``warmup`` [MiB per simulated minute].

        Raises:
            ValueError: fewer than three samples after the warm-up.
        """
        t = np.asarray(self.times)
        keep = t >= warmup
        if keep.sum() < 3:
            raise ValueError(f"warmup: got {warmup!r} s; leaves {int(keep.sum())} samples, needs 3 (run longer)")
        slope = np.polyfit(t[keep], np.asarray(self.rss)[keep], 1)[0]  # MiB/s
        return float(slope * 60.0)
