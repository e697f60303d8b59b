"""Validation during training: a greedy episode of the current learners on the train demand.

Every ``validation_every`` episodes the learners act greedily (no exploration, dropout off; PPO
agents as ``ppo.evaluation_actions`` says, by default sampled with a generator of their own, seeded
by the validation seed) for one episode of the training length on the train
demand, always with the run's validation seed
(one demand draw, so validations compare with each other, and never the test demand). It runs in
this process between two training episodes and draws from none of the training's random
generators, so validating does not change what is learned. The episode's folder is
``validation/episode-<k>/`` (``metrics.csv``, ``summary.json``); the learners of the lowest
validation trip delay so far (trip delay charges every vehicle due to depart, so keeping vehicles
out cannot improve it) are kept in ``best/`` beside ``best.json``.
"""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import replace
from pathlib import Path
from typing import Any

from sb3_tsc.env.simulation import libsumo_running
from sb3_tsc.metrics import atomic_write_text, json_text
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.envs import EnvFactory
from sb3_tsc.runner.evaluation import run_episode
from sb3_tsc.runner.folders import run_folder
from sb3_tsc.runner.modes import training_mode

VALIDATION_KEYS = {"mean_avg_delay_s": "val_avg_delay_s", "trip_delay_s": "val_trip_delay_s", "mean_queue_veh": "val_queue_veh", "throughput_veh_h": "val_throughput_veh_h"}


class Validator:
    """Runs the validation episodes of a training run and keeps its best learners.

    Parameters
    ----------
    config:
        The run (``validation_every``, train demand, episode length, validation seed).
    run_dir:
        The run folder.
    scenario:
        What the run trains on (None: its grid with the train demand).
    factory:
        Builds the evaluation env.
    best:
        ``{"episode": ..., "val_trip_delay_s": ...}`` of the best validation so far (resuming).
    """

    def __init__(self, config: TrainConfig, run_dir: Path, scenario: Any, factory: EnvFactory, best: dict[str, Any] | None = None) -> None:
        self.config = config
        self.run_dir = Path(run_dir)
        self.scenario = scenario
        self.factory = factory
        self.best = best

    def due(self, episodes_done: int, episodes_this_round: int = 1) -> bool:
        """True when the round that ended at ``episodes_done`` passed a multiple of ``validation_every``."""
        every = self.config.validation_every
        return every > 0 and episodes_done // every > (episodes_done - episodes_this_round) // every

    def run(self, learners: dict[str, Any], episodes_done: int) -> dict[str, float]:
        """One greedy validation episode of ``learners`` (learner name -> model: agents, or ``"shared"``)."""
        config = self.config
        scenario = self.scenario if self.scenario is not None else config.training_scenario()
        # libsumo allows one simulation per process: beside a live one, validate through TraCI
        backend = "traci" if libsumo_running() else config.env.backend
        env_config = replace(config.env, seed=config.validation_seed, backend=backend)
        with run_folder(self.run_dir / "validation" / f"episode-{episodes_done:04d}", "evaluation", overwrite=True) as out:
            env = self.factory.evaluation(config, scenario, env_config, out / "sumo")
            agents = list(env.unwrapped.possible_agents)
            greedy = training_mode(config).greedy(learners, agents, config, env_config.seed)
            run_config = {"validation_after_episodes": episodes_done, "train": config.to_dict(), "env": env_config.to_dict()}
            summary = run_episode(env, greedy, "validation", out, run_config, env_config.seed, progress=False)
        return {column: float(summary[key]) for key, column in VALIDATION_KEYS.items()}

    def record(self, values: dict[str, float], episodes_done: int) -> bool:
        """Note a validation; True if it is the best so far (its learners should then be kept)."""
        if self.best is not None and not values["val_trip_delay_s"] < self.best["val_trip_delay_s"]:
            return False
        self.best = {"episode": episodes_done - 1, "episodes_done": episodes_done, **values}
        return True

    def keep_best(self, checkpoint: Path) -> None:
        """Copy the checkpoint's learners to ``best/`` with ``best.json`` (replaced in one step)."""
        copy_best(self.run_dir, checkpoint, self.best)


def copy_best(run_dir: Path, checkpoint: Path, best: dict[str, Any] | None) -> None:
    """Replace ``best/`` in one step by the learners of ``checkpoint`` and ``best.json`` (``best``)."""
    tmp = Path(run_dir) / ".best.tmp"
    if tmp.exists():
        shutil.rmtree(tmp)
    shutil.copytree(Path(checkpoint) / "learners", tmp / "learners")
    atomic_write_text(tmp / "best.json", json_text(best))
    final = Path(run_dir) / "best"
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)


def restore_best(run_dir: Path, state: dict[str, Any], checkpoint: Path) -> None:
    """Make ``best/`` hold the learners that ``state`` (the runner state of ``checkpoint``) names as
    best. The checkpoint is written before the copy to ``best/``, so after a kill in between the
    named learners are those of that checkpoint: they are copied then."""
    best = state.get("best_validation")
    if not isinstance(best, dict):
        return
    try:
        kept = json.loads((Path(run_dir) / "best" / "best.json").read_text())
    except (OSError, ValueError):
        kept = None
    whole = (Path(run_dir) / "best" / "learners").is_dir()
    if whole and isinstance(kept, dict) and kept.get("episodes_done") == best.get("episodes_done"):
        return
    if best.get("episodes_done") == state.get("episodes_done"):
        copy_best(run_dir, checkpoint, best)
