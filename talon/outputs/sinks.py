"""The outputs of a run opened together and closed together, whatever happens."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol

from ..step_record import StepRecord

__all__ = ["Sink", "Sinks"]


class Sink(Protocol):
    """An output of a run: takes each :class:`StepRecord`, then is closed once."""

    def write(self, record: StepRecord) -> None: ...

    def close(self) -> None: ...


class Sinks:
    """The outputs of a run, written together and closed together.

    :meth:`close` closes every sink even when some fail (a full disk under the recording still
    leaves the JSON lines complete), then raises the first failure.
    """

    def __init__(self, sinks: Iterable[Sink] = ()) -> None:
        self.sinks: list[Sink] = list(sinks)
        self._closed = False

    def add(self, sink: Sink) -> None:
        """One more output, closed with the others."""
        self.sinks.append(sink)

    def write(self, record: StepRecord) -> None:
        """Give the step to every sink, even when one fails (its error is raised after)."""
        first: BaseException | None = None
        for sink in self.sinks:
            try:
                sink.write(record)
            except Exception as exn:
                first = first or exn
        if first is not None:
            raise first

    def close(self) -> None:
        """Close every sink (each once); re-raise the first error after all are closed."""
        if self._closed:
            return
        self._closed = True
        first: BaseException | None = None
        for sink in self.sinks:
            try:
                sink.close()
            except Exception as exn:
                first = first or exn
        if first is not None:
            raise first

    def __enter__(self) -> Sinks:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
