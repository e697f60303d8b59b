"""How to read the grid's demand (Table 1): a Max Pressure only study beside the thesis's MP columns.

Table 1 gives one probability p for every permitted OD pair, released "randomly with the
probability of p each second". Read per OD pair, the test schedule asks 52 p vehicles per second
of the grid (13 veh/s in the 0.25 period), far more than its 8 entrances take, and most vehicles
never enter. The study runs Max Pressure (never a learner) on the train schedule, on the seeds
of ``[calibration]`` (the search's train-demand validation seeds), for each reading and scale of
the plan, and sets network queue, fuel and delay, the per-intersection values, the vehicles
requested and inserted, and how long they waited to enter beside the thesis's Max Pressure
columns (Tables 4 to 6, maximum green 60 s). The train schedule and validation seeds, not the
test demand: the test demand is never used to choose anything, so the test episodes stay unseen.

Two choices, their rules fixed before looking at the results:

* the thesis match: the reading and scale with the smallest sum of the relative errors of the
  network queue and the fuel against the thesis's Max Pressure (171.4 veh, 403.7 ml/s), of
  their means over seeds. Delay is not used to choose: the thesis does not define its delay
  precisely enough to reproduce, and it is reported for comparison only;
* the light level: among the ``per_origin`` scales, the largest whose mean share of vehicles
  that waited more than 120 s to enter (``entry_wait_over_limit_share``) is under 0.05.

Both are written to ``calibration/chosen.json`` and the report ``calibration/summary.md``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from sb3_tsc.metrics import atomic_write_text, write_json
from sb3_tsc.reproduce.runsets import Plan, Scale, calibration_episode_s
from sb3_tsc.reproduce.tables import load_summaries, markdown_table, mean_spread, thesis_table, write_csv

THESIS_MP = {"mean_queue_veh": 171.4, "mean_fuel_ml_s": 403.7, "mean_avg_delay_s": 181.5}
"""The thesis's Max Pressure, network level (Table 6, maximum green 60 s)."""

LIGHT_READING = "per_origin"
LIGHT_MAX_SHARE = 0.05
"""The light level: the largest ``per_origin`` scale whose long-entry-wait share is under this."""

MEANS = (
    "mean_avg_delay_s", "trip_delay_s", "mean_queue_veh", "mean_fuel_ml_s", "throughput_veh_h", "loaded", "departed",
    "dropped", "backlog_end", "entry_wait_over_limit_share", "mean_avg_delay_incl_entering_s",
)  # fmt: skip
"""Summary keys averaged over seeds per setting (NaN where a summary lacks one)."""


def setting_rows(root: Path, plan: Plan) -> list[dict[str, Any]]:
    """One row per reading and scale: means over the plan's seeds, and the distance to the thesis's MP."""
    rows = []
    sec = plan.calibration
    readings = sec.readings if sec is not None else {}
    for reading, factors in readings.items():
        for factor in factors:
            folder = Path(root) / "calibration" / reading / f"x{float(factor):g}"
            summaries = load_summaries(folder / f"seed{s}" for s in sec.seeds)  # the plan's seeds only, not older runs beside them
            if not summaries:
                continue
            row: dict[str, Any] = {"reading": reading, "scale": float(factor), "seeds": len(summaries)}
            for key in MEANS:
                row[key] = mean_spread(s.get(key, float("nan")) for s in summaries)[0]
            row["dropped_share"] = row["dropped"] / row["loaded"] if row["loaded"] else float("nan")
            row["queue_error"] = row["mean_queue_veh"] / THESIS_MP["mean_queue_veh"] - 1.0
            row["fuel_error"] = row["mean_fuel_ml_s"] / THESIS_MP["mean_fuel_ml_s"] - 1.0
            row["distance"] = abs(row["queue_error"]) + abs(row["fuel_error"])
            row["_summaries"] = summaries
            rows.append(row)
    return rows


