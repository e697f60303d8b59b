"""The training section: how long a training episode takes next to SUMO alone on the same episode.

For the thesis grid (the tuned configuration, S2R2L, 16 learners on the train demand) and for each
benchmark map under its protocol (``resco-dqn.toml``), a short training runs in its own process
and the wall time of its last episode (a learning one: the first may still be filling the replay
buffers) is set beside SUMO alone on that episode: the same network, demand, SUMO seed, outputs and
control-step calls, with the network's own programs and nothing read. The thesis grid is measured
twice: as configured (pipelined, batched updates) and as runs trained before these were the
defaults (in one process, learners one after another), so the gain is one ratio of one run.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from sb3_tsc.benchmark.settings import CONFIGS
from sb3_tsc.benchmark.timing import in_child

TRAINING_LIMIT = 1.4  # a tuned thesis-grid training's wall time over SUMO alone, at most
SEQUENTIAL = {"pipelined": False, "learner": {"batched_updates": False}}  # how runs trained before


def thesis_training(seconds: float, episodes: int, seed: int, sequential: bool = False):
    """The tuned S2R2L training on the thesis grid (``sequential``: in one process, learners one
    after another), validation off."""
    from sb3_tsc.runner.config import load_config

    config = load_config(CONFIGS / "tuned.toml").with_overrides(scheme="s2r2l", episodes=episodes, seed=seed, validation_every=0, env={"episode_s": seconds})
    return config.with_overrides(**SEQUENTIAL) if sequential else config


def map_training(name: str, episodes: int, seed: int):
    """``resco-dqn.toml`` on benchmark map ``name`` under its protocol, for its own hour, validation off."""
    from sb3_tsc.reproduce.resco import episode_length
    from sb3_tsc.reproduce.resco_plan import HOUR
    from sb3_tsc.runner import ScenarioConfig
    from sb3_tsc.runner.config import load_config, merged
    from sb3_tsc.scenario.benchmark_maps import benchmark_map

    scenario = ScenarioConfig(benchmark_map=name)
    env = merged(benchmark_map(name).env_settings(), {"episode_s": episode_length(HOUR, scenario)})
    config = load_config(CONFIGS / "resco-dqn.toml").with_overrides(episodes=episodes, seed=seed, validation_every=0, env=env)
    return replace(config, scenario=scenario)


def time_training(config_dict: dict[str, Any], work: str) -> dict[str, float]:
    """Child process: train ``config_dict``; the wall time of its last episode and of the whole run."""
    import csv

    import torch

    torch.set_num_threads(1)
    from sb3_tsc.runner import TrainConfig, train

    config = TrainConfig.from_dict(config_dict)
    folder = Path(work) / "training"
    t0 = time.perf_counter()
    train(config, folder, progress=False, echo=False)
    total_s = time.perf_counter() - t0
    with (folder / "episodes.csv").open() as f:
        last = list(csv.DictReader(f))[-1]
    return {"episode_wall_s": float(last["wall_s"]), "run_wall_s": total_s}


def time_sumo_alone(config_dict: dict[str, Any], episode: int, work: str) -> float:
    """Child process: training episode ``episode`` of ``config_dict`` in SUMO alone (wall s,
    loading the network and routes left out)."""
    from sb3_tsc.env.simulation import Simulation
    from sb3_tsc.runner import TrainConfig, make_env
    from sb3_tsc.runner.monitor import episode_seed

    config = TrainConfig.from_dict(config_dict)
    env = make_env(config.training_scenario(), config.env, work_dir=Path(work) / "sumo-alone", tripinfo=True)
    sim = Simulation("libsumo")
    api = sim.start(env.sumo_command_args(episode_seed(config.seed, episode)))
    for light, spec in env.lights.items():  # SUMO starts on the env's program, loaded last
        api.trafficlight.setProgram(light, spec.program_id)
    t0 = time.perf_counter()
    t, step_s = 0.0, config.env.timing.control_step_s
    begin = api.simulation.getTime()
    while t + 1e-9 < config.env.episode_s:
        t += step_s
        api.simulationStep(begin + t)
    wall = time.perf_counter() - t0
    sim.close()
    return wall


def measure(label: str, config: Any, work: Path) -> dict[str, float]:
    """One training and SUMO alone on its last episode, each in a fresh process."""
    trained = in_child(time_training, config.to_dict(), str(work / label))
    alone = in_child(time_sumo_alone, config.to_dict(), config.episodes - 1, str(work / label))
    return {**trained, "sumo_s": alone, "simulated_s": config.env.episode_s}


def row(label: str, r: dict[str, float], target: str = "") -> str:
    ratio = r["episode_wall_s"] / r["sumo_s"]
    per_1000 = 1000 * r["episode_wall_s"] / r["simulated_s"]
    alone_1000 = 1000 * r["sumo_s"] / r["simulated_s"]
    return f"{label:<44}{r['simulated_s']:>9.0f}{per_1000:>12.2f}{alone_1000:>12.2f}{ratio:>9.2f}  {target}"


def section_training(thesis_seconds: float, thesis_episodes: int, maps: list[str], seed: int) -> None:
    """Print the training section: the thesis grid (as configured and sequential) and each map."""
    import os

    print(f"\n== training ({os.cpu_count()} cores): the last training episode's wall time beside SUMO alone on that episode")
    print("   SUMO alone: the same network, demand, SUMO seed and outputs, stepped every control step, its own programs.")
    print(f"{'training':<44}{'episode s':>9}{'wall/1000 s':>12}{'SUMO/1000 s':>12}{'x SUMO':>9}  target")
    with tempfile.TemporaryDirectory() as work:
        results = {}
        for label, sequential in (("thesis grid, tuned S2R2L, 16 learners", False), ("  the same, sequential (runs before)", True)):
            results[label] = measure(label.strip().replace(" ", "-").replace(",", ""), thesis_training(thesis_seconds, thesis_episodes, seed, sequential), Path(work))
        for label, r in results.items():
            ratio = r["episode_wall_s"] / r["sumo_s"]
            target = "" if label.startswith(" ") else f"<= {TRAINING_LIMIT:g}x {'met' if ratio <= TRAINING_LIMIT else 'MISSED'}"
            print(row(label, r, target), flush=True)
        first, second = results.values()
        print(f"   as configured: {second['episode_wall_s'] / first['episode_wall_s']:.2f}x faster than sequential per episode")
        for name in maps:
            r = measure(name, map_training(name, 2, seed), Path(work))
            print(row(f"{name}, resco-dqn, its protocol", r), flush=True)
