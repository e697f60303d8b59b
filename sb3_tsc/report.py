"""Comparison tables of run summaries, as Markdown and CSV."""

from __future__ import annotations

import csv
import io
import math
from typing import Any

COMPARISON_COLUMNS: list[tuple[str, str, str]] = [
    ("controller", "controller", "{}"),
    ("mean_avg_delay_s", "avg delay (s)", "{:.1f}"),
    ("mean_queue_veh", "queue (veh)", "{:.1f}"),
    ("mean_fuel_ml_s", "fuel (ml/s)", "{:.1f}"),
    ("throughput_veh_h", "throughput (veh/h)", "{:.0f}"),
    ("trip_delay_s", "trip delay (s)", "{:.1f}"),
    ("arrived", "arrived", "{:d}"),
    ("dropped", "dropped", "{:d}"),
    ("backlog_end", "backlog at end", "{:d}"),
]


def _missing(value: Any) -> bool:
    """No value: None (null in a summary read back from JSON) or NaN (in a summary in memory)."""
    return value is None or (isinstance(value, float) and math.isnan(value))


def _fmt(fmt: str, value: Any) -> str:
    return "n/a" if _missing(value) else fmt.format(value)


def comparison_markdown(summaries: list[dict[str, Any]]) -> str:
    """A Markdown table with one row per run summary."""
    head = [label for _key, label, _fmt_ in COMPARISON_COLUMNS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in summaries:
        lines.append("| " + " | ".join(_fmt(f, s.get(k)) for k, _l, f in COMPARISON_COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def comparison_csv(summaries: list[dict[str, Any]]) -> str:
    """A CSV table with one row per run summary, raw values; a missing value is an empty cell (as in ``metrics.csv``)."""
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow([k for k, _l, _f in COMPARISON_COLUMNS])
    for s in summaries:
        writer.writerow(["" if _missing(s.get(k)) else s.get(k) for k, _l, _f in COMPARISON_COLUMNS])
    return buf.getvalue()


def comparison_text(summaries: list[dict[str, Any]]) -> str:
    """A plain aligned table for the terminal."""
    head = [label for _key, label, _fmt_ in COMPARISON_COLUMNS]
    rows = [[_fmt(f, s.get(k)) for k, _l, f in COMPARISON_COLUMNS] for s in summaries]
    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(head)]
    out = ["  ".join(h.rjust(w) for h, w in zip(head, widths))]
    out += ["  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join(out)
