"""The headline comparison: every learner beside Max Pressure, fixed time and random on the same
test-demand draws, with 95 % confidence intervals over test seeds.

A test seed fixes the demand draw, so every controller of a seed faces the same vehicles; changes
against Max Pressure are therefore paired by seed folder (``seed7101`` of every controller): the
per-seed change in percent, its mean, its uncorrected Student-t 95 % interval and the two-sided
paired t-test of mean 0. The table makes many comparisons (every row but Max Pressure's, times
three quantities), so they are corrected as one family: Holm-adjusted p-values and
Bonferroni-simultaneous 95 % intervals. The target (S2R2L only) is judged on the simultaneous
intervals: those of the delay and trip delay changes below zero, and the mean throughput change
at least -1 %.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from sb3_tsc.metrics import atomic_write_text, read_summary
from sb3_tsc.reproduce.paired import change_cell, family_note, held_description, paired_changes, paired_family, seed_label, t_test
from sb3_tsc.reproduce.runsets import Scale
from sb3_tsc.reproduce.tables import BASELINES, ci95, markdown_table, write_csv

SCHEMES = ("idql", "s2rl", "s2r2l")
QUANTITIES = (("mean_avg_delay_s", "delay (s)"), ("trip_delay_s", "trip delay (s)"), ("throughput_veh_h", "throughput (veh/h)"))
EXTRA = (("mean_avg_delay_incl_entering_s", "delay incl. entering (s)"), ("entry_wait_over_limit_share", "entry wait over limit"))
"""Shown beside the compared quantities (means over seeds), not tested; older summaries lack them."""
BASELINE = "max-pressure"
TARGET_SCHEME = "s2r2l"
FAMILY = "every row but Max Pressure's x 3 quantities, those with at least 2 paired seeds"
THROUGHPUT_FLOOR_PCT = -1.0  # mean throughput at least 99 % of Max Pressure's


def paired_change_pct(values: dict[str, float], baseline: dict[str, float]) -> tuple[float, float, float, int]:
    """Mean per-seed change ``100 (x - b) / b`` over the seeds both have, and its uncorrected 95 %
    interval (``mean, low, high, count``).

    Parameters
    ----------
    values, baseline:
        Seed folder name -> value of the compared controller and of the baseline.
    """
    test = t_test(paired_changes(values, baseline).values())
    return test["pct"], test["low"], test["high"], int(test["n"])


def seed_summaries(folder: Path) -> dict[str, dict[str, Any]]:
    """``seedN`` -> summary of every finished run under ``folder``."""
    out = {}
    for d in sorted(Path(folder).glob("seed*")):
        if (d / "summary.json").is_file():
            out[d.name] = read_summary(d / "summary.json")
    return out


def mean_of(runs: dict[str, dict[str, Any]], key: str) -> tuple[float, float]:
    """Mean over seeds of a summary value and its 95 % half-width (NaN where summaries lack it)."""
    mean, half, _n = ci95(float(r.get(key, math.nan)) for r in runs.values())
    return mean, half


Group = tuple[str, str, dict[str, dict[str, Any]]]
"""(config or ``-``, controller, seed folder name -> summary) of one row."""


def headline_groups(root: Path, configs: list[str]) -> list[Group]:
    """The finished test runs of every baseline and every (config, scheme), by seed folder.

    Parameters
    ----------
    root:
        The results root (``testing/`` below it).
    configs:
        Training configurations whose learners are shown.
    """
    groups: list[Group] = [("-", c, seed_summaries(root / "testing" / "controllers" / c)) for c in BASELINES]
    groups += [(config, s, seed_summaries(root / "testing" / config / s)) for config in configs for s in SCHEMES]
    return [g for g in groups if g[2]]


def headline_rows(root: Path, configs: list[str]) -> list[dict[str, Any]]:
    """One row per baseline and per (config, scheme) with finished test runs (parameters as
    :func:`headline_groups`)."""
    return rows_of(headline_groups(root, configs))


def rows_of(groups: list[Group]) -> list[dict[str, Any]]:
    """The rows of ``groups``: every row but Max Pressure's compared with it seed by seed, the
    comparisons corrected over the whole table as one family."""
    reference = dict(next((g for _c, name, g in groups if name == BASELINE), {}))
    rows, compared = [], []
    for config, name, runs in groups:
        row: dict[str, Any] = {"config": config, "controller": name, "seeds": len(runs), "test_seeds": seed_label(runs)}
        for key, _label in (*QUANTITIES, *EXTRA):
            row[key], row[f"{key}_ci95"] = mean_of(runs, key)
        row["dropped"] = mean_of(runs, "dropped")[0]
        rows.append(row)
        if name != BASELINE:
            compared.append((row, runs))
    m = paired_family(compared, reference, [key for key, _label in QUANTITIES])
    for row, _runs in compared:
        row["family_size"] = m
    for row in rows:
        row["target_met"] = target_met(row) if row["controller"] == TARGET_SCHEME else None
    return rows


def target_met(row: dict[str, Any]) -> bool:
    """Delay and trip delay below Max Pressure's (the whole simultaneous interval of the paired
    change below 0) and the mean throughput change at least -1 %; not met without intervals."""
    return bool(
        row["mean_avg_delay_s_vs_mp_sim_high"] < 0
        and row["trip_delay_s_vs_mp_sim_high"] < 0
        and row["throughput_veh_h_vs_mp_pct"] >= THROUGHPUT_FLOOR_PCT
    )


def verdict(low: float, high: float) -> str:
    """What a simultaneous interval of a change against Max Pressure shows, and no more: a
    difference only where the whole interval lies on one side of 0."""
    if not (math.isfinite(low) and math.isfinite(high)):
        return "not established (fewer than 2 paired seeds)"
    if high < 0:
        return "lower than Max Pressure"
    if low > 0:
        return "higher than Max Pressure"
    return "not established (the interval holds 0)"


def claims(row: dict[str, Any]) -> str:
    """The sentence of one compared row (of :func:`rows_of`): each quantity's words come from
    :func:`verdict` of its simultaneous interval alone, so no sentence claims more than it shows."""
    parts = []
    for key, label in QUANTITIES:
        lo, hi = row[f"{key}_vs_mp_sim_low"], row[f"{key}_vs_mp_sim_high"]
        parts.append(f"{label.split(' (')[0]} {change_cell(row, key)}, {verdict(lo, hi)}")
    who = row["controller"] if row["config"] == "-" else f"{row['config']} {row['controller']}"
    seeds = f"test seed{'s' if row['seeds'] != 1 else ''} {row['test_seeds']}"
    text = f"{who} ({seeds}), changes in %: " + "; ".join(parts)
    if row.get("target_met") is not None:
        text += "; target " + ("met" if row["target_met"] else "not met")
    return text


def ordering(rows: list[dict[str, Any]], config: str) -> str | None:
    """Whether the thesis's ordering (S2R2L lowest mean delay, IDQL highest) holds for ``config``."""
    delay = {r["controller"]: r["mean_avg_delay_s"] for r in rows if r["config"] == config}
    if not all(s in delay for s in SCHEMES):
        return None
    ranked = sorted(SCHEMES, key=lambda s: delay[s])
    holds = ranked[0] == "s2r2l" and ranked[-1] == "idql"
    # as many decimals as it takes to show the order (a tie stays a tie: ``=``)
    distinct = len({delay[s] for s in ranked})
    digits = next((d for d in range(1, 7) if len({f"{delay[s]:.{d}f}" for s in ranked}) == distinct), 6)
    shown = [f"{s.upper()} {delay[s]:.{digits}f} s" for s in ranked]
    text = shown[0] + "".join((" = " if delay[a] == delay[b] else " < ") + t for a, b, t in zip(ranked, ranked[1:], shown[1:]))
    return f"config '{config}': {text}" + (" (the thesis's ordering holds)" if holds else " (the thesis's ordering does not hold)")


