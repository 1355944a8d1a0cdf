"""The readable report: the table printed to stdout."""

from __future__ import annotations

from typing import Any

from .clock import MJSTEP_PER_SAMPLE, MJSTEP_SCENE
from .report import STEP_FIGURES
from .targets import N12_TIME_KEYS, TARGETS


def _num(v: Any, spec: str = ".1f") -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if isinstance(v, float) and (abs(v) >= 1e6 or (v != 0 and abs(v) < 1e-3)):
        return format(v, ".3g")
    return format(v, spec)


def format_table(r: dict[str, Any]) -> str:
    """The readable report: the figures in physics steps with their targets and microseconds, the
    other figures, the scaling table, the machine."""
    tg = r["targets"]
    mj = r.get("mj_step") or {}
    lines = [f"scripts/bench.py ({r['mode']} run)", ""]
    lines.append(
        f"unit: mj_step_us = {_num(r.get('mj_step_us'), '.2f')} µs (median of {mj.get('samples', 0)} samples of "
        f"{mj.get('steps_per_sample', MJSTEP_PER_SAMPLE)} mj_step calls, {mj.get('scene', MJSTEP_SCENE.name)}; "
        f"start {_num(mj.get('median_start_us'), '.2f')}, end {_num(mj.get('median_end_us'), '.2f')} µs)"
    )
    if r.get("steps_paired"):
        lines.append("steps: over the unit timed beside each figure (paired samples), not over mj_step_us:")
        lines.append("  " + ", ".join(r["steps_paired"]))
    lines.append("")

    def mark_of(key: str) -> tuple[str, str]:
        if key not in tg:
            return "", ""
        t = tg[key]
        target = f"{'≤' if t['comparison'] == '<=' else '≥'} {t['limit']:g}"
        return target, "✓" if t["met"] else ("✗" if t["measured"] else "–")

    def lower(key: str, shown: str, v: Any) -> str:
        return "> " + shown if key in N12_TIME_KEYS and r.get("pgr_n12_is_lower_bound") and v is not None else shown

    head = f"{'figure':<28}{'steps':>12}{'(of minima)':>12}{'µs':>14}  {'target':>10}  met"
    lines += [head, "-" * len(head)]
    target_keys = [t.key for t in TARGETS]
    of_minima = r.get("steps_of_minima") or {}
    for key, us in STEP_FIGURES.items():
        target, mark = mark_of(key)
        lines.append(
            f"{key:<28}{lower(key, _num(r.get(key), '.2f'), r.get(key)):>12}{_num(of_minima.get(key), '.2f'):>12}"
            f"{lower(us, _num(r.get(us), '.1f'), r.get(us)):>14}  {target:>10}  {mark}"
        )
    for key in target_keys:
        if key in STEP_FIGURES:
            continue
        target, mark = mark_of(key)
        spec = ".4f" if key == "pgr_n12_factored_fraction" else ".2f"
        unit = tg[key]["unit"]
        lines.append(f"{key:<28}{_num(r.get(key), spec):>12}{'':>12}{unit:>14}  {target:>10}  {mark}")
    lines += ["", "information (microseconds and others)"]
    head = f"{'figure':<28}{'value':>14}{'(min)':>12}  {'unit':<5}"
    lines += [head, "-" * len(head)]

    def row(key: str, unit: str, spec: str = ".1f") -> None:
        v = r.get(key)
        t_min = r["timings"].get(key, {}).get("min_us")
        lo = "" if t_min is None else _num(t_min, spec)
        lines.append(f"{key:<28}{lower(key, _num(v, spec), v):>14}{lo:>12}  {unit:<5}")

    for label in ("talon", "paper"):
        for short in ("cr", "pcr", "pgr", "analyze"):
            row(f"{short}_{label}_us", "µs")
    row("naive_pgr_talon_us", "µs", ".0f")
    row("pgr_naive_agree", "")
    row("pgr_naive_rel_diff", "", ".2e")
    row("pgr_n12_ms", "ms")
    row("pgr_q8_over_q3", "x", ".1f")
    row("pgr_exact_small_n_agree", "")
    row("realtime_factor", "x", ".2f")
    row("realtime_sim_duration_s", "s", ".2f")
    row("realtime_wall_s", "s", ".2f")
    row("peak_rss_mb", "MiB")
    for kind in ("cold", "warm"):
        row(f"{kind}_start_s", "s", ".2f")
        row(f"{kind}_start_cpu_s", "s", ".2f")
        row(f"{kind}_start_peak_rss_mb", "MiB")
    if r.get("cold_start_s") is not None or r.get("warm_start_s") is not None:
        lines.append(f"  (start-up beside mj_step_us = {_num(r.get('mj_step_us'), '.2f')} µs)")
    rss = r.get("rss") or {}
    if rss.get("rss_at_end_mb") is not None:
        lines.append(
            f"memory run: {rss['scenario']}, {rss['sim_duration_s']:g} s simulated in {rss['loop_wall_s']:.0f} s, "
            f"RSS {rss['rss_at_warmup_mb']:.1f} MiB at {rss['warmup_s']:g} s -> {rss['rss_at_end_mb']:.1f} MiB at "
            f"the end (end to end {rss['end_to_end_mb_per_sim_min']:.3f} MiB/min)"
        )
    g = r.get("talon_grasp") or {}
    if g:
        lines += [
            "",
            f"talon grasp ({g['source']}): {g['n_contacts']} contacts, {g['n_joints']} joint(s), {g['joints']} joints; "
            f"CR {_num(g['cr'], '.4g')}, PCR {_num(g['pcr'], '.4g')}, PGR {_num(g['pgr'], '.4g')}; "
            f"PGR checked {g['states_checked']} / solved {g['states_solved']} of {g['states_total']} states",
        ]
    sc = r.get("pgr_scaling")
    if sc:
        lines += [
            "",
            "pgr_scaling (seeded random grasps; per (n, q): median and worst of the per-grasp medians)",
            f"{'n':>3}{'q':>3}{'states':>9}{'median ms':>12}{'worst ms':>12}{'checked':>10}{'solved':>9}"
            f"{'factored':>10}{'grasps':>8}{'reps':>6}  exact",
        ]
        for x in sc["rows"]:
            ex = [gr["exact_agree"] for gr in x["grasps"] if "exact_agree" in gr]
            exact = "" if not ex else ("✓" if all(ex) else "✗") + f" ({len(ex)})"
            errors = [gr for gr in x["grasps"] if gr.get("error")]
            worst = _num(x["worst_ms"], ".2f")
            if x["worst_is_lower_bound"]:
                worst = "> " + worst
            lines.append(
                f"{x['n']:>3}{x['q']:>3}{x['states_total']:>9}{_num(x['median_ms'], '.2f'):>12}{worst:>12}"
                f"{_num(x['states_checked_median'], '.0f'):>10}{_num(x['states_solved_median'], '.0f'):>9}"
                f"{_num(x.get('factored_fraction_max'), '.4f'):>10}"
                f"{x['measured']:>6}/{len(x['grasps'])}{_reps(x):>6}  {exact}"
                + (f"  errors: {len(errors)}" if errors else "")
            )
        for x in sc["rows"]:
            for gr in x["grasps"]:
                if gr.get("error"):
                    lines.append(f"  n={x['n']} q={x['q']} seed {gr['seed']}: {gr['error']}")
        lines.append(
            "reps: timed calls per grasp after one warm-up call; *: one call over the budget, timed cold; "
            "factored: largest fraction of the 3^n states factored"
        )
    missed = r["targets_missed"]
    lines += ["", "targets missed: " + (", ".join(missed) if missed else "none")]
    if r["targets_not_measured"]:
        lines.append("targets not measured: " + ", ".join(r["targets_not_measured"]))
    for k, v in r["notes"].items():
        lines.append(f"note {k}: {v}")
    m, gi = r["machine"], r["git"]
    lines += [
        "",
        f"machine: Python {m['python']}, numpy {m['numpy']}, {m['platform']}, {m['cpu_count']} CPUs "
        f"({m['cpu_model']}), OPENBLAS_CORETYPE={m['OPENBLAS_CORETYPE']}",
        f"load average (1, 5, 15 min): at start {_load(m.get('load_average_start'))}, "
        f"at end {_load(m.get('load_average'))}",
        f"git: {gi['commit']}" + (f" (+ uncommitted changes in {', '.join(gi['modified'])})" if gi["dirty"] else ""),
        f"benchmark wall time: {_num(r['bench_wall_s'], '.1f')} s",
    ]
    return "\n".join(lines)


def _reps(row: dict[str, Any]) -> str:
    """Fewest timed repetitions of a scaling row's grasps; ``*``: a single cold call (no warm-up)."""
    timed = [g for g in row["grasps"] if g.get("median_ms") is not None]
    if not timed:
        return "—"
    return f"{min(g['repeat'] for g in timed)}" + ("*" if any(not g["warm"] for g in timed) else "")


def _load(la: list[float] | None) -> str:
    return "—" if not la else " ".join(f"{x:.2f}" for x in la)
