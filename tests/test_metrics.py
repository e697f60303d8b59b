"""Episode metrics, atomic writes and comparison tables (no SUMO needed).

Every expected number is worked out by hand from the crafted inputs below.
"""

from __future__ import annotations

import csv
import math

import pytest

from sb3_tsc.metrics import EpisodeRecorder, atomic_write_text, write_json
from sb3_tsc.report import comparison_csv, comparison_markdown, comparison_text

NAN = float("nan")

# three control steps of a one-intersection network 'A'
ROWS = [
    {
        "time_s": 600.0, "avg_delay_s": 10.0, "avg_delay_incl_entering_s": 14.0, "queue_veh": 4.0, "fuel_ml_s": 1.5, "in_network": 20,
        "loaded": 30, "departed": 25, "arrived": 5, "backlog": 5, "dropped": 0, "teleports": 0,
        "A_delay_s": 8.0, "A_queue_veh": 2.0,
    },
    {
        "time_s": 1200.0, "avg_delay_s": 20.0, "avg_delay_incl_entering_s": 28.0, "queue_veh": 6.0, "fuel_ml_s": 2.5, "in_network": 30,
        "loaded": 60, "departed": 50, "arrived": 20, "backlog": 10, "dropped": 1, "teleports": 0,
        "A_delay_s": NAN, "A_queue_veh": 3.0,
    },
    {
        "time_s": 1800.0, "avg_delay_s": 36.0, "avg_delay_incl_entering_s": 45.0, "queue_veh": 11.0, "fuel_ml_s": 3.5, "in_network": 25,
        "loaded": 90, "departed": 70, "arrived": 45, "backlog": 18, "dropped": 2, "teleports": 1,
        "A_delay_s": 12.0, "A_queue_veh": 7.0,
    },
]  # fmt: skip

HEADER = (
    "time_s,avg_delay_s,avg_delay_incl_entering_s,queue_veh,fuel_ml_s,in_network,loaded,departed,arrived,backlog,dropped,teleports,"
    "A_delay_s,A_queue_veh"
)


@pytest.fixture
def recorder():
    rec = EpisodeRecorder(["A"])
    for row in ROWS:
        rec.record(row)
    return rec


# -- EpisodeRecorder -----------------------------------------------------------------------------


def test_summary_means_by_hand(recorder):
    s = recorder.summary()
    assert s["mean_avg_delay_s"] == pytest.approx(22.0)  # (10 + 20 + 36) / 3
    assert s["mean_avg_delay_incl_entering_s"] == pytest.approx(29.0)  # (14 + 28 + 45) / 3
    assert s["mean_queue_veh"] == pytest.approx(7.0)  # (4 + 6 + 11) / 3
    assert s["mean_fuel_ml_s"] == pytest.approx(2.5)  # (1.5 + 2.5 + 3.5) / 3
    assert s["mean_in_network"] == pytest.approx(25.0)  # (20 + 30 + 25) / 3
    assert s["mean_backlog"] == pytest.approx(11.0)  # (5 + 10 + 18) / 3


def test_summary_totals_come_from_the_last_row(recorder):
    s = recorder.summary()
    assert s["control_steps"] == 3
    assert s["recorded_from_s"] == 600.0
    assert s["recorded_to_s"] == 1800.0
    assert s["loaded"] == 90
    assert s["departed"] == 70
    assert s["arrived"] == 45
    assert s["dropped"] == 2
    assert s["backlog_end"] == 18
    assert s["in_network_end"] == 25
    assert s["teleports"] == 1
    for key in ("loaded", "departed", "arrived", "dropped", "backlog_end", "in_network_end", "teleports"):
        assert type(s[key]) is int, key


def test_summary_throughput_by_hand(recorder):
    # 45 arrived by t = 1800 s = 0.5 h
    assert recorder.summary()["throughput_veh_h"] == pytest.approx(90.0)


def test_summary_per_intersection_ignores_nan(recorder):
    inter = recorder.summary()["intersections"]
    assert list(inter) == ["A"]
    assert inter["A"]["delay_s"] == pytest.approx(10.0)  # (8 + 12) / 2, the NaN step left out
    assert inter["A"]["queue_veh"] == pytest.approx(4.0)  # (2 + 3 + 7) / 3


def test_summary_merges_trip_statistics(recorder):
    s = recorder.summary({"trip_delay_s": 76.0, "trips_dropped": 3})
    assert s["trip_delay_s"] == 76.0
    assert s["trips_dropped"] == 3
    assert s["arrived"] == 45


def test_summary_without_rows_raises():
    with pytest.raises(ValueError):
        EpisodeRecorder(["A"]).summary()


def test_missing_metric_is_recorded_as_nan():
    rec = EpisodeRecorder(["A", "B"])
    totals = {"loaded": 9, "departed": 8, "arrived": 7, "backlog": 1, "dropped": 0, "teleports": 0}
    rec.record({"time_s": 3600.0, "avg_delay_s": 3.0, "fuel_ml_s": 1.0, "in_network": 1, **totals, "A_delay_s": 4.0})
    row = rec.rows[0]
    assert row["arrived"] == 7.0
    assert math.isnan(row["queue_veh"])
    assert math.isnan(row["B_delay_s"])
    s = rec.summary()
    assert s["throughput_veh_h"] == pytest.approx(7.0)  # 7 / 1 h
    assert math.isnan(s["mean_queue_veh"])
    assert s["intersections"]["A"]["delay_s"] == 4.0
    assert math.isnan(s["intersections"]["B"]["delay_s"])


