"""Where the wall time goes, how far the env is from SUMO's own speed, and what parallel processes buy.

(One script of about 800 lines on purpose: each section's measurements sit beside the table it prints, and each
measurement is a module-level function so a spawned process can run it.)

    python experiments/bench.py [--seconds 3600] [--peer sumo-rl] [--skip SECTION ...]

One invocation prints five sections (each measurement in its own fresh process, so its peak
memory is its own):

modes     On five networks whose inputs are made at benchmark time (the thesis grid on its test
          demand; a light two-way grid with turn lanes and a random network from ``netgenerate``
          with ``randomTrips.py`` trips; SUMO's spider network; with ``--peer``, the RESCO 4 x 4
          grid that ships with sumo-rl), all under 5 s decisions, 3 s yellow, 10/60 s min/max
          green and no warm-up: simulated seconds per wall second, share of wall time inside
          SUMO's own ``simulationStep``, Python cost per agent decision and peak RSS of
            SUMO alone (the network's programs, nothing but ``simulationStep``),
            the env under Max Pressure and with random actions, each beside its replay: bare SUMO
              (no subscriptions, no outputs) replaying the run's recorded steps and signal states,
              the true limit (target: env at most 1.25x the replay, Python < 25 us per decision),
            with ``--peer sumo-rl``, sumo-rl 1.4.5's ``SumoEnvironment`` (gym dict interface,
              libsumo, SUMO_HOME set for it alone) with random actions under the same rules
              (target: this env at least 1.2x its speed),
            one episode of S2R2L training with the thesis configuration (target >= 85 % in
              SUMO's step), and greedy evaluation of the learners it produced (>= 90 %).
scaling   Square grids of 2 x 2 to 12 x 12 under Max Pressure at the same demand per entrance
          as the 4 x 4 test schedule: cost per simulated second and per agent, peak RSS.
memory    Peak RSS of a 16-agent S2R2L training episode whose 16 replay buffers are full
          (1e5 transitions each, thesis size); target < 2 GB.
parallel  A sweep of independent runs with 1 and 2 local worker processes (target >= 1.8x),
          and S2R2L training with K = 1 and K = 2 simulation workers.
cluster   A real Ray cluster on this machine (``ray start --head`` on 127.0.0.1 and a second node
          joined with ``ray start --address``, one CPU each): the sweep sent to it with
          ``--address`` against one local worker; both nodes are stopped at the end.

Every episode is timed whole, except SUMO's loading of the network and routes at the start (a
one-off per episode, not a per-step cost). Quote the ratios of one run: this machine is noisy.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import functools
import math
import multiprocessing as mp
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

CONFIGS = Path(__file__).resolve().parent / "configs"
SECTIONS = ("modes", "scaling", "memory", "parallel", "cluster")


# -- timing SUMO's step ----------------------------------------------------------------------------


class RecordingTrafficLights:
    """Forwards to SUMO's ``trafficlight`` domain and logs every signal change asked for (state,
    program and phase), to be replayed in the same order."""

    RECORDED = ("setRedYellowGreenState", "setProgram", "setPhase")

    def __init__(self, domain, ops: list | None) -> None:
        self._domain = domain
        self._ops = ops

    def __getattr__(self, name):
        method = getattr(self._domain, name)
        if self._ops is None or name not in self.RECORDED:
            return method
        ops = self._ops

        def recorded(*args):
            ops.append((name, *args))
            return method(*args)

        return recorded


class TimedApi:
    """Forwards to the SUMO API, adds up the wall time of ``simulationStep`` calls and (when
    ``ops`` is a list) logs the steps and signal states, for a replay in bare SUMO."""

    def __init__(self, api, start_s: float = 0.0, ops: list | None = None) -> None:
        self._api = api
        self.step_s = 0.0
        self.start_s = start_s  # loading the network and routes
        self.ops = ops
        self.trafficlight = RecordingTrafficLights(api.trafficlight, ops)

    def simulationStep(self, *args):
        if self.ops is not None:
            self.ops.append(("step", *args))
        t = time.perf_counter()
        result = self._api.simulationStep(*args)
        self.step_s += time.perf_counter() - t
        return result

    def __getattr__(self, name):
        return getattr(self._api, name)


def time_sumo_steps(record: bool = False) -> list[TimedApi]:
    """From now on, every simulation this process starts has its ``simulationStep`` timed (and,
    with ``record``, its steps and signal states logged in ``TimedApi.ops``)."""
    from sb3_tsc.env.simulation import Simulation

    timers: list[TimedApi] = []
    original = Simulation.start

    def timed_start(self, args):
        t = time.perf_counter()
        api = original(self, args)
        self.api = TimedApi(api, time.perf_counter() - t, [] if record else None)
        self.api.command_args = list(args)
        timers.append(self.api)
        return self.api

    Simulation.start = timed_start
    return timers


def peak_rss_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def in_child(fn, *args) -> Any:
    """Run ``fn(*args)`` in a fresh spawned process and return its result."""
    # not a multiprocessing.Pool: its daemonic workers could not start simulation workers
    with cf.ProcessPoolExecutor(1, mp_context=mp.get_context("spawn")) as pool:
        return pool.submit(fn, *args).result()


# -- networks --------------------------------------------------------------------------------------

# the side-by-side timing rules: 5 s decisions, 3 s yellow, 10/60 s min/max green, no warm-up
SIDE_BY_SIDE = {"timing": {"control_step_s": 5.0, "yellow_s": 3.0, "all_red_s": 0.0, "min_green_s": 10.0, "max_green_s": 60.0}, "warmup_s": 0.0, "clearance_from_program": False}
TURN_LANE_GRID = ["--grid", "--grid.number", "4", "--grid.length", "200", "--default.lanenumber", "2", "--turn-lanes", "1", "--turn-lanes.length", "60", "--tls.guess", "true"]
RANDOM_NET = ["--rand", "--rand.iterations", "80", "--rand.min-distance", "150", "--default.lanenumber", "2", "--tls.guess", "true", "--seed", "3"]


def benchmark_networks(folder: Path, seconds: float, seed: int, peer: bool) -> dict[str, dict[str, Any]]:
    """The benchmark's networks, their inputs written into ``folder`` now (SUMO's own tools):
    name -> ``{"net", "routes", "sumo_args"}``."""
    from sb3_tsc.runner import ScenarioConfig
    from sb3_tsc.scenario.generated import generate_network, random_trips
    from sb3_tsc.scenario.spider import SpiderSpec, build_spider

    grid = ScenarioConfig(demand="test").build().materialise(folder / "grid", seconds)
    networks = {"thesis grid 4x4, test demand": {"net": str(grid.net_file), "routes": str(grid.route_files[0]), "sumo_args": list(grid.extra_args)}}
    for name, options, period_s in (("two-way grid, turn lanes", TURN_LANE_GRID, 2.5), ("random network", RANDOM_NET, 2.0)):
        net = generate_network(folder / name.split()[0] / "net.net.xml", options)
        trips = random_trips(net, net.parent / "trips.rou.xml", seconds, period_s, seed=seed)
        networks[f"{name}, {3600 / period_s:.0f} trips/h"] = {"net": str(net), "routes": str(trips), "sumo_args": []}
    spec = SpiderSpec()
    net, routes = build_spider(folder / "spider", spec, end_s=seconds)
    networks[f"spider {spec.arms}x{spec.circles}, trips"] = {"net": str(net), "routes": str(routes), "sumo_args": []}
    if peer:
        resco = peer_package() / "nets" / "RESCO" / "grid4x4"
        networks["RESCO grid4x4 (sumo-rl's)"] = {"net": str(resco / "grid4x4.net.xml"), "routes": str(resco / "grid4x4_1.rou.xml"), "sumo_args": []}
    return networks


def peer_package() -> Path:
    """The installed sumo-rl package folder (found without importing it: it needs SUMO_HOME)."""
    import importlib.util

    spec = importlib.util.find_spec("sumo_rl")
    if spec is None or spec.origin is None:
        raise SystemExit("--peer sumo-rl needs the peer installed: pip install -e '.[peer]' (sumo-rl 1.4.5)")
    return Path(spec.origin).parent


def scenario_of(network: dict[str, Any]):
    from sb3_tsc.runner import ScenarioConfig

    return ScenarioConfig(net=network["net"], routes=(network["routes"],))


def env_config(network: dict[str, Any], seconds: float, seed: int):
    from sb3_tsc.env import EnvConfig

    return EnvConfig.from_dict({**SIDE_BY_SIDE, "episode_s": seconds, "seed": seed, "sumo_args": network["sumo_args"]})


def thesis_config(seconds: float, seed: int, network: dict[str, Any] | None = None):
    from sb3_tsc.runner.config import load_config

    env = {"episode_s": seconds} if network is None else {"episode_s": seconds, "sumo_args": network["sumo_args"]}
    return load_config(CONFIGS / "thesis.toml").with_overrides(scheme="s2r2l", episodes=1, seed=seed, env=env)


# -- one measurement per process -------------------------------------------------------------------


def run_sumo_alone(network: dict[str, Any], seconds: float, seed: int, work_dir: Path) -> tuple[float, int]:
    """SUMO with the network's own programs, nothing but ``simulationStep``: (wall s, steps)."""
    import numpy as np

    from sb3_tsc.env.simulation import Simulation
    from sb3_tsc.runner import make_env

    config = env_config(network, seconds, seed)
    env = make_env(scenario_of(network), config, work_dir=work_dir / "sumo-alone", tripinfo=False)
    sim = Simulation("libsumo")
    sumo_seed = int(np.random.default_rng(seed).integers(0, 2**31 - 1))  # the seed env.reset(seed) gives SUMO
    t0 = time.perf_counter()
    api = sim.start(env.sumo_command_args(sumo_seed))
    for light, spec in env.lights.items():  # SUMO starts on the env's program, loaded last
        api.trafficlight.setProgram(light, spec.program_id)
    t, steps = 0.0, 0
    while t < seconds:
        t += config.timing.control_step_s
        api.simulationStep(t)
        steps += 1
    wall = time.perf_counter() - t0
    sim.close()
    return wall, steps


