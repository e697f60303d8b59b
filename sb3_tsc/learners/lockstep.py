"""One learner per agent, fed by the lockstep runner instead of SB3's ``learn``.

SB3's ``OffPolicyAlgorithm.collect_rollouts`` steps an env, stores each transition, counts it,
calls the algorithm's per-step hook ``_on_step`` and trains on the ``train_freq`` schedule. In
the multi-agent runner the env is shared by all agents, so :class:`LockstepLearner` does the same
per agent and per control step, for transitions the runner hands it. It also keeps one n-step
stream per simulation worker in the replay buffer, so n-step returns never cross from one
worker's episode into another's. :class:`~sb3_tsc.learners.dqn.PrioritizedDQN` stays the
algorithm alone.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.logger import Logger

from sb3_tsc.learners.buffers import SharedPrioritizedBuffer
from sb3_tsc.learners.config import LearnerConfig
from sb3_tsc.learners.dqn import PrioritizedDQN


class SpacesOnlyEnv(gym.Env):
    """Carries an agent's spaces so SB3 can build a learner; the runner steps the real env."""

    def __init__(self, observation_space: gym.Space, action_space: gym.Space) -> None:
        self.observation_space = observation_space
        self.action_space = action_space

    def reset(self, *, seed=None, options=None):
        raise RuntimeError("SpacesOnlyEnv is not steppable; the multi-agent runner feeds the learner")

    def step(self, action):
        raise RuntimeError("SpacesOnlyEnv is not steppable; the multi-agent runner feeds the learner")


def make_learner(
    observation_space: gym.Space,
    action_space: gym.Space,
    learner: LearnerConfig,
    seed: int,
    beta_anneal_steps: int,
) -> PrioritizedDQN:
    """One agent's learner, to be fed by a :class:`LockstepLearner`.

    Parameters
    ----------
    observation_space, action_space:
        The agent's spaces (after its scheme wrapper).
    learner:
        Hyperparameters.
    seed:
        Seed of SB3, exploration and the PER sampler.
    beta_anneal_steps:
        Learning steps over which PER's beta rises to its final value.
    """
    model = PrioritizedDQN("MlpPolicy", SpacesOnlyEnv(observation_space, action_space), learner=learner, seed=seed, beta_anneal_steps=beta_anneal_steps)
    model.set_logger(Logger(folder=None, output_formats=[]))
    model.policy.set_training_mode(False)
    return model


class LockstepLearner:
    """Feeds one :class:`PrioritizedDQN` a transition per control step, as SB3's rollouts would.

    Parameters
    ----------
    model:
        The agent's learner (fresh from :func:`make_learner` or loaded from a checkpoint).
    streams:
        Simulation workers feeding it. With more than one, the buffer is split evenly into one
        prioritized n-step stream per worker, sampled jointly by priority
        (:class:`~sb3_tsc.learners.buffers.SharedPrioritizedBuffer`).
    """

    def __init__(self, model: PrioritizedDQN, streams: int = 1) -> None:
        self.model = model
        self.streams = int(streams)
        buffer = model.replay_buffer
        # a learner resumed without its replay buffer (not checkpointed) refills it for
        # learning_starts control steps before it learns again, as a fresh one does
        self.learns_from = model.num_timesteps + model.learning_starts if model.num_timesteps > 0 and buffer.size() == 0 else 0
        if streams == 1 or (isinstance(buffer, SharedPrioritizedBuffer) and buffer.n_envs == streams):
            return
        if not model.learner_config.per.enabled:
            raise ValueError("several experience streams need prioritized replay (per.enabled = true)")
        if buffer.size() > 0:
            raise ValueError("the replay buffer already holds transitions of another stream layout")
        # the n-step and PER settings SB3 built the single-stream buffer with
        model.replay_buffer = SharedPrioritizedBuffer(
            model.buffer_size, model.observation_space, model.action_space, model.device, n_envs=streams, **model.replay_buffer_kwargs
        )

    def observe(self, *transition: Any, **options: Any) -> bool:
        """Store one control step (:meth:`store`, same arguments) and learn at once when due; True if it learned."""
        if self.store(*transition, **options):
            self.learn()
            return True
        return False

    def store(
        self,
        obs: np.ndarray,
        action: int,
        reward: float,
        next_obs: np.ndarray,
        truncated: bool,
        terminated: bool = False,
        stream: int = 0,
        had_choice: bool | None = None,
        decision: bool | None = None,
    ) -> bool:
        """Store one control step and count it; True if the schedule says to learn now.

        A truncated step (time limit) is stored as ``done`` with ``TimeLimit.truncated`` set, so
        SB3 bootstraps it instead of treating it as terminal. ``stream`` is the simulation worker
        the step came from; every schedule counts control steps, so K workers give the same
        learning per step as one. ``had_choice`` (the action decided this step) and ``decision``
        (the agent has a choice at ``next_obs``) let a buffer that stores decisions gather the
        steps between two decision points into one transition. A learner that is due learns
        through :meth:`learn`, or with others through
        :func:`~sb3_tsc.learners.batched_update.train_together`, before its next step is stored.
        """
        model = self.model
        done = terminated or truncated
        info: dict = {"TimeLimit.truncated": truncated and not terminated}
        if had_choice is not None:
            info.update(had_choice=bool(had_choice), decision=bool(decision))
        infos = [info]
        buffer = model.replay_buffer.buffers[stream] if isinstance(model.replay_buffer, SharedPrioritizedBuffer) else model.replay_buffer
        buffer.add(obs[None], next_obs[None], np.array([[action]]), np.array([reward], dtype=np.float32), np.array([done]), infos)
        model.num_timesteps += 1
        model._on_step()  # SB3's per-step hook, as collect_rollouts calls it: target sync, epsilon
        due = model.num_timesteps >= max(model.learning_starts, self.learns_from) and model.num_timesteps % model.train_freq.frequency == 0
        return due and model.replay_buffer.size() > 0

    def learn(self) -> None:
        """One learning step, as SB3's rollouts call ``train``."""
        self.model.train(self.model.gradient_steps, self.model.batch_size)

    def end_episode(self) -> None:
        """Advance the learner's episode clock."""
        self.model.on_episode_end()
