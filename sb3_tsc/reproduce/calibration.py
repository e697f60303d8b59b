"""How to read the grid's demand (Table 1): a Max Pressure only study beside the thesis's MP columns.

Table 1 gives one probability p for every permitted OD pair, released "randomly with the
probability of p each second". Read per OD pair, the test schedule asks 52 p vehicles per second
of the grid (13 veh/s in the 0.25 period), far more than its 8 entrances take, and most vehicles
never enter. The study runs Max Pressure (never a learner) on the test schedule for each reading
and scale of the plan and sets network queue, fuel and delay, the per-intersection values, and
the vehicles requested, inserted and dropped beside the thesis's Max Pressure columns (Tables 4
to 6, maximum green 60 s).

Rule of choice, fixed before looking at the results: the reading and scale with the smallest sum
of the relative errors of the network queue and the fuel against the thesis's Max Pressure
(171.4 veh, 403.7 ml/s), averaged over seeds. Delay is not used to choose: the thesis does not
define its delay precisely enough to reproduce, and it is reported for comparison only.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from sb3_tsc.metrics import atomic_write_text
from sb3_tsc.reproduce.runsets import Plan, Scale, calibration_episode_s
from sb3_tsc.reproduce.tables import load_summaries, markdown_table, mean_spread, thesis_table, write_csv

THESIS_MP = {"mean_queue_veh": 171.4, "mean_fuel_ml_s": 403.7, "mean_avg_delay_s": 181.5}
"""The thesis's Max Pressure, network level (Table 6, maximum green 60 s)."""


def setting_rows(root: Path, plan: Plan) -> list[dict[str, Any]]:
    """One row per reading and scale: means over seeds, and the distance to the thesis's MP."""
    rows = []
    readings = plan.calibration.readings if plan.calibration is not None else {}
    for reading, factors in readings.items():
        for factor in factors:
            folder = Path(root) / "calibration" / reading / f"x{float(factor):g}"
            summaries = load_summaries(sorted(folder.glob("seed*")))
            if not summaries:
                continue
            row: dict[str, Any] = {"reading": reading, "scale": float(factor), "seeds": len(summaries)}
            for key in ("mean_avg_delay_s", "trip_delay_s", "mean_queue_veh", "mean_fuel_ml_s", "throughput_veh_h", "loaded", "departed", "dropped", "backlog_end"):
                row[key] = mean_spread(s.get(key, float("nan")) for s in summaries)[0]
            row["dropped_share"] = row["dropped"] / row["loaded"] if row["loaded"] else float("nan")
            row["queue_error"] = row["mean_queue_veh"] / THESIS_MP["mean_queue_veh"] - 1.0
            row["fuel_error"] = row["mean_fuel_ml_s"] / THESIS_MP["mean_fuel_ml_s"] - 1.0
            row["distance"] = abs(row["queue_error"]) + abs(row["fuel_error"])
            row["_summaries"] = summaries
            rows.append(row)
    return rows


def chosen(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The row the rule of choice picks (smallest queue + fuel distance)."""
    finite = [r for r in rows if not math.isnan(r["distance"])]
    return min(finite, key=lambda r: r["distance"]) if finite else None


def intersection_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per-intersection delay and queue of each setting beside the thesis's MP columns."""
    delay_ref, queue_ref = thesis_table("thesis_table4_delay.csv"), thesis_table("thesis_table5_queue.csv")
    out = []
    for agent in [a for a in delay_ref if a != "Network"]:
        row: dict[str, Any] = {"intersection": agent, "thesis_mp_delay_s": float(delay_ref[agent]["mp_delay_s"]), "thesis_mp_queue_veh": float(queue_ref[agent]["mp_queue_veh"])}
        for r in rows:
            label = f"{r['reading']} x{r['scale']:g}"
            per = [s["intersections"].get(agent, {}) for s in r["_summaries"]]
            row[f"{label} delay_s"] = mean_spread(p.get("delay_s", float("nan")) for p in per)[0]
            row[f"{label} queue_veh"] = mean_spread(p.get("queue_veh", float("nan")) for p in per)[0]
        out.append(row)
    return out


COLUMNS = [
    ("reading", "reading"),
    ("scale", "scale"),
    ("seeds", "seeds"),
    ("mean_queue_veh", "queue (veh)"),
    ("queue_error", "queue vs thesis"),
    ("mean_fuel_ml_s", "fuel (ml/s)"),
    ("fuel_error", "fuel vs thesis"),
    ("mean_avg_delay_s", "delay (s)"),
    ("trip_delay_s", "trip delay (s)"),
    ("throughput_veh_h", "throughput (veh/h)"),
    ("loaded", "requested"),
    ("departed", "inserted"),
    ("dropped", "dropped"),
    ("dropped_share", "dropped share"),
    ("distance", "distance"),
]


def report_calibration(root: Path, scale: Scale, plan: Plan) -> list[Path]:
    """``calibration/summary.{md,csv}`` and ``calibration/intersections.csv``."""
    rows = setting_rows(root, plan)
    if not rows:
        return []
    out = Path(root) / "calibration"
    best = chosen(rows)
    plain = [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows]
    thesis = {"reading": "thesis MP", "mean_queue_veh": THESIS_MP["mean_queue_veh"], "mean_fuel_ml_s": THESIS_MP["mean_fuel_ml_s"], "mean_avg_delay_s": THESIS_MP["mean_avg_delay_s"]}
    seconds = calibration_episode_s(scale, plan)
    text = (
        "# How to read Table 1: Max Pressure on the test schedule\n\n"
        + markdown_table([thesis, *plain], COLUMNS, digits=3)
        + f"\nScale: one Max Pressure episode of {float(seconds):g} s per seed (seeds {list(scale.seeds)}), "
        "maximum green 60 s; means over seeds. Errors are relative to the thesis's Max Pressure.\n"
        + (f"\nChosen by the rule (smallest |queue error| + |fuel error|): **{best['reading']} x{best['scale']:g}**.\n" if best else "")
    )
    written = [write_csv(out / "summary.csv", plain), out / "summary.md", write_csv(out / "intersections.csv", intersection_rows(rows))]
    atomic_write_text(out / "summary.md", text)
    return written
