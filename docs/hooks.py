"""MkDocs hook: the parts of the documentation that are generated at build time.

A page asks for a generated block with a marker on a line of its own::

    <!-- generated: NAME [ARG ...] -->

and the hook replaces the line by the block's Markdown before the page is rendered:

- ``cli``: ``talon --help`` and ``talon COMMAND --help`` of every subcommand, from the real
  parser (:func:`talon.cli.build_parser`), so the reference cannot go stale;
- ``validate-overview DIR ...``, ``validate-grasps DIR``, ``validate-spearman DIR``,
  ``validate-run DIR``: the validation study's tables, from ``docs/validate/DIR/summary.json``;
- ``bench-figures``, ``bench-scaling``, ``bench-start``, ``bench-run``: the benchmark's tables,
  from ``docs/data/bench.json`` (what ``scripts/bench.py --json`` writes,
  :func:`talon.bench.report.build_report`).

A results file that does not exist gives "not measured yet", so the site builds without a
benchmark run. An unknown marker name, or a marker's wrong arguments, fails the build.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import tomllib
from pathlib import Path
from typing import Any

from mkdocs.exceptions import PluginError

MARKER = re.compile(r"^<!-- generated: ([a-z-]+)((?: [^ >]+)*) -->$", re.MULTILINE)
"""A generated block's marker: its name and its space-separated arguments."""

HELP_COLUMNS = "100"
"""Width argparse wraps the help text to [characters]."""

NOT_MEASURED = "*Not measured yet*"


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Replace every marker of the page by its generated block (mkdocs event)."""
    docs_dir = Path(config["docs_dir"])

    def generate(m: re.Match[str]) -> str:
        name, args = m.group(1), m.group(2).split()
        if name not in GENERATORS:
            raise PluginError(
                f"{page.file.src_path}: unknown generated block {name!r} (known: {', '.join(GENERATORS)})"
            )
        try:
            return GENERATORS[name](docs_dir, *args)
        except TypeError as exn:
            raise PluginError(f"{page.file.src_path}: generated block {name!r} with arguments {args}: {exn}") from exn

    return MARKER.sub(generate, markdown)


SPHINX_ROLE = re.compile(r":(?:class|func|meth|mod|attr|data|exc|obj|const):(<code>)~?")
"""A Sphinx role left in a docstring (``:class:`x```), as it renders: the role's name before the code."""


def on_page_content(html: str, page: Any, config: Any, files: Any) -> str:
    """Drop the Sphinx roles of the docstrings from the API reference (mkdocs event): the
    docstrings are written for both Sphinx and plain reading; here the code span stays."""
    if not page.file.src_uri.startswith("api/"):
        return html
    return SPHINX_ROLE.sub(r"\1", html)


# ---------------------------------------------------------------------------------------------
# The command line


def _help_of(parser: Any, argv: list[str]) -> str:
    """What ``talon ARGV --help`` prints (argparse's public API: the help action exits)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
        parser.parse_args([*argv, "--help"])
    return out.getvalue().rstrip()


def cli(docs_dir: Path) -> str:
    """``talon --help`` and each subcommand's ``--help``, each under a heading of its own."""
    from talon.cli import SUBCOMMANDS, build_parser

    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = HELP_COLUMNS
    try:
        parser = build_parser()
        blocks = ["## `talon`", "", "```text", _help_of(parser, []), "```", ""]
        for name in SUBCOMMANDS:
            text = _help_of(build_parser(), [name])
            if not text:  # the subcommand's module is not in this checkout
                continue
            blocks += [f"## `talon {name}`", "", "```text", text, "```", ""]
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old
    return "\n".join(blocks)


# ---------------------------------------------------------------------------------------------
# Formatting


def _g(x: Any, digits: int = 3) -> str:
    """A number to ``digits`` significant digits; ``—`` for none."""
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return f"{x:,}"
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return f"{x:.{digits}g}"


def _signed(x: float | None) -> str:
    return "—" if x is None else f"{x:+.2f}"


def _range(values: list[float | None], digits: int = 3) -> str:
    vs = [v for v in values if v is not None]
    if not vs:
        return "—"
    lo, hi = min(vs), max(vs)
    return _g(lo, digits) if _g(lo, digits) == _g(hi, digits) else f"{_g(lo, digits)}–{_g(hi, digits)}"


def _table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# The validation study (docs/validate/DIR/summary.json, talon.studies.validation.analysis)


