"""Max Pressure (equations 5.1-5.3), its reduction to longest queue first on the grid, fixed time."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_tsc.controllers import FixedTime, MaxPressure, RandomStage, make_controller
from sb3_tsc.env import EnvConfig, SignalTiming, StageTimer, TrafficSignalEnv, read_traffic_lights
from sb3_tsc.errors import ConfigError
from sb3_tsc.runner import make_env
from sb3_tsc.runner.config import ScenarioConfig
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

    def count_turns(self):
        pass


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


def _fixed_time_act(lights, cycle_s, elapsed):
    env = FakeEnv(lights, {}, {}, elapsed=elapsed)
    controller = FixedTime(cycle_s=cycle_s)
    controller.reset(env)
    return set(controller.act(env).values())


def test_fixed_time_equal_splits(lights):
    # the grid's program gives each of its two stages 42 s green + 3 s yellow: equal shares
    assert all(spec.program_stage_s == [45.0, 45.0] for spec in lights.values())
    assert _fixed_time_act(lights, 60.0, 25.0) == {0}  # 25 s < 30 s split
    assert _fixed_time_act(lights, 60.0, 30.0) == {1}
    assert _fixed_time_act(lights, 10.0, 10.0) == {1}  # 5 s split raised to the 10 s min green
    assert _fixed_time_act(lights, None, 40.0) == {0}  # the program's own 90 s cycle: 45 s each
    assert _fixed_time_act(lights, None, 45.0) == {1}
    with pytest.raises(ConfigError):
        FixedTime(cycle_s=0)


PROGRAM_NET_TLS = """
    <tlLogic id="C" type="static" programID="0" offset="0">
        <phase duration="2" state="rrrr"/>
        <phase duration="30" state="GGrr"/>
        <phase duration="4" state="yyrr"/>
        <phase duration="12" state="rrGg"/>
        <phase duration="3" state="rryy"/>
        <phase duration="1" state="rrrr"/>
    </tlLogic>
"""


def test_fixed_time_takes_the_programs_splits(tmp_path, grid_net):
    # a grid light's program replaced by an unequal one: stage 0 owns 30 + 4 s, stage 1 owns
    # 12 + 3 + 1 s and the leading 2 s all-red (it wraps to the last stage): 34 s and 18 s
    import re

    text = grid_net.read_text()
    light = re.search(r'<tlLogic id="(\w+)"', text).group(1)
    block = re.search(rf'<tlLogic id="{light}".*?</tlLogic>', text, re.S).group(0)
    states = re.findall(r'state="(\w+)"', block)
    green0, green1 = states[0], states[2]
    yellow0, yellow1 = states[1], states[3]
    red = "r" * len(green0)
    program = (
        PROGRAM_NET_TLS.replace('id="C"', f'id="{light}"').replace("GGrr", green0).replace("yyrr", yellow0)
        .replace("rrGg", green1).replace("rryy", yellow1).replace("rrrr", red)
    )
    net = tmp_path / "unequal.net.xml"
    net.write_text(text.replace(block, program.strip()))
    spec = read_traffic_lights(net)[light]
    assert spec.program_stage_s == [34.0, 18.0]
    single = {light: spec}
    assert _fixed_time_act(single, None, 30.0) == {0}
    assert _fixed_time_act(single, None, 35.0) == {1}  # 34 s share over
    assert _fixed_time_act(single, 104.0, 55.0) == {0}  # twice the cycle: 68 s, capped at the 60 s max green
    assert _fixed_time_act(single, 104.0, 60.0) == {1}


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


class _LaneEnv:
    """Just what LaneMaxPressure reads: lights, the probe's lane index, halting counts, timers."""

    def __init__(self, halting: dict[str, float], current: int = 0, must_switch: bool = False, counts: dict[str, float] | None = None) -> None:
        from types import SimpleNamespace

        from sb3_tsc.env.topology import TrafficLightSpec

        counts = counts or {}
        lanes = ["s_0", "s_1", "w_0", "n_out_0", "e_out_0", "e_out_1"]
        # link 0: s_0 -> n_out_0 (through); link 1: s_1 -> e_out_0 (left); link 2: w_0 -> e_out_1 (through)
        links = [(0, "s_0", "n_out_0"), (1, "s_1", "e_out_0"), (2, "w_0", "e_out_1")]
        # stage 0: south through protected, its left permissive; stage 1: protected left only; stage 2: west through
        spec = TrafficLightSpec("J", ["Ggr", "rGr", "rrG"], ["s_0", "s_1", "w_0"], {}, [], {}, [], [], {}, (0.0, 0.0), links=links)
        self.lights = {"J": spec}
        self.probe = SimpleNamespace(index={lane: k for k, lane in enumerate(lanes)})
        self.snapshot = SimpleNamespace(
            lane_halting=np.array([halting.get(lane, 0.0) for lane in lanes]), lane_count=np.array([counts.get(lane, 0.0) for lane in lanes])
        )
        self.timers = {"J": SimpleNamespace(stage=current, must_switch=must_switch)}


