"""Where the wall time goes, how it grows with the network, and what parallel processes buy.

(One script of about 430 lines on purpose: each section's measurements sit beside the table it
prints, and each measurement is a module-level function so a spawned process can run it.)

    python experiments/bench.py [--seconds 3600] [--skip SECTION ...]

One invocation prints four sections (each measurement in its own fresh process, so its peak
memory is its own):

modes     For the built-in 4 x 4 grid on the literal test demand (a heavy load: SUMO's share of the
          wall time is measured where it is largest) and for SUMO's radial "spider" network
          (19 signals of 2 to 6 stages, random trips): simulated seconds per wall second, share
          of wall time inside SUMO's own ``simulationStep`` and peak RSS of
            SUMO alone (the network's fixed-time programs, nothing but ``simulationStep``),
            the env under Max Pressure, the env with random actions,
            one episode of S2R2L training with the thesis configuration, and
            greedy evaluation of the learners that training produced.
          Targets: env under Max Pressure >= 87 %, training >= 75 %, evaluation >= 85 %.
scaling   Square grids of 2 x 2 to 12 x 12 under Max Pressure at the same demand per entrance
          as the 4 x 4 test schedule: cost per simulated second and per agent, peak RSS.
memory    Peak RSS of a 16-agent S2R2L training episode whose 16 replay buffers are full
          (1e5 transitions each, thesis size); target < 2 GB.
parallel  A sweep of independent runs with 1 and 2 local worker processes (target >= 1.8x),
          and S2R2L training with K = 1 and K = 2 simulation workers.

Every episode is timed whole, the 300 s Max Pressure warm-up included, except SUMO's loading
of the network and routes at the start (a one-off per episode, not a per-step cost). Quote
the ratios of one run: this machine is noisy.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import multiprocessing as mp
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

CONFIGS = Path(__file__).resolve().parent / "configs"
SECTIONS = ("modes", "scaling", "memory", "parallel")


# -- timing SUMO's step ----------------------------------------------------------------------------


class TimedApi:
    """Forwards to the SUMO API and adds up the wall time of ``simulationStep`` calls."""

    def __init__(self, api, start_s: float = 0.0) -> None:
        self._api = api
        self.step_s = 0.0
        self.start_s = start_s  # loading the network and routes

    def simulationStep(self, *args):
        t = time.perf_counter()
        result = self._api.simulationStep(*args)
        self.step_s += time.perf_counter() - t
        return result

    def __getattr__(self, name):
        return getattr(self._api, name)


def time_sumo_steps() -> list[TimedApi]:
    """From now on, every simulation this process starts has its ``simulationStep`` timed."""
    from sb3_tsc.env.simulation import Simulation

    timers: list[TimedApi] = []
    original = Simulation.start

    def timed_start(self, args):
        t = time.perf_counter()
        api = original(self, args)
        self.api = TimedApi(api, time.perf_counter() - t)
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


def scenario_of(network: dict[str, Any], demand: str = "test-literal"):
    from sb3_tsc.runner import ScenarioConfig

    if network["kind"] == "grid":
        return ScenarioConfig(rows=network["n"], cols=network["n"], demand=demand)
    return ScenarioConfig(net=network["net"], routes=(network["routes"],))


def thesis_config(seconds: float, seed: int):
    from sb3_tsc.runner.config import load_config

    return load_config(CONFIGS / "thesis.toml").with_overrides(scheme="s2r2l", episodes=1, seed=seed, env={"episode_s": seconds})


# -- one measurement per process -------------------------------------------------------------------


def run_sumo_alone(network: dict[str, Any], seconds: float, seed: int, work_dir: Path) -> tuple[float, int]:
    """SUMO with the network's own programs, nothing but ``simulationStep``: (wall s, steps)."""
    import numpy as np

    from sb3_tsc.env import EnvConfig
    from sb3_tsc.env.simulation import Simulation
    from sb3_tsc.runner import make_env

    config = EnvConfig(episode_s=seconds, seed=seed)
    env = make_env(scenario_of(network), config, work_dir=work_dir / "sumo-alone", tripinfo=False)
    sim = Simulation("libsumo")
    sumo_seed = int(np.random.default_rng(seed).integers(0, 2**31 - 1))  # the seed env.reset(seed) gives SUMO
    t0 = time.perf_counter()
    api = sim.start(env.sumo_command_args(sumo_seed))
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
    from sb3_tsc.controllers import MaxPressure
    from sb3_tsc.env import EnvConfig
    from sb3_tsc.runner import make_env

    env = make_env(scenario_of(network), EnvConfig(episode_s=seconds, seed=seed), work_dir=work_dir / mode, tripinfo=False)
    mp_controller = MaxPressure()
    t0 = time.perf_counter()
    env.reset(seed=seed)
    steps = 0
    while env.agents:
        if mode == "random":
            actions = {a: int(env.action_space(a).sample()) for a in env.agents}
        else:
            actions = mp_controller.act(env)
        env.step(actions)
        steps += 1
    wall = time.perf_counter() - t0
    env.close()
    return wall, steps


