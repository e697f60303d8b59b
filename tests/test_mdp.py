"""The MDP's parts by name: every observation and reward worked out by hand on a crafted state,
the PettingZoo API for every combination on a two-way grid with left-turn phases, and a training
with the field's choices there."""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from sb3_tsc.env import EnvConfig, TrafficSignalEnv
from sb3_tsc.env.observations import OBSERVATIONS
from sb3_tsc.env.rewards import REWARDS
from sb3_tsc.errors import ConfigError
from sb3_tsc.runner import make_env
from sb3_tsc.scenario import FileScenario
from sb3_tsc.scenario.generated import generate_network, random_trips
from sb3_tsc.wrappers import apply_scheme

ROOT = Path(__file__).resolve().parents[1]
CAPACITY = 150 / 7  # vehicles a 150 m zone holds at 7 m each
TWO_WAY_LEFT_TURNS = ["--grid", "--grid.number", "3", "--grid.length", "200", "--grid.attach-length", "200", "--default.lanenumber", "2",
                      "--turn-lanes", "1", "--turn-lanes.length", "60", "--tls.guess", "true", "--no-turnarounds", "true",
                      "--default-junction-type", "traffic_light"]  # fmt: skip


def crafted(grid_net, empty_routes, **mdp):
    """Three vehicles halted on lane In01_X11_0 and one moving at 5 m/s on In01_X11_1, one step in."""
    env = TrafficSignalEnv(FileScenario(net_file=grid_net, route_files=[empty_routes]), EnvConfig(episode_s=200.0, warmup_s=0.0, **mdp))
    env.reset(seed=3)
    api = env.sim.api
    api.route.add("row1", ["In01_X11", "X11_X12"])
    for k, pos in enumerate((100.0, 110.0, 120.0)):
        api.vehicle.add(f"stopped{k}", "row1", typeID="car", departLane="0", departPos=str(pos), departSpeed="0")
    api.vehicle.add("mover", "row1", typeID="car", departLane="1", departPos="10", departSpeed="5")
    for vehicle in ("stopped0", "stopped1", "stopped2", "mover"):
        api.vehicle.setLaneChangeMode(vehicle, 0)
    api.simulationStep()
    for k in range(3):
        api.vehicle.setSpeed(f"stopped{k}", 0.0)
    api.vehicle.setSpeed("mover", 5.0)
    return env


def hold(env):
    return {a: t.stage for a, t in env.timers.items()}


def test_the_thesis_mdp_is_the_default_and_is_saved_as_before():
    config = EnvConfig()
    assert (config.observation, config.reward, config.actions) == ("thesis", "thesis", "stages")
    assert not {"observation", "reward", "actions"} & set(config.to_dict())  # configurations saved before stay the same
    assert EnvConfig(actions="phases").actions == "stages"  # the field's name for the same actions
    assert EnvConfig.from_dict(EnvConfig(observation="lanes", reward="queue").to_dict()).observation == "lanes"
    for bad, message in (({"observation": "pixels"}, "unknown observation 'pixels'; choose one of thesis, lanes, pressure"),
                         ({"reward": "speed"}, "unknown reward 'speed'; choose one of thesis, queue, waiting, pressure"),
                         ({"actions": "cycle"}, "unknown action set 'cycle'; choose one of stages, phases")):  # fmt: skip
        with pytest.raises(ConfigError, match=message):
            EnvConfig(**bad)


def test_lanes_observation_on_a_crafted_state(grid_net, empty_routes):
    env = crafted(grid_net, empty_routes, observation="lanes")
    assert env.observation_space("X11").shape == (4 * 4 + 2 + 1,)
    obs, *_ = env.step(hold(env))
    api = env.sim.api
    waited = sum(api.vehicle.getAccumulatedWaitingTime(f"stopped{k}") for k in range(3))  # SUMO's own count
    limit = api.lane.getMaxSpeed("In01_X11_1")
    # lanes in link order: In11_X11_0, In11_X11_1, In01_X11_0, In01_X11_1; each: count, queue, waiting, speed
    expected = [0, 0, 0, 0, 0, 0, 0, 0, 3 / CAPACITY, 3 / CAPACITY, waited / (CAPACITY * 60), 0,
                1 / CAPACITY, 0, 0, api.vehicle.getSpeed("mover") / limit, 1, 0, 5 / 60]  # fmt: skip
    np.testing.assert_allclose(obs["X11"], expected, atol=1e-6)
    assert waited > 0 and obs["X11"][15] == pytest.approx(5.0 / limit, abs=1e-6)
    env.close()


def test_time_features_keep_a_two_minute_scale_without_a_maximum_green(grid_net, empty_routes):
    """A protocol without a maximum green (the benchmark maps': 3600 s) reads time over 120 s."""
    from sb3_tsc.env import SignalTiming

    env = crafted(grid_net, empty_routes, observation="lanes", timing=SignalTiming(max_green_s=3600.0))
    obs, *_ = env.step(hold(env))
    waited = sum(env.sim.api.vehicle.getAccumulatedWaitingTime(f"stopped{k}") for k in range(3))
    assert obs["X11"][10] == pytest.approx(waited / (CAPACITY * 120), abs=1e-6)
    assert obs["X11"][-1] == pytest.approx(5 / 120, abs=1e-6)
    env.close()


