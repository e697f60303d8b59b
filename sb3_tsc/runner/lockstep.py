"""Independent learners in lockstep: one DQN per agent, all fed from the same simulations.

Read top to bottom:

    for each round of K episodes (K = 1: one simulation in this process):
        reset the simulations (Max Pressure warm-up inside, nothing stored)
        every control step:
            each agent acts epsilon-greedily on its own (scheme-shaped) observation, dropout off
              (all agents' Q-networks evaluated in one batch)
            the simulations advance 5 s; each transition goes into its own agent's buffer
              (simulation k's into stream k)
            each learner learns / syncs its target on its own schedule
              (batched_updates: those due learn together once every agent has stored the step)
        log the episodes, checkpoint everything atomically

With K worker processes the loop is pipelined: as soon as the workers return a step, the next
actions are chosen and sent, and the learners store and learn from the step while the workers
simulate the next one (actions then come from the policy one learning update behind).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from sb3_tsc.errors import ConfigError
from sb3_tsc.learners import BatchedGreedy, LockstepLearner, PrioritizedDQN, make_learner, train_together
from sb3_tsc.runner.checkpoint import load_learners, restore_random_states, save_checkpoint
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.context import TrainingRun
from sb3_tsc.runner.envs import EnvFactory
from sb3_tsc.runner.logging import RunLogger
from sb3_tsc.runner.progress import EpisodeBar, episode_line
from sb3_tsc.runner.simulations import InProcessSimulation, SimStep
from sb3_tsc.runner.validation import Validator
from sb3_tsc.runner.workers import WorkerSimulations

LearnerFactory = Callable[..., PrioritizedDQN]
"""Called like :func:`~sb3_tsc.learners.make_learner`: (obs space, action space, learner config, seed, beta steps)."""


def open_simulations(config: TrainConfig, run_dir: Path, scenario: Any, factory: EnvFactory):
    """One simulation in this process (K = 1) or K worker processes."""
    if config.sim_workers == 1:
        return InProcessSimulation(config, run_dir, scenario, factory)
    return WorkerSimulations(config, run_dir, config.sim_workers, scenario, factory)


def build_learners(config: TrainConfig, spaces: dict, state: dict | None, checkpoint: Path | None, learner_factory: LearnerFactory) -> tuple[dict[str, LockstepLearner], int]:
    """Fresh learners, or those of ``checkpoint``; and the control steps done so far."""
    if checkpoint is not None:
        models = load_learners(checkpoint, spaces, load_buffers=True)
        restore_random_states(state["random"])
        global_step = state["global_step"]
    else:
        models = {
            a: learner_factory(*spaces[a], config.learner, config.learner_seed(k), config.planned_learning_steps)
            for k, a in enumerate(spaces)
        }
        global_step = 0
    return {a: LockstepLearner(m, config.sim_workers) for a, m in models.items()}, global_step


class Lockstep:
    """The learners' side of the loop: acting, storing, logging, episode ends, validation, checkpoints."""

    def __init__(self, run: TrainingRun, learners: dict[str, LockstepLearner], logger: RunLogger, global_step: int) -> None:
        self.config = run.config
        self.run_dir = run.run_dir
        self.learners = learners
        self.logger = logger
        self.global_step = global_step
        self.acting = BatchedGreedy({a: lr.model for a, lr in learners.items()})
        self.validator = Validator(run.config, run.run_dir, run.scenario, run.factory, (run.state or {}).get("best_validation"))

    def choose(self, observations: list[dict[str, np.ndarray]]) -> list[dict[str, int]]:
        return [self.acting.epsilon_greedy(obs) for obs in observations]

    def observe(self, obs: list[dict], actions: list[dict], steps: list[SimStep]) -> None:
        """Hand every agent its transitions, simulation by simulation; log each learning step.

        A learner due to learn learns at once, or with ``batched_updates`` together with the
        others due once all of them have stored the simulation's step.
        """
        batched = self.config.learner.batched_updates
        for k, step in enumerate(steps):
            self.global_step += 1
            due: list[str] = []
            for a, learner in self.learners.items():
                choice = (step.had_choice[a], step.decision[a]) if step.had_choice is not None else (None, None)
                transition = (obs[k][a], actions[k][a], step.rewards[a], step.observations[a], step.truncations[a], step.terminations[a])
                if learner.store(*transition, stream=k, had_choice=choice[0], decision=choice[1]):
                    if batched:
                        due.append(a)
                    else:
                        learner.learn()
                        self.log_learning(a)
            if due:
                train_together([self.learners[a].model for a in due])
                for a in due:
                    self.log_learning(a)

    def log_learning(self, agent: str) -> None:
        model = self.learners[agent].model
        self.logger.learner(agent, model.stats, model.exploration_rate, self.global_step)

    def exploration_rate(self) -> float:
        return float(np.mean([lr.model.exploration_rate for lr in self.learners.values()]))

    def end_episodes(self, sims: Any, steps: list[SimStep], episodes_done: int, wall_s: float, echo: bool) -> list[dict[str, Any]]:
        """Advance every learner's episode clock per finished episode, validate if due, log, checkpoint."""
        summaries = []
        for step in steps:
            for learner in self.learners.values():
                learner.end_episode()
            summary = dict(step.summary)
            summary.update(epsilon=self.exploration_rate(), global_step=self.global_step, wall_s=wall_s)
            summaries.append(summary)
        models = {a: lr.model for a, lr in self.learners.items()}
        state = {"global_step": self.global_step, "config": self.config.to_dict(), "mode": "independent", "agents": list(self.learners)}
        close_round(self, sims, summaries, models, state, episodes_done, echo, save_buffers=self.config.save_replay_buffers)
        return summaries


