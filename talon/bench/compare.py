"""The monitored step of two source trees, timed interleaved in one process (the rule of issue 23).

A readability change lands unless the monitored step is more than 5 % slower than before it,
measured interleaved in one process against the code before it. :func:`compare_trees` does that
measurement:

1. The other tree's packages (:data:`PACKAGES`) and its ``models/`` are copied into a work
   directory under renamed top-level packages (``talon`` -> ``talon_ab`` ...), their absolute
   imports and dotted module names rewritten (:func:`rewrite_source`), so that both trees import
   side by side in this process. Its model lookup falls back to the copied ``models/`` beside the
   renamed packages (the name ``talon.models`` becomes ``talon_ab.models``, which is not installed).
   The work directory is named by a digest of what it holds and kept, so numba compiles the copy
   once (its cache lives in the work directory's ``__pycache__``).
2. Each tree runs ``paper-disturbances`` once to warm up (numba, MuJoCo, Rerun), then the two
   alternate: ``blocks`` runs each, A, B, A, B ... Each run goes through the tree's public entry
   point ``run_scenario(scenario, rrd_path=..., duration=..., progress=False)`` and gives the wall
   time per step of its loop (``RunSummary.wall_time / steps``), divided by the unit
   (:class:`~talon.bench.clock.MjStepClock`) timed just before that run: the monitored step in
   physics steps, as ``monitor_step_steps``.
3. The figure is the median over the pairs (A_i, B_i) of ``B_i / A_i``, with its spread.

A is the other tree (``--compare-tree``, the code before), B this tree (the code after): a ratio
above 1 means this tree's monitored step is slower.
"""

from __future__ import annotations

import hashlib
import importlib
import re
import shutil
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .clock import MjStepClock
from .config import REPO, SCENARIO, progress
from .machine import git_info

PACKAGES = ("talon", "robustness", "scenarios")
"""The top-level packages of a tree that are renamed in the copy."""

DATA_DIRS = ("models",)
"""Folders copied beside the renamed packages unchanged (the MJCF models)."""

SUFFIX = "_ab"
"""Appended to each renamed package (``talon`` -> ``talon_ab``)."""

FILE_SUFFIXES = ("xml", "json", "jsonl", "rrd", "csv", "md", "png", "stl", "obj", "msh", "py", "toml", "txt", "npz")
"""A dotted name followed by one of these is a file name (``talon.xml``), not a module: left alone."""

SKIPPED_SUFFIXES = (".pyc", ".nbi", ".nbc")
"""Files not copied (Python's and numba's caches)."""

WORK_ROOT = Path(tempfile.gettempdir()) / "talon-bench-compare"
"""Where the renamed copies are kept (one folder per digest of the copied sources)."""

DEFAULT_BLOCKS = 10
"""Runs of each tree, alternated, after the warm-up [-]."""

WARMUP_DURATION = 0.2
"""Simulated time of each tree's warm-up run [s]."""

UNIT_SAMPLES = 5
"""Samples of the unit timed just before each run [-]."""


def rewrite_source(text: str, names: tuple[str, ...] = PACKAGES, suffix: str = SUFFIX) -> str:
    """``text`` (Python source) with the absolute imports of ``names`` and their dotted module names
    (``talon.runner``, also inside strings such as ``"scenarios.hold"``) renamed to ``name + suffix``.

    Relative imports, attribute access (``self.talon.x``), paths (``models/talon.xml``), longer
    identifiers (``talon_scene``) and file names (``talon.xml``) are left alone.
    """
    alt = "|".join(re.escape(n) for n in names)
    files = "|".join(FILE_SUFFIXES)
    text = re.sub(rf"^(\s*)(import|from)(\s+)({alt})\b", rf"\1\2\3\4{suffix}", text, flags=re.M)
    return re.sub(rf"(?<![\w.\-/])({alt})\.(?!(?:{files})\b)(?=[A-Za-z_{{])", rf"\1{suffix}.", text)