def run_env(mode: str, network: dict[str, Any], seconds: float, seed: int, work_dir: Path) -> tuple[float, int]:
    """One env episode under Max Pressure or random actions: (wall s, control steps)."""
    import numpy as np

    from sb3_tsc.controllers import MaxPressure
    from sb3_tsc.runner import make_env

    env = make_env(scenario_of(network), env_config(network, seconds, seed), work_dir=work_dir / mode, tripinfo=False)
    mp_controller = MaxPressure()
    rng = np.random.default_rng(seed)
    stages = {a: s.n_stages for a, s in env.lights.items()}
    t0 = time.perf_counter()
    env.reset(seed=seed)
    if mode != "random":  # Max Pressure has the env count turning movements; random actions read none
        mp_controller.reset(env)
    steps = 0
    while env.agents:
        if mode == "random":
            actions = {a: int(rng.integers(stages[a])) for a in env.agents}
        else:
            actions = mp_controller.act(env)
        env.step(actions)
        steps += 1
    wall = time.perf_counter() - t0
    env.close()
    return wall, steps


def run_replay(ops: list, command_args: list[str], subscribed: bool = False) -> tuple[float, float]:
    """Bare SUMO (no outputs) replaying an env run's steps and signal changes: (wall s, s spent
    taking the subscription's results). With ``subscribed``, the env's one vehicle subscription is
    read after every step as well: the floor of any env that reads every vehicle's state once per
    control step."""
    from sb3_tsc.env.measurement import NetworkProbe
    from sb3_tsc.env.simulation import Simulation

    sim = Simulation("libsumo")
    api = sim.start(command_args)
    probe = NetworkProbe([], {}, 0.0)
    if subscribed:
        probe.attach(api)
    t0 = time.perf_counter()
    step, lights = api.simulationStep, api.trafficlight
    calls = {name: getattr(lights, name) for name in RecordingTrafficLights.RECORDED}
    read_s = 0.0
    for op in ops:
        if op[0] == "step":
            step(*op[1:])
            if subscribed:
                t_read = time.perf_counter()
                probe.vehicles()
                read_s += time.perf_counter() - t_read
        else:
            calls[op[0]](*op[1:])
    wall = time.perf_counter() - t0
    sim.close()
    return wall, read_s


