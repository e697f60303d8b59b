"""Independent DQN learners in lockstep: one per agent, all fed from the same simulations.

The DQN side of the lockstep loop (:mod:`sb3_tsc.runner.rounds`), every control step:

    each agent acts epsilon-greedily on its own (scheme-shaped) observation, dropout off
      (all agents' Q-networks evaluated in one batch)
    each transition goes into its own agent's buffer (simulation k's into stream k)
    each learner learns / syncs its target on its own schedule
      (batched_updates: those due learn together once every agent has stored the step)

Pipelined (the default), the simulations run in worker processes and actions come from the
policy one learning update behind.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Any, Callable

import numpy as np

from sb3_tsc.learners import BatchedGreedy, LockstepLearner, PrioritizedDQN, make_learner, train_together
from sb3_tsc.runner.checkpoint import load_learners, restore_random_states
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.context import TrainingRun
from sb3_tsc.runner.logging import RunLogger
from sb3_tsc.runner.rounds import close_round, train_rounds
from sb3_tsc.runner.simulations import SimStep
from sb3_tsc.runner.validation import Validator

LearnerFactory = Callable[..., PrioritizedDQN]
"""Called like :func:`~sb3_tsc.learners.make_learner`: (obs space, action space, learner config, seed, beta steps)."""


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
    """The DQN learners' side of the loop: acting, storing, logging, episode ends, validation, checkpoints."""

    pipelined = True  # acting one learning update behind lets the workers simulate meanwhile

    def __init__(self, run: TrainingRun, learners: dict[str, LockstepLearner], logger: RunLogger, global_step: int, agents: list[str] | None = None) -> None:
        self.config = run.config
        self.mode = run.mode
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
        state = {"global_step": self.global_step, "config": self.config.to_dict(), **self.mode.state_tags(), "agents": list(self.learners)}
        close_round(self, sims, summaries, models, state, episodes_done, echo, save_buffers=self.config.save_replay_buffers)
        return summaries


def train_lockstep(run: TrainingRun, learner_factory: LearnerFactory = make_learner) -> list[dict[str, Any]]:
    """Train independent DQN learners from the run's next episode."""
    build = partial(build_learners, run.config, state=run.state, checkpoint=run.checkpoint, learner_factory=learner_factory)
    return train_rounds(run, build, Lockstep)
