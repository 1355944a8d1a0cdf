"""``python -m talon.bench``: the benchmark (:mod:`talon.bench.cli`)."""

from talon.bench.cli import main

raise SystemExit(main())