def run_peer(network: dict[str, Any], seconds: float, seed: int) -> dict[str, float]:
    """sumo-rl's ``SumoEnvironment`` (its gym dict interface, libsumo) with random actions under the
    same timing rules: wall s, SUMO step s, control steps, agents."""
    import os

    import numpy as np

    # sumo-rl reads SUMO_HOME at import; this process is the peer's alone
    import sumo

    os.environ["SUMO_HOME"] = sumo.SUMO_HOME
    os.environ["LIBSUMO_AS_TRACI"] = "1"  # traci is then libsumo's functions (imported before libsumo itself)
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):  # traci announces the switch to libsumo
        import traci
        from sumo_rl import SumoEnvironment

    extra = " ".join(network["sumo_args"]) or None
    env = SumoEnvironment(
        net_file=network["net"], route_file=network["routes"], num_seconds=int(seconds), delta_time=5, yellow_time=3,
        min_green=10, max_green=60, sumo_seed=seed, sumo_warnings=False, additional_sumo_cmd=extra,
    )  # fmt: skip
    spent = [0.0]
    original = traci.simulationStep

    def timed_step(*args):
        t = time.perf_counter()
        result = original(*args)
        spent[0] += time.perf_counter() - t
        return result

    env.reset()  # starts SUMO: loading is not timed, as for this env
    traci.simulationStep = timed_step  # what sumo-rl calls (its self.sumo is the traci module)
    rng = np.random.default_rng(seed)
    agents = list(env.ts_ids)
    t0 = time.perf_counter()
    steps, done = 0, False
    while not done:
        _obs, _rewards, dones, _info = env.step({ts: int(rng.integers(env.action_spaces(ts).n)) for ts in agents})
        done = dones["__all__"]
        steps += 1
    wall = time.perf_counter() - t0
    traci.simulationStep = original
    env.close()
    return {"wall_s": wall, "step_s": spent[0], "control_steps": steps, "agents": len(agents), "rss_mb": peak_rss_mb()}


