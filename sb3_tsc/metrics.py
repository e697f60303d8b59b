"""Network metrics of an episode (thesis 5.4) and the files a run writes.

Every control step after the warm-up the environment's ``step_metrics`` holds: ``avg_delay_s``
(mean accumulated time below 0.1 m/s since entering, over the vehicles in the network),
``queue_veh`` (halting vehicles within the detection range of every light), ``fuel_ml_s``,
``in_network``, cumulative ``loaded``/``departed``/``arrived``/``dropped``, the ``backlog``
waiting to enter, and per intersection ``<id>_delay_s`` and ``<id>_queue_veh``.

``avg_delay_s`` keeps the thesis's definition (vehicles inside the network);
``avg_delay_incl_entering_s`` also counts the vehicles waiting to enter, each with its wait so far
(recorded episodes only: training envs do not read it). The trip-level delay, which charges every
vehicle due to depart its whole wait, is :mod:`sb3_tsc.trips`'s.
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path
from typing import Any, Iterable

NETWORK_COLUMNS = [
    "time_s",
    "avg_delay_s",
    "avg_delay_incl_entering_s",
    "queue_veh",
    "fuel_ml_s",
    "in_network",
    "loaded",
    "departed",
    "arrived",
    "backlog",
    "dropped",
    "teleports",
]
MEAN_COLUMNS = ["avg_delay_s", "avg_delay_incl_entering_s", "queue_veh", "fuel_ml_s", "in_network", "backlog"]


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file, so a crash never leaves half a file."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def strict_json(data: Any) -> Any:
    """``data`` as strict JSON values: numpy numbers and arrays as Python ones, paths as text, and
    NaN and infinities as None (JSON has no such numbers; a reader takes null as "no value")."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {k: strict_json(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [strict_json(v) for v in data]
    if hasattr(data, "dtype") and hasattr(data, "tolist"):  # a numpy number or array
        return strict_json(data.tolist())
    if isinstance(data, Path):
        return str(data)
    return data


def json_text(data: Any, indent: int | None = 2) -> str:
    """``data`` as strict JSON text (see :func:`strict_json`), ending in a newline.

    Raises ``TypeError`` for a value JSON cannot hold."""
    return json.dumps(strict_json(data), indent=indent, sort_keys=False, default=_unwritable, allow_nan=False) + "\n"


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` to ``path`` as strict JSON, atomically."""
    atomic_write_text(path, json_text(data))


def _unwritable(value: Any) -> Any:
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


def null_as_nan(data: Any) -> Any:
    """``data`` read from a written summary with every null (a metric with no value) as NaN, the
    way the toolkit holds a missing metric in memory."""
    if data is None:
        return float("nan")
    if isinstance(data, dict):
        return {k: null_as_nan(v) for k, v in data.items()}
    if isinstance(data, list):
        return [null_as_nan(v) for v in data]
    return data


def read_summary(path: Path) -> dict[str, Any]:
    """A run's ``summary.json`` as :func:`EpisodeRecorder.summary` made it: missing metrics as NaN.

    Summaries written before JSON was kept strict hold a bare ``NaN``; Python's reader takes it too."""
    return null_as_nan(json.loads(Path(path).read_text()))


def _nanmean(values: Iterable[float]) -> float:
    vals = [v for v in values if not math.isnan(v)]
    return sum(vals) / len(vals) if vals else float("nan")


class EpisodeRecorder:
    """Collects one row of metrics per control step and summarises the episode.

    Parameters
    ----------
    agents:
        Traffic-light ids, for the per-intersection columns.
    """

    def __init__(self, agents: list[str]) -> None:
        self.agents = list(agents)
        self.columns = NETWORK_COLUMNS + [f"{a}_{k}" for a in self.agents for k in ("delay_s", "queue_veh")]
        self.rows: list[dict[str, float]] = []

    def record(self, step_metrics: dict[str, float]) -> None:
        self.rows.append({c: float(step_metrics.get(c, float("nan"))) for c in self.columns})

    def write_csv(self, path: Path) -> None:
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp")
        with tmp.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=self.columns)
            writer.writeheader()
            for row in self.rows:
                writer.writerow({k: ("" if math.isnan(v) else round(v, 4)) for k, v in row.items()})
        os.replace(tmp, path)

    def summary(self, trips: dict[str, float] | None = None, begin_s: float = 0.0) -> dict[str, Any]:
        """Episode means, end-of-episode totals, trip-level delay and the per-intersection table.

        Throughput is the vehicles arrived since the episode began (``begin_s``) per simulated hour.
        """
        if not self.rows:
            raise ValueError("no control step was recorded")
        last = self.rows[-1]
        first_t = self.rows[0]["time_s"]
        out: dict[str, Any] = {f"mean_{c}": _nanmean(r[c] for r in self.rows) for c in MEAN_COLUMNS}
        out.update(
            {
                "control_steps": len(self.rows),
                "recorded_from_s": first_t,
                "recorded_to_s": last["time_s"],
                "loaded": int(last["loaded"]),
                "departed": int(last["departed"]),
                "arrived": int(last["arrived"]),
                "dropped": int(last["dropped"]),
                "backlog_end": int(last["backlog"]),
                "in_network_end": int(last["in_network"]),
                "teleports": int(last["teleports"]),
            }
        )
        hours = (last["time_s"] - begin_s) / 3600.0
        out["throughput_veh_h"] = out["arrived"] / hours if hours > 0 else float("nan")
        if trips is not None:
            out.update(trips)
        out["intersections"] = {
            a: {
                "delay_s": _nanmean(r[f"{a}_delay_s"] for r in self.rows),
                "queue_veh": _nanmean(r[f"{a}_queue_veh"] for r in self.rows),
            }
            for a in self.agents
        }
        return out