def run_training(network: dict[str, Any], seconds: float, seed: int, work_dir: Path) -> tuple[float, int]:
    """One S2R2L training episode, thesis config: (wall s, control steps)."""
    from sb3_tsc.runner import train

    config = thesis_config(seconds, seed)
    scenario = scenario_of(network, "train-literal") if network["kind"] == "grid" else scenario_of(network)
    t0 = time.perf_counter()
    train(config, work_dir / "training", progress=False, echo=False, scenario=scenario)
    return time.perf_counter() - t0, config.control_steps_per_episode


def run_evaluation(network: dict[str, Any], seconds: float, seed: int, work_dir: Path) -> tuple[float, int]:
    """Greedy evaluation of the learners ``run_training`` produced: (wall s, control steps)."""
    from sb3_tsc.runner import checkpoint_config, evaluate

    t0 = time.perf_counter()
    config = checkpoint_config(work_dir / "training", scenario=scenario_of(network), env={"episode_s": seconds, "seed": seed})
    summary = evaluate(config, work_dir / "evaluation", progress=False, overwrite=True)
    return time.perf_counter() - t0, summary["control_steps"]


def measure_mode(mode: str, network: dict[str, Any], seconds: float, seed: int, work: str) -> dict[str, float]:
    """Child process: one mode on one network; wall time, SUMO step time, peak RSS."""
    if mode in ("training", "evaluation"):
        import torch

        torch.set_num_threads(1)
        # process start-up is not the toolkit's cost: torch builds its optimizer machinery on first
        # use, and SB3 and TensorBoard take a moment to import
        torch.optim.SGD([torch.zeros(1, requires_grad=True)], lr=0.1)
        import sb3_tsc.runner.checkpoint  # noqa: F401
        import sb3_tsc.runner.evaluation  # noqa: F401
        import sb3_tsc.runner.training  # noqa: F401
    timers = time_sumo_steps()
    work_dir = Path(work)
    if mode == "sumo":
        wall, steps = run_sumo_alone(network, seconds, seed, work_dir)
    elif mode in ("max-pressure", "random"):
        wall, steps = run_env(mode, network, seconds, seed, work_dir)
    elif mode == "training":
        wall, steps = run_training(network, seconds, seed, work_dir)
    elif mode == "evaluation":
        wall, steps = run_evaluation(network, seconds, seed, work_dir)
    else:
        raise ValueError(mode)
    start_s = sum(t.start_s for t in timers)
    return {"wall_s": wall - start_s, "step_s": sum(t.step_s for t in timers), "control_steps": steps, "rss_mb": peak_rss_mb()}


MODES = [
    ("sumo", "SUMO alone (fixed-time programs)", None),
    ("max-pressure", "env, Max Pressure", 87.0),
    ("random", "env, random actions", None),
    ("training", "S2R2L training, thesis config", 75.0),
    ("evaluation", "greedy evaluation, all learners", 85.0),
]