def run_training(network: dict[str, Any], seconds: float, seed: int, work_dir: Path, batched: bool = False) -> tuple[float, int]:
    """One S2R2L training episode, thesis config (``batched``: the learners due at a step learn
    in one stacked pass): (wall s, control steps)."""
    from sb3_tsc.runner import train

    config = thesis_config(seconds, seed, network)
    folder = work_dir / "training"
    if batched:
        config = config.with_overrides(learner={"batched_updates": True})
        folder = work_dir / "training-batched"
    t0 = time.perf_counter()
    train(config, folder, progress=False, echo=False, scenario=scenario_of(network))
    return time.perf_counter() - t0, config.control_steps_per_episode


def run_evaluation(network: dict[str, Any], seconds: float, seed: int, work_dir: Path) -> tuple[float, int]:
    """Greedy evaluation of the learners ``run_training`` produced: (wall s, control steps)."""
    from sb3_tsc.runner import checkpoint_config, evaluate

    t0 = time.perf_counter()
    config = checkpoint_config(work_dir / "training", scenario=scenario_of(network), env={"episode_s": seconds, "seed": seed})
    summary = evaluate(config, work_dir / "evaluation", progress=False, overwrite=True)
    return time.perf_counter() - t0, summary["control_steps"]


def measure_mode(mode: str, network: dict[str, Any], seconds: float, seed: int, work: str) -> dict[str, Any]:
    """Child process: one mode on one network; wall time, SUMO step time, peak RSS (and, for the
    env modes, the run's steps and signal states for the replay)."""
    if mode == "sumo-rl":
        return run_peer(network, seconds, seed)
    if mode in ("training", "training-batched", "evaluation"):
        import torch

        torch.set_num_threads(1)
        # process start-up is not the toolkit's cost: torch builds its optimizer machinery on first
        # use, and SB3 and TensorBoard take a moment to import
        torch.optim.SGD([torch.zeros(1, requires_grad=True)], lr=0.1)
        import sb3_tsc.runner.checkpoint  # noqa: F401
        import sb3_tsc.runner.evaluation  # noqa: F401
        import sb3_tsc.runner.training  # noqa: F401
    timers = time_sumo_steps(record=mode in ("max-pressure", "random"))
    work_dir = Path(work)
    if mode == "sumo":
        wall, steps = run_sumo_alone(network, seconds, seed, work_dir)
    elif mode in ("max-pressure", "random"):
        wall, steps = run_env(mode, network, seconds, seed, work_dir)
    elif mode in ("training", "training-batched"):
        wall, steps = run_training(network, seconds, seed, work_dir, batched=mode == "training-batched")
    elif mode == "evaluation":
        wall, steps = run_evaluation(network, seconds, seed, work_dir)
    else:
        raise ValueError(mode)
    from sb3_tsc.env.topology import read_traffic_lights

    start_s = sum(t.start_s for t in timers)
    result = {"wall_s": wall - start_s, "step_s": sum(t.step_s for t in timers), "control_steps": steps, "rss_mb": peak_rss_mb()}
    result["agents"] = len(read_traffic_lights(network["net"]))
    if mode in ("max-pressure", "random"):
        result["replay"] = (timers[0].ops, timers[0].command_args)
    return result


def replay_in_child(ops: list, command_args: list[str], subscribed: bool = False) -> dict[str, float]:
    wall_s, read_s = run_replay(ops, command_args, subscribed)
    return {"wall_s": wall_s, "read_s": read_s, "rss_mb": peak_rss_mb()}


MODES = [
    ("sumo", "SUMO alone (the net's programs)", None),
    ("max-pressure", "env, Max Pressure", "env"),
    ("random", "env, random actions", "env"),
    ("sumo-rl", "sumo-rl 1.4.5, random actions", "peer"),
    ("training", "S2R2L training, thesis config", 85.0),
    ("training-batched", "  the same, batched updates", 85.0),
    ("evaluation", "greedy evaluation, all learners", 90.0),
]
REPLAY_LIMIT = 1.25  # env wall time over the replay's, at most
PYTHON_US_PER_DECISION = 25.0
PEER_SPEEDUP = 1.2  # the peer's wall time over this env's (random actions), at least