def _sources(tree: Path) -> list[Path]:
    """The files of ``tree`` that the copy holds (relative paths, sorted): its packages and data
    folders, without caches (``__pycache__``, numba's index and data) and build metadata."""
    out = []
    for top in (*PACKAGES, *DATA_DIRS):
        for p in sorted((tree / top).rglob("*")):
            rel = p.relative_to(tree)
            skipped = any(part == "__pycache__" or part.endswith(".egg-info") for part in rel.parts)
            if p.is_file() and not skipped and p.suffix not in SKIPPED_SUFFIXES:
                out.append(rel)
    return out


def renamed_copy(tree: Path, work_root: Path = WORK_ROOT, suffix: str = SUFFIX) -> Path:
    """A folder holding ``tree``'s packages renamed (``talon`` -> ``talon_ab`` ...) and its
    ``models/``; kept between runs under a digest of the sources (so numba's cache stays valid).

    Raises:
        FileNotFoundError: ``tree`` lacks one of :data:`PACKAGES` or :data:`DATA_DIRS`.
    """
    tree = Path(tree).resolve()
    missing = [top for top in (*PACKAGES, *DATA_DIRS) if not (tree / top).is_dir()]
    if missing:
        raise FileNotFoundError(f"--compare-tree: {tree} has no {', '.join(missing)} folder")
    files = _sources(tree)
    digest = hashlib.sha256(suffix.encode())
    for rel in files:
        digest.update(str(rel).encode() + b"\0" + (tree / rel).read_bytes() + b"\0")
    dest = Path(work_root) / digest.hexdigest()[:20]
    if (dest / "COMPLETE").is_file():
        return dest
    Path(work_root).mkdir(parents=True, exist_ok=True)
    building = Path(tempfile.mkdtemp(prefix="building-", dir=work_root))
    for rel in files:
        top = rel.parts[0]
        out = building / (top + suffix if top in PACKAGES else top) / rel.relative_to(top)
        out.parent.mkdir(parents=True, exist_ok=True)
        if rel.suffix == ".py":
            out.write_text(rewrite_source((tree / rel).read_text(encoding="utf-8"), suffix=suffix), encoding="utf-8")
        else:
            shutil.copy2(tree / rel, out)
    (building / "SOURCE").write_text(f"{tree}\n", encoding="utf-8")
    (building / "COMPLETE").write_text("", encoding="utf-8")
    try:
        building.rename(dest)
    except OSError:  # another process built the same copy meanwhile
        shutil.rmtree(building, ignore_errors=True)
    return dest


@dataclass
class Tree:
    """One tree's public entry points: ``run_scenario`` and the scenario it runs."""

    label: str
    path: Path
    run_scenario: Any
    scenario: Any

    @classmethod
    def load(cls, label: str, path: Path, prefix: str = "") -> Tree:
        """The tree whose packages import as ``talon + prefix`` etc. (``prefix`` empty: this process's)."""
        runner = importlib.import_module(f"talon{prefix}.runner")
        scenarios = importlib.import_module(f"scenarios{prefix}")
        return cls(label, path, runner.run_scenario, scenarios.get_scenario(SCENARIO))

    def step_us(self, rrd: Path, duration: float | None) -> tuple[float, int]:
        """One run: the wall time per step of its loop [µs] and its steps."""
        s = self.run_scenario(self.scenario, rrd_path=str(rrd), duration=duration, progress=False)
        return 1e6 * s.wall_time / s.steps, s.steps


