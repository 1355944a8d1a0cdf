"""Checks of a run's output files before the run starts: writable, and no file named twice.

Light on purpose (standard library only): the command line runs them before its slow imports, so
that a bad ``--rrd`` or ``--jsonl`` is a one-line error at once rather than after the start-up.
A check leaves nothing behind: it tries a new file's folder with a probe file of another name,
removed at once (the missing directories it made stay; the run would make them anyway).
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Mapping
from pathlib import Path

__all__ = ["OutputProblem", "output_problems"]


class OutputProblem(tuple):
    """``(option, path, allowed)``: what is wrong with one output (a :class:`FieldError`'s parts)."""

    __slots__ = ()

    def __new__(cls, option: str, path: str, allowed: str) -> OutputProblem:
        return super().__new__(cls, (option, path, allowed))

    @property
    def message(self) -> str:
        """``option: got 'path'; allowed``, the project's one-line error format."""
        option, path, allowed = self
        return f"{option}: got {path!r}; {allowed}"


def _is_devnull(path: Path) -> bool:
    try:
        return os.path.samefile(path, os.devnull)
    except OSError:
        return False


def _why(exn: OSError) -> str:
    return exn.strerror or type(exn).__name__


def _writable(option: str, text: str) -> OutputProblem | None:
    """What stops ``text`` from being written as an output, or ``None``."""
    if text == "":
        return OutputProblem(option, text, "must be a file path")
    path = Path(text)
    try:
        st = path.stat()
    except FileNotFoundError:
        st = None
    except OSError as exn:  # e.g. a component of the path is a file: ENOTDIR
        return OutputProblem(option, text, f"must be a writable file path ({_why(exn)})")
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            return OutputProblem(option, text, "must be a file path, not a directory")
        if not stat.S_ISREG(st.st_mode):
            if _is_devnull(path):
                return None
            return OutputProblem(option, text, "must be a regular file (not a device, FIFO or socket)")
        try:  # append mode: neither truncates nor changes the file
            with path.open("ab"):
                pass
        except OSError as exn:
            return OutputProblem(option, text, f"must be a writable file ({_why(exn)})")
        return None
    parent = path.parent
    existing = parent
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if existing.exists() and not existing.is_dir():
        return OutputProblem(option, text, f"{existing} is not a directory")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        # A file of another name in the same folder: the output's own name never exists half-made.
        fd, probe = tempfile.mkstemp(dir=parent, prefix=f".{path.name}.", suffix=".check")
    except OSError as exn:
        return OutputProblem(option, text, f"must be a writable file path ({_why(exn)})")
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)
    return None


def _same(a: str, b: str) -> bool:
    pa, pb = Path(a), Path(b)
    if os.path.abspath(pa) == os.path.abspath(pb) or pa.resolve() == pb.resolve():
        return True
    try:
        return os.path.samefile(pa, pb)  # hard links, bind mounts
    except OSError:
        return False


def output_problems(outputs: Mapping[str, str | os.PathLike | None]) -> list[OutputProblem]:
    """Everything wrong with a run's outputs, in the order given; empty when all can be written.

    Args:
        outputs: Option name (``--rrd``) -> path, or ``None`` for an output not asked for.
    """
    given = [(option, os.fspath(path)) for option, path in outputs.items() if path is not None]
    problems = [p for p in (_writable(option, text) for option, text in given) if p is not None]
    for i, (option, text) in enumerate(given):
        for other, other_text in given[:i]:
            if _same(text, other_text) and not _is_devnull(Path(text)):
                problems.append(OutputProblem(option, text, f"must not be the same file as {other}"))
    return problems