def test_lane_pressure_by_hand():
    from sb3_tsc.controllers import LaneMaxPressure

    env = _LaneEnv({"s_0": 6, "s_1": 8, "w_0": 9, "n_out_0": 2, "e_out_0": 1, "e_out_1": 4})
    mp = LaneMaxPressure(permissive_weight=0.5)
    mp.reset(env)
    # stage 0: (6 - 2) + 0.5 (8 - 1) = 7.5; stage 1: 8 - 1 = 7; stage 2: 9 - 4 = 5
    assert mp.stage_pressures(env, "J") == pytest.approx([7.5, 7.0, 5.0])
    assert mp.act(env) == {"J": 0}
    # a long protected-left queue wins over the through stage that lets it go only in gaps
    env = _LaneEnv({"s_0": 1, "s_1": 12, "n_out_0": 0})
    mp.reset(env)
    assert mp.stage_pressures(env, "J") == pytest.approx([7.0, 12.0, 0.0]) and mp.act(env) == {"J": 1}
    # with permissive links weighed like protected ones the protected-left stage could never win
    full = LaneMaxPressure(permissive_weight=1.0)
    full.reset(env)
    assert full.stage_pressures(env, "J")[0] >= full.stage_pressures(env, "J")[1]
    # a stage that must end is excluded; ties keep the current stage
    env = _LaneEnv({"s_1": 12}, current=1, must_switch=True)
    mp.reset(env)
    assert mp.act(env) == {"J": 0}
    env = _LaneEnv({"s_0": 5, "w_0": 5}, current=2)
    mp.reset(env)
    assert mp.act(env) == {"J": 2}
    with pytest.raises(ConfigError, match="permissive_weight"):
        LaneMaxPressure(permissive_weight=1.5)


def test_edge_pressure_measures_dedicated_lanes_and_estimates_shared_ones():
    from types import SimpleNamespace

    from sb3_tsc.env.topology import TrafficLightSpec

    # edge s: s_0 -> n (through), s_1 -> e (a left-turn lane): dedicated lanes, measured;
    # edge w: w_0 -> e and w_0 -> n: a shared lane, its queue split by turning proportions (eq. 5.1)
    links = [(0, "s_0", "n_0"), (1, "s_1", "e_0"), (2, "w_0", "e_1"), (3, "w_0", "n_0")]
    movements = [("s", "n"), ("s", "e"), ("w", "e"), ("w", "n")]
    edge_lanes = {"s": ["s_0", "s_1"], "w": ["w_0"], "n": ["n_0"], "e": ["e_0", "e_1"]}
    spec = TrafficLightSpec(
        "J", ["GGrr", "rGrr", "rrGG"], ["s_0", "s_1", "w_0"], {}, movements, {m: [k] for k, m in enumerate(movements)}, ["s", "w"], ["n", "e"], edge_lanes, (0.0, 0.0), links=links
    )
    halting = {"s_0": 2.0, "s_1": 10.0, "w_0": 6.0, "n_0": 1.0, "e_0": 0.0, "e_1": 3.0}
    env = FakeEnv({"J": spec}, {"s": 12.0, "w": 6.0, "n": 1.0, "e": 3.0}, {"s": {"n": 0.9, "e": 0.1}, "w": {"e": 0.5, "n": 0.5}})
    lanes = list(halting)
    env.probe = SimpleNamespace(index={lane: k for k, lane in enumerate(lanes)})
    env.snapshot = SimpleNamespace(lane_halting=np.array([halting[lane] for lane in lanes]))
    # n and e leave the network: their own queues 1 and 3 downstream. Saturation 1800 per lane: s 3600, w 1800
    # (s,n): 3600 (2 - 1) = 3600; (s,e): 3600 (10 - 3) = 25200; (w,e): 1800 (6 * 0.5 - 3) = 0; (w,n): 1800 (3 - 1) = 3600
    assert MaxPressure().stage_pressures(env, "J") == pytest.approx([28800.0, 25200.0, 3600.0])
    # estimated by turning proportions, the left lane's 10 vehicles would count 12 * 0.1 = 1.2: stage 1 at 3600 (1.2 - 3) < 0


