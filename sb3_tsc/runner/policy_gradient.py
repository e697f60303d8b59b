"""PPO agents in lockstep: one SB3 ``PPO`` per agent (or one shared by all), fed from the same simulations.

Read top to bottom:

    for each round of K episodes (K = 1: one simulation in this process):
        reset the simulations (Max Pressure warm-up inside, nothing stored)
        every control step:
            each agent samples its stage request from its policy (its value and log-probability kept)
            the simulations advance 5 s; each agent's control step goes to its rollout of that
              simulation, which keeps only the agent's decisions (the rewards of the forced steps
              after a decision are discounted into it: a semi-MDP, see sb3_tsc.learners.rollouts)
            an agent whose rollout holds n_steps decisions trains on it (SB3's PPO update) and
              starts a new one
        log the episodes, validate if due, checkpoint everything atomically (rollouts in progress too)

Shared mode (``learners = "shared"``): one PPO acts for every agent on padded observations;
each agent keeps its own rollout per simulation, and every full rollout updates the shared network.

Unlike the DQN loop, K worker processes are not pipelined: PPO's update compares the new policy
with the one that sampled the rollout's actions, so every action is sampled after the update of
the step before.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from sb3_tsc.errors import ConfigError
from sb3_tsc.learners import LockstepPPO, PolicyActing, make_ppo
from sb3_tsc.runner.checkpoint import ALGORITHM_KEY, load_learners, restore_random_states
from sb3_tsc.runner.config import SHARED, TrainConfig
from sb3_tsc.runner.context import TrainingRun
from sb3_tsc.runner.lockstep import close_round, open_simulations
from sb3_tsc.runner.logging import RunLogger
from sb3_tsc.runner.progress import EpisodeBar
from sb3_tsc.runner.simulations import SimStep
from sb3_tsc.runner.validation import Validator

ROLLOUTS_KEY = "rollouts"
"""Runner-state key of the agents' rollouts in progress."""


def build_agents(config: TrainConfig, spaces: dict, state: dict | None, checkpoint: Path | None) -> tuple[dict[str, LockstepPPO], int]:
    """Fresh PPO learners, or those of ``checkpoint`` with their rollouts; and the control steps
    done so far. Independent: one per agent. Shared: one for every agent (the agents' spaces are
    padded alike), with a rollout per agent and simulation."""
    k_sims = config.sim_workers
    shared = config.learners == SHARED
    names = [SHARED] if shared else list(spaces)
    streams = k_sims * len(spaces) if shared else k_sims
    if checkpoint is None:
        first = next(iter(spaces))
        models = {n: make_ppo(*spaces[first if shared else n], config.ppo, config.learner_seed(k)) for k, n in enumerate(names)}
        return {n: LockstepPPO(m, streams) for n, m in models.items()}, 0
    if state.get(ALGORITHM_KEY, "dqn") != "ppo":
        raise ConfigError(f"checkpoint '{checkpoint}' holds DQN learners, not PPO ones; resume it with algorithm = 'dqn'")
    learner_spaces = {SHARED: next(iter(spaces.values()))} if shared else spaces
    learners = {n: LockstepPPO(m, streams) for n, m in load_learners(checkpoint, learner_spaces, load_buffers=False).items()}
    for name, saved in state.get(ROLLOUTS_KEY, {}).items():
        learners[name].load_state(saved)
    restore_random_states(state["random"])  # after loading: SB3 reseeds the global generators on load
    return learners, state["global_step"]


