"""The headline table: Student-t intervals, paired t-tests and their corrections over the table,
checked against values worked out by hand (closed forms of the t distribution with 1 and 2
degrees of freedom, not scipy)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from sb3_tsc.reproduce import load_plan, scale_from_plan
from sb3_tsc.reproduce.headline import claims, headline_rows, ordering, paired_change_pct, report_headline, target_met, verdict
from sb3_tsc.reproduce.tables import ci95

PLAN = Path(__file__).resolve().parents[1] / "experiments" / "configs" / "reproduce.toml"


def t2_quantile(a: float) -> float:
    """Quantile of Student's t with 2 degrees of freedom (exact)."""
    return (2 * a - 1) / math.sqrt(2 * a * (1 - a))


def t2_two_sided_p(t: float) -> float:
    """Two-sided p-value of Student's t with 2 degrees of freedom (exact)."""
    return 1 - abs(t) / math.sqrt(t * t + 2)


def test_ci95_by_hand():
    mean, half, n = ci95([1.0, 2.0, 3.0])
    # sd 1, t(0.975, 2) = 4.302653
    assert (mean, n) == (2.0, 3) and half == pytest.approx(t2_quantile(0.975) / 3**0.5, rel=1e-9)
    assert ci95([5.0])[0] == 5.0 and ci95([5.0])[1] != ci95([5.0])[1]  # one seed: no interval (nan)


def test_changes_are_paired_by_seed():
    mean, low, high, n = paired_change_pct({"seed0": 90.0, "seed1": 110.0, "seed9": 1.0}, {"seed0": 100.0, "seed1": 100.0})
    # -10 % and +10 %: mean 0, sd 14.142, t(0.975, 1) = tan(pi (0.975 - 1/2)) = 12.7062 -> half-width 127.06; seed9 has no partner
    half = math.tan(math.pi * 0.475) * math.sqrt(200) / math.sqrt(2)
    assert n == 2 and mean == pytest.approx(0.0) and high == pytest.approx(half, rel=1e-9) and low == pytest.approx(-half, rel=1e-9)


def _write(root, folder, seed, delay, trip, throughput, **extra):
    d = root / folder / f"seed{seed}"
    d.mkdir(parents=True)
    summary = {"mean_avg_delay_s": delay, "trip_delay_s": trip, "throughput_veh_h": throughput, "dropped": 10, **extra}
    (d / "summary.json").write_text(json.dumps(summary))


def _two_rows(root, s2r2l_delay, s2r2l_throughput=(1000.0, 1000.0, 1000.0), seeds=(7101, 7102, 7103)):
    """Max Pressure (delay 100, trip delay 200, throughput 1000 on every seed) and S2R2L with
    trip delay changes -10, -15... as given: a family of 3 comparisons."""
    for seed, delay, trip, q in zip(seeds, s2r2l_delay, (180.0, 176.0, 184.0), s2r2l_throughput):
        _write(root, "testing/controllers/max-pressure", seed, 100.0, 200.0, 1000.0)
        _write(root, "testing/tuned/s2r2l", seed, delay, trip, q)
    return {r["controller"]: r for r in headline_rows(root, ["tuned"])}


