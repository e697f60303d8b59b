"""One measured run of the modes section in this process: SUMO alone, the env, a replay of an env
run in bare SUMO, S2R2L training and greedy evaluation."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from sb3_tsc.benchmark.settings import env_config, scenario_of, thesis_config
from sb3_tsc.benchmark.timing import RecordingTrafficLights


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
    t, steps, begin = 0.0, 0, api.simulation.getTime()
    while t < seconds:
        t += config.timing.control_step_s
        api.simulationStep(begin + t)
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


def run_replay(ops: list, command_args: list[str], subscribed: bool = False, kept: list | None = None) -> tuple[float, float]:
    """Bare SUMO (no outputs) replaying an env run's steps and signal changes: (wall s, s spent
    taking the subscription's results). With ``subscribed``, the env's one vehicle subscription is
    read after every step as well: the floor of any env that reads every vehicle's state once per
    control step; ``kept`` (a list) then gets each step's results."""
    from sb3_tsc.env.config import TRAINING_FUEL_INTERVAL_S
    from sb3_tsc.env.measurement import NetworkProbe
    from sb3_tsc.env.simulation import Simulation

    sim = Simulation("libsumo")
    api = sim.start(command_args)
    probe = NetworkProbe([], {}, 0.0)
    probe.fuel_interval_s = TRAINING_FUEL_INTERVAL_S  # the subscription of the env's run, which writes no trip output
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
                vehicles = probe.vehicles()
                read_s += time.perf_counter() - t_read
                if kept is not None:
                    kept.append(vehicles)
        else:
            calls[op[0]](*op[1:])
    wall = time.perf_counter() - t0
    sim.close()
    return wall, read_s


def run_training(network: dict[str, Any], seconds: float, seed: int, work_dir: Path, batched: bool = False) -> tuple[float, int]:
    """One S2R2L training episode, thesis config, the simulation in this process so that SUMO's
    step is timed (``batched``: the learners due at a step learn in one stacked pass, else one
    after another): (wall s, control steps)."""
    from sb3_tsc.runner import train

    config = thesis_config(seconds, seed, network).with_overrides(pipelined=False, learner={"batched_updates": batched})
    folder = work_dir / ("training-batched" if batched else "training")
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
