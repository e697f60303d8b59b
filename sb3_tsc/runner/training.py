"""Training: a run folder, its configuration, and the loop of its learner mode.

* independent learners (the thesis): :mod:`sb3_tsc.runner.lockstep`, one DQN per agent fed in
  lockstep by one simulation or K worker processes;
* one shared learner (parameter sharing): :mod:`sb3_tsc.runner.shared`, SB3's own ``learn``;
* independent PPO agents (``algorithm = "ppo"``): :mod:`sb3_tsc.runner.policy_gradient`, fed in
  lockstep on the same decision points and simulations as the DQN learners.

A run folder holds ``config.json``, ``episodes.csv``, ``tb/`` (TensorBoard), ``checkpoints/``
and ``sumo/``; a killed run resumes from its last complete episode.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import torch as th

from sb3_tsc.errors import ConfigError
from sb3_tsc.learners import make_learner
from sb3_tsc.metrics import write_json
from sb3_tsc.runner.checkpoint import latest_checkpoint, load_runner_state
from sb3_tsc.runner.config import SHARED, TrainConfig
from sb3_tsc.runner.context import TrainingRun
from sb3_tsc.runner.envs import EnvFactory
from sb3_tsc.runner.folders import run_folder
from sb3_tsc.runner.lockstep import LearnerFactory, train_lockstep
from sb3_tsc.runner.policy_gradient import train_ppo
from sb3_tsc.runner.shared import train_shared
from sb3_tsc.scenario import ScenarioConfig


def prepare_run(run_dir: Path, config: TrainConfig | None, resume: bool, episodes: int | None = None) -> tuple[TrainConfig, dict[str, Any] | None, Path | None]:
    """The run's configuration, and when resuming its runner state and checkpoint."""
    if resume:
        checkpoint = latest_checkpoint(run_dir)
        if checkpoint is None:
            raise ConfigError(f"'{run_dir}' has no checkpoint to resume; train into it first (without --resume)")
        state = load_runner_state(checkpoint)
        saved = TrainConfig.from_dict(state["config"])
        done = int(state["episodes_done"])
        if episodes is not None and episodes < done:
            raise ConfigError(f"'{run_dir}' has trained {done} episodes already; give --episodes {done} or more to extend it")
        if episodes is not None and episodes != saved.episodes:
            saved = saved.with_overrides(episodes=episodes)  # resuming may extend a run
        return saved, state, checkpoint
    if config is None:
        raise ConfigError("no training configuration given")
    if latest_checkpoint(run_dir) is not None:
        raise ConfigError(f"'{run_dir}' already holds a training run; pass --resume to continue it or choose another --out")
    run_dir.mkdir(parents=True, exist_ok=True)
    return config, None, None


def train(
    config: TrainConfig | None,
    run_dir: str | Path,
    resume: bool = False,
    progress: bool = True,
    echo: bool = True,
    scenario: Any = None,
    episodes: int | None = None,
    factory: EnvFactory | None = None,
    learner_factory: LearnerFactory = make_learner,
) -> list[dict[str, Any]]:
    """Train (or resume) a run in ``run_dir``; return the summaries of the episodes trained now.

    Parameters
    ----------
    config:
        The run's configuration (None when resuming).
    run_dir:
        Run folder: ``config.json``, ``episodes.csv``, ``tb/``, ``checkpoints/``, ``sumo/``.
    resume:
        Continue from the last complete episode of ``run_dir``.
    progress:
        Show a progress bar per episode.
    echo:
        Print one line per finished episode.
    scenario:
        Train on this scenario instead of ``config``'s own: a ``ScenarioConfig`` becomes the run's
        ``scenario`` (saved, so resuming and evaluating use it); a scenario object (e.g. a
        ``FileScenario``) is not saved and must be passed again when resuming.
    episodes:
        When resuming: train up to this many episodes in all (default: the run's own number).
    factory:
        Builds the env stacks (default: the traffic-signal env with a Max Pressure warm-up).
    learner_factory:
        Builds each independent DQN learner (default :func:`~sb3_tsc.learners.make_learner`).
    """
    run_dir = Path(run_dir)
    if isinstance(scenario, ScenarioConfig) and config is not None:
        config, scenario = replace(config, scenario=scenario), None
    if not resume and config is None:
        raise ConfigError("no training configuration given")
    if resume and latest_checkpoint(run_dir) is None:
        raise ConfigError(f"'{run_dir}' has no checkpoint to resume; train into it first (without --resume)")
    with run_folder(run_dir, "training", resume=resume):
        config, state, checkpoint = prepare_run(run_dir, config, resume, episodes)
        th.set_num_threads(config.torch_threads)
        saved = {"train": config.to_dict(), "planned_learning_steps": config.planned_learning_steps}
        if not (run_dir / "config.json").is_file() or json.loads((run_dir / "config.json").read_text()) != saved:
            write_json(run_dir / "config.json", saved)  # a resume rewrites it only when it extends the run
        if echo and config.never_learns:
            print(
                f"note: learning never starts in this run (learning_starts {config.learner.learning_starts} >= its "
                f"{config.episodes * config.control_steps_per_episode} control steps); "
                "the learners keep their initial weights: train longer or lower learner.learning_starts",
                flush=True,
            )
        run = TrainingRun(config, run_dir, state, checkpoint, progress, echo, scenario, factory or EnvFactory())
        if config.algorithm == "ppo":
            return train_ppo(run)
        if config.learners == SHARED:
            return train_shared(run)
        return train_lockstep(run, learner_factory)
