"""PPO agents in lockstep: one SB3 ``PPO`` per agent (or one shared by all), fed from the same simulations.

The PPO side of the lockstep loop (:mod:`sb3_tsc.runner.rounds`), every control step:

    each agent samples its stage request from its policy (its value and log-probability kept)
    each agent's control step goes to its rollout of that simulation, which keeps only the
      agent's decisions (the rewards of the forced steps after a decision are discounted into
      it: a semi-MDP, see sb3_tsc.learners.rollouts)
    an agent whose rollout holds n_steps decisions trains on it (SB3's PPO update) and starts a
      new one

and every round's checkpoint holds the rollouts in progress too.

Shared mode (``learners = "shared"``): one PPO acts for every agent on padded observations;
each agent keeps its own rollout per simulation, and every full rollout updates the shared network.

Unlike the DQN loop, K worker processes are not pipelined: PPO's update compares the new policy
with the one that sampled the rollout's actions, so every action is sampled after the update of
the step before.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Any, Callable

from sb3_tsc.learners import LockstepPPO, PolicyActing, make_ppo
from sb3_tsc.runner.checkpoint import load_learners, restore_random_states
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.context import TrainingRun
from sb3_tsc.runner.logging import RunLogger
from sb3_tsc.runner.modes import TrainingMode
from sb3_tsc.runner.rounds import close_round, train_rounds
from sb3_tsc.runner.simulations import SimStep
from sb3_tsc.runner.validation import Validator

ROLLOUTS_KEY = "rollouts"
"""Runner-state key of the agents' rollouts in progress."""


def build_agents(config: TrainConfig, spaces: dict, state: dict | None, checkpoint: Path | None, mode: TrainingMode) -> tuple[dict[str, LockstepPPO], int]:
    """Fresh PPO learners, or those of ``checkpoint`` with their rollouts; and the control steps
    done so far. Independent: one per agent. Shared: one for every agent (the agents' spaces are
    padded alike), with a rollout per agent and simulation."""
    streams = config.sim_workers * (len(spaces) if mode.shared else 1)
    learner_spaces = mode.learner_spaces(spaces)
    if checkpoint is None:
        models = {n: make_ppo(*learner_spaces[n], config.ppo, config.learner_seed(k)) for k, n in enumerate(learner_spaces)}
        return {n: LockstepPPO(m, streams) for n, m in models.items()}, 0
    learners = {n: LockstepPPO(m, streams) for n, m in load_learners(checkpoint, learner_spaces, load_buffers=False).items()}
    for name, saved in state.get(ROLLOUTS_KEY, {}).items():
        learners[name].load_state(saved)
    restore_random_states(state["random"])  # after loading: SB3 reseeds the global generators on load
    return learners, state["global_step"]


class PolicyGradient:
    """The PPO agents' side of the loop: sampling, storing, learning, episode ends, validation, checkpoints."""

    # PPO's update compares the new policy with the one that sampled the rollout: never act ahead
    pipelined = False
    exploration_rate: Callable[[], float] | None = None

    def __init__(self, run: TrainingRun, learners: dict[str, LockstepPPO], logger: RunLogger, global_step: int, agents: list[str]) -> None:
        self.config = run.config
        self.mode = run.mode
        self.run_dir = run.run_dir
        self.learners = learners
        # agent -> (its learner's name, first rollout stream: one per simulation after it)
        k_sims = run.config.sim_workers
        owner = self.mode.by_agent({n: n for n in learners}, agents)
        self.route = {a: (owner[a], i * k_sims if self.mode.shared else 0) for i, a in enumerate(agents)}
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
            **self.mode.state_tags(),
            "agents": list(self.route),
            ROLLOUTS_KEY: {n: learner.state() for n, learner in self.learners.items()},
        }
        close_round(self, sims, summaries, models, state, episodes_done, echo)
        return summaries


def train_ppo(run: TrainingRun, learner_factory: Any = None) -> list[dict[str, Any]]:
    """Train PPO agents (independent, or one shared PPO) from the run's next episode."""
    build = partial(build_agents, run.config, state=run.state, checkpoint=run.checkpoint, mode=run.mode)
    return train_rounds(run, build, PolicyGradient)
