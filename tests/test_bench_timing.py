"""The training benchmark's timers: SUMO's step, the env's step and the episode, from one run."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from sb3_tsc.benchmark.timing import in_child
from sb3_tsc.benchmark.training import time_training
from sb3_tsc.runner.config import load_config

ROOT = Path(__file__).resolve().parents[1]


def test_the_env_step_lies_between_sumo_step_and_the_episode(tmp_path):
    config = load_config(ROOT / "experiments" / "configs" / "thesis.toml").with_overrides(
        episodes=2, seed=3, validation_every=0, env={"episode_s": 400.0}, learner={"learning_starts": 4}
    )
    result = in_child(time_training, config.to_dict(), str(tmp_path), True)  # a fresh process: the timers patch it
    # one episode's timers (the last), not both episodes' sums: each at most that episode's wall time
    assert 0 < result["step_s"] < result["env_step_s"] < result["episode_wall_s"] < result["run_wall_s"]
    with (tmp_path / "training" / "episodes.csv").open() as f:
        walls = [float(r["wall_s"]) for r in csv.DictReader(f)]
    assert result["episode_wall_s"] == walls[-1] and len(walls) == 2
    ops, args = result["replay"]
    assert any(op[0] == "step" for op in ops) and "--seed" in args


def test_a_lane_stretch_is_held_by_its_corners():
    from sb3_tsc.benchmark.zones import zone_points

    shape = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)]
    assert zone_points(shape, 5.0) == [(5.0, 0.0), (10.0, 0.0), (10.0, 10.0)]
    assert zone_points(shape, 0.0) == shape  # a whole lane
    assert zone_points(shape, 15.0) == [(10.0, 5.0), (10.0, 10.0)]


def test_the_zone_circles_hold_every_zone_vehicle():
    from sb3_tsc.benchmark.zones import THESIS, measure_zones

    r = in_child(measure_zones, THESIS, 600.0, 2)
    assert r["steps"] == 120 and r["mismatches"] == 0 and r["junctions"] == 24  # the 16 lights and the 8 exits of the one-way grid
    assert 0 < r["in_zones"] <= r["in_circles"] <= r["vehicles"]


def test_the_race_is_won_at_the_first_validation_at_or_below_max_pressure():
    from sb3_tsc.benchmark.race import first_beat

    result = {"rule_s": 50.0, "validations": [(2, 1.0, 70.0), (4, 2.1, 50.0), (6, 3.0, 40.0)]}
    assert first_beat(result) == (4, 2.1, 50.0)  # equal counts as beaten
    assert first_beat({**result, "rule_s": 30.0}) is None


def test_a_short_race_records_every_validation_after_its_training_minutes(tmp_path):
    from sb3_tsc.benchmark.race import race

    config = load_config(ROOT / "experiments" / "configs" / "thesis.toml").with_overrides(episodes=2, seed=3, validation_every=1, env={"episode_s": 400.0})
    r = in_child(race, config.to_dict(), "max-pressure", str(tmp_path))
    assert [v[0] for v in r["validations"]] == [1, 2] and r["episodes"] == 2
    with (tmp_path / "training" / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    walls_s = [float(row["wall_s"]) for row in rows]
    assert [v[1] for v in r["validations"]] == pytest.approx([walls_s[0] / 60, (walls_s[0] + walls_s[1]) / 60], rel=1e-12)
    summary = json.loads((tmp_path / "max-pressure" / "summary.json").read_text())
    saved = json.loads((tmp_path / "max-pressure" / "config.json").read_text())
    assert r["rule_s"] == summary["trip_delay_s"] and saved["env"]["seed"] == config.validation_seed  # the validation episode


def test_the_benchmark_maps_total_is_a_hundred_episodes_a_map():
    from sb3_tsc.benchmark.training import resco_total

    # 8 maps whose last episodes took 60 s together, SUMO alone 27 s: 100 x 60 s = 1.67 h, 100 x 27 s = 0.75 h
    assert resco_total(8, 60.0, 27.0).endswith("1.7 h; SUMO alone on them 0.8 h (target <= 2 h: met)")
    assert resco_total(8, 180.0, 36.0).endswith("5.0 h; SUMO alone on them 1.0 h (target <= 2 h: MISSED)")
    assert resco_total(8, 360.0, 90.0).endswith("10.0 h; SUMO alone on them 2.5 h (target <= 2 h: MISSED; the target is below SUMO alone)")


def test_the_thesis_scale_total_is_fifty_episodes_of_20000_s():
    from sb3_tsc.benchmark.training import thesis_total

    # an episode of 20000 s in 30 s, SUMO alone 18 s: 50 x 30 s = 25 min, 50 x 18 s = 15 min
    assert thesis_total(30.0, 18.0, 20000.0).endswith("25 min; SUMO alone on it 15 min (target <= 30 min: met)")
    # a 2000 s episode in 6 s is 60 s per 20000 s: 50 min; SUMO alone 2.4 s, 20 min
    assert thesis_total(6.0, 2.4, 2000.0).endswith("50 min; SUMO alone on it 20 min (target <= 30 min: MISSED)")
    # SUMO alone needing 60 s per episode (50 min) puts the target below its floor
    assert thesis_total(90.0, 60.0, 20000.0).endswith("75 min; SUMO alone on it 50 min (target <= 30 min: MISSED; the target is below SUMO alone)")


def test_the_maps_are_timed_with_the_configuration_their_search_chose(tmp_path, monkeypatch):
    import sb3_tsc.benchmark.training as training

    configs = tmp_path / "experiments" / "configs"
    configs.mkdir(parents=True)
    monkeypatch.setattr(training, "CONFIGS", configs)
    assert training.map_config() == "resco-dqn"  # no search has chosen
    chosen = tmp_path / "results" / "resco-search" / "chosen.json"
    chosen.parent.mkdir(parents=True)
    chosen.write_text(json.dumps({"candidate": "mine", "score": 0.1}))
    assert training.map_config() == "resco-dqn"  # a choice with no configuration file
    (configs / "mine.toml").write_text('base = "resco-dqn"\n')
    assert training.map_config() == "mine"
    chosen.write_text("{not json")
    assert training.map_config() == "resco-dqn"


def test_the_peer_keeps_the_waiting_memory_this_env_keeps():
    """SUMO pays for the waiting-time memory at every step; the peer runs with this env's (the
    episode and a second: a whole trip's waiting) so that both simulate the same work."""
    from sb3_tsc.benchmark.peer import env_waiting_memory_s

    network = {"net": "any.net.xml", "routes": "any.rou.xml", "sumo_args": []}
    assert env_waiting_memory_s(network, 3600.0, 0) == 3601
    assert env_waiting_memory_s(network, 1800.0, 5) == 1801
