"""What users read: bounds on settings, examples in messages, labels and lines of the command line."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from sb3_tsc.cli.commands import summary_line
from sb3_tsc.errors import ConfigError
from sb3_tsc.runner.config import TrainConfig, load_config
from sb3_tsc.scenario import GridSpec
from sb3_tsc.scenario.reality import RealityConfig

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("threads", [0, -2, 257])
def test_torch_threads_outside_its_range_is_refused(threads):
    with pytest.raises(ConfigError, match=rf"torch_threads={threads} is outside 1..256"):
        TrainConfig(torch_threads=threads)


def test_a_training_toml_with_no_torch_threads_is_refused_at_load(tmp_path):
    text = (ROOT / "experiments" / "configs" / "thesis.toml").read_text().replace("torch_threads = 1", "torch_threads = 0")
    (tmp_path / "c.toml").write_text(text)
    with pytest.raises(ConfigError, match="torch_threads=0 is outside 1..256"):
        load_config(tmp_path / "c.toml")


def test_grid_and_driver_types_have_upper_bounds():
    GridSpec(rows=30, cols=2)
    with pytest.raises(ConfigError, match=r"grid size 31x4 is above the built-in grid's 30x30; .* netgenerate and pass --net"):
        GridSpec(rows=31)
    RealityConfig(driver_types=1000)
    with pytest.raises(ConfigError, match=r"driver_types=1000000 is outside 1..1000"):
        RealityConfig(driver_types=1_000_000)


def test_messages_never_offer_none_as_a_number():
    # sigma defaults to None (SUMO's own): the example must still be a number
    for kwargs, shown in (({"sigma": math.nan}, "give a number such as 1.0"), ({"tau_s": "x"}, "write e.g. tau_s = 1.0"), ({"seed": "a"}, "seed = 0")):
        with pytest.raises(ConfigError) as err:
            RealityConfig(**kwargs)
        assert shown in str(err.value) and "None" not in str(err.value)


def test_a_ppo_training_is_labelled_with_its_algorithm():
    assert TrainConfig(scheme="idql").label == "idql"
    assert TrainConfig(scheme="s2r2l", algorithm="ppo").label == "s2r2l-ppo"


def test_summary_lines_show_missing_figures_as_na():
    line = summary_line({"mean_avg_delay_s": 19.04, "trip_delay_s": None, "throughput_veh_h": 4521.6})
    assert line == "delay 19.0 s, trip delay n/a s, throughput 4522 veh/h"
    assert "n/a" in summary_line({"mean_avg_delay_s": math.nan, "trip_delay_s": 1.0, "throughput_veh_h": 1.0})


def test_the_ordering_line_shows_enough_decimals_to_tell_the_schemes_apart():
    from sb3_tsc.reproduce.headline import ordering

    def rows(**delay):
        return [{"config": "c", "controller": k, "mean_avg_delay_s": v} for k, v in delay.items()]

    assert ordering(rows(idql=50.2, s2rl=49.04, s2r2l=48.96), "c") == "config 'c': S2R2L 48.96 s < S2RL 49.04 s < IDQL 50.20 s (the thesis's ordering holds)"
    assert ordering(rows(idql=50.2, s2rl=49.0, s2r2l=49.0), "c").startswith("config 'c': S2RL 49.0 s = S2R2L 49.0 s < IDQL 50.2 s")


def test_a_run_set_without_trainings_is_described_without_them():
    from sb3_tsc.reproduce import Scale

    scale = Scale(name="quick", train_episodes=2, train_episode_s=600.0, eval_episode_s=600.0, seeds=(0,))
    assert scale.describe(training=False) == "scale 'quick': evaluation episodes of 600 s (test demand), seeds [0]"
    assert scale.describe().startswith("scale 'quick': 2 training episodes of 600 s (train demand), evaluation")


def test_an_env_seed_in_a_training_toml_is_refused_not_ignored(tmp_path):
    text = (ROOT / "experiments" / "configs" / "thesis.toml").read_text()
    assert "\n[env]\n" in text
    (tmp_path / "c.toml").write_text(text.replace("\n[env]\n", "\n[env]\nseed = 5\n", 1))
    with pytest.raises(ConfigError, match=r"\[env\] seed = 5 is not used by a training.*train --seed"):
        load_config(tmp_path / "c.toml")


def test_a_training_is_handed_only_a_scenario_it_can_save(tmp_path):
    from sb3_tsc.runner import train

    with pytest.raises(ConfigError, match="a training's scenario is a ScenarioConfig"):
        train(TrainConfig(), tmp_path / "run", scenario=object())
    assert not (tmp_path / "run").exists()
