"""The environment on SUMO: crafted states, reward sign, timing rules, API contract, bad use."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from sb3_tsc.controllers import MaxPressure
from sb3_tsc.env import EnvConfig, SignalTiming, TrafficSignalEnv, transition_states
from sb3_tsc.errors import ConfigError, EpisodeError
from sb3_tsc.runner import make_env
from sb3_tsc.scenario import FileScenario, GridScenario
from sb3_tsc.wrappers import apply_scheme


def empty_env(grid_net, empty_routes, episode_s=200.0, **kwargs) -> TrafficSignalEnv:
    config = EnvConfig(episode_s=episode_s, warmup_s=0.0, **kwargs)
    return TrafficSignalEnv(FileScenario(net_file=grid_net, route_files=[empty_routes]), config)


def hold(env, agent_stage=None):
    """Actions that request each light's current stage (or the given ones)."""
    actions = {a: t.stage for a, t in env.timers.items()}
    actions.update(agent_stage or {})
    return actions


class SecondBySecond:
    """Wraps the SUMO API so every multi-second step runs one second at a time, recording states."""

    def __init__(self, api, light: str) -> None:
        self._api, self.light, self.states = api, light, []

    def simulationStep(self, target=0.0):
        while self._api.simulation.getTime() + 1e-9 < target:
            self._api.simulationStep()
            self.states.append((self._api.simulation.getTime(), self._api.trafficlight.getRedYellowGreenState(self.light)))

    def __getattr__(self, name):
        return getattr(self._api, name)


def test_spaces_and_neighbours(grid_net, empty_routes):
    env = empty_env(grid_net, empty_routes)
    assert env.possible_agents == [f"X{r}{c}" for r in range(1, 5) for c in range(1, 5)]
    for agent in env.possible_agents:
        space = env.observation_space(agent)
        assert space.shape == (11,) and space.dtype == np.float32
        assert float(space.low.min()) == 0.0 and float(space.high.max()) == 1.0
        assert env.action_space(agent).n == 2
    assert env.neighbours["X11"] == ["X12", "X21"]
    assert env.neighbours["X22"] == ["X12", "X23", "X32", "X21"]
    env.close()


def test_observation_and_reward_on_crafted_state(grid_net, empty_routes):
    env = empty_env(grid_net, empty_routes)
    env.reset(seed=3)
    api = env.sim.api
    api.route.add("row1", ["In01_X11", "X11_X12"])
    for k, pos in enumerate((100.0, 110.0, 120.0)):
        api.vehicle.add(f"stopped{k}", "row1", typeID="car", departLane="0", departPos=str(pos), departSpeed="0")
    api.vehicle.add("mover", "row1", typeID="car", departLane="1", departPos="10", departSpeed="5")
    for vehicle in ("stopped0", "stopped1", "stopped2", "mover"):
        api.vehicle.setLaneChangeMode(vehicle, 0)  # stay on the lane they were put on
    api.simulationStep()  # insert them (t = 1 s)
    for k in range(3):
        api.vehicle.setSpeed(f"stopped{k}", 0.0)
    api.vehicle.setSpeed("mover", 5.0)

    obs, rewards, *_ = env.step(hold(env))
    # lanes of X11 in link order: In11_X11_0, In11_X11_1, In01_X11_0, In01_X11_1
    # occupancy 7 m * n / 150 m, queue 7 m * halting / 150 m, stage one-hot, elapsed 5 s / 60 s
    expected = [0, 0, 21 / 150, 7 / 150, 0, 0, 21 / 150, 0, 1, 0, 5 / 60]
    np.testing.assert_allclose(obs["X11"], expected, atol=1e-6)
    assert env.step_metrics["X11_queue_veh"] == 3.0
    assert env.step_metrics["queue_veh"] == 3.0
    assert env.step_metrics["in_network"] == 4.0
    assert rewards["X11"] == 0.0  # waiting is counted from the first sensed step

    obs, rewards, *_ = env.step(hold(env))
    # three vehicles halted the whole 5 s step: the zone's waiting grew by 15 s
    assert rewards["X11"] == pytest.approx(-15.0)
    assert all(r == 0.0 for a, r in rewards.items() if a != "X11")

    for k in range(3):
        api.vehicle.setSpeed(f"stopped{k}", -1.0)  # back to normal driving
    later = []
    for _ in range(8):
        _obs, rewards, *_ = env.step(hold(env, {"X11": 1}))  # give the row its green
        later.append(rewards["X11"])
    # the waited vehicles leave the zone and take their waiting with them: positive reward
    assert max(later) >= 10.0
    env.close()


