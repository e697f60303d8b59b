"""Parameter sharing (thesis 3.3): one DQN for every agent, trained by SB3's own ``learn``.

The env stack of :meth:`EnvFactory.training <sb3_tsc.runner.envs.EnvFactory.training>` is
padded to equal observation sizes (optionally tagged with a one-hot agent id) by SuperSuit and
vectorised into an SB3 VecEnv with one sub-env per agent. :class:`EpisodeCallback` logs every
learning step and every finished episode (whose summary the monitor leaves in ``infos``) and
checkpoints between episodes.
"""

from __future__ import annotations

import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.utils import set_random_seed

from sb3_tsc.learners import PrioritizedDQN
from sb3_tsc.runner.checkpoint import random_states, restore_random_states, save_checkpoint
from sb3_tsc.runner.config import SHARED, TrainConfig
from sb3_tsc.runner.context import TrainingRun
from sb3_tsc.runner.envs import shared_vec_env
from sb3_tsc.runner.logging import RunLogger
from sb3_tsc.runner.monitor import episode_summary
from sb3_tsc.runner.progress import EpisodeBar, episode_line
from sb3_tsc.runner.validation import Validator


def shared_model(config: TrainConfig, vec: Any, n_agents: int, state: dict | None, checkpoint: Path | None) -> tuple[PrioritizedDQN, int]:
    """A fresh shared learner on ``vec``, or the one of ``checkpoint``; and the control steps done."""
    if checkpoint is not None:
        model = PrioritizedDQN.load(Path(checkpoint) / "learners" / f"{SHARED}.zip", env=vec, device="cpu")
        buffer = Path(checkpoint) / "buffers" / f"{SHARED}.pkl"
        if buffer.is_file():
            model.load_replay_buffer(buffer)
        else:  # not checkpointed: refill it for learning_starts control steps before learning again, as a fresh learner does
            model.learning_starts = model.num_timesteps + config.learner.learning_starts * n_agents
        if SHARED in state.get("action_space_rng", {}):
            model.action_space.np_random.bit_generator.state = state["action_space_rng"][SHARED]
        restore_random_states(state["random"])
        global_step = state["global_step"]
    else:
        seed = config.learner_seed(0)
        # SuperSuit's vector env has no seed(): seed SB3's generators here, episodes seed the env
        set_random_seed(seed)
        lc = config.learner
        model = PrioritizedDQN(
            "MlpPolicy",
            vec,
            learner=lc,
            shared_buffer=True,
            seed=None,
            beta_anneal_steps=config.planned_learning_steps,
            # SB3 counts transitions (one per agent and control step) here; keep control steps
            target_update_interval=lc.target_update_interval * n_agents,
            learning_starts=lc.learning_starts * n_agents,
        )
        model.per_rng = np.random.default_rng(seed)
        model.action_space.seed(seed)
        global_step = 0
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model, global_step