def test_max_wave_by_hand():
    from sb3_tsc.controllers import MaxWave

    # what lies downstream does not count; a lane green in a stage counts once, permissive or not
    env = _LaneEnv({}, counts={"s_0": 3, "s_1": 4, "w_0": 6, "n_out_0": 50, "e_out_1": 50})
    wave = make_controller("max-wave")
    assert isinstance(wave, MaxWave)
    wave.reset(env)
    # stage 0 (Ggr): s_0 + s_1 = 7; stage 1 (rGr): s_1 = 4; stage 2 (rrG): w_0 = 6
    assert wave.stage_waves(env, "J") == [7.0, 4.0, 6.0] and wave.act(env) == {"J": 0}
    env = _LaneEnv({}, current=0, must_switch=True, counts={"s_0": 3, "s_1": 4, "w_0": 6})
    wave.reset(env)
    assert wave.act(env) == {"J": 2}
    env = _LaneEnv({}, current=2, counts={"s_0": 6, "w_0": 6})
    wave.reset(env)
    assert wave.act(env) == {"J": 2}  # a tie keeps the current stage


def test_lane_max_pressure_reads_every_link_of_the_grid(lights):
    from sb3_tsc.controllers import LaneMaxPressure

    env = make_env(GridScenario(), EnvConfig(episode_s=600.0, warmup_s=0.0, seed=1))
    try:
        env.reset()
        mp = make_controller("max-pressure-lane")
        assert isinstance(mp, LaneMaxPressure)
        mp.reset(env)
        for _ in range(60):  # let queues build up
            env.step(mp.act(env))
        h, idx = env.snapshot.lane_halting, env.probe.index
        assert h.sum() > 0
        for agent, spec in env.lights.items():
            assert len(spec.links) == len(spec.stages[0])  # one connection per link index on the grid
            weight = {"G": 1.0, "g": 0.5}
            by_hand = [sum(weight.get(state[k], 0.0) * (h[idx[i]] - h[idx[o]]) for k, i, o in spec.links) for state in spec.stages]
            assert mp.stage_pressures(env, agent) == pytest.approx(by_hand)
    finally:
        env.close()