def _summary(docs_dir: Path, name: str) -> dict[str, Any] | None:
    path = docs_dir / "validate" / name / "summary.json"
    if not path.is_file():
        return None
    return json.loads(path.read_text())


CR_ZERO = 1e-6
"""CR at or below this is zero to rounding (the study's ``prop1_atol``, when its summary has none)
[scaled wrench units]: such a grasp has no meaningful ``s_slip / CR``."""


def _cr_zero(s: dict[str, Any]) -> float:
    return (s.get("constants") or {}).get("prop1_atol", CR_ZERO)


def _slip_over_cr(s: dict[str, Any], g: dict[str, Any]) -> str:
    """``min_u s_slip / CR`` of a grasp; a dash where CR is zero to rounding."""
    if g["cr"] is None or g["cr"] <= _cr_zero(s):
        return "— (CR ≈ 0)"
    return _g(g["min_slip_over_cr"])


def _study_name(s: dict[str, Any], name: str) -> str:
    # A summary without ``contact_models`` predates that field: those runs were on `soft`, then
    # the scene's default (docs/validate/soft/).
    models = ", ".join(s.get("contact_models") or ["soft"])
    policy = ", ".join(s.get("grip_policies") or ["fixed"])
    directions = s["per_grasp"][0]["directions"] if s["per_grasp"] else 0
    return f"`{name}`: {models}, {policy} grip, {s['grasps']} × {directions}"


def validate_run(docs_dir: Path, name: str) -> str:
    """One line on a study's run: its size, seed and compute time."""
    s = _summary(docs_dir, name)
    if s is None:
        return f"{NOT_MEASURED} (no `docs/validate/{name}/summary.json`)."
    qs = s.get("quasi_static") or {}
    return (
        f"This run ({_study_name(s, name)}) has {s['ramps']} ramps plus {len(qs.get('ramps', []))} at half the rate, "
        f"directions seed {s.get('directions_seed')}, {s['compute_time_s'] / 60:.1f} min of compute "
        f"({s['wall_time_s'] / 60:.1f} min wall time); the ramp that strains the claims most (`worst.rrd`) is "
        f"direction {s['worst']['direction']} of `{s['worst']['grasp']}`."
    )


def validate_overview(docs_dir: Path, *names: str) -> str:
    """The studies side by side: each claim, how it fared."""
    if not names:
        raise TypeError("needs at least one study directory")
    studies = [(n, _summary(docs_dir, n)) for n in names]
    head = [""] + [f"`{n}`" if s is None else _study_name(s, n) for n, s in studies]

    def cell(s: dict[str, Any] | None, f: Any) -> str:
        return NOT_MEASURED if s is None else f(s)

    def prop1(s: dict[str, Any]) -> str:
        p = s["proposition_1"]
        return f"{'**holds**' if p['holds'] else '**fails**'}: {p['violations']} violations in {p['directions']}"

    def tightest(s: dict[str, Any]) -> str:
        zero = _cr_zero(s)
        ratios = [g["min_slip_over_cr"] for g in s["per_grasp"] if g["cr"] is not None and g["cr"] > zero]
        return _g(min((r for r in ratios if r is not None), default=None)) + " (grasps with CR > 0)"

    def pgr_safe(s: dict[str, Any]) -> str:
        p = s["pgr_safe"]
        ratios = [g["min_loss_over_pgr"] for g in s["per_grasp"]]
        return f"{p['grasps_with_pgr_below_every_loss']} of {p['grasps']} grasps; ratio {_range(ratios)}"

    def censored(s: dict[str, Any]) -> str:
        return f"{sum(g['loss_censored'] for g in s['per_grasp'])} of {s['ramps']}"

    def fd(s: dict[str, Any]) -> str:
        f = s["force_distribution"]
        return f"{_g(f['median_rel_error'], 2)} ({_g(f['max_rel_error'])}); undefined {f['undefined']}"

    def quasi(s: dict[str, Any]) -> str:
        q = s.get("quasi_static")
        if not q:
            return "—"
        word = "holds" if q["quasi_static"] else "fails"
        return f"{word}: largest change {100 * q['max_relative_change']:.1f} % (tolerance {100 * q['tolerance']:.0f} %)"

    def rho(target: str):
        def f(s: dict[str, Any]) -> str:
            sp = s["spearman"]
            return ", ".join(
                _signed((sp.get(m) or {}).get(target, {}).get("rho"))
                for m in ("cr", "pcr", "pgr", "epsilon_l1", "sigma_min_g")
            )

        return f

    rows = [
        ("Proposition 1 (`s_slip ≥ CR`)", prop1),
        ("tightest `min_u s_slip / CR`", tightest),
        ("PGR below every `s_loss`; `min_u s_loss / PGR`", pgr_safe),
        ("loss censored at the cap", censored),
        ("force distribution `δt = −G_K^R δw`: median relative error (max)", fd),
        ("quasi-static check (ramps at half the rate)", quasi),
        ("Spearman ρ with `min_u s_loss`: CR, PCR, PGR, ε, σ_min(G)", rho("min_s_loss_capped")),
        ("Spearman ρ with `min_u s_slip`: CR, PCR, PGR, ε, σ_min(G)", rho("min_s_slip_capped")),
    ]
    return _table(head, [[label] + [cell(s, f) for _, s in studies] for label, f in rows])