class PolicyGradient:
    """The agents' side of the loop: sampling, storing, learning, episode ends, validation, checkpoints."""

    def __init__(self, run: TrainingRun, learners: dict[str, LockstepPPO], logger: RunLogger, global_step: int, agents: list[str]) -> None:
        self.config = run.config
        self.run_dir = run.run_dir
        self.learners = learners
        shared = SHARED in learners
        # agent -> (its learner's name, first rollout stream: one per simulation after it)
        k_sims = run.config.sim_workers
        self.route = {a: (SHARED, i * k_sims) if shared else (a, 0) for i, a in enumerate(agents)}
        self.logger = logger
        self.global_step = global_step
        self.acting = PolicyActing({a: learners[name].model for a, (name, _) in self.route.items()})
        self.validator = Validator(run.config, run.run_dir, run.scenario, run.factory, (run.state or {}).get("best_validation"))
        self.sampled: list[tuple[dict[str, float], dict[str, float]]] = []

    def choose(self, observations: list[dict[str, Any]]) -> list[dict[str, int]]:
        """Every simulation's sampled actions; their values and log-probabilities are kept for :meth:`observe`."""
        actions, self.sampled = [], []
        for obs in observations:
            acts, values, log_probs = self.acting.sample(obs)
            actions.append(acts)
            self.sampled.append((values, log_probs))
        return actions

    def observe(self, obs: list[dict], actions: list[dict], steps: list[SimStep]) -> None:
        """Hand every agent its control steps, simulation by simulation; train a full rollout at once."""
        for k, step in enumerate(steps):
            self.global_step += 1
            values, log_probs = self.sampled[k]
            for a, (name, first_stream) in self.route.items():
                learner = self.learners[name]
                choice = (step.had_choice[a], step.decision[a]) if step.had_choice is not None else (None, None)
                full = learner.store(
                    obs[k][a], actions[k][a], values[a], log_probs[a], step.rewards[a], step.observations[a],
                    step.truncations[a], step.terminations[a], stream=first_stream + k, had_choice=choice[0], decision=choice[1],
                )  # fmt: skip
                if full:
                    learner.learn(first_stream + k)
                    self.logger.policy_update(name, learner.stats, self.global_step)

    def end_episodes(self, sims: Any, steps: list[SimStep], episodes_done: int, wall_s: float, echo: bool) -> list[dict[str, Any]]:
        """Validate if due, log the finished episodes, checkpoint."""
        summaries = [{**step.summary, "epsilon": None, "global_step": self.global_step, "wall_s": wall_s} for step in steps]
        models = {n: learner.model for n, learner in self.learners.items()}
        state = {
            "global_step": self.global_step,
            "config": self.config.to_dict(),
            "mode": SHARED if SHARED in self.learners else "independent",
            ALGORITHM_KEY: "ppo",
            "agents": list(self.route),
            ROLLOUTS_KEY: {n: learner.state() for n, learner in self.learners.items()},
        }
        close_round(self, sims, summaries, models, state, episodes_done, echo)
        return summaries


def run_round(sims: Any, agents: PolicyGradient, episodes: list[int], bar: EpisodeBar) -> list[SimStep]:
    """Simulate episodes ``episodes`` (one per simulation) to their end; return the last steps."""
    obs = sims.reset(episodes)
    while True:
        actions = agents.choose(obs)
        sims.step_async(actions)
        steps = sims.step_wait()
        agents.observe(obs, actions, steps)
        bar.update(steps[0], None)
        if steps[0].summary is not None:
            return steps
        obs = [s.observations for s in steps]


def train_ppo(run: TrainingRun) -> list[dict[str, Any]]:
    """Train PPO agents (independent, or one shared PPO) from the run's next episode."""
    config = run.config
    k_sims = config.sim_workers
    if run.first_episode % k_sims:
        raise ConfigError(f"the checkpoint is at episode {run.first_episode}, not a multiple of sim_workers={k_sims}")
    sims = open_simulations(config, run.run_dir, run.scenario, run.factory)
    summaries: list[dict[str, Any]] = []
    logger = None
    try:
        spaces = sims.spaces()
        learners, global_step = build_agents(config, spaces, run.state, run.checkpoint)
        logger = RunLogger(run.run_dir, run.first_episode, purge_step=run.purge_step)
        loop = PolicyGradient(run, learners, logger, global_step, list(spaces))
        for first in range(run.first_episode, config.episodes, k_sims):
            started = time.perf_counter()
            with EpisodeBar(run.progress, config, first, workers=k_sims) as bar:
                steps = run_round(sims, loop, list(range(first, first + k_sims)), bar)
            summaries += loop.end_episodes(sims, steps, first + k_sims, time.perf_counter() - started, run.echo)
    finally:
        if logger is not None:
            logger.close()
        sims.close()
    return summaries