def section_modes(networks: dict[str, dict[str, Any]], seconds: float, seed: int) -> None:
    print(f"\n== modes: {seconds:g} s episodes (warm-up included), seed {seed}")
    print(f"{'network':<22}{'mode':<34}{'sim s/wall s':>12}{'in SUMO step':>14}{'peak RSS':>10}  target")
    with tempfile.TemporaryDirectory() as work:
        for name, network in networks.items():
            folder = Path(work) / name.split()[0]
            for row, (mode, label, target) in enumerate(MODES):
                r = in_child(measure_mode, mode, network, seconds, seed, str(folder))
                share = 100 * r["step_s"] / r["wall_s"]
                verdict = "" if target is None else f">= {target:g} %: {'met' if share >= target else 'MISSED'}"
                print(f"{name if row == 0 else '':<22}{label:<34}{seconds / r['wall_s']:>12.0f}{share:>12.1f} %{r['rss_mb']:>7.0f} MB  {verdict}", flush=True)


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


def section_memory(seconds: float, seed: int) -> None:
    print(f"\n== memory: S2R2L training episode of {seconds:g} s, thesis config, every replay buffer full")
    with tempfile.TemporaryDirectory() as work:
        r = in_child(training_with_full_buffers, seconds, seed, work)
    verdict = "met" if r["rss_mb"] < 2048 else "MISSED"
    print(
        f"{r['learners']} learners x {r['capacity']:.0f} transitions: buffers {r['buffer_mb']:.0f} MB, "
        f"peak RSS of the training process {r['rss_mb']:.0f} MB (target < 2048 MB: {verdict}), {r['wall_s']:.0f} s wall"
    )


# -- parallel --------------------------------------------------------------------------------------


def sweep_wall(workers: int, runs: int, seconds: float, root: Path) -> float:
    from sb3_tsc.reproduce import RunSpec, execute

    specs = [RunSpec(f"sweep/seed{s}", "controller", {"controller": "max-pressure", "seconds": seconds, "seed": s}) for s in range(runs)]
    t0 = time.perf_counter()
    status = execute(specs, root, CONFIGS, workers=workers, echo=False)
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


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=3600.0, help="episode length of the modes section (default 3600)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--skip", nargs="*", default=[], choices=SECTIONS, help="sections to leave out")
    p.add_argument("--scaling", type=int, nargs="*", default=[2, 4, 8, 12], metavar="N", help="grid sizes (default 2 4 8 12)")
    p.add_argument("--scaling-seconds", type=float, default=1500.0, help="episode length of the scaling runs (default 1500)")
    p.add_argument("--memory-seconds", type=float, default=1300.0, help="training episode with full buffers (default 1300)")
    p.add_argument("--sweep-runs", type=int, default=4, help="runs in the sweep of the parallel section (default 4)")
    p.add_argument("--sweep-seconds", type=float, default=1800.0, help="episode length of each sweep run (default 1800)")
    p.add_argument("--train-episodes", type=int, default=2, help="training episodes for K = 1 vs 2 (default 2)")
    p.add_argument("--train-seconds", type=float, default=1800.0, help="their length (default 1800)")
    args = p.parse_args()

    import platform

    import libsumo

    print(f"sb3-tsc benchmark: Python {platform.python_version()}, SUMO {libsumo.getVersion()[1]}")
    started = time.perf_counter()
    if "modes" not in args.skip:
        from sb3_tsc.scenario.spider import SpiderSpec, build_spider

        with tempfile.TemporaryDirectory() as folder:
            spec = SpiderSpec()
            net, routes = build_spider(folder, spec, end_s=args.seconds)
            networks = {
                "grid 4x4, literal test": {"kind": "grid", "n": 4},
                f"spider {spec.arms}x{spec.circles}, trips": {"kind": "files", "net": str(net), "routes": str(routes)},
            }
            section_modes(networks, args.seconds, args.seed)
    if "scaling" not in args.skip and args.scaling:
        section_scaling(args.scaling, args.scaling_seconds, args.seed)
    if "memory" not in args.skip:
        section_memory(args.memory_seconds, args.seed)
    if "parallel" not in args.skip:
        section_parallel(args.sweep_runs, args.sweep_seconds, args.train_episodes, args.train_seconds, args.seed)
    print(f"\nbenchmark wall time {time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