def validate_grasps(docs_dir: Path, name: str) -> str:
    """One row per grasp: the measures at ``s = 0`` and what the ramps found."""
    s = _summary(docs_dir, name)
    if s is None:
        return f"{NOT_MEASURED} (no `docs/validate/{name}/summary.json`).\n"
    head = [
        "grasp",
        "contacts",
        "CR",
        "PCR",
        "PGR",
        "ε (L1)",
        "σ_min(G)",
        "Prop. 1 violations",
        "min s_slip / CR",
        "min s_loss",
        "min s_loss / PGR",
        "loss censored",
        "FD error (median)",
    ]
    rows = [
        [
            f"`{g['grasp']}`",
            str(g["contacts"]),
            _g(g["cr"]),
            _g(g["pcr"]),
            _g(g["pgr"]),
            _g(g["epsilon_l1"]),
            _g(g["sigma_min_g"]),
            str(g["prop1_violations"]),
            _slip_over_cr(s, g),
            _g(g["min_s_loss"]),
            _g(g["min_loss_over_pgr"]),
            f"{g['loss_censored']}/{g['directions']}",
            _g(g["fd_rel_error_median"]),
        ]
        for g in s["per_grasp"]
    ]
    return _table(head, rows)


def validate_spearman(docs_dir: Path, name: str) -> str:
    """Spearman's rank correlation of each metric with the simulated limits, across the grasps."""
    s = _summary(docs_dir, name)
    if s is None:
        return f"{NOT_MEASURED} (no `docs/validate/{name}/summary.json`).\n"
    targets = ["min_s_loss_capped", "mean_s_loss_capped", "min_s_slip_capped", "mean_s_slip_capped"]
    head = ["metric", "min_u s_loss", "mean_u s_loss", "min_u s_slip", "mean_u s_slip"]
    rows = []
    for metric, by_target in s["spearman"].items():
        cells = []
        for t in targets:
            c = by_target.get(t) or {}
            cells.append("—" if c.get("rho") is None else f"{c['rho']:+.2f} (p = {_g(c['p'], 2)})")
        rows.append([f"`{metric}`", *cells])
    return _table(head, rows)


# ---------------------------------------------------------------------------------------------
# The benchmark (docs/data/bench.json, talon.bench.report.build_report)


def _bench(docs_dir: Path) -> dict[str, Any] | None:
    path = docs_dir / "data" / "bench.json"
    if not path.is_file():
        return None
    return json.loads(path.read_text())


def _target_texts(docs_dir: Path) -> dict[str, str]:
    """What each target figure measures, from the benchmark's own target file."""
    path = docs_dir.resolve().parent / "talon" / "bench" / "targets.toml"
    if not path.is_file():
        return {}
    return {t["key"]: t["measures"] for t in tomllib.loads(path.read_text()).get("target", [])}


def _no_bench() -> str:
    return (
        f"{NOT_MEASURED}: `docs/data/bench.json` is not in this checkout "
        "(`scripts/bench.py --json docs/data/bench.json` writes it).\n"
    )


