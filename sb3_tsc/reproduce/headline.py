"""The headline comparison: every learner beside Max Pressure, fixed time and random on the same
test-demand draws, with 95 % confidence intervals over seeds.

A seed fixes the demand draw, so every controller of a seed faces the same vehicles; changes
against Max Pressure are therefore paired by seed: the per-seed change in percent, its mean and
its Student-t 95 % interval over seeds. The target is met when the intervals of the delay and
trip delay changes lie below zero and the mean throughput is at least 99 % of Max Pressure's.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from sb3_tsc.metrics import atomic_write_text, read_summary
from sb3_tsc.reproduce.runsets import Scale
from sb3_tsc.reproduce.tables import BASELINES, ci95, markdown_table, write_csv

SCHEMES = ("idql", "s2rl", "s2r2l")
QUANTITIES = (("mean_avg_delay_s", "delay (s)"), ("trip_delay_s", "trip delay (s)"), ("throughput_veh_h", "throughput (veh/h)"))
BASELINE = "max-pressure"
TARGET_SCHEME = "s2r2l"


def paired_change_pct(values: dict[str, float], baseline: dict[str, float]) -> tuple[float, float, float, int]:
    """Mean per-seed change ``100 (x - b) / b`` over the seeds both have, and its 95 % interval
    (``mean, low, high, count``)."""
    changes = [100.0 * (values[s] - baseline[s]) / baseline[s] for s in sorted(values) if s in baseline and baseline[s]]
    mean, half, n = ci95(changes)
    return mean, mean - half, mean + half, n


def seed_summaries(folder: Path) -> dict[str, dict[str, Any]]:
    """``seedN`` -> summary of every finished run under ``folder``."""
    out = {}
    for d in sorted(Path(folder).glob("seed*")):
        if (d / "summary.json").is_file():
            out[d.name] = read_summary(d / "summary.json")
    return out


def headline_rows(root: Path, configs: list[str]) -> list[dict[str, Any]]:
    """One row per baseline and per (config, scheme) with finished test runs."""
    groups: list[tuple[str, str, dict[str, dict[str, Any]]]] = []
    for c in BASELINES:
        groups.append(("-", c, seed_summaries(root / "testing" / "controllers" / c)))
    for config in configs:
        for s in SCHEMES:
            groups.append((config, s, seed_summaries(root / "testing" / config / s)))
    reference = dict(next((g for _c, name, g in groups if name == BASELINE), {}))
    rows = []
    for config, name, runs in groups:
        if not runs:
            continue
        row: dict[str, Any] = {"config": config, "controller": name, "seeds": len(runs)}
        for key, _label in QUANTITIES:
            row[key], row[f"{key}_ci95"], _n = ci95(r[key] for r in runs.values())
            mine = {s: float(r[key]) for s, r in runs.items()}
            base = {s: float(r[key]) for s, r in reference.items()}
            row[f"{key}_vs_mp_pct"], row[f"{key}_vs_mp_low"], row[f"{key}_vs_mp_high"], _n = paired_change_pct(mine, base)
        row["dropped"] = float(np.mean([r["dropped"] for r in runs.values()]))
        row["target_met"] = target_met(row) if name in SCHEMES else None
        rows.append(row)
    return rows


def target_met(row: dict[str, Any]) -> bool:
    """Delay and trip delay below Max Pressure's (whole interval of the paired change below 0) and
    throughput at least 99 % of MP's (mean paired change >= -1 %)."""
    return bool(row["mean_avg_delay_s_vs_mp_high"] < 0 and row["trip_delay_s_vs_mp_high"] < 0 and row["throughput_veh_h_vs_mp_pct"] >= -1.0)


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
    def interval(key: str) -> str:
        mean, lo, hi = row[f"{key}_vs_mp_pct"], row[f"{key}_vs_mp_low"], row[f"{key}_vs_mp_high"]
        if math.isnan(mean):
            return "n/a"
        return f"{mean:+.1f} [{lo:+.1f}, {hi:+.1f}]" if math.isfinite(lo) else f"{mean:+.1f}"

    out = {"config": row["config"], "controller": row["controller"], "seeds": row["seeds"], "dropped": f"{row['dropped']:.0f}"}
    for key, _label in QUANTITIES:
        half = row[f"{key}_ci95"]
        out[key] = f"{row[key]:.1f}" + (f" ± {half:.1f}" if math.isfinite(half) else "")
        out[f"{key}_vs_mp"] = "" if row["controller"] == BASELINE else interval(key)
    out["target_met"] = {True: "yes", False: "no", None: ""}[row["target_met"]]
    return out


def report_headline(root: Path, scale: Scale, configs: list[str]) -> list[Path]:
    """``testing/headline.csv`` and ``headline.md`` from the finished test runs of ``configs``."""
    rows = headline_rows(Path(root), configs)
    if not any(r["controller"] in SCHEMES for r in rows):
        return []
    out = Path(root) / "testing"
    written = [write_csv(out / "headline.csv", rows)]
    columns = [("config", "config"), ("controller", "controller"), ("seeds", "seeds")]
    columns += [(key, f"{label}, mean ± 95 % CI") for key, label in QUANTITIES]
    columns += [("dropped", "dropped")]
    columns += [(f"{key}_vs_mp", f"{label.split(' (')[0]} vs MP %, mean [95 % CI]") for key, label in QUANTITIES]
    columns += [("target_met", "target met")]
    lines = [
        "# Headline: test demand, every controller on the same demand draws",
        "",
        f"{scale.describe()}. Intervals are Student-t 95 % intervals over seeds; the changes against Max Pressure "
        "are paired by seed (the same vehicles). Target (S2R2L): delay and trip delay intervals below 0, throughput "
        "at least 99 % of Max Pressure's.",
        "",
        markdown_table([_display(r) for r in rows], columns),
    ]
    lines += [f"- {text}" for text in (ordering(rows, c) for c in configs) if text]
    path = out / "headline.md"
    atomic_write_text(path, "\n".join(lines) + "\n")
    return [*written, path]