def _display(row: dict[str, Any]) -> dict[str, Any]:
    out = {k: row[k] for k in ("config", "controller", "seeds", "test_seeds")}
    out["dropped"] = f"{row['dropped']:.0f}" if math.isfinite(row["dropped"]) else "n/a"
    for key, _label in (*QUANTITIES, *EXTRA):
        mean, half = row[key], row[f"{key}_ci95"]
        digits = 3 if key == "entry_wait_over_limit_share" else 1
        out[key] = "n/a" if not math.isfinite(mean) else f"{mean:.{digits}f}" + (f" ± {half:.{digits}f}" if math.isfinite(half) else "")
    for key, _label in QUANTITIES:
        out[f"{key}_vs_mp"] = "" if row["controller"] == BASELINE else change_cell(row, key)
    out["target_met"] = {True: "yes", False: "no", None: ""}[row["target_met"]]
    return out


def report_headline(root: Path, scale: Scale, configs: list[str]) -> list[Path]:
    """``testing/headline.csv`` and ``headline.md`` from the finished test runs of ``configs``.

    Parameters
    ----------
    root:
        The results root.
    scale:
        The scale the runs were made at (named in the text, with the seeds the rows hold).
    configs:
        Training configurations whose learners are shown.
    """
    groups = headline_groups(Path(root), configs)
    rows = rows_of(groups)
    if not any(r["controller"] in SCHEMES for r in rows):
        return []
    out = Path(root) / "testing"
    written = [write_csv(out / "headline.csv", rows)]
    columns = [("config", "config"), ("controller", "controller"), ("seeds", "seeds"), ("test_seeds", "test seeds")]
    columns += [(key, f"{label}, mean ± 95 % CI") for key, label in QUANTITIES]
    columns += [(key, label) for key, label in EXTRA] + [("dropped", "dropped")]
    columns += [(f"{key}_vs_mp", f"{label.split(' (')[0]} vs MP %, mean [simultaneous 95 % CI]") for key, label in QUANTITIES]
    columns += [("target_met", "target met")]
    held = {seed for _config, _name, runs in groups for seed in runs}
    m = max((r.get("family_size", 0) for r in rows), default=0)
    lines = [
        "# Headline: test demand, every controller on the same demand draws",
        "",
        f"{held_description(scale, held)}. Means ± Student-t 95 % intervals over each row's test seeds. {family_note(m, FAMILY)} "
        "Target (S2R2L only): the simultaneous intervals of the delay and trip delay changes below 0, and the mean "
        "throughput change at least -1 % (99 % of Max Pressure's).",
        "",
        markdown_table([_display(r) for r in rows], columns),
    ]
    lines += [f"- {claims(r)}" for r in rows if r["controller"] != BASELINE]
    lines += [f"- order of the mean delays (means only, not a test), {text}" for text in (ordering(rows, c) for c in configs) if text]
    path = out / "headline.md"
    atomic_write_text(path, "\n".join(lines) + "\n")
    return [*written, path]