def bench_run(docs_dir: Path) -> str:
    """Where and when the benchmark ran: its mode, the machine, the commit."""
    r = _bench(docs_dir)
    if r is None:
        return _no_bench()
    m, gi = r.get("machine") or {}, r.get("git") or {}
    versions = m.get("versions") or {}
    load = m.get("load_average_start")
    load_text = "" if not load else f", load average {load[0]:.1f} at the start"
    wall = r.get("bench_wall_s")
    commit = (gi.get("commit") or "?")[:10] + (" with uncommitted changes" if gi.get("dirty") else "")
    return (
        f"The figures below are the committed `docs/data/bench.json`: a {r['mode']} run at commit {commit}, "
        f"Python {m.get('python')}, numpy {m.get('numpy')}, MuJoCo {versions.get('mujoco')}, "
        f"Rerun {versions.get('rerun-sdk')}, {m.get('cpu_count')} CPUs "
        f"({m.get('cpu_model')}){load_text}; the whole run took {_g(wall)} s.\n"
    )


INFORMATION = (
    (
        "realtime_factor",
        "×",
        "simulated time over wall time of that run of paper-disturbances (> 1: faster than real time)",
    ),
    ("peak_rss_mb", "MiB", "the peak resident set size of that run's process"),
)
"""Figures of the report shown without a target: key, unit, what it is."""


def bench_figures(docs_dir: Path) -> str:
    """Every figure in physics steps and every target, with its microseconds and the unit beside it."""
    r = _bench(docs_dir)
    if r is None:
        return _no_bench()
    targets = r.get("targets") or {}
    texts = _target_texts(docs_dir)
    minima = r.get("steps_of_minima") or {}
    timings = r.get("timings") or {}
    paired = set(r.get("steps_paired") or [])
    rows = [
        ["`mj_step_us` (the unit)", "1 step", "", _g(r.get("mj_step_us")), "", "", "one `mj_step` of the soft scene"]
    ]
    step_keys = [k for k, v in r.items() if k.endswith("_steps") and (v is None or isinstance(v, (int, float)))]
    keys = list(dict.fromkeys([*step_keys, *targets]))
    for key in keys:
        t = targets.get(key)
        us_key = key[: -len("_steps")] + "_us" if key.endswith("_steps") else None
        us = None if us_key is None else r.get(us_key)
        t_min = None if us_key is None else (timings.get(us_key) or {}).get("min_us")
        us_text = "" if us is None else _g(us) + ("" if t_min is None else f"; min {_g(t_min)}")
        unit = "steps" if key.endswith("_steps") else ("" if t is None or t["unit"] == "-" else t["unit"])
        target = "" if t is None else f"{'≤' if t['comparison'] == '<=' else '≥'} {_g(t['limit'])} {unit}".rstrip()
        met = "" if t is None else ("✓" if t["met"] else ("✗" if t["measured"] else "not measured"))
        value = _g(r.get(key)) if r.get(key) is None else f"{_g(r.get(key))} {unit}".rstrip()
        if key in paired:
            value += " (paired)"
        rows.append([f"`{key}`", value, _g(minima.get(key)), us_text, target, met, texts.get(key, "")])
    for key, unit, what in INFORMATION:
        rows.append(
            [f"`{key}`", _g(r.get(key)) if r.get(key) is None else f"{_g(r.get(key))} {unit}", "", "", "", "", what]
        )
    head = ["figure", "value", "steps of minima", "µs (median; min)", "target", "met", "what it measures"]
    out = _table(head, rows)
    missed = r.get("targets_missed") or []
    out += f"\nTargets missed: {', '.join(f'`{k}`' for k in missed) if missed else 'none'}.\n"
    notes = r.get("notes") or {}
    if notes:
        out += "\nNotes of the run:\n\n" + "\n".join(f"- `{k}`: {v}" for k, v in notes.items()) + "\n"
    return out


def bench_start(docs_dir: Path) -> str:
    """Cold and warm start of the first command, beside the unit."""
    r = _bench(docs_dir)
    if r is None:
        return _no_bench()
    keys = ["cold_start_s", "warm_start_s", "mj_step_us"]
    if all(r.get(k) is None for k in keys[:2]):
        return f"{NOT_MEASURED}: the committed `bench.json` has no `cold_start_s` or `warm_start_s`.\n"
    units = {"cold_start_s": "s", "warm_start_s": "s", "mj_step_us": "µs"}
    return _table(["figure", "value"], [[f"`{k}`", f"{_g(r.get(k))} {units[k]}"] for k in keys])