@pytest.mark.parametrize("request_kind", ["switch", "keep"])
def test_min_max_green_and_yellow(grid_net, empty_routes, request_kind):
    env = empty_env(grid_net, empty_routes, episode_s=200.0)
    env.reset(seed=0)
    rec = SecondBySecond(env.sim.api, "X22")
    env.sim.api = rec
    while env.agents:
        t = env.timers["X22"]
        wanted = 1 - t.stage if request_kind == "switch" else t.stage
        env.step(hold(env, {"X22": wanted}))
    env.close()
    times = [t for t, _ in rec.states]
    states = [s for _, s in rec.states]
    assert times == [float(k) for k in range(1, 201)]
    # runs of identical states
    runs = []
    for t, s in rec.states:
        if runs and runs[-1][0] == s:
            runs[-1][1] += 1
        else:
            runs.append([s, 1])
    greens = {"GGGrrr", "rrrGGG"}
    # every change between the two stages passes through exactly 3 s of yellow on the losing links
    for (a, _), (b, nb), (c, _) in zip(runs, runs[1:], runs[2:]):
        if a in greens and c in greens and a != c:
            assert b == ("yyyrrr" if a == "GGGrrr" else "rrryyy") and nb == 3
    for (a, _), (b, _) in zip(runs, runs[1:]):
        assert not (a in greens and b in greens), "switched without yellow"
    assert set(states) == {"GGGrrr", "yyyrrr", "rrrGGG", "rrryyy"}
    # stage time from one switch to the next (yellow + green): 10 s when switching asap, 60 s when kept
    starts = [0] + [k for k in range(1, len(states)) if states[k] in ("yyyrrr", "rrryyy") and states[k - 1] in greens]
    durations = [b - a for a, b in zip(starts, starts[1:])]
    assert durations and all(d == (10 if request_kind == "switch" else 60) for d in durations)


def test_end_to_end_test_demand_under_max_pressure(tmp_path):
    env = make_env(GridScenario(), EnvConfig(episode_s=700.0), work_dir=tmp_path)
    obs, _ = env.reset(seed=1)
    mp = MaxPressure()
    rows = []
    while env.agents:
        obs, rewards, terms, truncs, infos = env.step(mp.act(env))
        rows.append(dict(env.step_metrics))
        for agent, o in obs.items():
            assert env.observation_space(agent).contains(o)
        assert all(math.isfinite(r) for r in rewards.values())
    env.close()
    assert len(rows) == (700 - 300) // 5
    assert all(truncs.values()) and not any(terms.values())
    last = rows[-1]
    assert last["departed"] > 500 and last["arrived"] > 200  # vehicles enter, travel and leave
    assert last["loaded"] == last["departed"] + last["backlog"] + last["dropped"]
    for row in rows:
        for key in ("avg_delay_s", "queue_veh", "fuel_ml_s", "in_network", "backlog"):
            assert math.isfinite(row[key]) and row[key] >= 0
    assert max(r["fuel_ml_s"] for r in rows) > 0
    assert (tmp_path / "tripinfo.xml.gz").is_file()


@pytest.mark.parametrize("scheme", ["idql", "s2rl", "s2r2l"])
def test_parallel_api(scheme):
    env = apply_scheme(make_env(GridScenario(), EnvConfig(episode_s=400.0, warmup_s=100.0)), scheme)
    parallel_api_test(env, num_cycles=100)
    env.close()


def test_scheme_observation_sizes():
    env = apply_scheme(make_env(GridScenario(), EnvConfig(episode_s=400.0)), "s2rl")
    sizes = {a: env.observation_space(a).shape[0] for a in env.possible_agents}
    assert sizes["X11"] == 33 and sizes["X12"] == 44 and sizes["X22"] == 55 and sizes["X44"] == 33
    assert sorted(set(sizes.values())) == [33, 44, 55]
    env.close()


def test_bad_actions_and_finished_episode(grid_net, empty_routes):
    env = empty_env(grid_net, empty_routes, episode_s=10.0)
    env.reset(seed=0)
    for bad in (2, -1, "a", [0, 1], 1.5, 1.0, "1", True, np.array([0.0]), np.array([[0, 1]])):
        with pytest.raises(ConfigError, match="outside its action space"):
            env.step({"X11": bad})
    env.step({**hold(env), "X11": np.int64(1), "X12": np.array([1]), "X13": np.array(0)})  # what SB3 and samplers give
    with pytest.raises(ConfigError, match="unknown agent"):
        env.step({"Y99": 0})
    env.step(hold(env))
    assert env.agents == []
    with pytest.raises(EpisodeError, match="call reset"):
        env.step({})
    env.close()


