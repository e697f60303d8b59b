"""The controllers on networks made with SUMO's tools: trip delay, delay, throughput and drops.

One row per network and controller (mean and sample sd over seeds; each seed is its own random
trips and SUMO seed, the same for every controller), and per network whether Max Pressure on
lanes beats fixed time and the network's own program on trip delay.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sb3_tsc.metrics import atomic_write_text, read_summary
from sb3_tsc.reproduce.runsets import Plan, Scale
from sb3_tsc.reproduce.tables import markdown_table, mean_spread, write_csv

QUANTITIES = (
    ("trip_delay_s", "trip delay (s)"),
    ("mean_avg_delay_s", "delay (s)"),
    ("throughput_veh_h", "throughput (veh/h)"),
    ("dropped", "dropped"),
)
CHALLENGER = "max-pressure-lane"
BEATEN = ("fixed-time", "sumo-static")


def network_rows(root: Path, plan: Plan) -> list[dict[str, Any]]:
    sec = plan.networks
    if sec is None:
        return []
    rows = []
    for name in sec.nets:
        for controller in sec.controllers:
            runs = [read_summary(p) for p in sorted((Path(root) / "networks" / name / controller).glob("seed*/summary.json"))]
            if not runs:
                continue
            row: dict[str, Any] = {"network": name, "controller": controller, "seeds": len(runs)}
            for key, _label in QUANTITIES:
                row[key], row[f"{key}_sd"], _n = mean_spread(float(r[key]) for r in runs)
            rows.append(row)
    return rows


def verdicts(rows: list[dict[str, Any]]) -> list[str]:
    """Per network: does Max Pressure on lanes have a lower mean trip delay than fixed time and the net's program?"""
    out = []
    for name in dict.fromkeys(r["network"] for r in rows):
        by = {r["controller"]: r for r in rows if r["network"] == name}
        if CHALLENGER not in by or not all(b in by for b in BEATEN):
            continue
        mine = by[CHALLENGER]["trip_delay_s"]
        wins = all(mine < by[b]["trip_delay_s"] for b in BEATEN)
        others = ", ".join(f"{b} {by[b]['trip_delay_s']:.1f} s" for b in BEATEN)
        out.append(f"{name}: {CHALLENGER} {mine:.1f} s against {others}: {'lower' if wins else 'NOT lower'}")
    return out


def report_networks(root: Path, scale: Scale, plan: Plan) -> list[Path]:
    rows = network_rows(root, plan)
    if not rows:
        return []
    out = Path(root) / "networks"
    written = [write_csv(out / "summary.csv", rows)]
    seconds = plan.section("networks").seconds
    columns = [("network", "network"), ("controller", "controller"), ("seeds", "seeds")]
    for key, label in QUANTITIES:
        columns += [(key, label), (f"{key}_sd", "sd")]
    lines = [
        "# Controllers on networks made with SUMO's tools",
        "",
        f"One episode of {seconds:g} s per seed (300 s Max Pressure warm-up not recorded); random trips of "
        "randomTrips.py with the seed; mean and sample sd over seeds. Trip delay charges every vehicle due to depart "
        "(dropped ones their whole wait).",
        "",
        markdown_table(rows, columns),
        *[f"- {v}" for v in verdicts(rows)],
    ]
    md = out / "summary.md"
    atomic_write_text(md, "\n".join(lines) + "\n")
    return [*written, md]