def close_round(
    loop: Any, sims: Any, summaries: list[dict[str, Any]], models: dict[str, Any], state: dict[str, Any], episodes_done: int, echo: bool, save_buffers: bool = False
) -> None:
    """The end of a round of episodes in every lockstep loop: validate if due, write the episodes'
    rows, checkpoint (``state`` plus the best validation), then their TensorBoard points, keep the
    best learners, and print the episode lines.

    Parameters
    ----------
    loop:
        The learners' side of the loop (its ``config``, ``run_dir``, ``logger`` and ``validator``).
    sims:
        The simulations (released for a validation).
    summaries:
        One summary per finished episode (a validation joins the last).
    models, state:
        What the checkpoint holds.
    episodes_done:
        Episodes finished with this round.
    """
    best = False
    if loop.validator.due(episodes_done, len(summaries)):
        sims.release()
        validation = loop.validator.run(models, episodes_done)
        summaries[-1].update(validation)
        best = loop.validator.record(validation, episodes_done)
    for summary in summaries:
        loop.logger.episode(summary)
    saved = save_checkpoint(loop.run_dir, episodes_done, models, {**state, "best_validation": loop.validator.best}, save_buffers=save_buffers)
    for summary in summaries:
        loop.logger.episode_scalars(summary)
    if best:
        loop.validator.keep_best(saved)
    if echo:
        for summary in summaries:
            print(episode_line(summary, loop.config, saved), flush=True)


def run_round(sims, lockstep: Lockstep, episodes: list[int], bar: EpisodeBar) -> list[SimStep]:
    """Simulate episodes ``episodes`` (one per simulation) to their end; return the last steps."""
    obs = sims.reset(episodes)
    actions = lockstep.choose(obs)
    sims.step_async(actions)
    while True:
        steps = sims.step_wait()
        next_obs = [s.observations for s in steps]
        ended = steps[0].summary is not None
        if sims.overlaps and not ended:
            next_actions = lockstep.choose(next_obs)
            sims.step_async(next_actions)  # the workers simulate while the learners learn
        lockstep.observe(obs, actions, steps)
        bar.update(steps[0], lockstep.exploration_rate)
        if ended:
            return steps
        if not sims.overlaps:
            next_actions = lockstep.choose(next_obs)
            sims.step_async(next_actions)
        obs, actions = next_obs, next_actions


def train_lockstep(run: TrainingRun, learner_factory: LearnerFactory = make_learner) -> list[dict[str, Any]]:
    """Train independent learners from the run's next episode."""
    config = run.config
    k_sims = config.sim_workers
    if run.first_episode % k_sims:
        raise ConfigError(f"the checkpoint is at episode {run.first_episode}, not a multiple of sim_workers={k_sims}")
    sims = open_simulations(config, run.run_dir, run.scenario, run.factory)
    summaries: list[dict[str, Any]] = []
    logger = None
    try:
        learners, global_step = build_learners(config, sims.spaces(), run.state, run.checkpoint, learner_factory)
        logger = RunLogger(run.run_dir, run.first_episode, purge_step=run.purge_step)
        lockstep = Lockstep(run, learners, logger, global_step)
        for first in range(run.first_episode, config.episodes, k_sims):
            started = time.perf_counter()
            with EpisodeBar(run.progress, config, first, workers=k_sims) as bar:
                steps = run_round(sims, lockstep, list(range(first, first + k_sims)), bar)
            summaries += lockstep.end_episodes(sims, steps, first + k_sims, time.perf_counter() - started, run.echo)
    finally:
        if logger is not None:
            logger.close()
        sims.close()
    return summaries