def section_modes(networks: dict[str, dict[str, Any]], seconds: float, seed: int, peer: bool) -> None:
    print(f"\n== modes: {seconds:g} s episodes, seed {seed}; 5 s decisions, 3 s yellow, 10/60 s min/max green")
    print("   Python per decision: wall time outside SUMO's step per agent and control step. x replay: wall time over")
    print("   bare SUMO replaying the same run's steps and signal changes (no subscriptions, no outputs): the true limit.")
    print("   read floor: that replay reading the env's one vehicle subscription after each step, over the bare replay;")
    print("   what any env reading every vehicle once per control step pays before its own Python, and (us) the Python")
    print("   of taking the subscription's results alone, per decision: no such env spends less per decision.")
    print(f"{'network':<38}{'mode':<34}{'sim s/wall s':>12}{'in SUMO step':>14}{'Python/dec.':>12}{'x replay':>9}{'read floor':>15}{'peak RSS':>10}  target")
    with tempfile.TemporaryDirectory() as work:
        for name, network in networks.items():
            folder = Path(work) / name.split()[0]
            random_wall = None
            for row, (mode, label, target) in enumerate(m for m in MODES if peer or m[0] != "sumo-rl"):
                r = in_child(measure_mode, mode, network, seconds, seed, str(folder))
                share = 100 * r["step_s"] / r["wall_s"]
                per_decision_us = 1e6 * (r["wall_s"] - r["step_s"]) / (r["control_steps"] * r["agents"])
                ratio, floor, verdicts = "", "", []
                if "replay" in r:
                    replay = in_child(replay_in_child, *r["replay"])
                    subscribed = in_child(replay_in_child, *r["replay"], True)
                    x = r["wall_s"] / replay["wall_s"]
                    read_us = 1e6 * subscribed["read_s"] / (r["control_steps"] * r["agents"])
                    ratio, floor = f"{x:.2f}", f"{subscribed['wall_s'] / replay['wall_s']:.2f}, {read_us:.0f} us"
                    verdicts += [f"<= {REPLAY_LIMIT:g}x {'met' if x <= REPLAY_LIMIT else 'MISSED'}"]
                    verdicts += [f"< {PYTHON_US_PER_DECISION:g} us {'met' if per_decision_us < PYTHON_US_PER_DECISION else 'MISSED'}"]
                if mode == "random":
                    random_wall = r["wall_s"]
                if target == "peer" and random_wall is not None:
                    speedup = r["wall_s"] / random_wall
                    verdicts += [f"this env {speedup:.2f}x its speed (>= {PEER_SPEEDUP:g}x {'met' if speedup >= PEER_SPEEDUP else 'MISSED'})"]
                if isinstance(target, float):
                    verdicts += [f">= {target:g} % in step {'met' if share >= target else 'MISSED'}"]
                python = f"{per_decision_us:.0f} us" if mode != "sumo" else "-"
                print(
                    f"{name if row == 0 else '':<38}{label:<34}{seconds / r['wall_s']:>12.0f}{share:>12.1f} %{python:>12}{ratio:>9}{floor:>15}"
                    f"{r['rss_mb']:>7.0f} MB  {'; '.join(verdicts)}",
                    flush=True,
                )


# -- scaling ---------------------------------------------------------------------------------------


def pairs_per_origin(n: int) -> float:
    """Permitted OD pairs per origin on an n x n grid: (3 n^2 + n) pairs over 2 n origins."""
    return (3 * n * n + n) / (2 * n)


def grid_under_max_pressure(n: int, seconds: float, seed: int) -> dict[str, float]:
    """Child process: an n x n grid at the 4 x 4 test demand per entrance, under Max Pressure."""
    from sb3_tsc.controllers import MaxPressure
    from sb3_tsc.env import EnvConfig
    from sb3_tsc.runner import make_env
    from sb3_tsc.scenario import TEST_LITERAL, DemandSchedule, GridScenario, GridSpec

    timers = time_sumo_steps()
    scale = pairs_per_origin(4) / pairs_per_origin(n)
    demand = DemandSchedule(f"test-per-entrance-{n}x{n}", tuple(p * scale for p in TEST_LITERAL.probabilities))
    env = make_env(GridScenario(spec=GridSpec(rows=n, cols=n), demand=demand), EnvConfig(episode_s=seconds, seed=seed), tripinfo=False)
    controller = MaxPressure()
    t0 = time.perf_counter()
    env.reset(seed=seed)
    while env.agents:
        env.step(controller.act(env))
    wall = time.perf_counter() - t0 - sum(t.start_s for t in timers)
    agents = len(env.possible_agents)
    env.close()
    return {"agents": agents, "wall_s": wall, "step_s": sum(t.step_s for t in timers), "rss_mb": peak_rss_mb()}


def section_scaling(sizes: list[int], seconds: float, seed: int) -> None:
    print(f"\n== scaling: Max Pressure, {seconds:g} s episodes, 4 x 4 test demand per entrance, seed {seed}")
    print("   grid  agents  sim s/wall s  ms per sim s  us per sim s per agent  in SUMO step  peak RSS")
    for n in sizes:
        r = in_child(grid_under_max_pressure, n, seconds, seed)
        per_s = 1000 * r["wall_s"] / seconds
        print(
            f"{n:>4}x{n:<3}{r['agents']:>6}  {seconds / r['wall_s']:>12.0f}  {per_s:>12.2f}  {1000 * per_s / r['agents']:>22.0f}"
            f"  {100 * r['step_s'] / r['wall_s']:>11.1f} %  {r['rss_mb']:>6.0f} MB",
            flush=True,
        )


