"""Compile (or load from numba's cache) the kernels an analysis needs, before it is timed.

The first use of a kernel after installation compiles it (numba, tens of seconds for the
searches) and writes it to the cache of :mod:`robustness.jit`; later processes load it in
milliseconds. :func:`warm_kernels` analyses one grasp (the paper's by default) so that this
happens up front, and on a machine of two cores or more compiles the PGR search in a forked
child process while this one compiles CR and PCR: the two share no kernel of note, and the child
inherits what this process compiled before it forks (the grasp's preparation). The analysis at
the end then loads the search from the cache the child wrote. Where ``os.fork`` is missing, or
with ``processes=1``, everything compiles here, one kernel after the other.
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from . import kernels
from .engine import GraspModel
from .measures import analyze, contact_robustness, pgr_bounds, potential_contact_robustness
from .snapshot import GraspSnapshot
from .snapshot_file import load_snapshot, paper_grasp_path
from .tolerances import INNER_ATOL

__all__ = ["warm_kernels", "search_kernels"]


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def search_kernels(model: GraspModel) -> None:
    """Call the PGR search's kernels once on ``model`` (bounds, then the line search for at most
    one joint, else the visiting order and the scan), with the argument types PGR gives them."""
    ub, dmin, rmin = pgr_bounds(model)
    if model.q <= 1:
        kernels.line_search(ub, rmin, 0.0, model.kernel_data, INNER_ATOL)
        return
    order, lead = kernels.visiting_order(ub, 0.0, model.n)
    ranges = np.array([[0, lead], [lead, order.shape[0]]], dtype=np.int64)
    kernels.scan(order, ranges, np.array([0.0]), ub, rmin, dmin, model.kernel_data, INNER_ATOL)


def _search_child(model: GraspModel) -> int:
    """Fork a child that runs :func:`search_kernels` and exits (0 on success); its pid. The child
    never writes to the standard streams (a thread of this process may hold their locks)."""
    with warnings.catch_warnings():  # Python >= 3.12 warns of fork with threads: see above
        warnings.simplefilter("ignore", DeprecationWarning)
        pid = os.fork()
    if pid:
        return pid
    status = 1
    try:
        search_kernels(model)
        status = 0
    finally:
        os._exit(status)  # no clean-up: it is this process's to do


def warm_kernels(snapshot: GraspSnapshot | None = None, *, processes: int | None = None) -> None:
    """Analyse ``snapshot`` (default: the paper's grasp, :func:`paper_grasp_path`) once, so that
    every kernel :func:`robustness.analyze` runs on a grasp of its kind is compiled or loaded.

    Args:
        snapshot: The grasp (its numbers of contacts and joints choose the kernels).
        processes: At most this many processes compile (default: 2 if this process may run on
            two cores or more, else 1); see the module.
    """
    snap = load_snapshot(paper_grasp_path()) if snapshot is None else snapshot
    if processes is None:
        processes = 2 if _cores() >= 2 else 1
    model = GraspModel(snap)
    if processes >= 2 and hasattr(os, "fork") and model.rows is not None and model.compiled and model.n:
        model.kernel_data  # noqa: B018  (prepared before the fork: the child inherits it, compiled)
        pid = _search_child(model)
        try:
            contact_robustness(model)
            potential_contact_robustness(model)
        finally:
            os.waitpid(pid, 0)  # a failure there shows again below, compiled here
    analyze(snap)