def test_second_libsumo_env_in_one_process_is_refused(grid_net, empty_routes):
    first = empty_env(grid_net, empty_routes)
    second = empty_env(grid_net, empty_routes)
    first.reset(seed=0)
    with pytest.raises(ConfigError, match="libsumo"):
        second.reset(seed=0)
    # a TraCI environment runs beside the libsumo one
    third = empty_env(grid_net, empty_routes, backend="traci")
    third.reset(seed=0)
    assert third.time_s == 0.0
    first.step(hold(first))
    third.step(hold(third))
    assert first.time_s == 5.0 and third.time_s == 5.0
    third.close()
    first.close()
    second.reset(seed=0)  # free once the first is closed
    second.close()


def test_seeded_episodes_repeat(tmp_path):
    def run(seed):
        env = make_env(GridScenario(), EnvConfig(episode_s=400.0, warmup_s=100.0))
        env.reset(seed=seed)
        mp = MaxPressure()
        while env.agents:
            env.step(mp.act(env))
        m = dict(env.step_metrics)
        env.close()
        return m

    a, b, c = run(5), run(5), run(6)
    assert a == b
    assert a != c


def test_config_validation():
    with pytest.raises(ConfigError, match="warm-up"):
        EnvConfig(episode_s=300.0, warmup_s=300.0)
    with pytest.raises(ConfigError, match="not positive"):
        EnvConfig(episode_s=0.0)
    with pytest.raises(ConfigError, match="transition"):
        SignalTiming(control_step_s=3.0, yellow_s=3.0)
    with pytest.raises(ConfigError, match="unknown env setting"):
        EnvConfig.from_dict({"episode_seconds": 5})
    cfg = EnvConfig.from_dict({"episode_s": 1000.0, "timing": {"max_green_s": 40.0}})
    assert cfg.timing.max_green_s == 40.0 and EnvConfig.from_dict(cfg.to_dict()) == cfg


def test_decision_points_follow_the_timing_rules(grid_net, empty_routes):
    """``decision``: the agent has a choice at this observation (elapsed green >= 10 s and < 60 s);
    ``had_choice``: the request just applied decided the step (thesis Algorithm 8)."""
    env = empty_env(grid_net, empty_routes, episode_s=120.0)
    _obs, infos = env.reset(seed=0)
    flags = [(None, infos["X22"]["decision"], env.timers["X22"].elapsed_s)]
    while env.agents:
        _obs, _r, _t, _tr, infos = env.step(hold(env))  # always ask for the current stage
        flags.append((infos["X22"]["had_choice"], infos["X22"]["decision"], env.timers["X22"].elapsed_s))
    env.close()
    elapsed = [e for _h, _d, e in flags]
    assert elapsed[:14] == [0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 5]  # forced switch at 60 s
    decision = [d for _h, d, _e in flags]
    assert decision[:15] == [False, False] + [True] * 10 + [False, False, True]
    # every step's had_choice is the decision flag of the observation it was chosen on
    assert [h for h, _d, _e in flags[1:]] == decision[:-1]


def test_yellow_and_all_red_come_from_each_lights_program(tmp_path, grid_net, empty_routes):
    """A program with 2 s yellow and 1 s all-red: the env shows them at a switch, in that order;
    given yellow/all-red times replace the program's."""
    import re

    from sb3_tsc.env.topology import read_traffic_lights

    text = Path(grid_net).read_text()
    # 2 s yellow followed by a 1 s all-red phase, in every light's program
    text = re.sub(r'<phase duration="3"\s+state="([ry]+)"/>', lambda m: f'<phase duration="2" state="{m.group(1)}"/><phase duration="1" state="{"r" * len(m.group(1))}"/>', text)
    net = tmp_path / "clearance.net.xml"
    net.write_text(text)
    assert {(s.program_yellow_s, s.program_all_red_s) for s in read_traffic_lights(net).values()} == {(2.0, 1.0)}
    env = TrafficSignalEnv(FileScenario(net_file=net, route_files=[empty_routes]), EnvConfig(episode_s=200.0, warmup_s=0.0))
    assert set(env.clearance_s.values()) == {(2.0, 1.0)}
    try:
        env.reset()
        rec = SecondBySecond(env.sim.api, "X11")
        env.sim.api = rec
        for _ in range(2):  # minimum green: 10 s
            env.step({a: 0 for a in env.agents})
        rec.states.clear()
        env.step({a: 1 for a in env.agents})
        start = rec.states[0][0] - 1.0
        yellow, red = transition_states(env.lights["X11"].stages[0], env.lights["X11"].stages[1])
        green = env.lights["X11"].stages[1]
        # the state each second of the step ran under: yellow for 2 s, all-red for 1 s, then the new green
        assert rec.states == [(start + 1.0, yellow), (start + 2.0, yellow), (start + 3.0, red), (start + 4.0, green), (start + 5.0, green)]
    finally:
        env.close()
    given = TrafficSignalEnv(FileScenario(net_file=net, route_files=[empty_routes]), EnvConfig(episode_s=200.0, warmup_s=0.0, clearance_from_program=False))
    assert set(given.clearance_s.values()) == {(3.0, 0.0)}
    given.close()