# -- memory ----------------------------------------------------------------------------------------


def fill_buffer(learner, rng) -> int:
    """Fill a learner's replay buffer to capacity with valid random transitions; return its bytes."""
    import numpy as np

    buffer = learner.replay_buffer
    n = buffer.buffer_size
    buffer.observations[:] = rng.random(buffer.observations.shape, dtype=np.float32)
    buffer.next_observations[:] = rng.random(buffer.next_observations.shape, dtype=np.float32)
    buffer.actions[:] = rng.integers(0, learner.action_space.n, buffer.actions.shape)
    buffer.rewards[:] = rng.normal(size=buffer.rewards.shape).astype(np.float32)
    buffer.dones[:] = 0.0
    buffer.timeouts[:] = 0.0
    buffer.full, buffer.pos = True, 0
    buffer.tree.update(np.arange(n), np.ones(n))
    learner.num_timesteps = n  # past learning_starts: the episode learns from the full buffer
    return sum(getattr(buffer, k).nbytes for k in ("observations", "next_observations", "actions", "rewards", "dones", "timeouts"))


def training_with_full_buffers(seconds: float, seed: int, work: str) -> dict[str, float]:
    """Child process: one S2R2L training episode (thesis config) whose 16 buffers start full."""
    import numpy as np
    import torch

    torch.set_num_threads(1)
    from sb3_tsc.learners import make_learner
    from sb3_tsc.runner import train

    rng = np.random.default_rng(seed)
    sizes: list[int] = []

    def make_full_learner(*args, **kwargs):
        learner = make_learner(*args, **kwargs)
        sizes.append(fill_buffer(learner, rng))
        return learner

    config = thesis_config(seconds, seed)
    t0 = time.perf_counter()
    train(config, Path(work) / "full-buffers", progress=False, echo=False, learner_factory=make_full_learner)
    return {"wall_s": time.perf_counter() - t0, "buffer_mb": sum(sizes) / 2**20, "learners": len(sizes), "capacity": config.learner.buffer_size, "rss_mb": peak_rss_mb()}


