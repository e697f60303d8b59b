"""The training section: how long a training episode takes next to SUMO alone on the same episode.

For the thesis grid (the tuned configuration, S2R2L, 16 learners on the train demand) and for each
benchmark map under its protocol (the configuration the maps' search chose, :func:`map_config`),
a short training runs in its own process
and the wall time of its last episode (a learning one: the first may still be filling the replay
buffers) is set beside SUMO alone on that episode. SUMO alone is bare SUMO replaying the steps and
signal changes the same training made in one process (``pipelined = false``, recorded): the same
network, demand, seed, signals and outputs, nothing read; so it is the floor of any controller
that produced that traffic (the network's own programs would make other traffic). The replay is
also run reading the env's one vehicle subscription each step: the floor of an env that reads
every vehicle. The thesis grid is also trained as runs trained before pipelining and batched
updates were the defaults (in one process, learners one after another).
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from sb3_tsc.benchmark.settings import CONFIGS
from sb3_tsc.benchmark.timing import in_child, time_env_steps, time_sumo_steps

TRAINING_LIMIT = 1.4  # a tuned thesis-grid training's wall time over SUMO alone, at most
THESIS_EPISODES, THESIS_EPISODE_S = 50, 20000.0  # the thesis's training: 50 episodes of 20000 s
THESIS_LIMIT_MIN = 30.0  # such a training (tuned S2R2L) on the 2 cores, at most
RESCO_EPISODES = 100  # per map, RESCO's training length
RESCO_LIMIT_H = 2.0  # reproduce resco's trainings (one configuration, one seed, every map), at most
SEQUENTIAL = {"pipelined": False, "learner": {"batched_updates": False}}  # how runs trained before


def thesis_training(seconds: float, episodes: int, seed: int, sequential: bool = False):
    """The tuned S2R2L training on the thesis grid (``sequential``: in one process, learners one
    after another), validation off."""
    from sb3_tsc.runner.config import load_config

    config = load_config(CONFIGS / "tuned.toml").with_overrides(scheme="s2r2l", episodes=episodes, seed=seed, validation_every=0, env={"episode_s": seconds})
    return config.with_overrides(**SEQUENTIAL) if sequential else config


def map_config() -> str:
    """The benchmark maps' training configuration: the one their search chose
    (``results/resco-search/chosen.json``, what ``reproduce resco`` reports first), else ``resco-dqn``."""
    from sb3_tsc.reproduce.resco_search import chosen_candidate

    name = chosen_candidate(CONFIGS.parents[1] / "results")
    return name if name is not None and (CONFIGS / f"{name}.toml").is_file() else "resco-dqn"


def map_training(name: str, episodes: int, seed: int, config_name: str = "resco-dqn"):
    """Configuration ``config_name`` on benchmark map ``name`` under its protocol, for its own hour, validation off."""
    from sb3_tsc.reproduce.resco import episode_length
    from sb3_tsc.reproduce.resco_plan import HOUR
    from sb3_tsc.runner import ScenarioConfig
    from sb3_tsc.runner.config import load_config, merged
    from sb3_tsc.scenario.benchmark_maps import benchmark_map

    scenario = ScenarioConfig(benchmark_map=name)
    env = merged(benchmark_map(name).env_settings(), {"episode_s": episode_length(HOUR, scenario)})
    config = load_config(CONFIGS / f"{config_name}.toml").with_overrides(episodes=episodes, seed=seed, validation_every=0, env=env)
    return replace(config, scenario=scenario)


def time_training(config_dict: dict[str, Any], work: str, record: bool = False) -> dict[str, Any]:
    """Child process: train ``config_dict``; the wall time of its last episode and of the whole
    run, and with ``record`` (a simulation in this process) the last simulation's steps and signal
    changes, for a replay."""
    import csv

    import torch

    torch.set_num_threads(1)
    from sb3_tsc.runner import TrainConfig, train

    config = TrainConfig.from_dict(config_dict)
    timers = time_sumo_steps(record=True) if record else []
    env_steps = time_env_steps() if record else []
    folder = Path(work) / "training"
    t0 = time.perf_counter()
    train(config, folder, progress=False, echo=False)
    total_s = time.perf_counter() - t0
    with (folder / "episodes.csv").open() as f:
        last = list(csv.DictReader(f))[-1]
    result: dict[str, Any] = {"episode_wall_s": float(last["wall_s"]), "run_wall_s": total_s}
    if timers:
        result["replay"] = (timers[-1].ops, timers[-1].command_args)
        result["step_s"] = timers[-1].step_s
        result["env_step_s"] = env_steps[-1]
    return result


def measure(config: Any, work: Path) -> dict[str, Any]:
    """The training as configured, the same in one process (its last episode recorded), and bare
    SUMO replaying that episode's steps and signal changes with and without the env's vehicle
    subscription; each in a fresh process."""
    from sb3_tsc.benchmark.modes import replay_in_child

    configured = in_child(time_training, config.to_dict(), str(work / "configured"))
    in_process = in_child(time_training, config.with_overrides(pipelined=False).to_dict(), str(work / "in-process"), True)
    bare = in_child(replay_in_child, *in_process["replay"])
    subscribed = in_child(replay_in_child, *in_process["replay"], True)
    return {
        "configured_s": configured["episode_wall_s"], "in_process_s": in_process["episode_wall_s"], "sumo_step_s": in_process["step_s"], "env_step_s": in_process["env_step_s"],
        "replay_s": bare["wall_s"], "subscribed_s": subscribed["wall_s"], "simulated_s": config.env.episode_s,
    }  # fmt: skip


def row(label: str, wall_s: float, r: dict[str, float], target: str = "") -> str:
    return f"{label:<50}{r['simulated_s']:>9.0f}{1000 * wall_s / r['simulated_s']:>12.2f}{wall_s / r['replay_s']:>10.2f}  {target}"


def section_training(thesis_seconds: float, thesis_episodes: int, maps: list[str], seed: int) -> None:
    """Print the training section: the thesis grid (as configured, in one process, sequential) and each map."""
    import os

    print(f"\n== training ({os.cpu_count()} cores): the last training episode's wall time beside bare SUMO replaying it")
    print("   replay: SUMO alone on that episode of the training run in one process: its steps and signal changes, its")
    print("   outputs, nothing read (the floor); + subscription: the same, reading the env's vehicle subscription each step.")
    print(f"{'training':<50}{'episode s':>9}{'wall/1000 s':>12}{'x replay':>10}  target")
    with tempfile.TemporaryDirectory() as work:
        thesis = measure(thesis_training(thesis_seconds, thesis_episodes, seed), Path(work) / "thesis")
        sequential = in_child(time_training, thesis_training(thesis_seconds, thesis_episodes, seed, sequential=True).to_dict(), str(Path(work) / "sequential"))
        ratio = thesis["configured_s"] / thesis["replay_s"]
        print(row("thesis grid, tuned S2R2L, 16 learners", thesis["configured_s"], thesis, f"<= {TRAINING_LIMIT:g}x {'met' if ratio <= TRAINING_LIMIT else 'MISSED'}"))
        print(row("  in one process (pipelined = false)", thesis["in_process_s"], thesis))
        print(row("  sequential: one process, one learner at a time", sequential["episode_wall_s"], thesis))
        print(row("  replay + subscription (the floor of this env)", thesis["subscribed_s"], thesis))
        print(row("  SUMO's step inside the one-process run", thesis["sumo_step_s"], thesis))
        print(row("  the env's step inside it (a pipelined run's floor)", thesis["env_step_s"], thesis), flush=True)
        print(thesis_total(thesis["configured_s"], thesis["replay_s"], thesis["simulated_s"]), flush=True)
        episode_s, replay_s = 0.0, 0.0
        config_name = map_config()
        for name in maps:
            r = measure(map_training(name, 2, seed, config_name), Path(work) / name)
            extra = f"(in one process {r['in_process_s'] / r['replay_s']:.2f}x, env's step {r['env_step_s'] / r['replay_s']:.2f}x, floor {r['subscribed_s'] / r['replay_s']:.2f}x)"
            print(row(f"{name}, {config_name}, its protocol", r["configured_s"], r, extra), flush=True)
            episode_s, replay_s = episode_s + r["configured_s"], replay_s + r["replay_s"]
        if maps:
            print(resco_total(len(maps), episode_s, replay_s), flush=True)


def target_verdict(value: float, floor: float, limit: float) -> str:
    """``met`` if ``value`` is within ``limit``; else ``MISSED``, saying so when SUMO alone
    (``floor``) is already over it."""
    if value <= limit:
        return "met"
    return "MISSED; the target is below SUMO alone" if floor > limit else "MISSED"


def thesis_total(episode_wall_s: float, replay_s: float, simulated_s: float) -> str:
    """The line for a thesis-scale training (50 episodes of 20000 s) at the measured rate of one
    episode of ``simulated_s`` (wall ``episode_wall_s``), beside SUMO alone on the same episodes
    (``replay_s``: its floor)."""
    scale = THESIS_EPISODES * THESIS_EPISODE_S / simulated_s / 60
    minutes, floor_min = scale * episode_wall_s, scale * replay_s
    verdict = target_verdict(minutes, floor_min, THESIS_LIMIT_MIN)
    return (
        f"a thesis-scale training ({THESIS_EPISODES} x {THESIS_EPISODE_S:g} s, at this rate): {minutes:.0f} min; "
        f"SUMO alone on it {floor_min:.0f} min (target <= {THESIS_LIMIT_MIN:g} min: {verdict})"
    )


def resco_total(n_maps: int, episode_s: float, replay_s: float) -> str:
    """The line for ``reproduce resco``'s trainings: 100 episodes per map at the measured rates,
    one training at a time, beside SUMO alone on the same episodes (its floor)."""
    hours, floor_h = RESCO_EPISODES * episode_s / 3600, RESCO_EPISODES * replay_s / 3600
    verdict = target_verdict(hours, floor_h, RESCO_LIMIT_H)
    return (
        f"reproduce resco's trainings ({n_maps} maps x {RESCO_EPISODES} episodes, one at a time, at these rates): {hours:.1f} h; "
        f"SUMO alone on them {floor_h:.1f} h (target <= {RESCO_LIMIT_H:g} h: {verdict})"
    )
