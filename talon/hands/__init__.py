"""The shipped hand descriptions (``*.toml``, package data; see :mod:`talon.hand`)."""