def bench_scaling(docs_dir: Path) -> str:
    """PGR on seeded random grasps of 4–12 contacts and 1–3 joints (``pgr_scaling``)."""
    r = _bench(docs_dir)
    if r is None:
        return _no_bench()
    sc = r.get("pgr_scaling")
    if not sc:
        return f"{NOT_MEASURED}: the committed `bench.json` has no `pgr_scaling`.\n"
    head = [
        "contacts",
        "joints",
        "states",
        "median ms",
        "worst ms",
        "checked",
        "solved",
        "factored (largest fraction)",
        "grasps",
    ]
    rows = []
    for x in sc["rows"]:
        worst = _g(x.get("worst_ms"))
        if x.get("worst_is_lower_bound"):
            worst = "> " + worst
        rows.append(
            [
                str(x["n"]),
                str(x["q"]),
                _g(x["states_total"]),
                _g(x.get("median_ms")),
                worst,
                _g(x.get("states_checked_median")),
                _g(x.get("states_solved_median")),
                _g(x.get("factored_fraction_max")),
                f"{x.get('measured')}/{len(x.get('grasps', []))}",
            ]
        )
    return _table(head, rows)


def paper_sensing(docs_dir: Path) -> str:
    """The paper's experiment under ground truth and under the paper's sensing, beside the paper's
    numbers (from ``docs/data/paper-sensing.json``, written by ``scripts/paper_sensing.py``)."""
    path = docs_dir / "data" / "paper-sensing.json"
    if not path.is_file():
        return f"{NOT_MEASURED}: run `scripts/paper_sensing.py` (it writes `docs/data/paper-sensing.json`).\n"
    r = json.loads(path.read_text())
    paper = r["paper"]
    rows = [["paper (section 4)", _g(paper["pcr"]), _g(paper["pgr"], 4), f"≈ {_g(paper['pgr_over_pcr'])}", "—"]]
    for label, run in r["runs"].items():
        dips = ", ".join(f"{k} {v:+.3g}" for k, v in run["min_pgr_per_disturbance"].items())
        rest = [_g(run["pcr_rest"]), _g(run["pgr_rest"], 4), _g(run["pgr_over_pcr"])]
        rows.append([f"{label} (`{run['scenario']}`)", *rest, dips])
    head = ["run", "PCR at rest [N]", "PGR at rest [N]", "PGR/PCR", "least PGR under each disturbance [N]"]
    return _table(head, rows)


def hand_rows(result: dict[str, Any]) -> list[list[str]]:
    """The per-hand rows of ``scripts/bench.py --hands`` as table cells (shared with the README's test)."""
    rows = []
    for r in result["rows"]:
        if "error" in r:
            rows.append([f"`{r['hand']}`", "—", "—", "—", "—", "—", "—", "—", "—", r["error"]])
            continue
        speedup = r.get("pgr_exhaustive_speedup")
        rows.append(
            [f"`{r['hand']}`", str(r["n_contacts"]), str(r["n_joints"]), _g(r["internal_dim"]),
             _g(r["mj_step_us"]), _g(r["cr_steps"]), _g(r["pcr_steps"]), _g(r["pgr_steps"]),
             _g(r["monitor_step_steps"]), "—" if speedup is None else f"{speedup:.0f}×"]
        )  # fmt: skip
    return rows


HAND_HEAD = ["hand", "n", "q", "dim F_a", "mj_step [µs]", "CR", "PCR", "PGR", "monitored step", "exhaustive PGR"]
"""Columns of the per-hand table (CR to the monitored step in mj_step of the hand's own scene)."""


def hand_table(result: dict[str, Any]) -> str:
    """The per-hand table of a ``scripts/bench.py --hands`` result (the docs' and the README's)."""
    return _table(HAND_HEAD, hand_rows(result))


def bench_hands(docs_dir: Path) -> str:
    """The per-hand rows (``docs/data/bench-hands.json``, written by ``scripts/bench.py --hands``)."""
    path = docs_dir / "data" / "bench-hands.json"
    if not path.is_file():
        return f"{NOT_MEASURED}: run `scripts/bench.py --hands --json docs/data/bench-hands.json`.\n"
    return hand_table(json.loads(path.read_text()))


GENERATORS = {
    "cli": cli,
    "bench-hands": bench_hands,
    "paper-sensing": paper_sensing,
    "validate-run": validate_run,
    "validate-overview": validate_overview,
    "validate-grasps": validate_grasps,
    "validate-spearman": validate_spearman,
    "bench-run": bench_run,
    "bench-figures": bench_figures,
    "bench-start": bench_start,
    "bench-scaling": bench_scaling,
}
"""Marker name -> ``f(docs_dir, *args) -> Markdown``."""
