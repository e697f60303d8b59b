"""Max Pressure (equations 5.1-5.3), its reduction to longest queue first on the grid, fixed time."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_tsc.controllers import FixedTime, MaxPressure, RandomStage, make_controller
from sb3_tsc.env import EnvConfig, SignalTiming, StageTimer, TrafficSignalEnv, read_traffic_lights
from sb3_tsc.errors import ConfigError
from sb3_tsc.runner import make_env
from sb3_tsc.scenario import GridScenario


class FakeEnv:
    """Just the public state a controller reads."""

    def __init__(self, lights, queues, shares, stages=None, elapsed=30.0):
        self.lights = lights
        self.edge_queues = queues
        self._shares = shares
        self.controlled_edges = {e for s in lights.values() for e in s.incoming_edges}
        self.config = EnvConfig()
        self.timers = {}
        for a, s in lights.items():
            t = StageTimer(s.n_stages, self.config.timing, initial_stage=(stages or {}).get(a, 0))
            t.elapsed_s = elapsed
            self.timers[a] = t

    def turn_proportions(self, edge):
        return self._shares.get(edge, {})


@pytest.fixture(scope="module")
def lights(grid_net):
    return read_traffic_lights(grid_net)


def test_pressure_by_hand(lights):
    # X22: row approach X21_X22 (stage 1: links 3-5), column approach X12_X22 (stage 0: links 0-2)
    queues = {"X21_X22": 4.0, "X12_X22": 6.0, "X22_X23": 2.0, "X22_X32": 8.0}
    shares = {
        "X21_X22": {"X22_X23": 0.75, "X22_X32": 0.25},
        "X12_X22": {"X22_X32": 0.5, "X22_X23": 0.5},
        "X22_X23": {"X23_X24": 0.5, "X23_X33": 0.5},
        "X22_X32": {"X32_X42": 1.0, "X32_X33": 0.0},
    }
    env = FakeEnv(lights, queues, shares)
    # downstream terms sum_n p(m,n) * q_m p(m,n):  X22_X23: 2*(0.25+0.25) = 1.0;  X22_X32: 8*(1+0) = 8.0
    # stage 0 (column): 3600 * [(6*0.5 - 8.0) + (6*0.5 - 1.0)] = 3600 * (-3.0)
    # stage 1 (row):    3600 * [(4*0.75 - 1.0) + (4*0.25 - 8.0)] = 3600 * (-5.0)
    mp = MaxPressure()
    pressures = mp.stage_pressures(env, "X22")
    assert pressures == pytest.approx([-3.0 * 3600, -5.0 * 3600])
    assert mp.act(env)["X22"] == 0


def test_exit_edges_use_their_own_queue(lights):
    # X44's outgoing edges are network exits: their downstream term is their own queue
    queues = {"X34_X44": 3.0, "X43_X44": 1.0, "X44_Out14": 5.0, "X44_Out04": 0.0}
    shares = {"X34_X44": {"X44_Out14": 1.0, "X44_Out04": 0.0}, "X43_X44": {"X44_Out14": 0.0, "X44_Out04": 1.0}}
    env = FakeEnv(lights, queues, shares)
    # column stage: 3600 * [(3 - 5) + (0 - 0)] = -7200; row stage: 3600 * [(0 - 5) + (1 - 0)] = -14400
    assert MaxPressure().stage_pressures(env, "X44") == pytest.approx([-7200.0, -14400.0])


def test_max_pressure_is_longest_queue_first_on_the_grid(lights):
    rng = np.random.default_rng(7)
    mp = MaxPressure()
    for _ in range(200):
        queues = {e: float(rng.integers(0, 30)) for s in lights.values() for e in (*s.incoming_edges, *s.outgoing_edges)}
        shares = {}
        for s in lights.values():
            for edge in s.incoming_edges:
                outs = sorted({m for l, m in s.movements if l == edge})
                w = rng.random(len(outs))
                shares[edge] = dict(zip(outs, w / w.sum()))
        stages = {a: int(rng.integers(2)) for a in lights}
        env = FakeEnv(lights, queues, shares, stages)
        chosen = mp.act(env)
        for agent, spec in lights.items():
            # longest queue first, computed directly: stage 0 serves the column (north) approach
            column, row = spec.incoming_edges  # link order: column approach first on the grid
            assert spec.stage_movements(0)[0][0] == column
            q_col, q_row = queues[column], queues[row]
            expected = stages[agent] if q_col == q_row else (0 if q_col > q_row else 1)
            assert chosen[agent] == expected


def test_max_pressure_must_switch_and_ties(lights):
    queues = {e: 5.0 for s in lights.values() for e in (*s.incoming_edges, *s.outgoing_edges)}
    env = FakeEnv(lights, queues, {}, {a: 1 for a in lights})
    assert set(MaxPressure().act(env).values()) == {1}  # a tie keeps the current stage
    env = FakeEnv(lights, queues, {}, {a: 1 for a in lights}, elapsed=60.0)
    assert set(MaxPressure().act(env).values()) == {0}  # at max green the current stage is excluded


def test_max_pressure_matches_lqf_in_simulation():
    env = make_env(GridScenario(), EnvConfig(episode_s=600.0, warmup_s=100.0))
    env.reset(seed=2)
    mp = MaxPressure()
    checked = 0
    while env.agents:
        actions = mp.act(env)
        for agent, spec in env.lights.items():
            column, row = spec.incoming_edges
            q_col, q_row = env.edge_queues[column], env.edge_queues[row]
            if q_col != q_row and not env.timers[agent].must_switch:
                assert actions[agent] == (0 if q_col > q_row else 1)
                checked += 1
        env.step(actions)
    env.close()
    assert checked > 500


def test_fixed_time_equal_splits(lights):
    env = FakeEnv(lights, {}, {}, elapsed=25.0)
    assert set(FixedTime(cycle_s=60.0).act(env).values()) == {0}  # 25 s < 30 s split
    env = FakeEnv(lights, {}, {}, elapsed=30.0)
    assert set(FixedTime(cycle_s=60.0).act(env).values()) == {1}
    env = FakeEnv(lights, {}, {}, elapsed=10.0)
    assert set(FixedTime(cycle_s=10.0).act(env).values()) == {1}  # 5 s split raised to the 10 s min green
    with pytest.raises(ConfigError):
        FixedTime(cycle_s=0)


def test_make_controller_and_random(lights):
    with pytest.raises(ConfigError, match="unknown controller 'greedy'"):
        make_controller("greedy")
    env = FakeEnv(lights, {}, {})
    a = [RandomStage(seed=3).act(env) for _ in range(1)][0]
    b = RandomStage(seed=3).act(env)
    assert a == b and set(a.values()) <= {0, 1}
    assert isinstance(make_controller("max-pressure"), MaxPressure)
    timing = SignalTiming()
    assert timing.transition_s == 3.0


class AllRedEnv(TrafficSignalEnv):
    """Every light shows red all the time, whatever is requested: nobody is served."""

    def _advance(self, requests):
        api = self.sim.api
        t0 = api.simulation.getTime()
        for agent, spec in self.lights.items():
            api.trafficlight.setRedYellowGreenState(agent, "r" * len(spec.stages[0]))
        api.simulationStep(t0 + self.config.timing.control_step_s)


def test_holding_every_light_red_never_looks_better_than_max_pressure(tmp_path):
    """Keeping vehicles out of the network must not pay: with every light red, trip delay (which
    charges vehicles waiting to enter and dropped ones), network delay and throughput are all worse."""
    from sb3_tsc.runner import EnvFactory, EvalConfig, evaluate
    from sb3_tsc.scenario import ScenarioConfig

    env = EnvConfig(episode_s=900.0, warmup_s=0.0, seed=3)
    config = EvalConfig(env=env, scenario=ScenarioConfig(demand="test"), controller="max-pressure")
    mp = evaluate(config, tmp_path / "mp", progress=False)
    red = evaluate(config, tmp_path / "red", progress=False, factory=EnvFactory(env_class=AllRedEnv))
    assert red["arrived"] == 0 < mp["arrived"]
    assert red["trip_delay_s"] > mp["trip_delay_s"]
    assert red["mean_avg_delay_s"] > mp["mean_avg_delay_s"]
    assert red["throughput_veh_h"] < mp["throughput_veh_h"]
