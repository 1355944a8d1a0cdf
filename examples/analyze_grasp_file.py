"""Analyse a grasp snapshot file: print CR, PCR, PGR and the contacts PGR lets go of.

Shows :func:`robustness.load_snapshot` and :func:`robustness.analyze` on a JSON grasp file, and
how to read the result objects: each measure's value and binding constraint, and PGR's arg-max
contact states (the contacts it lets slip or detach to reach its value).

Usage::

    python examples/analyze_grasp_file.py [FILE]

FILE defaults to the paper's grasp shipped with the package
(``robustness/data/paper_talon_grasp.json``, also ``robustness.paper_grasp_path()``).
Exit status 1 when the grasp is not immobilised (the measures have no value).
"""

from __future__ import annotations

import sys

import robustness as rb


def main(argv: list[str]) -> int:
    path = argv[1] if len(argv) > 1 else rb.paper_grasp_path()
    snapshot = rb.load_snapshot(path)
    analysis = rb.analyze(snapshot)
    print(f"grasp: {path} ({snapshot.n_contacts} contacts, {snapshot.n_joints} joint(s))")
    if not analysis.cr.immobilised:
        print(f"not immobilised: {analysis.cr.reason}")
        return 1
    for result in (analysis.cr, analysis.pcr, analysis.pgr):
        if result is None:  # PCR and PGR need every contact's max_force
            continue
        print(f"{result.name:<3} = {result.value:.6g}   binding: {result.binding}")
    pgr = analysis.pgr
    if pgr is None:
        print(f"no PCR/PGR: {analysis.note}")
        return 0
    print("PGR's contact states: " + ", ".join(f"{i}:{s}" for i, s in enumerate(pgr.states)))
    released = [f"contact {i} ({s})" for i, s in enumerate(pgr.states) if s != "stick"]
    print("PGR lets go of: " + (", ".join(released) if released else "none (every contact sticks)"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