def compare_trees(
    other: Path,
    blocks: int = DEFAULT_BLOCKS,
    duration: float | None = None,
    work_root: Path = WORK_ROOT,
    this: Path = REPO,
) -> dict[str, Any]:
    """Time the monitored step of ``other`` (A) and of this process's tree (B) interleaved; the
    report (see the module docstring). ``duration``: simulated time of each run [s] (``None``:
    the scenario's)."""
    if blocks < 1:
        raise ValueError(f"--compare-blocks must be >= 1, got {blocks}")
    copy = renamed_copy(Path(other), work_root)
    if str(copy) not in sys.path:
        sys.path.append(str(copy))
    progress(f"compare: {other} as {', '.join(p + SUFFIX for p in PACKAGES)} (copy in {copy})")
    trees = (Tree.load("A", Path(other).resolve(), SUFFIX), Tree.load("B", Path(this).resolve()))
    clock = MjStepClock()
    clock.sample(UNIT_SAMPLES)
    runs: dict[str, list[dict[str, float]]] = {"A": [], "B": []}
    with tempfile.TemporaryDirectory(prefix="bench_compare_") as tmp:
        rrd = Path(tmp) / f"{SCENARIO}.rrd"
        for t in trees:  # numba compiles (or loads) the copy's kernels here
            progress(f"compare: warm-up of {t.label} ({t.path})")
            t.step_us(rrd, WARMUP_DURATION)
        for k in range(blocks):
            for t in trees:
                unit = statistics.median(clock.sample(UNIT_SAMPLES))
                t0 = time.perf_counter()
                us, steps = t.step_us(rrd, duration)
                wall = time.perf_counter() - t0
                runs[t.label].append({"step_us": us, "unit_us": unit, "steps": us / unit, "n": steps, "wall_s": wall})
            a, b = runs["A"][-1]["steps"], runs["B"][-1]["steps"]
            progress(f"compare: block {k + 1}/{blocks}: A {a:.2f}, B {b:.2f} steps, B/A {b / a:.3f}")
    return summarise(runs, other=trees[0].path, this=trees[1].path, duration=duration)


def summarise(runs: dict[str, list[dict[str, float]]], *, other: Path, this: Path, duration: float | None):
    """The comparison's report from the runs of A and B (in the order they ran)."""
    ratios = [b["steps"] / a["steps"] for a, b in zip(runs["A"], runs["B"], strict=True)]
    q = statistics.quantiles(ratios, n=4, method="inclusive") if len(ratios) >= 2 else [ratios[0]] * 3
    trees = {}
    for key, label, path in (("a", "A", other), ("b", "B", this)):
        steps = statistics.median(r["steps"] for r in runs[label])
        trees[key] = {"tree": str(path), "git": git_info(Path(path)), "steps_median": steps}
    return {
        "scenario": SCENARIO,
        **trees,
        "blocks": len(ratios),
        "duration_s": duration,
        "steps_per_run": sorted({int(r["n"]) for rs in runs.values() for r in rs}),
        "ratio_b_over_a_median": statistics.median(ratios),
        "ratio_b_over_a_min": min(ratios),
        "ratio_b_over_a_max": max(ratios),
        "ratio_b_over_a_quartiles": [q[0], q[2]],
        "ratios": ratios,
        "runs": runs,
    }


def format_compare(r: dict[str, Any]) -> str:
    """The comparison as a few lines of text."""
    lo, hi = r["ratio_b_over_a_quartiles"]
    what = "the scenario's duration" if r["duration_s"] is None else f"{r['duration_s']:g} s simulated"
    return "\n".join(
        [
            f"monitored step of {r['scenario']} ({what} per run, {r['blocks']} runs of each tree, alternated)",
            f"  A (before): {r['a']['tree']} @ {r['a']['git']['commit']}: median {r['a']['steps_median']:.3f} steps",
            f"  B (after):  {r['b']['tree']} @ {r['b']['git']['commit']}: median {r['b']['steps_median']:.3f} steps",
            f"  B / A: median {r['ratio_b_over_a_median']:.4f} of the per-block ratios (quartiles {lo:.4f} - {hi:.4f}, "
            f"range {r['ratio_b_over_a_min']:.4f} - {r['ratio_b_over_a_max']:.4f}); above 1: B is slower",
        ]
    )