def test_columns_are_the_documented_ones_in_order():
    rec = EpisodeRecorder(["A", "B"])
    assert rec.columns == [
        "time_s", "avg_delay_s", "avg_delay_incl_entering_s", "queue_veh", "fuel_ml_s", "in_network", "loaded", "departed",
        "arrived", "backlog", "dropped", "teleports",
        "A_delay_s", "A_queue_veh", "B_delay_s", "B_queue_veh",
    ]  # fmt: skip


def test_write_csv_header_and_nan_as_empty_cell(recorder, tmp_path):
    path = tmp_path / "metrics.csv"
    recorder.write_csv(path)
    lines = path.read_text().splitlines()
    assert lines[0] == HEADER
    assert len(lines) == 4
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 3
    assert rows[1]["A_delay_s"] == ""
    assert rows[0]["A_delay_s"] != "" and float(rows[0]["A_delay_s"]) == 8.0
    assert float(rows[1]["time_s"]) == 1200.0
    assert float(rows[1]["A_queue_veh"]) == 3.0
    assert float(rows[2]["fuel_ml_s"]) == 3.5
    assert float(rows[2]["arrived"]) == 45.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.csv"]


# -- atomic writes -------------------------------------------------------------------------------


def test_atomic_write_text_overwrites_completely_and_leaves_no_tmp(tmp_path):
    path = tmp_path / "out.txt"
    path.write_text("a much longer old content\n" * 50)
    atomic_write_text(path, "short\n")
    assert path.read_text() == "short\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]
    atomic_write_text(tmp_path / "new.txt", "fresh")
    assert (tmp_path / "new.txt").read_text() == "fresh"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new.txt", "out.txt"]


def test_write_json_converts_numpy_and_paths(tmp_path):
    import json

    import numpy as np

    path = tmp_path / "s.json"
    write_json(path, {"n": np.int64(3), "x": np.float32(0.5), "p": tmp_path / "f"})
    assert json.loads(path.read_text()) == {"n": 3, "x": 0.5, "p": str(tmp_path / "f")}
    assert path.read_text().endswith("}\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json"]


# -- comparison tables ---------------------------------------------------------------------------

SUMMARIES = [
    {
        "controller": "fixed",
        "mean_avg_delay_s": 181.54,
        "mean_queue_veh": 12.34,
        "mean_fuel_ml_s": 2.06,
        "throughput_veh_h": 1234.6,
        "trip_delay_s": 200.04,
        "arrived": 1500,
        "dropped": 3,
        "backlog_end": 0,
    },
    {
        "controller": "s2r2l",
        "mean_avg_delay_s": NAN,
        "mean_queue_veh": 8.96,
        # mean_fuel_ml_s missing
        "throughput_veh_h": 1301.2,
        "trip_delay_s": None,
        "arrived": 1520,
        "dropped": 0,
        # backlog_end missing
    },
]


def test_comparison_markdown():
    assert comparison_markdown(SUMMARIES) == (
        "| controller | avg delay (s) | queue (veh) | fuel (ml/s) | throughput (veh/h) | trip delay (s) "
        "| arrived | dropped | backlog at end |\n"
        "|---|---|---|---|---|---|---|---|---|\n"
        "| fixed | 181.5 | 12.3 | 2.1 | 1235 | 200.0 | 1500 | 3 | 0 |\n"
        "| s2r2l | n/a | 9.0 | n/a | 1301 | n/a | 1520 | 0 | n/a |\n"
    )


def test_comparison_text_is_right_aligned_under_the_headers():
    lines = comparison_text(SUMMARIES).split("\n")
    assert lines == [
        "controller  avg delay (s)  queue (veh)  fuel (ml/s)  throughput (veh/h)  trip delay (s)  arrived  dropped  backlog at end",
        "     fixed          181.5         12.3          2.1                1235           200.0     1500        3               0",
        "     s2r2l            n/a          9.0          n/a                1301             n/a     1520        0             n/a",
    ]  # fmt: skip


def test_comparison_text_widens_a_column_for_a_long_cell():
    lines = comparison_text([{"controller": "max_pressure_long", "arrived": 7}]).split("\n")
    # 'max_pressure_long' has 17 characters > len('controller') = 10
    assert lines[0].startswith("       controller  avg delay (s)")
    assert lines[1].startswith("max_pressure_long            n/a")


def test_comparison_text_with_no_runs_is_the_header():
    # comparison_markdown([]) is the bare header; the text table should be too
    assert comparison_markdown([]).count("\n") == 2
    assert comparison_text([]) == (
        "controller  avg delay (s)  queue (veh)  fuel (ml/s)  throughput (veh/h)  trip delay (s)  arrived  dropped  backlog at end"
    )


def test_comparison_csv_keys_and_raw_values():
    rows = list(csv.reader(comparison_csv(SUMMARIES[:1]).splitlines()))
    assert rows[0] == [
        "controller", "mean_avg_delay_s", "mean_queue_veh", "mean_fuel_ml_s", "throughput_veh_h",
        "trip_delay_s", "arrived", "dropped", "backlog_end",
    ]  # fmt: skip
    assert rows[1] == ["fixed", "181.54", "12.34", "2.06", "1234.6", "200.04", "1500", "3", "0"]
