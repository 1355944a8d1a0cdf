"""The MJCF models of the talon, shipped as the package data of ``talon.models``.

``pyproject.toml`` maps this folder to the package ``talon.models``, so that a wheel carries the
models and :mod:`talon.model` finds them with :mod:`importlib.resources` in any installation.
"""
