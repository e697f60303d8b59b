"""The headline table: Student-t intervals and changes against Max Pressure paired by seed, by hand."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sb3_tsc.reproduce import load_plan, scale_from_plan
from sb3_tsc.reproduce.headline import headline_rows, ordering, paired_change_pct, report_headline, target_met
from sb3_tsc.reproduce.tables import ci95

PLAN = Path(__file__).resolve().parents[1] / "experiments" / "configs" / "reproduce.toml"


def test_ci95_by_hand():
    mean, half, n = ci95([1.0, 2.0, 3.0])
    # sd 1, t(0.975, 2) = 4.302653
    assert (mean, n) == (2.0, 3) and half == pytest.approx(4.302653 / 3**0.5, rel=1e-6)
    assert ci95([5.0])[0] == 5.0 and ci95([5.0])[1] != ci95([5.0])[1]  # one seed: no interval (nan)


def test_changes_are_paired_by_seed():
    mean, low, high, n = paired_change_pct({"seed0": 90.0, "seed1": 110.0, "seed9": 1.0}, {"seed0": 100.0, "seed1": 100.0})
    # -10 % and +10 %: mean 0, sd 14.142, t(0.975, 1) = 12.7062 -> half-width 127.06; seed9 has no partner
    assert n == 2 and mean == pytest.approx(0.0) and high == pytest.approx(127.062, rel=1e-4) and low == pytest.approx(-127.062, rel=1e-4)


def _write(root, folder, seed, delay, trip, throughput):
    d = root / folder / f"seed{seed}"
    d.mkdir(parents=True)
    (d / "summary.json").write_text(json.dumps({"mean_avg_delay_s": delay, "trip_delay_s": trip, "throughput_veh_h": throughput, "dropped": 10}))


def test_headline_rows_target_and_ordering(tmp_path):
    for seed, (mp, s2r2l, idql, s2rl) in enumerate([(100, 60, 120, 90), (110, 70, 130, 95), (90, 50, 100, 80)]):
        _write(tmp_path, "testing/controllers/max-pressure", seed, mp, 2 * mp, 1000.0)
        _write(tmp_path, "testing/controllers/random", seed, 2 * mp, 3 * mp, 900.0)
        _write(tmp_path, "testing/tuned/s2r2l", seed, s2r2l, 2 * s2r2l, 995.0)
        _write(tmp_path, "testing/tuned/idql", seed, idql, 2 * idql, 1000.0)
        _write(tmp_path, "testing/tuned/s2rl", seed, s2rl, 2 * s2rl, 980.0)
    rows = {r["controller"]: r for r in headline_rows(tmp_path, ["tuned"])}
    assert set(rows) == {"max-pressure", "random", "idql", "s2rl", "s2r2l"}
    s = rows["s2r2l"]
    changes = [-40.0, 100 * (70 - 110) / 110, 100 * (50 - 90) / 90]
    assert s["mean_avg_delay_s_vs_mp_pct"] == pytest.approx(sum(changes) / 3)
    assert s["throughput_veh_h_vs_mp_pct"] == pytest.approx(-0.5)
    assert s["target_met"] is True and rows["idql"]["target_met"] is False
    assert rows["s2rl"]["target_met"] is False  # lower delay, but 98 % of MP's throughput
    assert rows["max-pressure"]["target_met"] is None
    assert "the thesis's ordering holds" in ordering(list(rows.values()), "tuned")
    plan = load_plan(PLAN)
    written = report_headline(tmp_path, scale_from_plan(plan, "reduced"), ["tuned"])
    text = written[-1].read_text()
    assert "| tuned | s2r2l | 3 |" in text and "| yes |" in text and "fixed-time" not in text


def test_target_needs_the_whole_interval_below_zero():
    row = {"mean_avg_delay_s_vs_mp_high": 0.5, "trip_delay_s_vs_mp_high": -3.0, "throughput_veh_h_vs_mp_pct": 0.0}
    assert not target_met(row)
    assert target_met({**row, "mean_avg_delay_s_vs_mp_high": -0.1})
    assert not target_met({**row, "mean_avg_delay_s_vs_mp_high": -0.1, "throughput_veh_h_vs_mp_pct": -1.5})