@pytest.mark.parametrize(
    "name", ["grid-max-pressure", "spider-max-pressure", "spider-random", "random-max-pressure", "random-random"]
)
def test_episodes_give_the_recorded_observations_rewards_and_metrics(name, tmp_path):
    """Every observation, reward, network metric, edge queue and (where Max Pressure reads them)
    turning share of the recorded episodes, to 1e-9: recorded with the per-lane reading of the
    env before it read everything from one vehicle subscription (``tests/trajectory.py``)."""
    import json
    from importlib.metadata import version

    from trajectory import DATA, record, same, scenarios

    stored = np.load(DATA)
    recorded_with = json.loads(str(stored["versions"]))
    if recorded_with != {"eclipse-sumo": version("eclipse-sumo")}:
        pytest.skip(f"the episodes were recorded with {recorded_with}")
    scenario, config, controller = scenarios(tmp_path)[name]
    now = record(scenario, config, controller, tmp_path / "run")
    # without a trip output the env reads the fuel rate at the first step of each simulated minute
    # (NaN between): where it reads it, it is what the recording holds at every step
    names = list(now["metric_names"])
    time_s, fuel = now["metrics"][:, names.index("time_s")], names.index("fuel_ml_s")
    minute = np.floor(np.concatenate([[config.warmup_s], time_s]) / 60.0)  # the warm-up's last reading read its minute
    read = minute[1:] != minute[:-1]
    assert read.sum() == round((config.episode_s - config.warmup_s) / 60.0)
    assert np.array_equal(~np.isnan(now["metrics"][:, fuel]), read)
    expected = {key: stored[f"{name}/{key}"].copy() for key in ("obs", "reward", "metrics", "edges", "turns")}
    expected["metrics"][~read, fuel] = np.nan
    keys = ["obs", "reward", "metrics", "edges"] + (["turns"] if controller == "max-pressure" else [])
    for key in keys:
        assert same(expected[key], now[key]), key


def test_sumo_failing_mid_episode_is_one_line(tmp_path, grid_net):
    """A route with an unknown edge, read ahead by SUMO a few hundred seconds in: SUMO's own
    message in one line, not a traceback from inside libsumo."""
    from sb3_tsc.errors import SumoError

    routes = tmp_path / "bad.rou.xml"
    good = "".join(f'  <vehicle id="v{t}" type="car" depart="{t}"><route edges="In11_X11 X11_X21"/></vehicle>\n' for t in range(0, 1500, 100))
    routes.write_text(f'<routes>\n  <vType id="car"/>\n{good}  <vehicle id="late" type="car" depart="1500"><route edges="In11_X11 nowhere"/></vehicle>\n</routes>\n')
    env = make_env(FileScenario(net_file=grid_net, route_files=[routes]), EnvConfig(episode_s=2000.0, warmup_s=0.0, seed=0))
    try:
        env.reset(seed=0)
        with pytest.raises(SumoError, match="nowhere") as caught:
            while env.agents:
                env.step(hold(env))
        assert "\n" not in str(caught.value)
    finally:
        env.close()


def test_missing_actions_and_a_closed_env(grid_net, empty_routes):
    env = empty_env(grid_net, empty_routes, episode_s=60.0)
    env.reset(seed=0)
    actions = hold(env)
    del actions["X23"]
    with pytest.raises(ConfigError, match="no action for agent.*X23"):
        env.step(actions)
    env.close()
    with pytest.raises(EpisodeError, match="call reset"):
        env.step(hold(env))