@pytest.mark.parametrize("kind, sumo_type", [("static", 0), ("actuated", 3), ("delay", 5)])  # TraCI's tlLogic type codes
def test_sumo_runs_the_networks_own_program(kind, sumo_type, grid_net, empty_routes):
    """After the controller's reset SUMO runs the lights: their states are the program's phases,
    yellow included, whatever the agents request, under the logic of the named kind."""
    from sb3_tsc.controllers import SumoProgram
    from sb3_tsc.scenario import FileScenario

    env = make_env(FileScenario(net_file=grid_net, route_files=[empty_routes]), EnvConfig(episode_s=400.0, warmup_s=0.0, seed=1))
    try:
        controller = SumoProgram(kind)
        controller.prepare(env)  # SUMO loads the actuated and delay-based programs at its start
        env.reset()
        api = env.sim.api
        program_states = {a: {p.state for p in api.trafficlight.getAllProgramLogics(a)[0].phases} for a in env.lights}
        controller.reset(env)
        for a in env.lights:
            running = [g for g in api.trafficlight.getAllProgramLogics(a) if g.programID == api.trafficlight.getProgram(a)]
            assert running[0].type == sumo_type
            greens = [p for p in running[0].phases if "G" in p.state and "y" not in p.state]
            if kind != "static":  # the grid's program leaves them open: the env's 10/60 s
                assert {(p.minDur, p.maxDur) for p in greens} == {(10.0, 60.0)}
        seen: dict[str, set[str]] = {a: set() for a in env.lights}
        while env.agents:
            env.step({a: 1 for a in env.agents})  # ignored: SUMO runs the program
            for a in env.lights:
                seen[a].add(api.trafficlight.getRedYellowGreenState(a))
        for a in env.lights:
            assert seen[a] <= program_states[a] and any("y" in s for s in seen[a]), a
            assert api.trafficlight.getProgram(a) == ("0" if kind == "static" else f"sb3-{kind}")
    finally:
        env.close()
    with pytest.raises(ConfigError, match="program kind"):
        SumoProgram("delay_based")


def test_sumo_programs_join_a_configurations_own_additional_files(tmp_path, grid_net, empty_routes):
    """With a .sumocfg, the programs file is added to the configuration's additional files
    (an ``-a`` on the command line would otherwise replace them)."""
    from sb3_tsc.controllers import SumoProgram
    from sb3_tsc.scenario import FileScenario

    detectors = tmp_path / "own.add.xml"
    detectors.write_text('<additional><inductionLoop id="mine" lane="X11_X12_0" pos="10" period="60" file="NUL"/></additional>')
    cfg = tmp_path / "own.sumocfg"
    cfg.write_text(
        f'<configuration><input><net-file value="{grid_net}"/><route-files value="{empty_routes}"/>'
        f'<additional-files value="{detectors.name}"/></input></configuration>'
    )
    env = make_env(FileScenario(sumocfg=cfg), EnvConfig(episode_s=60.0, warmup_s=0.0, seed=1))
    try:
        SumoProgram("actuated").prepare(env)
        env.reset()
        api = env.sim.api
        assert "mine" in api.inductionloop.getIDList()
        assert all("sb3-actuated" in {g.programID for g in api.trafficlight.getAllProgramLogics(a)} for a in env.lights)
    finally:
        env.close()


# Edge Max Pressure on the thesis grid (test demand, seed 0, 300 s warm-up, 1500 s recorded): the
# hash of its requests and the agents' rewards, recorded with the code before Max Pressure on lanes,
# SUMO's programs and upstream detection were added.
PINNED_EDGE_MP = {"steps": 300, "switches": 1627, "sha256": "5eda581aae17b6d15e06f5717aa7ebb3b29cbc121711f897a902ecd82dac2a7d"}


def test_edge_max_pressure_decides_on_the_grid_as_before():
    import hashlib
    import json
    from importlib.metadata import version

    if version("eclipse-sumo") != "1.28.0":
        pytest.skip("the pinned decisions were recorded with eclipse-sumo 1.28.0")
    # recorded at the grid's earlier demand level and drop limit, named here
    scenario = ScenarioConfig(demand="test", reading="per_origin", demand_scale=2.0)
    env = make_env(scenario, EnvConfig(episode_s=1800.0, warmup_s=300.0, seed=0, max_depart_delay_s=120.0), tripinfo=False)
    mp = MaxPressure()
    try:
        env.reset(seed=0)
        mp.reset(env)
        digest = hashlib.sha256()
        steps = switches = 0
        previous = None
        while env.agents:
            actions = mp.act(env)
            digest.update(json.dumps(sorted(actions.items())).encode())
            if previous is not None:
                switches += sum(actions[a] != previous[a] for a in actions)
            previous = actions
            _obs, rewards, *_ = env.step(actions)
            digest.update(json.dumps(sorted((a, round(r, 6)) for a, r in rewards.items())).encode())
            steps += 1
    finally:
        env.close()
    assert {"steps": steps, "switches": switches, "sha256": digest.hexdigest()} == PINNED_EDGE_MP
