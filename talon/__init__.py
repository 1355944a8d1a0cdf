"""The Instrumented Talon in MuJoCo: simulation bridge, online monitor, recording and CLI.

This package owns every MuJoCo and Rerun call; the measures themselves live in
:mod:`robustness`. Importing :mod:`talon` is cheap: heavy modules load when used.
"""


def __getattr__(name: str) -> str:
    """``talon.__version__``: the installed distribution's version (read when first asked)."""
    if name == "__version__":
        from .cli import package_version

        return package_version()
    raise AttributeError(f"module 'talon' has no attribute {name!r}")