class EpisodeCallback(BaseCallback):
    """Logs learning steps and episodes, checkpoints between episodes, stops after the last one.

    SB3 calls ``_on_step`` after the env step and before it stores the transition and runs the
    algorithm's own per-step hook. An episode's checkpoint therefore waits for the next callback
    (the next step, or the end of the rollout), with the random states of the step it ended on,
    so that it holds the episode's last transition and schedule update.

    Parameters
    ----------
    run:
        The run (configuration, folder, where it stands, env factory for validation).
    logger:
        The run's TensorBoard / CSV logger.
    global_step:
        Control steps done before this ``learn`` call.
    agents:
        Agent ids (saved in the checkpoint).
    """

    def __init__(self, run: TrainingRun, logger: RunLogger, global_step: int, agents: list[str], base: Any = None) -> None:
        super().__init__()
        self.progress = run.progress
        self.base = base  # the traffic-signal env under the wrappers: its simulated time drives the bar
        self.bar: EpisodeBar | None = None
        self.config = run.config
        self.mode = run.mode
        self.run_dir = run.run_dir
        self.run_logger = logger
        self.global_step = global_step
        self.episodes_done = run.first_episode
        self.agents = agents
        self.echo = run.echo
        self.validator = Validator(run.config, run.run_dir, run.scenario, run.factory, (run.state or {}).get("best_validation"))
        self.summaries: list[dict[str, Any]] = []
        self.pending: tuple[dict[str, Any], dict[str, Any]] | None = None
        self.learning_steps = 0
        self.started = time.perf_counter()

    def _on_training_start(self) -> None:
        self.learning_steps = self.model.learning_steps

    def _on_step(self) -> bool:
        self.finish_pending()
        if self.episodes_done >= self.config.episodes:
            return False  # the step that began after the last episode is not stored
        self.global_step += 1
        model = self.model
        if model.learning_steps != self.learning_steps:
            self.learning_steps = model.learning_steps
            self.run_logger.learner(SHARED, model.stats, model.exploration_rate, self.global_step)
        self.show_progress()
        summary = episode_summary(self.locals["infos"])
        if summary is not None:
            self.close_bar()
            model.on_episode_end()
            self.episodes_done += 1
            summary = {**summary, "global_step": self.global_step, "wall_s": time.perf_counter() - self.started}
            self.started = time.perf_counter()
            runner_state = {
                "random": random_states(),
                "action_space_rng": {SHARED: model.action_space.np_random.bit_generator.state},
            }
            self.pending = (summary, runner_state)
        return True

    def _on_rollout_end(self) -> None:
        self.finish_pending()

    def _on_training_end(self) -> None:
        self.close_bar()
        self.finish_pending()

    def show_progress(self) -> None:
        """The episode's bar over simulated seconds, as the lockstep runner shows it."""
        if not self.progress or self.base is None:
            return
        if self.bar is None:
            self.bar = EpisodeBar(True, self.config, self.episodes_done)
        step = SimpleNamespace(elapsed_s=self.base.elapsed_s, avg_delay_s=self.base.step_metrics.get("avg_delay_s", 0.0))
        self.bar.update(step, lambda: self.model.exploration_rate)

    def close_bar(self) -> None:
        if self.bar is not None:
            self.bar.__exit__(None, None, None)
            self.bar = None

    def finish_pending(self) -> None:
        """Log and checkpoint the episode that ended on the previous step."""
        if self.pending is None:
            return
        summary, runner_state = self.pending
        self.pending = None
        summary = {**summary, "epsilon": self.model.exploration_rate}
        episodes_done = summary["episode"] + 1
        best = False
        if self.validator.due(episodes_done):
            validation = self.validator.run({SHARED: self.model}, episodes_done)
            summary.update(validation)
            best = self.validator.record(validation, episodes_done)
        self.run_logger.episode(summary)
        state = {**runner_state, "global_step": summary["global_step"], "config": self.config.to_dict(), **self.mode.state_tags(), "agents": self.agents}
        state["best_validation"] = self.validator.best
        saved = save_checkpoint(self.run_dir, episodes_done, {SHARED: self.model}, state, save_buffers=self.config.save_replay_buffers)
        self.run_logger.episode_scalars(summary)
        if best:
            self.validator.keep_best(saved)
        self.summaries.append(summary)
        if self.echo:
            print(episode_line(summary, self.config, saved), flush=True)


def train_shared(run: TrainingRun, learner_factory: Any = None) -> list[dict[str, Any]]:
    """Train the shared learner from the run's next episode (SB3 builds it: ``learner_factory`` is
    for independent learners)."""
    config = run.config
    stack = run.factory.training(config, run.run_dir, run.scenario, run.first_episode)
    agents = list(stack.base.possible_agents)
    vec = shared_vec_env(stack.top, config.agent_id_feature)
    model, global_step = shared_model(config, vec, len(agents), run.state, run.checkpoint)
    logger = RunLogger(run.run_dir, run.first_episode, purge_step=run.purge_step)
    callback = EpisodeCallback(run, logger, global_step, agents, stack.base)
    remaining = (config.episodes - run.first_episode) * config.control_steps_per_episode * len(agents)
    try:
        if remaining > 0:
            model.learn(total_timesteps=remaining, callback=callback, reset_num_timesteps=run.checkpoint is None, progress_bar=False)  # the callback shows the episode bar
    finally:
        logger.close()
        vec.close()
    return callback.summaries
