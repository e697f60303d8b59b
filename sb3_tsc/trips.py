"""Trip-level delay of an episode, from SUMO's own outputs, charging every vehicle due to depart.

A vehicle is *due* once its departure time has come. Each due vehicle is charged its whole wait:
SUMO's time loss plus the time spent waiting to enter for arrived and unfinished trips, the wait
so far for vehicles still waiting to enter when the episode ends, and, for vehicles dropped at the
entrance (only with a ``--max-depart-delay`` limit), the time from their due time to the end of
the episode. So a controller cannot look better by keeping vehicles out of the network. This is
the benchmark maps' definition of trip delay (RESCO), extended to dropped vehicles.

SUMO drops a vehicle in the first one-second step ``t`` at which ``t - due > limit``; its summary
output counts it as discarded in that step, so a vehicle discarded in the step at ``t`` was due at
``t - limit - 1`` (``tests/test_trips.py`` checks this against SUMO's pending vehicles).
"""

from __future__ import annotations

import bisect
import gzip
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Iterator

from sb3_tsc.errors import OutputError

ENTRY_WAIT_LIMIT_S = 120.0
"""A vehicle that waits longer than this to enter counts in ``entry_wait_over_limit_share``."""


def _open(path: Path):
    return gzip.open(path, "rb") if str(path).endswith(".gz") else open(path, "rb")


def list_tripinfos(stream) -> Iterator[ET.Element]:
    """Yield the ``<tripinfo>`` elements of a tripinfo document, one at a time."""
    for _event, elem in ET.iterparse(stream):
        if elem.tag == "tripinfo":
            yield elem


def sumo_discarded(summary_file: Path) -> tuple[list[float], list[float]]:
    """Times and SUMO's cumulative ``discarded`` count (insertions abandoned after
    ``--max-depart-delay``) from its ``--summary-output``, one entry per simulated second."""
    times: list[float] = []
    counts: list[float] = []
    with _open(summary_file) as stream:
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


def dropped_due_times(summary_file: Path | None, max_depart_delay_s: float | None) -> list[float]:
    """The due time of every vehicle SUMO dropped at the entrance, from its summary output.

    Parameters
    ----------
    summary_file:
        SUMO's ``--summary-output`` of the episode (None or missing: nothing was recorded).
    max_depart_delay_s:
        The episode's drop limit (None: SUMO drops nothing).
    """
    if max_depart_delay_s is None or summary_file is None or not Path(summary_file).is_file():
        return []
    times, counts = sumo_discarded(summary_file)
    due: list[float] = []
    previous = 0.0
    for t, count in zip(times, counts):
        due.extend([t - max_depart_delay_s - 1.0] * int(round(count - previous)))
        previous = count
    return due


def trip_statistics(
    tripinfo_file: Path,
    end_s: float,
    dropped_due_s: list[float] | None = None,
    arrived: int | None = None,
    entry_wait_limit_s: float = ENTRY_WAIT_LIMIT_S,
) -> dict[str, float]:
    """Trip-level delay from SUMO's tripinfo output (written with ``write-unfinished`` and
    ``write-undeparted``).

    Parameters
    ----------
    tripinfo_file:
        The tripinfo XML (plain or ``.gz``) of the finished simulation.
    end_s:
        When the episode ended: a dropped vehicle is charged its wait up to here.
    dropped_due_s:
        Due times of the vehicles SUMO dropped at the entrance (they have no tripinfo entry; see
        :func:`dropped_due_times`).
    arrived:
        Vehicles SUMO counted as arrived; a trip output with another number of arrivals is
        incomplete and refused.
    entry_wait_limit_s:
        Waits to enter longer than this count in ``entry_wait_over_limit_share``.

    Raises :class:`~sb3_tsc.errors.OutputError` when the file is missing, unreadable or incomplete:
    a trip delay from part of the trips would be a wrong number.
    """
    sums, counts, over_limit = _charges(Path(tripinfo_file), entry_wait_limit_s)
    if arrived is not None and counts["arrived"] != int(arrived):
        raise OutputError(
            f"SUMO's trip output '{tripinfo_file}' lists {counts['arrived']} arrived trips but SUMO counted {int(arrived)}; "
            "the file is incomplete (changed while SUMO ran?); run the episode again"
        )
    dropped_waits = [max(0.0, end_s - due) for due in (dropped_due_s or [])]
    over_limit += sum(w > entry_wait_limit_s for w in dropped_waits)
    total_n = sum(counts.values()) + len(dropped_waits)
    total = sum(sums.values()) + sum(dropped_waits)
    nan = float("nan")
    return {
        "trip_delay_s": total / total_n if total_n else nan,
        "trip_delay_arrived_s": sums["arrived"] / counts["arrived"] if counts["arrived"] else nan,
        "trips_due": int(total_n),
        "trips_arrived": counts["arrived"],
        "trips_unfinished": counts["unfinished"],
        "trips_waiting_to_enter": counts["waiting"],
        "trips_dropped": len(dropped_waits),
        "entry_wait_over_limit_share": over_limit / total_n if total_n else nan,
    }


def _charges(tripinfo_file: Path, entry_wait_limit_s: float) -> tuple[dict[str, float], dict[str, int], int]:
    """Summed charges and counts of the arrived, unfinished and still waiting trips of a trip
    output, and how many waited longer than ``entry_wait_limit_s`` to enter."""
    sums = {"arrived": 0.0, "unfinished": 0.0, "waiting": 0.0}
    counts = {"arrived": 0, "unfinished": 0, "waiting": 0}
    over_limit = 0
    if not tripinfo_file.is_file():
        raise OutputError(f"SUMO's trip output '{tripinfo_file}' is missing, so the trip delay cannot be computed; run the episode again and leave its sumo/ folder alone while it runs")
    try:
        with _open(tripinfo_file) as stream:
            for elem in list_tripinfos(stream):
                depart_delay = float(elem.get("departDelay", 0.0))
                if float(elem.get("depart", -1)) < 0:  # still waiting to enter: its wait so far
                    kind, charge = "waiting", depart_delay
                else:
                    kind = "arrived" if float(elem.get("arrival", -1)) >= 0 else "unfinished"
                    charge = float(elem.get("timeLoss", 0.0)) + depart_delay
                sums[kind] += charge
                counts[kind] += 1
                over_limit += depart_delay > entry_wait_limit_s
                elem.clear()
    except (OSError, EOFError, ET.ParseError, ValueError) as exc:
        raise OutputError(f"SUMO's trip output '{tripinfo_file}' cannot be read ({' '.join(str(exc).split())}); run the episode again") from None
    return sums, counts, over_limit
