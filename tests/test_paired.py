"""Changes paired by test seed: Holm's adjustment, the t-test's edge cases and the naming of the
seeds a report holds, by hand."""

from __future__ import annotations

import math

import pytest

from sb3_tsc.reproduce import Scale
from sb3_tsc.reproduce.paired import change_cell, correct_family, held_description, holm, paired_changes, seed_label, t_test


def test_holm_by_hand():
    # sorted 0.01, 0.03, 0.04: 3 x 0.01 = 0.03, 2 x 0.03 = 0.06, max(0.06, 1 x 0.04) = 0.06; NaN is no test
    assert holm([0.04, 0.01, math.nan, 0.03]) == pytest.approx([0.06, 0.03, math.nan, 0.06], nan_ok=True)
    assert holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])  # capped at 1
    assert holm([]) == []


def test_the_family_counts_the_tests_with_a_p_value():
    tests = [t_test([-10.0, -12.0, -8.0]), t_test([5.0]), t_test([1.0, -1.0, 0.0])]
    assert correct_family(tests) == 2
    assert math.isnan(tests[1]["p_holm"]) and math.isnan(tests[1]["sim_high"]) and tests[1]["pct"] == 5.0
    # m = 2, df 2: t quantile at 1 - 0.05 / 4 = 0.9875, exact: (2a - 1) / sqrt(2a(1 - a))
    q = (2 * 0.9875 - 1) / math.sqrt(2 * 0.9875 * 0.0125)
    assert tests[0]["sim_high"] == pytest.approx(-10 + q * 2 / math.sqrt(3))


def test_equal_changes_on_every_seed():
    same = t_test([-4.0, -4.0, -4.0])
    assert same["p"] == 0.0 and same["low"] == same["high"] == -4.0
    none = t_test([0.0, 0.0])
    assert none["p"] == 1.0
    assert math.isnan(t_test([])["pct"]) and t_test([])["n"] == 0


def test_changes_pair_only_the_seeds_both_hold():
    got = paired_changes({"seed7101": 90.0, "seed7102": math.nan, "seed7103": 50.0}, {"seed7101": 100.0, "seed7102": 100.0, "seed7103": 0.0})
    assert got == {"seed7101": pytest.approx(-10.0)}


def test_seeds_are_named():
    assert seed_label(["seed7103", "seed7101", "seed7102", "seed7104", "seed7105"]) == "7101-7105"
    assert seed_label(["seed7101", "seed7103"]) == "7101, 7103"
    assert seed_label(["seed7101", "seed7102"]) == "7101, 7102"
    assert seed_label(["seed7201", "seed7202", "seed7203", "seed7205"]) == "7201-7203, 7205"
    assert seed_label([]) == "none"


def test_a_description_names_the_seeds_held_not_the_scale_s_list():
    scale = Scale(name="paper", train_episodes=50, train_episode_s=20000.0, eval_episode_s=20000.0, seeds=(0, 1, 2), test_seeds=(7201, 7202, 7203))
    assert "[0, 1, 2]" in scale.describe() and "[7201, 7202, 7203]" in scale.describe()
    text = held_description(scale, ["seed7201"])
    assert text.endswith("(test demand), test seed 7201 (paired with training seed 0)") and text.startswith("scale 'paper': 50 training episodes")
    assert held_description(scale, ["seed7203", "seed7202"]).endswith("test seeds 7202, 7203 (paired with training seeds 1, 2)")
    assert held_description(scale, ["seed0", "seed1", "seed2"], tested=False).endswith("(test demand), training seeds 0-2")


def test_a_cell_shows_the_simultaneous_interval_and_the_star():
    row = {"d_vs_mp_pct": -10.0, "d_vs_mp_sim_low": -18.83, "d_vs_mp_sim_high": -1.17, "d_vs_mp_p_holm": 0.039}
    assert change_cell(row, "d") == "-10.0 [-18.8, -1.2]*"
    assert change_cell({**row, "d_vs_mp_p_holm": 0.06}, "d") == "-10.0 [-18.8, -1.2]"
    assert change_cell({"d_vs_mp_pct": 3.0, "d_vs_mp_sim_low": math.nan, "d_vs_mp_sim_high": math.nan, "d_vs_mp_p_holm": math.nan}, "d") == "+3.0 [n/a]"
    assert change_cell({}, "d") == "n/a"
