"""``python -m talon.bench``: the benchmark (:mod:`talon.bench.cli`)."""

from talon.bench.cli import main

if __name__ == "__main__":  # importing the module (the docs, a test walking every module) runs nothing
    raise SystemExit(main())
