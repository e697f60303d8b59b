"""Domain randomisation: the ranges, their draws, and an env that simulates another draw each episode."""

import pytest

from sb3_tsc.env import EnvConfig
from sb3_tsc.errors import ConfigError
from sb3_tsc.runner import ScenarioConfig, make_env
from sb3_tsc.scenario.randomisation import RealityRanges


def test_draws_are_seeded_within_their_ranges_and_keep_the_fixed_settings():
    ranges = RealityRanges.from_dict({"tau_s": [0.8, 1.6], "demand_level": [0.5, 1.5], "driver_spread": 0.2})
    draws = [ranges.draw(seed) for seed in range(20)]
    assert all(0.8 <= d.tau_s <= 1.6 and 0.5 <= d.demand_level <= 1.5 and d.driver_spread == 0.2 for d in draws)
    assert ranges.draw(7) == ranges.draw(7) and ranges.draw(7) != ranges.draw(8)
    assert [d.seed for d in draws] == list(range(20))
    # nothing else drawn: the settings without a range keep the simulator's values
    assert all(d.sigma is None and d.od_weight_spread == 0.0 for d in draws)
    assert RealityRanges.from_dict(ranges.to_dict()) == ranges


@pytest.mark.parametrize(
    "settings,message",
    [
        ({"colour": [0, 1]}, "'colour' cannot be drawn"),
        ({"miss_rate": [0.0, 0.2]}, "'miss_rate' cannot be drawn"),
        ({"tau_s": [2.0, 1.0]}, "low above high"),
        ({"tau_s": [1.0]}, "is not a range"),
        ({"sigma": [0.5, 1.5]}, "sigma=1.5 is outside"),
        ({"tau_s": [1.0, 2.0], "seed": 3}, "cannot fix the seed"),
        ({"driver_spread": 0.1}, "names no setting to draw"),
    ],
)
def test_bad_ranges_get_one_line_errors(settings, message):
    with pytest.raises(ConfigError, match=message) as info:
        RealityRanges.from_dict(settings)
    assert "\n" not in str(info.value)


def test_a_scenario_has_a_reality_or_draws_one():
    with pytest.raises(ConfigError, match="both reality and randomise"):
        ScenarioConfig(reality={"tau_s": 1.2}, randomise={"tau_s": [1.0, 2.0]})
    config = ScenarioConfig(rows=2, cols=2, randomise={"demand_level": [0.5, 1.5]})
    assert ScenarioConfig.from_dict(config.to_dict()) == config
    assert "randomise" not in ScenarioConfig().to_dict()  # saved configurations without it are unchanged
    scenario = config.build()
    assert scenario.for_episode(4).reality == config.randomise.draw(4) and scenario.for_episode(4).randomise is None
    assert ScenarioConfig(rows=2, cols=2).build().for_episode(4).reality is None


def test_every_episode_simulates_the_draw_of_its_seed(tmp_path):
    config = ScenarioConfig(rows=2, cols=2, randomise={"demand_level": [0.3, 1.5], "tau_s": [0.8, 1.6]})
    env = make_env(config, EnvConfig(episode_s=120.0, warmup_s=0.0, seed=0), work_dir=tmp_path / "env", tripinfo=False)
    seen = []
    try:
        for _ in range(2):
            env.reset()
            drawn = config.build().for_episode(env.episode_seed).reality
            assert env.sim.api.vehicletype.getTau("car") == pytest.approx(drawn.tau_s)
            routes = (tmp_path / "env" / "episode" / "test.rou.xml").read_text()
            assert f'probability="{0.0}"' not in routes
            seen.append((env.episode_seed, drawn.demand_level, routes))
            while env.agents:
                env.step({a: 0 for a in env.agents})
    finally:
        env.close()
    assert seen[0][0] != seen[1][0] and seen[0][1] != seen[1][1] and seen[0][2] != seen[1][2]
    # the route files are the episode's; the network stays the scenario's
    assert env.inputs.net_file.parent == tmp_path / "env"


def test_the_command_line_evaluates_in_reality_and_refuses_bad_settings(tmp_path):
    import json
    import subprocess
    import sys
    from pathlib import Path

    run = [sys.executable, str(Path(__file__).resolve().parents[1] / "experiments" / "run.py")]
    reality = tmp_path / "reality.toml"
    reality.write_text("[reality]\nseed = 3\ntau_s = 1.5\ndemand_level = 1.2\nmiss_rate = 0.1\n")
    out = tmp_path / "mp"
    proc = subprocess.run([*run, "evaluate", "--rows", "2", "--cols", "2", "--seconds", "400", "--reality", str(reality), "--out", str(out), "--no-progress"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    described = json.loads((out / "config.json").read_text())["scenario"]["reality"]
    assert described["tau_s"] == 1.5 and described["demand_level"] == 1.2 and described["miss_rate"] == 0.1
    reality.write_text("sigma = 2.0\n")  # the settings may also fill the whole file
    proc = subprocess.run([*run, "evaluate", "--reality", str(reality)], capture_output=True, text=True)
    assert proc.returncode == 2 and "sigma=2.0 is outside [0, 1]" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_a_randomised_training_is_evaluated_on_the_scenario_as_it_is():
    from sb3_tsc.runner import TrainConfig

    config = TrainConfig(scenario=ScenarioConfig(randomise={"tau_s": [0.8, 1.6]}))
    assert config.training_scenario().randomise is not None and config.training_scenario().demand == "train"
    assert config.evaluation_scenario().randomise is None and config.evaluation_scenario().demand == "test"
