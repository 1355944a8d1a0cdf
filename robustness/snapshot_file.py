"""Reading grasp snapshot files: the hardened file reading and the packaged paper grasp.

:func:`load_snapshot` reads only a regular file of bounded size (never a FIFO, a device or a
socket, which could block or fill the memory), parses it with the strict JSON parser
(:mod:`robustness.strict_json`) and validates it as a :class:`~robustness.snapshot.GraspSnapshot`.
Writing is :meth:`GraspSnapshot.to_json <robustness.snapshot.GraspSnapshot.to_json>`.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from .errors import SnapshotError
from .snapshot import GraspSnapshot
from .strict_json import parse_strict_json

__all__ = ["MAX_FILE_BYTES", "load_snapshot", "paper_grasp_path"]

MAX_FILE_BYTES = 64 * 1024 * 1024
"""Largest snapshot file :func:`load_snapshot` reads [bytes] (64 MiB: a 14-contact grasp takes
a few kB; the cap keeps a wrong path, a device or a runaway file from filling the memory)."""


def load_snapshot(path: str | Path) -> GraspSnapshot:
    """Read a grasp snapshot JSON file.

    Only a regular file of at most :data:`MAX_FILE_BYTES` is read: the path is checked with
    ``stat`` before it is opened (a FIFO or a device is never opened, so ``/dev/zero`` or a pipe
    with no writer cannot block or fill the memory), opened non-blocking and checked again on
    the open descriptor. The JSON parser rejects ``NaN``/``Infinity``, numbers beyond the float
    range (``1e400``, a 400-digit integer) and keys given twice in one object, naming the field.

    Raises:
        SnapshotError: the file is missing, is not a regular file, is too large, is not JSON, or
            a field is invalid.
    """
    return GraspSnapshot.from_dict(parse_strict_json(_read_bounded(Path(path)), str(path)))


def paper_grasp_path() -> Path:
    """Path of the paper's reconstructed Instrumented Talon grasp shipped with the package."""
    return Path(__file__).parent / "data" / "paper_talon_grasp.json"


_FILE_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO, a named pipe"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _check_regular(st: os.stat_result, path: Path) -> None:
    if not stat.S_ISREG(st.st_mode):
        kind = next((name for test, name in _FILE_KINDS if test(st.st_mode)), "not a regular file")
        raise SnapshotError("(file)", str(path), f"must be a regular file (it is {kind})")


def _read_bounded(path: Path) -> str:
    """The text of a regular file of at most MAX_FILE_BYTES, never opening anything else."""
    cap = f"{MAX_FILE_BYTES // (1024 * 1024)} MB"
    try:
        st = os.stat(path)
    except (OSError, ValueError) as exn:
        reason = exn.strerror if isinstance(exn, OSError) else str(exn)
        raise SnapshotError("(file)", str(path), f"must be a readable file ({reason})") from exn
    _check_regular(st, path)
    if st.st_size > MAX_FILE_BYTES:
        raise SnapshotError("(file)", str(path), f"must be at most {cap} (it has {st.st_size} bytes)")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except OSError as exn:
        raise SnapshotError("(file)", str(path), f"must be a readable file ({exn.strerror})") from exn
    try:
        _check_regular(os.fstat(fd), path)  # the path may have been replaced between stat and open
        chunks, size = [], 0
        while size <= MAX_FILE_BYTES:
            chunk = os.read(fd, min(1 << 20, MAX_FILE_BYTES + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exn:
        raise SnapshotError("(file)", str(path), f"must be a readable file ({exn.strerror})") from exn
    finally:
        os.close(fd)
    if size > MAX_FILE_BYTES:
        raise SnapshotError("(file)", str(path), f"must be at most {cap} (it grew while being read)")
    data = b"".join(chunks)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exn:
        raise SnapshotError("(file)", str(path), f"must be UTF-8 JSON text (byte {exn.start} is not)") from exn