def test_t_test_holm_and_simultaneous_intervals_by_hand(tmp_path):
    rows = _two_rows(tmp_path, (90.0, 93.0, 87.0), (1000.0, 1010.0, 990.0))
    s = rows["s2r2l"]
    # delay changes -10, -7, -13: mean -10, sd 3; trip delay -10, -12, -8: mean -10, sd 2; throughput 0, +1, -1: mean 0
    se_delay, se_trip = 3 / math.sqrt(3), 2 / math.sqrt(3)
    p_delay, p_trip = t2_two_sided_p(-10 / se_delay), t2_two_sided_p(-10 / se_trip)
    assert p_delay == pytest.approx(0.0287141, abs=1e-6) and p_trip == pytest.approx(0.0130718, abs=1e-6)
    assert s["mean_avg_delay_s_vs_mp_pct"] == pytest.approx(-10.0)
    assert s["mean_avg_delay_s_vs_mp_p"] == pytest.approx(p_delay, rel=1e-9)
    assert s["trip_delay_s_vs_mp_p"] == pytest.approx(p_trip, rel=1e-9)
    assert s["throughput_veh_h_vs_mp_p"] == pytest.approx(1.0)
    # uncorrected 95 % interval
    q = t2_quantile(0.975)
    assert (s["mean_avg_delay_s_vs_mp_low"], s["mean_avg_delay_s_vs_mp_high"]) == pytest.approx((-10 - q * se_delay, -10 + q * se_delay))
    # Holm over m = 3: trip 3 p, delay max(3 p_trip, 2 p_delay), throughput 1
    assert s["family_size"] == 3
    assert s["trip_delay_s_vs_mp_p_holm"] == pytest.approx(3 * p_trip, rel=1e-9)
    assert s["mean_avg_delay_s_vs_mp_p_holm"] == pytest.approx(2 * p_delay, rel=1e-9)
    assert s["throughput_veh_h_vs_mp_p_holm"] == pytest.approx(1.0)
    # Bonferroni-simultaneous: t quantile at 1 - 0.05 / 6 = 7.6489
    qm = t2_quantile(1 - 0.05 / 6)
    assert qm == pytest.approx(7.6489, abs=1e-4)
    assert s["trip_delay_s_vs_mp_sim_low"] == pytest.approx(-10 - qm * se_trip) and s["trip_delay_s_vs_mp_sim_high"] == pytest.approx(-10 + qm * se_trip)
    assert s["mean_avg_delay_s_vs_mp_sim_high"] == pytest.approx(-10 + qm * se_delay)  # +3.25: above 0
    assert s["target_met"] is False  # the delay's simultaneous interval holds 0 (its uncorrected one does not)
    assert s["mean_avg_delay_s_vs_mp_high"] == pytest.approx(-10 + q * se_delay) and s["mean_avg_delay_s_vs_mp_high"] < 0
    assert s["mean_avg_delay_s_vs_mp_p_holm"] > 0.05 > s["trip_delay_s_vs_mp_p_holm"]  # 0.057 and 0.039
    text = claims(s)
    assert "delay -10.0 [-23.2, +3.2], not established" in text and "trip delay -10.0 [-18.8, -1.2]*, lower than Max Pressure" in text


def test_the_target_flips_when_one_seed_crosses(tmp_path):
    # delay changes -10, -12, -8 (sim. high -1.17 < 0): met; seed 7103 at -3 instead: sim. high +12.5, not met
    met = _two_rows(tmp_path / "a", (90.0, 88.0, 92.0))["s2r2l"]
    missed = _two_rows(tmp_path / "b", (90.0, 88.0, 97.0))["s2r2l"]
    qm = t2_quantile(1 - 0.05 / 6)
    assert met["mean_avg_delay_s_vs_mp_sim_high"] == pytest.approx(-10 + qm * 2 / math.sqrt(3))
    assert met["target_met"] is True and missed["target_met"] is False
    assert "delay -10.0 [-18.8, -1.2]*, lower than Max Pressure" in claims(met)
    assert claims(missed).startswith("tuned s2r2l (test seeds 7101-7103), changes in %: delay -8.3 [-29.2, +12.5], not established (the interval holds 0);")
    assert claims(missed).endswith("; target not met") and "lower than Max Pressure" in claims(missed)  # the trip delay's
    # throughput: mean change -2.9 / 3 = -0.97 % is enough, -3.1 / 3 = -1.03 % is not
    assert _two_rows(tmp_path / "c", (90.0, 88.0, 92.0), (1000.0, 1000.0, 971.0))["s2r2l"]["target_met"] is True
    assert _two_rows(tmp_path / "d", (90.0, 88.0, 92.0), (1000.0, 1000.0, 969.0))["s2r2l"]["target_met"] is False


