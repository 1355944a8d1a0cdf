"""What a command says while numba compiles (the first run after installation or an upgrade).

The engine's kernels and the simulator's readouts are compiled by numba on their first use and
cached on disk; a later run loads them in a fraction of a second and this module says nothing.
When something does compile, :func:`compile_notice` prints a line to ``stream`` at once, the
moment numba starts (it listens to numba's ``numba:compile`` events), then, while compiling
lasts, the time so far and the function being compiled at least every :data:`TICK_S` (one
redrawn progress line on a terminal with ``bar``, else a line each time), and at the end how
long it took.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import IO

__all__ = ["TICK_S", "compile_notice", "CompileNotice"]

TICK_S = 1.0
"""Longest time between two words of the notice while numba compiles [s]."""

FIRST_LINE = "compiling the engine's kernels (first run after installation; numba caches them for the next runs)"
"""The notice's first line, printed when numba starts compiling."""


def _name(dispatcher) -> str:
    """``module.function`` of a numba dispatcher (its Python function's), or its repr."""
    fn = getattr(dispatcher, "py_func", None)
    if fn is None:
        return repr(dispatcher)
    return f"{fn.__module__}.{fn.__qualname__}".split(".<locals>")[0]


class CompileNotice:
    """A listener of numba's compile events that tells ``stream`` about them (see the module).

    Args:
        stream: Where the notice goes (``sys.stderr`` for a command).
        bar: How to say how long it has taken so far, at least every ``tick`` seconds: a redrawn
            progress line if ``stream`` is a terminal (tqdm), else a line each time.
        tick: See ``bar`` [s].
    """

    def __init__(self, stream: IO[str], *, bar: bool = True, tick: float = TICK_S) -> None:
        from numba.core.event import Listener

        self.stream, self.tick = stream, tick
        self.use_bar = bar
        self.started: float | None = None  # perf_counter of the first compile
        self.compiled = 0  # outermost functions compiled
        self._depth = 0
        self._current = ""
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._ticker: threading.Thread | None = None
        self._bar = None
        notice = self

        class _Listener(Listener):
            def on_start(self, event) -> None:
                notice._on_start(_name(event.data["dispatcher"]))

            def on_end(self, event) -> None:
                notice._on_end()

        self.listener = _Listener()

    # ------------------------------------------------------------------ events
    def _on_start(self, name: str) -> None:
        with self._lock:
            self._depth += 1
            if self._depth == 1:
                self._current = name
            if self.started is not None:
                return
            self.started = time.perf_counter()
            self._say(FIRST_LINE)
        self._ticker = threading.Thread(target=self._tick, name="compile-notice", daemon=True)
        self._ticker.start()

    def _on_end(self) -> None:
        with self._lock:
            self._depth -= 1
            if self._depth == 0:
                self.compiled += 1
                self._current = ""

    # ------------------------------------------------------------------ output
    def _say(self, line: str) -> None:
        print(line, file=self.stream, flush=True)

    def _status(self) -> str:
        took = time.perf_counter() - (self.started or time.perf_counter())
        what = f": {self._current}" if self._current else ""
        return f"  compiling, {took:.0f} s, {self.compiled} functions compiled{what}"

    def _tick(self) -> None:
        if self.use_bar and hasattr(self.stream, "isatty") and self.stream.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=None, file=self.stream, bar_format="{desc}", desc=self._status(), leave=False)
        while not self._stop.wait(self.tick):
            with self._lock:
                status = self._status()
                if self._bar is not None:
                    self._bar.set_description_str(status)  # redrawn at once
                else:
                    self._say(status)

    def close(self) -> None:
        """Stop the progress and, if anything compiled, print how long it took."""
        self._stop.set()
        if self._ticker is not None:
            self._ticker.join()
        if self._bar is not None:
            self._bar.close()
        if self.started is not None:
            took = time.perf_counter() - self.started
            self._say(f"compiled {self.compiled} functions in {took:.0f} s (cached: the next runs start in seconds)")


@contextmanager
def compile_notice(stream: IO[str] | None = None, *, bar: bool = True, tick: float = TICK_S) -> Iterator[CompileNotice]:
    """Tell ``stream`` (default ``sys.stderr``) about every numba compile inside the block (see the module)."""
    from numba.core import event

    notice = CompileNotice(sys.stderr if stream is None else stream, bar=bar, tick=tick)
    event.register("numba:compile", notice.listener)
    try:
        yield notice
    finally:
        event.unregister("numba:compile", notice.listener)
        notice.close()
