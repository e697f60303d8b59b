"""Training: a run folder, its configuration, and the loop of its training mode
(:mod:`sb3_tsc.runner.modes`):

* independent DQN learners (the thesis): :mod:`sb3_tsc.runner.lockstep`, one per agent fed in
  lockstep (:mod:`sb3_tsc.runner.rounds`) by one simulation or K worker processes;
* one shared DQN learner (parameter sharing): :mod:`sb3_tsc.runner.shared`, SB3's own ``learn``;
* PPO agents, independent or shared: :mod:`sb3_tsc.runner.policy_gradient`, fed by the same
  lockstep loop on the same decision points and simulations as the DQN learners.

A run folder holds ``config.json``, ``episodes.csv``, ``tb/`` (TensorBoard), ``checkpoints/``
and ``sumo/``; a killed run resumes from its last complete episode.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import torch as th

from sb3_tsc.errors import ConfigError, OutputError
from sb3_tsc.learners import make_learner
from sb3_tsc.metrics import strict_json, write_json
from sb3_tsc.runner.checkpoint import latest_checkpoint, load_runner_state, saved_config
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.context import TrainingRun
from sb3_tsc.runner.envs import EnvFactory
from sb3_tsc.runner.folders import folder_run, run_folder
from sb3_tsc.runner.lockstep import LearnerFactory
from sb3_tsc.runner.modes import training_mode
from sb3_tsc.runner.validation import restore_best
from sb3_tsc.scenario import ScenarioConfig


def no_checkpoint(run_dir: Path) -> str:
    """Why ``run_dir`` cannot be resumed, and what can be done instead."""
    kind, _state = folder_run(run_dir)
    if kind in ("training", "partial", None):
        return f"'{run_dir}' has no checkpoint to resume (its training never ran or stopped before the first); train into it without --resume"
    what = "files that are not a run of sb3-tsc" if kind == "other" else f"a{'n' if kind[0] in 'aeiou' else ''} {kind} run"
    return f"'{run_dir}' has no checkpoint to resume (it holds {what}, not a training); give a training run folder"


def prepare_run(run_dir: Path, config: TrainConfig | None, resume: bool, episodes: int | None = None) -> tuple[TrainConfig, dict[str, Any] | None, Path | None]:
    """The run's configuration, and when resuming its runner state and checkpoint (``best/`` made
    to match the state first: a kill may have come between a checkpoint and its copy there)."""
    if resume:
        checkpoint = latest_checkpoint(run_dir)
        if checkpoint is None:
            raise ConfigError(no_checkpoint(run_dir))
        state = load_runner_state(checkpoint)
        saved = saved_config(state, checkpoint)
        done = int(state["episodes_done"])
        if episodes is not None and episodes < done:
            raise ConfigError(f"'{run_dir}' has trained {done} episodes already; give --episodes {done} or more to extend it")
        if episodes is not None and episodes != saved.episodes:
            saved = saved.with_overrides(episodes=episodes)  # resuming may extend a run
        restore_best(run_dir, state, checkpoint)
        return saved, state, checkpoint
    if config is None:
        raise ConfigError("no training configuration given")
    if latest_checkpoint(run_dir) is not None:
        raise ConfigError(f"'{run_dir}' already holds a training run; pass --resume to continue it or choose another --out")
    run_dir.mkdir(parents=True, exist_ok=True)
    return config, None, None


def train_or_continue(config: TrainConfig, run_dir: str | Path, progress: bool = True, factory: EnvFactory | None = None) -> list[dict[str, Any]]:
    """Train ``config`` into ``run_dir``, or continue the training of the same settings that a
    kill stopped there (it resumes from its last checkpoint; a finished one trains nothing).

    Parameters
    ----------
    config:
        The run's configuration.
    run_dir:
        Its folder.
    progress:
        Show a progress bar per episode.
    factory:
        Builds the env stacks (default: the traffic-signal env with a Max Pressure warm-up).
    """
    run_dir = Path(run_dir)
    checkpoint = latest_checkpoint(run_dir)
    if checkpoint is None:
        return train(config, run_dir, progress=progress, factory=factory)
    if saved_config(load_runner_state(checkpoint), checkpoint) != config:
        raise OutputError(f"'{run_dir}' holds a training of other settings (e.g. another --seed); choose another --out")
    return train(None, run_dir, resume=True, progress=progress, factory=factory)


def train(
    config: TrainConfig | None,
    run_dir: str | Path,
    resume: bool = False,
    progress: bool = True,
    echo: bool = True,
    scenario: ScenarioConfig | None = None,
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
        Train on this scenario instead of ``config``'s own: it becomes the run's ``scenario``,
        saved with it, so resuming and evaluating rebuild it from the run folder alone. When
        resuming, it is used only by a run saved without one.
    episodes:
        When resuming: train up to this many episodes in all (default: the run's own number).
    factory:
        Builds the env stacks (default: the traffic-signal env with a Max Pressure warm-up).
    learner_factory:
        Builds each independent DQN learner (default :func:`~sb3_tsc.learners.make_learner`).
    """
    run_dir = Path(run_dir)
    if scenario is not None and not isinstance(scenario, ScenarioConfig):
        raise ConfigError(f"a training's scenario is a ScenarioConfig (saved with the run), not a {type(scenario).__name__}; describe it as ScenarioConfig(net=..., routes=...)")
    if scenario is not None and config is not None:
        config = replace(config, scenario=scenario)
    if not resume and config is None:
        raise ConfigError("no training configuration given")
    if resume and latest_checkpoint(run_dir) is None:
        raise ConfigError(no_checkpoint(run_dir))
    with run_folder(run_dir, "training", resume=resume):
        config, state, checkpoint = prepare_run(run_dir, config, resume, episodes)
        if scenario is not None and config.scenario is None:
            config = replace(config, scenario=scenario)  # a run saved before trainings kept their scenario
        mode = training_mode(config)  # before anything is written: a pair without a mode is refused
        if checkpoint is not None:
            mode.check_resume(state, checkpoint)
        th.set_num_threads(config.torch_threads)
        saved = {"train": config.to_dict(), "planned_learning_steps": config.planned_learning_steps}
        if not (run_dir / "config.json").is_file() or json.loads((run_dir / "config.json").read_text()) != strict_json(saved):
            write_json(run_dir / "config.json", saved)  # a resume rewrites it only when it extends the run
        if echo and config.never_learns:
            print(
                f"note: learning never starts in this run (learning_starts {config.learner.learning_starts} >= its "
                f"{config.episodes * config.control_steps_per_episode} control steps); "
                "the learners keep their initial weights: train longer or lower learner.learning_starts",
                flush=True,
            )
        run = TrainingRun(config, run_dir, state, checkpoint, progress, echo, factory or EnvFactory())
        return mode.train(run, learner_factory)
