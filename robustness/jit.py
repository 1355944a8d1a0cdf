"""The decorators of the compiled kernels, and a disk cache that notices any change to them.

Numba's own cache judges each function by the file it is defined in, but a kernel's machine code
also holds the code of the kernels it calls in other files and the constants it reads from
:mod:`robustness.tolerances`. So every kernel here is cached under one stamp: a hash of every
kernel file (a module of this package or of its subpackages that imports this one, or numba's
``njit``), of this one
and of every module of the package they import from, transitively. Edit any of them and every
kernel is recompiled on its next use, with no manual step; the cache lives in
``robustness/__pycache__/kernels-<hash>`` (or under ``NUMBA_CACHE_DIR`` if that is set), and the
directories of other hashes are removed.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import shutil
from pathlib import Path

from numba import njit
from numba.core import caching, config

_PACKAGE = Path(__file__).resolve().parent
_RELATIVE_IMPORT = re.compile(r"^from (\.+)([\w.]*) import", re.MULTILINE)
_IMPORTS_JIT = re.compile(r"^(from \.+jit import|from numba import [\w, ]*\bnjit\b)", re.MULTILINE)
"""A kernel file: it imports this module's decorators, or numba's own (:mod:`robustness.scaling`)."""


def _module_file(path: Path, dots: str, name: str) -> Path:
    """The file of the module ``from <dots><name> import`` names in the file ``path``."""
    base = path.parent
    for _ in range(len(dots) - 1):
        base = base.parent
    target = base.joinpath(*name.split(".")) if name else base
    return target / "__init__.py" if target.is_dir() else target.with_suffix(".py")


def kernel_sources() -> tuple[Path, ...]:
    """The files whose change must recompile the kernels (see the module docstring), sorted."""
    texts = {p: p.read_text(encoding="utf-8") for p in _PACKAGE.rglob("*.py")}
    todo = [p for p, text in texts.items() if _IMPORTS_JIT.search(text)]
    todo.append(_PACKAGE / "jit.py")
    seen: set[Path] = set()
    while todo:
        path = todo.pop()
        if path in seen or path not in texts:
            continue
        seen.add(path)
        todo.extend(_module_file(path, dots, name) for dots, name in _RELATIVE_IMPORT.findall(texts[path]))
    return tuple(sorted(seen))


@functools.cache
def source_stamp() -> str:
    """SHA-256 of the kernel sources (names and contents), hex."""
    h = hashlib.sha256()
    for path in kernel_sources():
        h.update(str(path.relative_to(_PACKAGE)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


class _KernelCacheLocator(caching.InTreeCacheLocator):
    """Numba cache locator for the functions defined in this package (see the module docstring)."""

    def __init__(self, py_func, py_file):
        super().__init__(py_func, py_file)
        # Under NUMBA_CACHE_DIR, a folder of this package's own (named as it is), so that the stale
        # stamps removed below are never another copy's (a test's package holding this module).
        self._base = base = Path(config.CACHE_DIR) / _PACKAGE.name if config.CACHE_DIR else _PACKAGE / "__pycache__"
        self._cache_path = str(base / f"kernels-{source_stamp()[:16]}")

    def ensure_cache_path(self):
        fresh = not os.path.isdir(self._cache_path)
        super().ensure_cache_path()
        if fresh:  # the kernels of earlier sources are never loaded again
            for old in self._base.glob("kernels-*"):
                if str(old) != self._cache_path:
                    shutil.rmtree(old, ignore_errors=True)

    def get_source_stamp(self):
        return source_stamp()

    @classmethod
    def from_function(cls, py_func, py_file):
        if _PACKAGE not in Path(py_file).resolve().parents:
            return None  # another library's function: numba's own locators
        return super().from_function(py_func, py_file)


if _KernelCacheLocator not in caching.CacheImpl._locator_classes:
    caching.CacheImpl._locator_classes.insert(0, _KernelCacheLocator)

jit = njit(cache=True, nogil=True, error_model="numpy")
"""A compiled kernel: cached on disk, releases the GIL, numpy's error model (no exceptions)."""

inline = njit(cache=True, nogil=True, error_model="numpy", inline="always")
"""For small helpers called per row: inlined, so that no array argument is reference-counted per call."""