def chosen(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The row the thesis-match rule picks (smallest queue + fuel distance)."""
    finite = [r for r in rows if not math.isnan(r["distance"])]
    return min(finite, key=lambda r: r["distance"]) if finite else None


def light(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The light level: the largest ``per_origin`` scale whose mean long-entry-wait share is under 0.05."""
    # NaN (a summary without the share) is never under the limit
    under = [r for r in rows if r["reading"] == LIGHT_READING and r["entry_wait_over_limit_share"] < LIGHT_MAX_SHARE]
    return max(under, key=lambda r: r["scale"]) if under else None


def intersection_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per-intersection delay and queue of each setting beside the thesis's MP columns."""
    delay_ref, queue_ref = thesis_table("thesis_table4_delay.csv"), thesis_table("thesis_table5_queue.csv")
    out = []
    for agent in [a for a in delay_ref if a != "Network"]:
        row: dict[str, Any] = {"intersection": agent, "thesis_mp_delay_s": float(delay_ref[agent]["mp_delay_s"]), "thesis_mp_queue_veh": float(queue_ref[agent]["mp_queue_veh"])}
        for r in rows:
            label = f"{r['reading']} x{r['scale']:g}"
            per = [s.get("intersections", {}).get(agent, {}) for s in r["_summaries"]]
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
    ("loaded", "loaded"),
    ("departed", "departed"),
    ("entry_wait_over_limit_share", "entry wait > 120 s share"),
    ("mean_avg_delay_incl_entering_s", "delay incl. entering (s)"),
    ("distance", "distance"),
]


def choice(row: dict[str, Any] | None, *keys: str) -> dict[str, Any] | None:
    """A chosen setting for ``chosen.json``.

    Parameters
    ----------
    row:
        The setting's row of :func:`setting_rows`, or None (nothing chosen: None).
    keys:
        Its values written beside its reading and scale.
    """
    return None if row is None else {"reading": row["reading"], "demand_scale": row["scale"], **{k: row[k] for k in keys}}


def choices_text(best: dict[str, Any] | None, lit: dict[str, Any] | None) -> str:
    """The two choices in words, for the report (``best``: the thesis match, ``lit``: the light level)."""
    match = f"**{best['reading']} x{best['scale']:g}**" if best else "none (no setting has finished)"
    level = f"**{lit['reading']} x{lit['scale']:g}**" if lit else f"none (no {LIGHT_READING} scale has a share under {LIGHT_MAX_SHARE:g})"
    return (
        f"\nThesis match, chosen by the rule (smallest |queue error| + |fuel error|): {match}.\n"
        f"\nLight level (the largest {LIGHT_READING} scale whose mean share of vehicles waiting more than 120 s to enter "
        f"is under {LIGHT_MAX_SHARE:g}): {level}.\n"
    )


def report_calibration(root: Path, scale: Scale, plan: Plan) -> list[Path]:
    """``calibration/summary.{md,csv}``, ``calibration/intersections.csv`` and ``calibration/chosen.json``."""
    rows = setting_rows(root, plan)
    if not rows:
        return []
    out = Path(root) / "calibration"
    best, lit = chosen(rows), light(rows)
    plain = [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows]
    thesis = {"reading": "thesis MP", "mean_queue_veh": THESIS_MP["mean_queue_veh"], "mean_fuel_ml_s": THESIS_MP["mean_fuel_ml_s"], "mean_avg_delay_s": THESIS_MP["mean_avg_delay_s"]}
    seconds, seeds = calibration_episode_s(scale, plan), list(plan.section("calibration").seeds)
    text = (
        "# How to read Table 1: Max Pressure on the train schedule\n\n"
        + markdown_table([thesis, *plain], COLUMNS, digits=3)
        + f"\nScale: one Max Pressure episode of {float(seconds):g} s of the train schedule per seed (validation seeds {seeds}; "
        "the test demand is never used to choose), maximum green 60 s; means over seeds. Errors are relative to the thesis's "
        "Max Pressure (its test demand). Delay incl. entering counts the vehicles waiting to enter with their wait so far.\n"
        + choices_text(best, lit)
    )
    chosen_json = {
        "thesis_match": choice(best, "distance", "queue_error", "fuel_error"),
        "light": choice(lit, "entry_wait_over_limit_share"),
        "demand": "train",
        "seeds": seeds,
        "episode_s": float(seconds),
    }
    written = [write_csv(out / "summary.csv", plain), out / "summary.md", write_csv(out / "intersections.csv", intersection_rows(rows)), out / "chosen.json"]
    atomic_write_text(out / "summary.md", text)
    write_json(out / "chosen.json", chosen_json)
    return written