def current_rss_mb() -> float:
    """Resident memory of this process now (Linux), MB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return float(line.split()[1]) / 1024.0
    return float("nan")


def env_memory_growth(seconds: float, seed: int, work: str) -> dict[str, Any]:
    """Child process: the thesis grid's test demand under Max Pressure for ``seconds``; resident
    memory every 1000 simulated s (SUMO keeps what it builds for vehicles and routes)."""
    from sb3_tsc.controllers import MaxPressure
    from sb3_tsc.env import EnvConfig
    from sb3_tsc.runner import ScenarioConfig, make_env

    env = make_env(ScenarioConfig(demand="test").build(), EnvConfig(episode_s=seconds, seed=seed), work_dir=Path(work) / "growth")
    controller = MaxPressure()
    env.reset(seed=seed)
    controller.reset(env)
    samples: list[tuple[float, float]] = []
    while env.agents:
        env.step(controller.act(env))
        if env.elapsed_s % 1000.0 < env.config.timing.control_step_s:
            samples.append((env.elapsed_s, current_rss_mb()))
    env.close()
    return {"samples": samples, "rss_mb": peak_rss_mb()}


def section_memory(seconds: float, seed: int) -> None:
    print(f"\n== memory: S2R2L training episode of {seconds:g} s, thesis config, every replay buffer full")
    with tempfile.TemporaryDirectory() as work:
        r = in_child(training_with_full_buffers, seconds, seed, work)
    verdict = "met" if r["rss_mb"] < 2048 else "MISSED"
    print(
        f"{r['learners']} learners x {r['capacity']:.0f} transitions: buffers {r['buffer_mb']:.0f} MB, "
        f"peak RSS of the training process {r['rss_mb']:.0f} MB (target < 2048 MB: {verdict}), {r['wall_s']:.0f} s wall"
    )
    with tempfile.TemporaryDirectory() as work:
        g = in_child(env_memory_growth, seconds, seed, work)
    (t0, m0), (t1, m1) = g["samples"][0], g["samples"][-1]
    print(
        f"the env alone, thesis grid test demand, Max Pressure, {seconds:g} s: resident {m0:.0f} MB at {t0:.0f} s, "
        f"{m1:.0f} MB at {t1:.0f} s ({1000 * (m1 - m0) / max(t1 - t0, 1):.1f} MB per 1000 simulated s), peak {g['rss_mb']:.0f} MB"
    )


# -- parallel --------------------------------------------------------------------------------------


def sweep_wall(workers: int | None, runs: int, seconds: float, root: Path, executor: str = "local", address: str | None = None) -> float:
    from sb3_tsc.reproduce import RunSpec, execute

    specs = [RunSpec(f"sweep/seed{s}", "controller", {"controller": "max-pressure", "seconds": seconds, "seed": s}) for s in range(runs)]
    t0 = time.perf_counter()
    status = execute(specs, root, CONFIGS, workers=workers, echo=False, executor=executor, address=address)
    wall = time.perf_counter() - t0
    if set(status.values()) != {"finished"}:
        raise RuntimeError(f"sweep failed: {status}")
    return wall


def training_throughput(k: int, episodes: int, seconds: float, seed: int, work: str) -> dict[str, float]:
    """Child process: S2R2L training (thesis config) with K simulation workers."""
    import torch

    torch.set_num_threads(1)
    from sb3_tsc.runner import train

    config = thesis_config(seconds, seed).with_overrides(episodes=episodes, sim_workers=k)
    t0 = time.perf_counter()
    train(config, Path(work) / f"k{k}", progress=False, echo=False)
    return {"wall_s": time.perf_counter() - t0, "transitions": episodes * config.control_steps_per_episode}


def section_parallel(runs: int, sweep_seconds: float, train_episodes: int, train_seconds: float, seed: int) -> None:
    import os

    print(f"\n== parallel ({os.cpu_count()} cores)")
    with tempfile.TemporaryDirectory() as work:
        walls = {w: sweep_wall(w, runs, sweep_seconds, Path(work) / f"w{w}") for w in (1, 2)}
    print(
        f"sweep of {runs} Max Pressure runs of {sweep_seconds:g} s: 1 worker {walls[1]:.1f} s, 2 workers {walls[2]:.1f} s "
        f"-> {walls[1] / walls[2]:.2f}x runs per hour (target >= 1.8x)"
    )
    with tempfile.TemporaryDirectory() as work:
        r = {k: in_child(training_throughput, k, train_episodes, train_seconds, seed, work) for k in (1, 2)}
    rates = {k: v["transitions"] / v["wall_s"] for k, v in r.items()}
    print(
        f"S2R2L training, {train_episodes} episodes of {train_seconds:g} s: K=1 {r[1]['wall_s']:.1f} s "
        f"({rates[1]:.0f} control steps/s), K=2 {r[2]['wall_s']:.1f} s ({rates[2]:.0f} control steps/s) -> {rates[2] / rates[1]:.2f}x"
    )


# -- cluster ---------------------------------------------------------------------------------------

RAY_PORT = 6399


def ray_cli(*args: str) -> None:
    import os
    import subprocess

    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    proc = subprocess.run([str(Path(sys.executable).parent / "ray"), *args], capture_output=True, text=True, env=env, timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(f"ray {' '.join(args)} failed: {proc.stderr.strip().splitlines()[-1:]}")


def section_cluster(runs: int, sweep_seconds: float) -> None:
    """A two-node Ray cluster on this machine (a head and a second node joined to it, one CPU
    each): the same sweep on one local worker and sent to the cluster with ``--address``."""
    address = f"127.0.0.1:{RAY_PORT}"
    print(f"\n== cluster: Ray head + 1 joined node on 127.0.0.1 (1 CPU each), sweep of {runs} Max Pressure runs of {sweep_seconds:g} s")
    with tempfile.TemporaryDirectory() as work:
        one = sweep_wall(1, runs, sweep_seconds, Path(work) / "local")
        ray_cli("start", "--head", "--node-ip-address", "127.0.0.1", "--port", str(RAY_PORT), "--num-cpus", "1", "--include-dashboard", "false", "--disable-usage-stats")
        try:
            ray_cli("start", "--address", address, "--node-ip-address", "127.0.0.1", "--num-cpus", "1", "--disable-usage-stats")
            cluster = sweep_wall(None, runs, sweep_seconds, Path(work) / "cluster", executor="ray", address=address)
        finally:
            ray_cli("stop")
    print(f"1 local worker {one:.1f} s, the 2-node cluster {cluster:.1f} s -> {one / cluster:.2f}x; both nodes stopped")


# -- command line ----------------------------------------------------------------------------------


class OneLineParser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit code 2, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


@functools.cache
def shortest_episode_s() -> tuple[float, str]:
    """The shortest episode every run of the benchmark accepts, and why: the warm-up plus one
    control step of the env defaults (sweep, scaling) and of the thesis configuration (training)."""
    from sb3_tsc.env import EnvConfig
    from sb3_tsc.runner.config import load_config

    env = max((EnvConfig(), load_config(CONFIGS / "thesis.toml").env), key=lambda e: e.warmup_s + e.timing.control_step_s)
    return env.warmup_s + env.timing.control_step_s, f"a {env.warmup_s:g} s warm-up and one {env.timing.control_step_s:g} s control step"


def memory_episode_s() -> tuple[float, str]:
    """The shortest episode of the memory section: its env samples resident memory every 1000
    simulated s, and growth needs two samples."""
    low, why = shortest_episode_s()
    return max(low, 2000.0), "memory is sampled every 1000 simulated s and growth needs two samples"


def episode_seconds(example: float, shortest: Callable[[], tuple[float, str]] = shortest_episode_s) -> Callable[[str], float]:
    """argparse type: an episode length in simulated s, finite and at least ``shortest()``."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a number; give simulated seconds such as {example:g}") from None
        if not math.isfinite(value):  # NaN passes every comparison; an infinite episode never ends
            raise argparse.ArgumentTypeError(f"{text} is not a finite number; give simulated seconds such as {example:g}")
        if value <= 0:
            raise argparse.ArgumentTypeError(f"{text} is not positive; give simulated seconds such as {example:g}")
        low, why = shortest()
        if value < low:
            raise argparse.ArgumentTypeError(f"{text} s is too short ({why}); give at least {low:g} s, e.g. {example:g}")
        return value

    return parse