def test_pressure_observation_on_a_crafted_state(grid_net, empty_routes):
    env = crafted(grid_net, empty_routes, observation="pressure")
    obs, *_ = env.step(hold(env))
    # movements of X11: In11->X21, In11->X12, In01->X21, In01->X12; 4 vehicles on In01, none sensed downstream
    np.testing.assert_allclose(obs["X11"], [0, 0, 4 / CAPACITY, 4 / CAPACITY, 1, 0, 5 / 60], atol=1e-6)
    assert env.observation_space("X11").low.min() == -1.0
    env.close()


@pytest.mark.parametrize("reward,second_step", [("thesis", -15.0), ("queue", -3.0), ("waiting", -15.0), ("pressure", -4.0)])
def test_every_reward_on_a_crafted_state(grid_net, empty_routes, reward, second_step):
    env = crafted(grid_net, empty_routes, reward=reward)
    env.step(hold(env))
    _obs, rewards, *_ = env.step(hold(env))
    # the three halted vehicles wait the whole 5 s step in the zone (15 s); 3 halt; 4 on X11's incoming edges, 0 leaving
    assert rewards["X11"] == pytest.approx(second_step)
    assert all(r == 0.0 for a, r in rewards.items() if a != "X11")
    env.close()


@pytest.fixture(scope="module")
def two_way_grid(tmp_path_factory):
    folder = tmp_path_factory.mktemp("twoway")
    net = generate_network(folder / "net.net.xml", TWO_WAY_LEFT_TURNS)
    return net, random_trips(net, folder / "trips.rou.xml", 400.0, 1.0, seed=0)


@pytest.mark.parametrize("observation,reward", list(itertools.product(OBSERVATIONS, REWARDS)))
def test_the_parallel_api_holds_for_every_combination(two_way_grid, observation, reward):
    net, routes = two_way_grid
    env = make_env(FileScenario(net_file=net, route_files=[routes]), EnvConfig(episode_s=200.0, warmup_s=0.0, observation=observation, reward=reward))
    assert env.action_space("B1").n == 4  # through and protected left on both axes
    parallel_api_test(env, num_cycles=20)
    env.close()
    s2r2l = apply_scheme(make_env(FileScenario(net_file=net, route_files=[routes]), EnvConfig(episode_s=200.0, warmup_s=0.0, observation=observation, reward=reward)), "s2r2l")
    obs, _ = s2r2l.reset(seed=0)
    assert all(s2r2l.observation_space(a).contains(o) for a, o in obs.items())  # the schemes work on every observation
    s2r2l.close()


@pytest.mark.parametrize("network", ["thesis grid", "two-way grid with left turns"])
def test_train_and_evaluate_with_the_fields_mdp(two_way_grid, tmp_path, network):
    net, routes = two_way_grid
    files = ["--net", str(net), "--routes", str(routes)] if network.startswith("two-way") else []
    run, common = tmp_path / "run", [*files, "--warmup-s", "100", "--no-progress"]
    train = [sys.executable, str(ROOT / "experiments" / "run.py"), "train", "--observation", "lanes", "--reward", "queue", "--actions", "phases",
             "--scheme", "s2r2l", "--episodes", "1", "--seconds", "400", "--out", str(run), *common]  # fmt: skip
    proc = subprocess.run(train, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    saved = json.loads((run / "config.json").read_text())["train"]["env"]
    assert (saved["observation"], saved["reward"]) == ("lanes", "queue")
    evaluate = [sys.executable, str(ROOT / "experiments" / "run.py"), "evaluate", "--checkpoint", str(run), "--seconds", "300", "--out", str(tmp_path / "eval"), "--no-progress"]
    proc = subprocess.run(evaluate, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "eval" / "config.json").read_text())["env"]["observation"] == "lanes"
    resumed = subprocess.run([sys.executable, str(ROOT / "experiments" / "run.py"), "train", "--resume", str(run), "--reward", "pressure"], capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 2 and "drop --reward" in resumed.stderr


def test_a_new_episode_reads_none_of_the_last_episodes_vehicles(grid_net, tmp_path):
    # libsumo keeps a simulation's subscription results until the next one's first step
    routes = tmp_path / "r.rou.xml"
    routes.write_text('<routes><vType id="car" length="5" minGap="2"/>'
                      '<flow id="f" type="car" begin="0" end="400" from="In11_X11" to="X41_Out11" probability="0.5"/></routes>')  # fmt: skip
    env = make_env(FileScenario(net_file=grid_net, route_files=[routes]), EnvConfig(episode_s=400.0, warmup_s=0.0, observation="lanes"))
    env.reset(seed=1)
    for _ in range(30):
        env.step(hold(env))
    assert env.snapshot.lane_count.sum() > 0
    obs, _ = env.reset(seed=2)
    assert len(env.snapshot.accumulated_wait_s) == 0 and env.snapshot.lane_count.sum() == 0
    assert all(float(o[:-3].sum()) == 0.0 for o in obs.values())  # no lane value before the first vehicle enters
    env.close()
