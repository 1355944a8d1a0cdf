#!/usr/bin/env python3
"""Where the unmet performance targets of issue 11 have their floor, measured: the command line of
:mod:`talon.bench.floors` (its docstring says what it measures).

Usage::

    .venv/bin/python scripts/floors.py                 # the talon (seconds)
    .venv/bin/python scripts/floors.py --n12 --json floors.json   # also 12 contacts, 1-3 joints (minutes)
"""

import sys

from talon.bench.floors import main

if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("floors.py: interrupted (nothing written)", file=sys.stderr)
        sys.exit(130)
