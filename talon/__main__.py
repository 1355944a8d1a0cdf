"""``python -m talon``: the ``talon`` command line (:func:`talon.cli.main`)."""

import sys

from talon.cli import main

if __name__ == "__main__":
    sys.exit(main())
