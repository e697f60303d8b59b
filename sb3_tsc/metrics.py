"""Network metrics of an episode (thesis 5.4) and the files a run writes.

Every control step after the warm-up the environment's ``step_metrics`` holds: ``avg_delay_s``
(mean accumulated time below 0.1 m/s since entering, over the vehicles in the network),
``queue_veh`` (halting vehicles within the detection range of every light), ``fuel_ml_s``,
``in_network``, cumulative ``loaded``/``departed``/``arrived``/``dropped``, the ``backlog``
waiting to enter, and per intersection ``<id>_delay_s`` and ``<id>_queue_veh``.

The trip-level delay charges every vehicle that was due to depart: SUMO's time loss plus the
time spent waiting to enter for arrived and unfinished trips, the wait so far for vehicles still
waiting to enter, and the full ``max_depart_delay_s`` for vehicles dropped at the entrance. So a
controller cannot look better by keeping vehicles out of the network.
"""

from __future__ import annotations

import bisect
import csv
import gzip
import json
import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Iterable

NETWORK_COLUMNS = [
    "time_s",
    "avg_delay_s",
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
MEAN_COLUMNS = ["avg_delay_s", "queue_veh", "fuel_ml_s", "in_network", "backlog"]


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

    def summary(self, trips: dict[str, float] | None = None, max_depart_delay_s: float | None = None, begin_s: float = 0.0) -> dict[str, Any]:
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


def list_tripinfos(stream):
    """Yield the ``<tripinfo>`` elements of a tripinfo document, one at a time."""
    for _event, elem in ET.iterparse(stream):
        if elem.tag == "tripinfo":
            yield elem


def sumo_discarded(summary_file: Path) -> tuple[list[float], list[float]]:
    """Times and SUMO's cumulative ``discarded`` count (insertions abandoned after
    ``--max-depart-delay``) from its ``--summary-output``, one entry per simulated second."""
    times: list[float] = []
    counts: list[float] = []
    opener = gzip.open if str(summary_file).endswith(".gz") else open
    with opener(summary_file, "rb") as stream:
        for _event, elem in ET.iterparse(stream):
            if elem.tag == "step":
                times.append(float(elem.get("time")))
                counts.append(float(elem.get("discarded", 0)))
                elem.clear()
    return times, counts


def correct_drops(rows: list[dict[str, float]], summary_file: Path | None) -> None:
    """Replace every row's live ``dropped`` estimate by SUMO's count at that time (in place).

    After ``simulationStep(t)`` TraCI reports the state SUMO's summary writes for second ``t - 1``.
    """
    if summary_file is None or not Path(summary_file).is_file() or not rows:
        return
    times, counts = sumo_discarded(summary_file)
    if not times:
        return
    for row in rows:
        k = bisect.bisect_right(times, row["time_s"] - 1.0 + 1e-9) - 1
        row["dropped"] = float(counts[k]) if k >= 0 else 0.0


def trip_statistics(tripinfo_file: Path, dropped: int, max_depart_delay_s: float | None, arrived: int | None = None) -> dict[str, float]:
    """Trip-level delay from SUMO's tripinfo output (written with ``write-unfinished``).

    Parameters
    ----------
    tripinfo_file:
        The tripinfo XML (plain or ``.gz``) of the finished simulation.
    dropped:
        Vehicles SUMO dropped at the entrance (they have no tripinfo entry).
    max_depart_delay_s:
        Wait charged to each dropped vehicle.
    arrived:
        Vehicles SUMO counted as arrived; a trip output with another number of arrivals is
        incomplete and refused.

    Raises :class:`~sb3_tsc.errors.OutputError` when the file is missing, unreadable or incomplete:
    a trip delay from part of the trips would be a wrong number.
    """
    from sb3_tsc.errors import OutputError

    arrived_sum = arrived_n = 0.0
    unfinished_sum = unfinished_n = 0.0
    waiting_sum = waiting_n = 0.0
    if not Path(tripinfo_file).is_file():
        raise OutputError(f"SUMO's trip output '{tripinfo_file}' is missing, so the trip delay cannot be computed; run the episode again and leave its sumo/ folder alone while it runs")
    opener = gzip.open if str(tripinfo_file).endswith(".gz") else open
    try:
        with opener(tripinfo_file, "rb") as stream:
            for elem in list_tripinfos(stream):
                depart_delay = float(elem.get("departDelay", 0.0))
                time_loss = float(elem.get("timeLoss", 0.0))
                if float(elem.get("depart", -1)) < 0:
                    waiting_sum += depart_delay
                    waiting_n += 1
                elif float(elem.get("arrival", -1)) >= 0:
                    arrived_sum += time_loss + depart_delay
                    arrived_n += 1
                else:
                    unfinished_sum += time_loss + depart_delay
                    unfinished_n += 1
                elem.clear()
    except (OSError, EOFError, ET.ParseError, ValueError) as exc:
        raise OutputError(f"SUMO's trip output '{tripinfo_file}' cannot be read ({' '.join(str(exc).split())}); run the episode again") from None
    if arrived is not None and int(arrived_n) != int(arrived):
        raise OutputError(
            f"SUMO's trip output '{tripinfo_file}' lists {int(arrived_n)} arrived trips but SUMO counted {int(arrived)}; "
            "the file is incomplete (changed while SUMO ran?); run the episode again"
        )
    dropped_charge = dropped * (max_depart_delay_s or 0.0)
    total_n = arrived_n + unfinished_n + waiting_n + dropped
    total = arrived_sum + unfinished_sum + waiting_sum + dropped_charge
    return {
        "trip_delay_s": total / total_n if total_n else float("nan"),
        "trip_delay_arrived_s": arrived_sum / arrived_n if arrived_n else float("nan"),
        "trips_arrived": int(arrived_n),
        "trips_unfinished": int(unfinished_n),
        "trips_waiting_to_enter": int(waiting_n),
        "trips_dropped": int(dropped),
    }
