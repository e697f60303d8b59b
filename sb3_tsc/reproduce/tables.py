"""Numbers of the reproduced experiments: loading run outputs, mean and spread over seeds, and
percentage improvements over Max Pressure (thesis Tables 4 to 6)."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from sb3_tsc.metrics import atomic_write_text, read_summary

METRICS = [
    ("mean_avg_delay_s", "avg delay (s)"),
    ("mean_queue_veh", "queue (veh)"),
    ("mean_fuel_ml_s", "fuel (ml/s)"),
    ("throughput_veh_h", "throughput (veh/h)"),
    ("trip_delay_s", "trip delay (s)"),
    ("dropped", "dropped"),
    ("backlog_end", "backlog at end"),
]


BASELINES = ("max-pressure", "max-pressure-lane", "fixed-time", "random")
"""The rule-based controllers reported beside the learners (rows appear where their runs exist);
``max-pressure`` (the thesis's equations on edges) is the one changes are measured against."""

REFERENCE = Path(__file__).resolve().parents[2] / "experiments" / "reference"
"""The thesis's published numbers (Tables 4 to 6), as CSV."""


def thesis_table(name: str) -> dict[str, dict[str, str]]:
    """Rows of a thesis table by intersection (Tables 4, 5) or by ``controller@max_green`` (Table 6)."""
    path = REFERENCE / name
    if not path.is_file():
        return {}
    with path.open() as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}
    if "intersection" in rows[0]:
        return {r["intersection"]: r for r in rows}
    return {f"{r['controller']}@{float(r['max_green_s']):g}": r for r in rows}


def improvement_pct(baseline: float, value: float) -> float:
    """Reduction of ``value`` relative to ``baseline`` in percent (positive = better than baseline),
    as the thesis's "% Improvement" columns: (baseline - value) / baseline * 100."""
    if baseline == 0 or math.isnan(baseline) or math.isnan(value):
        return float("nan")
    return (baseline - value) / baseline * 100.0


def mean_spread(values: Iterable[float]) -> tuple[float, float, int]:
    """Mean, sample standard deviation (0 for a single value) and count, NaNs ignored."""
    vals = np.array([v for v in values if v is not None and not math.isnan(v)], dtype=float)
    if vals.size == 0:
        return float("nan"), float("nan"), 0
    return float(vals.mean()), float(vals.std(ddof=1)) if vals.size > 1 else 0.0, int(vals.size)


def ci95(values: Iterable[float]) -> tuple[float, float, int]:
    """Mean, half-width of the Student-t 95 % interval of the mean (nan below 2 values) and count."""
    from scipy import stats

    vals = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if vals.size == 0:
        return float("nan"), float("nan"), 0
    if vals.size < 2:
        return float(vals.mean()), float("nan"), 1
    half = float(stats.t.ppf(0.975, vals.size - 1) * vals.std(ddof=1) / math.sqrt(vals.size))
    return float(vals.mean()), half, int(vals.size)


def load_summaries(folders: Iterable[Path]) -> list[dict[str, Any]]:
    """The ``summary.json`` of every folder that has one."""
    out = []
    for folder in folders:
        path = Path(folder) / "summary.json"
        if path.is_file():
            out.append(read_summary(path))
    return out


def intersection_table(groups: dict[str, list[dict[str, Any]]], quantity: str, baseline: str = "max-pressure") -> list[dict[str, Any]]:
    """Per-intersection mean (over seeds) of ``delay_s`` or ``queue_veh`` for each group, plus a
    Network row, and the % improvement of every group over ``baseline`` (Tables 4 and 5).

    Parameters
    ----------
    groups:
        Column name -> run summaries (one per seed).
    quantity:
        ``delay_s`` (Table 4) or ``queue_veh`` (Table 5).
    """
    network_key = {"delay_s": "mean_avg_delay_s", "queue_veh": "mean_queue_veh"}[quantity]
    agents: list[str] = []
    for runs in groups.values():
        for run in runs:
            for a in run["intersections"]:
                if a not in agents:
                    agents.append(a)
    rows = []
    for agent in [*agents, "Network"]:
        row: dict[str, Any] = {"intersection": agent}
        for name, runs in groups.items():
            if agent == "Network":
                vals = [r[network_key] for r in runs]
            else:
                vals = [r["intersections"][agent][quantity] for r in runs if agent in r["intersections"]]
            row[name], row[f"{name}_sd"], _n = mean_spread(vals)
            row[f"{name}_ci95"] = ci95(vals)[1]
        for name in groups:
            if name != baseline and baseline in groups:
                row[f"{name}_vs_{baseline}_pct"] = improvement_pct(row[baseline], row[name])
        rows.append(row)
    return rows


def write_csv(path: Path, rows: list[dict[str, Any]]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns: list[str] = []
    for row in rows:
        for k in row:
            if k not in columns:
                columns.append(k)
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=columns)
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _cell(row.get(k)) for k in columns})
    atomic_write_text(path, text.getvalue())
    return path


def _cell(value: Any) -> Any:
    if isinstance(value, float):
        if math.isnan(value):
            return ""
        # small values (p-values) keep 4 significant digits rather than rounding to 0
        return round(value, 4) if value == 0 or abs(value) >= 1e-3 else float(f"{value:.4g}")
    return value


def markdown_table(rows: list[dict[str, Any]], columns: list[tuple[str, str]], digits: int = 1) -> str:
    """A Markdown table of ``rows`` with (key, header) ``columns``."""
    lines = ["| " + " | ".join(h for _k, h in columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        cells = []
        for key, _h in columns:
            v = row.get(key)
            if isinstance(v, float):
                cells.append("n/a" if math.isnan(v) else f"{v:.{digits}f}")
            else:
                cells.append("n/a" if v is None else str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def read_metrics_csv(path: Path) -> dict[str, np.ndarray]:
    """Columns of a run's ``metrics.csv`` as float arrays (empty cells as NaN)."""
    with Path(path).open() as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}
    return {k: np.array([float(r[k]) if r[k] != "" else np.nan for r in rows]) for k in rows[0]}


def read_episodes_csv(path: Path) -> dict[str, np.ndarray]:
    return read_metrics_csv(path)