def whole_number(low: int, high: int | None = None, hint: str = "") -> Callable[[str], int]:
    """argparse type: a whole number from ``low`` to ``high`` (no upper bound when None); ``hint``
    says what to give."""
    hint = hint or (f"{low} or more" if high is None else f"{low} to {high}")

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a whole number; give {hint}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"{text} is below {low}; give {hint}")
        if high is not None and value > high:
            raise argparse.ArgumentTypeError(f"{text} is above {high}; give {hint}")
        return value

    return parse


def grid_side(text: str) -> int:
    """argparse type: a side of the scaling section's square grids, within the built-in grid's limits."""
    from sb3_tsc.scenario.grid import MAX_GRID_SIDE

    return whole_number(1, MAX_GRID_SIDE, f"a grid side from 1 to {MAX_GRID_SIDE}")(text)


def make_parser() -> argparse.ArgumentParser:
    """The benchmark's options; every number is checked here, before any measurement runs."""
    p = OneLineParser(prog="bench.py", description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=episode_seconds(3600), default=3600.0, help="episode length of the modes section (default 3600)")
    p.add_argument("--seed", type=whole_number(0, 2**32 - 1, f"a seed from 0 to {2**32 - 1}"), default=0)
    p.add_argument("--skip", nargs="*", default=[], choices=SECTIONS, help="sections to leave out")
    p.add_argument("--peer", choices=["sumo-rl"], help="also run the peer env side by side (pip install -e '.[peer]')")
    p.add_argument("--scaling", type=grid_side, nargs="*", default=[2, 4, 8, 12], metavar="N", help="grid sizes (default 2 4 8 12)")
    p.add_argument(
        "--scaling-seconds", type=episode_seconds(1500), default=1500.0, help="episode length of the scaling runs (default 1500)"
    )
    p.add_argument(
        "--memory-seconds",
        type=episode_seconds(20000, memory_episode_s),
        default=20000.0,
        help="training episode with full buffers, and the env alone (default 20000: the thesis's)",
    )
    p.add_argument(
        "--sweep-runs", type=whole_number(1, hint="1 or more runs"), default=4, help="runs in the sweep of the parallel section (default 4)"
    )
    p.add_argument("--sweep-seconds", type=episode_seconds(1800), default=1800.0, help="episode length of each sweep run (default 1800)")
    p.add_argument(
        "--train-episodes", type=whole_number(1, hint="1 or more episodes"), default=2, help="training episodes for K = 1 vs 2 (default 2)"
    )
    p.add_argument("--train-seconds", type=episode_seconds(1800), default=1800.0, help="their length (default 1800)")
    return p


def main(argv: list[str] | None = None) -> int:
    p = make_parser()
    args = p.parse_args(argv)
    if args.peer == "sumo-rl" and "modes" not in args.skip:
        try:
            peer_package()  # checked now: the modes section needs it only after its networks are built
        except SystemExit as exc:
            p.error(str(exc))

    import platform

    import libsumo

    print(f"sb3-tsc benchmark: Python {platform.python_version()}, {libsumo.getVersion()[1]}")
    started = time.perf_counter()
    if "modes" not in args.skip:
        with tempfile.TemporaryDirectory() as folder:
            networks = benchmark_networks(Path(folder), args.seconds, args.seed, args.peer == "sumo-rl")
            section_modes(networks, args.seconds, args.seed, args.peer == "sumo-rl")
    if "scaling" not in args.skip and args.scaling:
        section_scaling(args.scaling, args.scaling_seconds, args.seed)
    if "memory" not in args.skip:
        section_memory(args.memory_seconds, args.seed)
    if "parallel" not in args.skip:
        section_parallel(args.sweep_runs, args.sweep_seconds, args.train_episodes, args.train_seconds, args.seed)
    if "cluster" not in args.skip:
        section_cluster(args.sweep_runs, args.sweep_seconds)
    print(f"\nbenchmark wall time {time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
