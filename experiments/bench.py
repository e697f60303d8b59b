"""Where the wall time goes: SUMO's own step versus the environment's code.

    python experiments/bench.py [--seconds 3600] [--demand test]

Runs the built-in grid on the test demand twice in one invocation:

1. SUMO alone: the network's own fixed-time programs, nothing in Python but ``simulationStep``
   once per control step, with the same SUMO options as the environment;
2. the environment under Max Pressure, timing every ``simulationStep`` call.

It prints the share of wall time inside SUMO's step and how much the environment adds on top
of that step time (target: at most 15 %). Ratios from one run are what to quote: this machine
is noisy.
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


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=3600.0, help="episode length (default 3600)")
    p.add_argument("--demand", default="test")
    p.add_argument("--seed", type=int, default=0)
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
