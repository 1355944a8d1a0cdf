"""The optional libraries of the validation study: the ``study`` extra of the package.

The core install runs every command but ``talon validate``; the study also needs Dask (its
scheduling, :mod:`talon.studies.validation.schedule`) and matplotlib (its figures,
:mod:`talon.studies.validation.figures`). :func:`require_study_libraries` says in one line which
extra installs them.
"""

from __future__ import annotations

import importlib

from ..errors import TalonError

__all__ = ["STUDY_EXTRA", "STUDY_INSTALL", "STUDY_LIBRARIES", "MissingExtraError", "missing_study_libraries",
           "require_study_libraries"]  # fmt: skip

STUDY_EXTRA = "study"
"""Name of the extra (``[project.optional-dependencies]`` in pyproject.toml)."""

STUDY_INSTALL = f'pip install "talon-robustness[{STUDY_EXTRA}]" (in a checkout: pip install -e ".[{STUDY_EXTRA}]")'
"""How to install it."""

STUDY_LIBRARIES = (("dask", "dask.distributed"), ("matplotlib", "matplotlib"))
"""``(name, module)`` of each library the study imports: the name the error reports, the module
that must import."""


class MissingExtraError(TalonError):
    """A library of the ``study`` extra does not import.

    Attributes:
        field: ``"study extra"``.
        value: The names of the missing libraries.
        allowed: How to install them (:data:`STUDY_INSTALL`).
    """

    def __init__(self, missing: list[str]) -> None:
        self.field, self.value, self.allowed = "study extra", list(missing), STUDY_INSTALL
        Exception.__init__(
            self,
            f"the study needs its optional libraries (missing: {', '.join(missing)}); install them: {STUDY_INSTALL}",
        )


def missing_study_libraries() -> list[str]:
    """Names of the libraries of the extra that do not import (none: the extra is installed)."""
    missing = []
    for name, module in STUDY_LIBRARIES:
        try:
            importlib.import_module(module)
        except ImportError:
            missing.append(name)
    return missing


def require_study_libraries() -> None:
    """Raise :class:`MissingExtraError` unless every library of the extra imports."""
    missing = missing_study_libraries()
    if missing:
        raise MissingExtraError(missing)
