"""Process-wide settings for running the measures in a control loop.

The engine's linear algebra is made of many small matrix products. OpenBLAS spreads even those
over threads, and on a small machine whose other core is busy (a simulator, a recorder, a test
runner) a 90x18 by 18x729 product then waits for the busy core and takes many times longer than
on one thread, and so does PGR on the talon. The engine leaves the process's threads alone (a
library should); the project's applications (the ``talon`` command, scenario runs, the
benchmark) call :func:`single_threaded_blas` once, and a user calling the measures in a loop can
do the same.
"""

from __future__ import annotations

_limiter = None


def single_threaded_blas() -> None:
    """Limit the BLAS libraries loaded in this process to one thread (idempotent)."""
    global _limiter
    if _limiter is None:
        from threadpoolctl import threadpool_limits

        _limiter = threadpool_limits(limits=1, user_api="blas")
