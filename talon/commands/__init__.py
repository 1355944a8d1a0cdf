"""Subcommands of the ``talon`` command line; each module has ``HELP``, ``configure`` and ``run``."""