def test_rows_name_their_seeds_and_one_seed_has_no_interval(tmp_path):
    for seed in (7101, 7102, 7103, 7104, 7105):
        _write(tmp_path, "testing/controllers/max-pressure", seed, 100.0, 200.0, 1000.0)
    for seed in (7101, 7103):
        _write(tmp_path, "testing/tuned/s2r2l", seed, 80.0 + seed % 2, 150.0, 1000.0)
    _write(tmp_path, "testing/tuned/idql", 7102, 90.0, 150.0, 1000.0)
    rows = {r["controller"]: r for r in headline_rows(tmp_path, ["tuned"])}
    assert rows["max-pressure"]["test_seeds"] == "7101-7105" and rows["s2r2l"]["test_seeds"] == "7101, 7103"
    idql = rows["idql"]
    assert idql["mean_avg_delay_s_vs_mp_pct"] == pytest.approx(-10.0) and idql["target_met"] is None  # no verdict but S2R2L's
    assert all(math.isnan(idql[f"mean_avg_delay_s_vs_mp_{f}"]) for f in ("low", "high", "p", "p_holm", "sim_low", "sim_high"))
    assert "delay -10.0 [n/a], not established (fewer than 2 paired seeds)" in claims(idql)
    text = report_headline(tmp_path, scale_from_plan(load_plan(PLAN), "reduced"), ["tuned"])[-1].read_text()
    assert "| tuned | s2r2l | 2 | 7101, 7103 |" in text and "| tuned | idql | 1 | 7102 |" in text
    assert "| -10.0 [n/a] |" in text and "m = 3 comparisons" in text  # S2R2L's three only: IDQL's have no test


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
    assert s["family_size"] == 12  # 4 rows x 3 quantities
    assert s["target_met"] is True
    assert rows["idql"]["target_met"] is None and rows["s2rl"]["target_met"] is None and rows["max-pressure"]["target_met"] is None
    assert "the thesis's ordering holds" in ordering(list(rows.values()), "tuned")
    plan = load_plan(PLAN)
    written = report_headline(tmp_path, scale_from_plan(plan, "reduced"), ["tuned"])
    text = written[-1].read_text()
    assert "| tuned | s2r2l | 3 | 0-2 |" in text and "| yes |" in text and "fixed-time" not in text
    assert "m = 12 comparisons" in text and "Holm" in text and "1 - 0.05 / (2 x 12)" in text
    assert "order of the mean delays (means only, not a test)" in text
    csv = written[0].read_text().splitlines()[0].split(",")
    for column in ("mean_avg_delay_s_vs_mp_low", "mean_avg_delay_s_vs_mp_p", "mean_avg_delay_s_vs_mp_p_holm", "mean_avg_delay_s_vs_mp_sim_high"):
        assert column in csv


def test_a_one_seed_section_names_that_seed_only(tmp_path):
    # the paper scale lists seeds [0, 1, 2]; the section ran one test seed
    _write(tmp_path, "testing/controllers/max-pressure", 7201, 100.0, 200.0, 1000.0, entry_wait_over_limit_share=0.125)
    _write(tmp_path, "testing/tuned/s2r2l", 7201, 90.0, 190.0, 1000.0, mean_avg_delay_incl_entering_s=95.0)
    text = report_headline(tmp_path, scale_from_plan(load_plan(PLAN), "paper"), ["tuned"])[-1].read_text()
    assert "test seed 7201 (paired with training seed 0)." in text
    assert "[0, 1, 2]" not in text and "0-2" not in text and "7202" not in text and "7203" not in text
    assert "| 95.0 |" in text and "| 0.125 |" in text  # the new summary keys, where a summary has them
    assert "*" not in text.split("|---|")[1].split("\n- ")[0]  # one seed: no test, no star
    assert "no intervals or p-values (n/a)" in text


def test_target_needs_the_whole_simultaneous_interval_below_zero():
    row = {"mean_avg_delay_s_vs_mp_sim_high": 0.5, "trip_delay_s_vs_mp_sim_high": -3.0, "throughput_veh_h_vs_mp_pct": 0.0}
    assert not target_met(row)
    assert target_met({**row, "mean_avg_delay_s_vs_mp_sim_high": -0.1})
    assert not target_met({**row, "mean_avg_delay_s_vs_mp_sim_high": -0.1, "throughput_veh_h_vs_mp_pct": -1.5})
    assert not target_met({**row, "mean_avg_delay_s_vs_mp_sim_high": math.nan, "trip_delay_s_vs_mp_sim_high": math.nan})


def test_the_words_never_claim_more_than_the_interval():
    assert verdict(-3.0, -0.01) == "lower than Max Pressure"
    assert verdict(0.01, 3.0) == "higher than Max Pressure"
    for low, high in ((-3.0, 0.0), (-3.0, 0.5), (0.0, 2.0), (math.nan, math.nan), (-3.0, math.nan)):
        assert verdict(low, high).startswith("not established")
