"""What Ctrl-C (SIGINT), SIGTERM and SIGHUP do: exit at once while starting, stop cleanly while running.

Two regimes, one signal set (:data:`STOP_SIGNALS`):

* **Start-up** (:func:`install_startup_guard`, called first thing by the ``talon`` command): until a
  run has opened its files, nothing needs closing, and the imports in progress (numpy, numba,
  MuJoCo) must not print a traceback. A stop signal prints one line and exits at once with status
  130 (``os._exit``: no exception unwinds through half-imported modules).
* **Run** (:func:`deferred`, around the loop and its teardown): a stop signal only sets
  :attr:`StopRequest.requested`; the loop finishes the step in progress, closes the recording and
  the JSON lines with everything buffered, and the caller prints the summary. The second signal
  does the same (two quick Ctrl-C, two SIGTERMs: still one clean stop). From the third on, the step
  in progress is abandoned at once (``KeyboardInterrupt``) unless the loop is writing its outputs
  or closing them (:attr:`StopRequest.protected`), which always complete.

Deferring also keeps the signal out of compiled code: a ``KeyboardInterrupt`` raised while a numba
kernel is on the stack surfaces as a ``SystemError`` instead.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator
from typing import Any

__all__ = [
    "ABORT_AT_SIGNAL",
    "EXIT_INTERRUPTED",
    "STOP_SIGNALS",
    "StopRequest",
    "deferred",
    "install_startup_guard",
    "restore",
]

EXIT_INTERRUPTED = 130
"""Exit status of an interrupted command (128 + SIGINT, as shells report Ctrl-C)."""

STOP_SIGNALS: tuple[signal.Signals, ...] = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)
)
"""The signals that stop a command: Ctrl-C, ``kill``, a closed terminal."""

ABORT_AT_SIGNAL = 3
"""The stop signal (counting from 1) from which the step in progress is abandoned at once [-]."""


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


Handlers = dict[int, Any]


def install_startup_guard(prog: str) -> Handlers:
    """Make every stop signal print ``<prog>: interrupted`` and exit with status 130 at once.

    For the start-up of a command (imports, parsing, building the simulation), when no output is
    open. Does nothing outside the main thread (signal handlers can only be set there).

    Returns:
        The handlers it replaced, for :func:`restore`.
    """
    if not _in_main_thread():
        return {}
    line = f"{prog}: interrupted\n".encode()

    def exit_now(signum: int, frame: Any) -> None:
        for stream in (sys.stdout, sys.stderr):  # what was printed before the signal stays printed
            with contextlib.suppress(Exception):
                stream.flush()
        with contextlib.suppress(Exception):
            os.write(2, line)
        os._exit(EXIT_INTERRUPTED)

    previous = {sig: signal.getsignal(sig) for sig in STOP_SIGNALS}
    for sig in STOP_SIGNALS:
        signal.signal(sig, exit_now)
    return previous


def restore(previous: Handlers) -> None:
    """Put back the handlers :func:`install_startup_guard` replaced."""
    if not _in_main_thread():
        return
    for sig, handler in previous.items():
        signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


class StopRequest:
    """The stop signals received while a run is in progress (see the module docstring).

    Attributes:
        count: Stop signals received so far [-].
        signal_name: Name of the first one (``"SIGINT"``, ...), ``None`` before any.
        protected: While true, even the third signal only counts (outputs are being written).
    """

    def __init__(self) -> None:
        self.count = 0
        self.signal_name: str | None = None
        self.protected = False

    @property
    def requested(self) -> bool:
        """True once a stop signal has arrived: finish the step and stop."""
        return self.count > 0

    def handle(self, signum: int, frame: Any) -> None:
        """The signal handler."""
        self.count += 1
        if self.signal_name is None:
            self.signal_name = signal.Signals(signum).name
        if self.count >= ABORT_AT_SIGNAL and not self.protected:
            raise KeyboardInterrupt


_active: StopRequest | None = None


@contextlib.contextmanager
def deferred() -> Iterator[StopRequest]:
    """Defer the stop signals for the duration of the block; yields the :class:`StopRequest`.

    Nested blocks share the outer block's request. Outside the main thread no handler can be
    installed: the request then never fires (the caller's own signal handling applies).
    """
    global _active
    if _active is not None:
        yield _active
        return
    request = StopRequest()
    if not _in_main_thread():
        yield request
        return
    previous = {sig: signal.getsignal(sig) for sig in STOP_SIGNALS}
    _active = request
    try:
        for sig in STOP_SIGNALS:
            signal.signal(sig, request.handle)
        yield request
    finally:
        _active = None
        for sig, handler in previous.items():
            signal.signal(sig, handler if handler is not None else signal.SIG_DFL)
