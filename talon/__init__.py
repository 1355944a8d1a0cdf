"""The Instrumented Talon in MuJoCo: simulation bridge, online monitor, recording and CLI.

This package owns every MuJoCo and Rerun call; the measures themselves live in
:mod:`robustness`. Importing :mod:`talon` is cheap: heavy modules load when used.
"""
