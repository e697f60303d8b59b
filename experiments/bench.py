"""Where the wall time goes: SUMO's own step versus the environment, learners and logging.

    python experiments/bench.py [--seconds 3600] [--demand test] [--train-seconds 3600]

In one invocation, on the built-in grid:

1. SUMO alone: the network's own fixed-time programs, nothing in Python but ``simulationStep``
   once per control step, with the same SUMO options as the environment;
2. the environment under Max Pressure, timing every ``simulationStep`` call (target: the
   environment adds at most 15 % on top of SUMO's step time);
3. one episode of S2R2L training with the thesis configuration (16 independent learners, one
   learning step every 16 control steps), again timing SUMO's step (target: at least 70 % of
   the wall time inside it).

With ``--scaling 2 4 8 12`` it also runs square grids of those sizes under Max Pressure at the
same demand per entrance as the 4 x 4 test schedule (each in its own process, peak memory
included) and prints the cost per simulated second and per agent.

Ratios from one run are what to quote: this machine is noisy.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sb3_tsc.controllers import MaxPressure  # noqa: E402
from sb3_tsc.env import EnvConfig, TrafficSignalEnv  # noqa: E402
from sb3_tsc.env.simulation import Simulation  # noqa: E402
from sb3_tsc.scenario import GridScenario, schedule_by_name  # noqa: E402


class TimedApi:
    """Forwards to the SUMO API and adds up the wall time of ``simulationStep`` calls."""

    def __init__(self, api) -> None:
        self._api = api
        self.step_s = 0.0

    def simulationStep(self, *args):
        t = time.perf_counter()
        result = self._api.simulationStep(*args)
        self.step_s += time.perf_counter() - t
        return result

    def __getattr__(self, name):
        return getattr(self._api, name)


def sumo_alone(env: TrafficSignalEnv, seconds: float, control_step_s: float) -> tuple[float, float]:
    """Wall time of SUMO alone over ``seconds``, stepping once per control step."""
    sim = Simulation("libsumo")
    api = sim.start(env._sumo_args(env.episode_seed or 0))
    t0 = time.perf_counter()
    t = 0.0
    while t < seconds:
        t += control_step_s
        api.simulationStep(t)
    wall = time.perf_counter() - t0
    sim.close()
    return wall, wall


def env_under_max_pressure(env: TrafficSignalEnv) -> tuple[float, float, int]:
    mp = MaxPressure()
    t0 = time.perf_counter()
    env.reset(seed=env.config.seed)
    timed = TimedApi(env.sim.api)
    # the warm-up ran untimed inside reset; time the controlled part only
    env.sim.api = timed
    t1 = time.perf_counter()
    steps = 0
    while env.agents:
        env.step(mp.act(env))
        steps += 1
    wall = time.perf_counter() - t1
    env.sim.api = timed._api
    env.close()
    del t0
    return wall, timed.step_s, steps


def s2r2l_training(seconds: float, seed: int) -> tuple[float, float, int]:
    """Wall time and SUMO step time of one S2R2L training episode with the thesis configuration."""
    import tempfile

    from sb3_tsc.runner.config import load_config
    from sb3_tsc.runner.train import train

    timers: list[TimedApi] = []
    original_start = Simulation.start

    def timed_start(self, args):
        api = original_start(self, args)
        self.api = TimedApi(api)
        timers.append(self.api)
        return self.api

    import torch

    # process start-up is not training: torch imports its compiler stack on the first optimizer
    torch.optim.SGD([torch.zeros(1, requires_grad=True)], lr=0.1)
    config = load_config(Path(__file__).resolve().parent / "configs" / "thesis.toml")
    config = config.with_overrides(scheme="s2r2l", episodes=1, seed=seed, env={"episode_s": seconds})
    Simulation.start = timed_start
    try:
        with tempfile.TemporaryDirectory() as run:
            t0 = time.perf_counter()
            train(config, Path(run) / "bench", progress=False, echo=False)
            wall = time.perf_counter() - t0
    finally:
        Simulation.start = original_start
    return wall, sum(t.step_s for t in timers), config.control_steps_per_episode


def pairs_per_origin(n: int) -> float:
    """Permitted OD pairs per origin on an n x n grid: (3 n^2 + n) pairs over 2 n origins."""
    return (3 * n * n + n) / (2 * n)


def grid_under_max_pressure(n: int, seconds: float, seed: int, queue) -> None:
    """Child process: an n x n grid at the 4 x 4 test demand per entrance, under Max Pressure."""
    import resource

    from sb3_tsc.scenario import DemandSchedule, GridSpec, TEST_SCHEDULE

    scale = pairs_per_origin(4) / pairs_per_origin(n)
    demand = DemandSchedule(f"test-per-entrance-{n}x{n}", tuple(p * scale for p in TEST_SCHEDULE.probabilities))
    env = TrafficSignalEnv(GridScenario(spec=GridSpec(rows=n, cols=n), demand=demand), EnvConfig(episode_s=seconds, seed=seed), tripinfo=False)
    wall, step_s, steps = env_under_max_pressure(env)
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    queue.put((n, len(env.possible_agents), wall, step_s, steps, rss_mb))


def scaling(sizes: list[int], seconds: float, seed: int) -> None:
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    controlled = seconds - EnvConfig().warmup_s
    print(f"scaling under Max Pressure, {seconds:g} s episodes ({controlled:g} s timed), 4 x 4 test demand per entrance:")
    print("   grid  agents  sim s/wall s  ms per sim s  us per sim s per agent  in SUMO step  peak RSS")
    for n in sizes:
        queue = ctx.Queue()
        child = ctx.Process(target=grid_under_max_pressure, args=(n, seconds, seed, queue))
        child.start()
        n_, agents, wall, step_s, _steps, rss = queue.get()
        child.join()
        per_s = 1000 * wall / controlled
        print(
            f"{n:>4}x{n:<3}{agents:>6}  {controlled / wall:>12.0f}  {per_s:>12.2f}  {1000 * per_s / agents:>22.0f}"
            f"  {100 * step_s / wall:>11.1f} %  {rss:>6.0f} MB"
        )


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=3600.0, help="episode length (default 3600)")
    p.add_argument("--demand", default="test")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--train-seconds", type=float, default=3600.0, help="S2R2L training episode length (default 3600; 0 skips)")
    p.add_argument("--scaling", type=int, nargs="*", default=[], metavar="N", help="also run N x N grids (e.g. 2 4 8 12)")
    p.add_argument("--scaling-seconds", type=float, default=1500.0, help="episode length of the scaling runs (default 1500)")
    args = p.parse_args()

    config = EnvConfig(episode_s=args.seconds, seed=args.seed)
    env = TrafficSignalEnv(scenario=GridScenario(demand=schedule_by_name(args.demand)), config=config)
    env.reset(seed=args.seed)  # draws the episode seed used by both measurements
    seed = env.episode_seed
    env.close()

    wall_env, step_env, steps = env_under_max_pressure(env)
    controlled_s = args.seconds - config.warmup_s
    env._rng = None  # not used by sumo_alone
    env._episode_seed = seed
    wall_sumo, _ = sumo_alone(env, controlled_s, config.timing.control_step_s)

    share = step_env / wall_env
    added = (wall_env - step_env) / step_env
    print(f"grid 4x4, {args.demand} demand, {args.seconds:g} s episode ({controlled_s:g} s controlled), seed {args.seed}")
    print(f"SUMO alone (fixed-time programs):  {wall_sumo:7.2f} s wall  {controlled_s / wall_sumo:8.0f} sim s per wall s")
    print(f"env under Max Pressure:            {wall_env:7.2f} s wall  {controlled_s / wall_env:8.0f} sim s per wall s  ({steps} control steps)")
    print(f"  of which inside SUMO's step:     {step_env:7.2f} s  = {100 * share:5.1f} % of the env's wall time")
    print(f"  environment code on top of step: {100 * added:5.1f} % of SUMO's step time (target <= 15 %)")
    if args.train_seconds > 0:
        import torch

        torch.set_num_threads(1)
        wall_t, step_t, steps_t = s2r2l_training(args.train_seconds, args.seed)
        print(
            f"S2R2L training, thesis config ({args.train_seconds:g} s episode, train demand, warm-up and "
            f"{steps_t} control steps): {wall_t:7.2f} s wall"
        )
        print(f"  of which inside SUMO's step:     {step_t:7.2f} s  = {100 * step_t / wall_t:5.1f} % of the wall time (target >= 70 %)")
        print(f"  learners, wrappers, logging:     {wall_t - step_t:7.2f} s  = {100 * (wall_t - step_t) / wall_t:5.1f} %")
    if args.scaling:
        scaling(args.scaling, args.scaling_seconds, args.seed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
