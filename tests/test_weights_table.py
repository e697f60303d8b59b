"""The self-weight study against Max Pressure: paired changes per weight, corrected over every
weight and quantity, by hand; and the report of a study run on one seed."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from sb3_tsc.reproduce import load_plan, scale_from_plan
from sb3_tsc.reproduce.report import report_weights
from sb3_tsc.reproduce.weights_table import weight_rows

PLAN = Path(__file__).resolve().parents[1] / "experiments" / "configs" / "reproduce.toml"


def _run(folder: Path, delay: float, trip: float, throughput: float) -> None:
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps({"mean_avg_delay_s": delay, "trip_delay_s": trip, "throughput_veh_h": throughput, "dropped": 5}))
    (folder / "metrics.csv").write_text("time_s,avg_delay_s,queue_veh,fuel_ml_s\n5,1.0,2.0,3.0\n10,2.0,3.0,4.0\n")


def t2_p(t: float) -> float:
    """Two-sided p-value of Student's t with 2 degrees of freedom (exact)."""
    return 1 - abs(t) / math.sqrt(t * t + 2)


def test_weights_against_max_pressure_by_hand(tmp_path):
    seeds = (7101, 7102, 7103)
    for i, seed in enumerate(seeds):
        _run(tmp_path / "testing" / "controllers" / "max-pressure" / f"seed{seed}", 100.0, 200.0, 1000.0)
        _run(tmp_path / "weights" / "tuned" / "n0" / f"seed{seed}" / "test", (150.0, 160.0, 140.0)[i], 200.0, 900.0)
        _run(tmp_path / "weights" / "tuned" / "n2" / f"seed{seed}" / "test", (90.0, 93.0, 87.0)[i], (180.0, 176.0, 184.0)[i], (1000.0, 1010.0, 990.0)[i])
    rows = {r["self_weight"]: r for r in weight_rows(tmp_path, "tuned", [0.0, 0.5, 2.0])}
    assert set(rows) == {0.0, 2.0}  # no runs of n = 0.5
    n0, n2 = rows[0.0], rows[2.0]
    assert n0["family_size"] == 6 and n0["test_seeds"] == "7101-7103"
    # n = 0: delay +50, +60, +40 (sd 10); trip delay 0 on every seed; throughput -10 on every seed
    p_n0_delay = t2_p(50 / (10 / math.sqrt(3)))
    # n = 2: delay -10, -7, -13 (sd 3); trip delay -10, -12, -8 (sd 2); throughput 0, +1, -1
    p_n2_delay, p_n2_trip = t2_p(10 / math.sqrt(3)), t2_p(10 / (2 / math.sqrt(3)))
    assert n0["mean_avg_delay_s_vs_mp_p"] == pytest.approx(p_n0_delay) and n2["mean_avg_delay_s_vs_mp_p"] == pytest.approx(p_n2_delay)
    assert n0["throughput_veh_h_vs_mp_p"] == 0.0 and n0["trip_delay_s_vs_mp_p"] == 1.0
    # Holm over 6: 0 -> 0; 0.01307 (twice) -> 5 p; 0.02871 -> 3 p; 1, 1 -> 1
    assert n0["throughput_veh_h_vs_mp_p_holm"] == 0.0
    assert n0["mean_avg_delay_s_vs_mp_p_holm"] == pytest.approx(5 * p_n0_delay) and n2["trip_delay_s_vs_mp_p_holm"] == pytest.approx(5 * p_n2_trip)
    assert n2["mean_avg_delay_s_vs_mp_p_holm"] == pytest.approx(3 * p_n2_delay)
    assert n2["throughput_veh_h_vs_mp_p_holm"] == 1.0 and n0["trip_delay_s_vs_mp_p_holm"] == 1.0
    # Bonferroni over 6: t quantile (df 2) at 1 - 0.05 / 12
    a = 1 - 0.05 / 12
    q = (2 * a - 1) / math.sqrt(2 * a * (1 - a))
    assert n2["trip_delay_s_vs_mp_sim_high"] == pytest.approx(-10 + q * 2 / math.sqrt(3))  # +0.86: holds 0
    assert n0["mean_avg_delay_s_vs_mp_sim_low"] == pytest.approx(50 - q * 10 / math.sqrt(3))


def test_a_study_on_one_seed_names_that_seed(tmp_path):
    _run(tmp_path / "testing" / "controllers" / "max-pressure" / "seed7101", 100.0, 200.0, 1000.0)
    for n, delay in ((0.0, 150.0), (2.0, 90.0)):
        _run(tmp_path / "weights" / "tuned" / f"n{n:g}" / "seed7101" / "test", delay, 190.0, 990.0)
    written = report_weights(tmp_path, scale_from_plan(load_plan(PLAN), "reduced"), load_plan(PLAN))
    names = {p.name for p in written}
    assert names == {"fig16_weights_tuned.png", "weights_tuned.csv", "weights_tuned.md", "weights_vs_mp_tuned.csv", "weights_vs_mp_tuned.md"}
    sweep = (tmp_path / "weights" / "weights_tuned.md").read_text()
    assert "test seed 7101 (paired with training seed 0)\n" in sweep and "7102" not in sweep and "| s2r2l | 2.00 | 1 | 7101 |" in sweep
    table = (tmp_path / "weights" / "weights_vs_mp_tuned.md").read_text()
    assert "test seed 7101 (paired with training seed 0)." in table and "7102" not in table and "[0, 1" not in table
    assert "| 0 | 1 | 7101 | 150.0 | 190.0 | 990.0 | +50.0 [n/a] | -5.0 [n/a] | -1.0 [n/a] |" in table
    assert "*" not in table.split("|---|")[1] and "not established (fewer than 2 paired seeds)" in table
