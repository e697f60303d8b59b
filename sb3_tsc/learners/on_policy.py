"""PPO agents fed by the lockstep runner: SB3's ``PPO`` per agent, its rollouts made of decisions.

SB3's ``OnPolicyAlgorithm.collect_rollouts`` steps an env with the policy's sampled actions, adds
each step (with its value and log-probability) to the rollout buffer, and when ``n_steps`` are in
computes the returns and advantages from the last value and calls ``train``. In the multi-agent
runner the env is shared by all agents, so :class:`LockstepPPO` does the same per agent, for the
control steps the runner hands it, through one :class:`~sb3_tsc.learners.rollouts.DecisionStream`
per simulation (a rollout never crosses from one simulation's episode into another's). The model
stays SB3's ``PPO``: ``train`` reads ``self.rollout_buffer``, so the stream that filled is lent to
it for the update.

:class:`PolicyActing` evaluates a set of PPO agents: sampled actions with their values and
log-probabilities while training, the most likely action (greedy) in evaluation.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.logger import Logger

from sb3_tsc.learners.config import PPOConfig
from sb3_tsc.learners.lockstep import SpacesOnlyEnv
from sb3_tsc.learners.rollouts import DecisionRolloutBuffer, DecisionStream


def make_ppo(observation_space: gym.Space, action_space: gym.Space, config: PPOConfig, seed: int) -> PPO:
    """One agent's PPO, to be fed by a :class:`LockstepPPO`.

    Parameters
    ----------
    observation_space, action_space:
        The agent's spaces (after its scheme wrapper).
    config:
        Hyperparameters.
    seed:
        Seed of SB3 (network initialisation).
    """
    arch = list(config.net_arch)
    model = PPO(
        "MlpPolicy",
        SpacesOnlyEnv(observation_space, action_space),
        learning_rate=config.learning_rate,
        n_steps=config.n_steps,
        batch_size=config.batch_size,
        n_epochs=config.n_epochs,
        gamma=config.gamma,
        gae_lambda=config.gae_lambda,
        clip_range=config.clip_range,
        ent_coef=config.ent_coef,
        vf_coef=config.vf_coef,
        max_grad_norm=config.max_grad_norm,
        target_kl=config.target_kl,
        policy_kwargs={"net_arch": {"pi": arch, "vf": arch}},
        seed=seed,
        device="cpu",
    )
    model.set_logger(Logger(folder=None, output_formats=[]))
    model.policy.set_training_mode(False)
    return model


def batch_of_one(obs: np.ndarray) -> th.Tensor:
    """One observation as the batch a policy takes."""
    return th.as_tensor(np.asarray(obs, dtype=np.float32)[None])


def value_of(model: PPO, obs: np.ndarray) -> float:
    """The model's value of one observation."""
    with th.no_grad():
        return float(model.policy.predict_values(batch_of_one(obs))[0, 0])


class LockstepPPO:
    """Feeds one ``PPO`` a control step at a time and trains it when a rollout is full.

    Parameters
    ----------
    model:
        The agent's PPO (fresh from :func:`make_ppo` or loaded from a checkpoint).
    streams:
        Simulations feeding it, each with its own rollout of ``model.n_steps`` decisions.
    """

    def __init__(self, model: PPO, streams: int = 1) -> None:
        self.model = model
        self.streams = [
            DecisionStream(
                DecisionRolloutBuffer(
                    model.n_steps, model.observation_space, model.action_space, "cpu", gae_lambda=model.gae_lambda, gamma=model.gamma
                ),
                model.gamma,
            )
            for _ in range(int(streams))
        ]
        self.stats: dict[str, float] = {}
        self.updates = 0

    def store(
        self,
        obs: np.ndarray,
        action: int,
        value: float,
        log_prob: float,
        reward: float,
        next_obs: np.ndarray,
        truncated: bool,
        terminated: bool = False,
        stream: int = 0,
        had_choice: bool | None = None,
        decision: bool | None = None,
    ) -> bool:
        """Take one control step of simulation ``stream``; True if its rollout is full (call :meth:`learn`).

        ``value`` and ``log_prob`` are those :class:`PolicyActing` gave with ``action``;
        ``had_choice`` / ``decision`` as for the DQN learners (None: every step is a decision).
        """
        self.model.num_timesteps += 1
        choice = (True, True) if had_choice is None else (bool(had_choice), bool(decision))
        return self.streams[stream].add(
            obs, action, value, log_prob, reward, next_obs, terminated, truncated, lambda o: value_of(self.model, o), *choice
        )

    def learn(self, stream: int = 0) -> None:
        """SB3's PPO update on the full rollout of ``stream``, then a fresh rollout for it."""
        model = self.model
        model.rollout_buffer = self.streams[stream].buffer
        model.train()
        model.policy.set_training_mode(False)
        self.stats = {k.split("/", 1)[-1]: float(v) for k, v in model.logger.name_to_value.items() if k.startswith("train/")}
        model.logger.dump(model.num_timesteps)  # no output formats: this only clears the values
        self.streams[stream].clear()
        self.updates += 1

    def state(self) -> list[DecisionStream]:
        """The rollouts in progress (saved with a checkpoint, so a resume carries them on)."""
        return self.streams

    def load_state(self, streams: list[DecisionStream]) -> None:
        if len(streams) != len(self.streams):
            raise ValueError(f"the saved rollouts are of {len(streams)} simulations, not {len(self.streams)}")
        self.streams = list(streams)


class PolicyActing:
    """Actions of a set of PPO agents, one forward pass per agent (no gradients).

    Parameters
    ----------
    models:
        Agent -> ``PPO``.
    """

    def __init__(self, models: dict[str, Any]) -> None:
        self.models = dict(models)

    def sample(self, observations: dict[str, np.ndarray]) -> tuple[dict[str, int], dict[str, float], dict[str, float]]:
        """Sampled action, value and log-probability of every agent (training)."""
        actions, values, log_probs = {}, {}, {}
        with th.no_grad():
            for agent, model in self.models.items():
                action, value, log_prob = model.policy(batch_of_one(observations[agent]))
                actions[agent], values[agent], log_probs[agent] = int(action[0]), float(value[0, 0]), float(log_prob[0])
        return actions, values, log_probs

    def probabilities(self, observations: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Every agent's action probabilities."""
        with th.no_grad():
            dists = {agent: model.policy.get_distribution(batch_of_one(observations[agent])) for agent, model in self.models.items()}
        return {agent: dist.distribution.probs[0].numpy() for agent, dist in dists.items()}

    def act(self, observations: dict[str, np.ndarray]) -> dict[str, int]:
        """The most likely action of every agent."""
        return {agent: int(p.argmax()) for agent, p in self.probabilities(observations).items()}

    def sample_with(self, observations: dict[str, np.ndarray], generator: th.Generator) -> dict[str, int]:
        """An action drawn from every agent's policy with ``generator`` (a seeded evaluation)."""
        return {agent: draw_action(th.as_tensor(p), generator) for agent, p in self.probabilities(observations).items()}


def draw_action(probs: th.Tensor, generator: th.Generator | None) -> int:
    """An action drawn from ``probs`` with ``generator``, or the most likely one (None)."""
    return int(probs.argmax()) if generator is None else int(th.multinomial(probs.double(), 1, generator=generator))


def evaluation_acting(models: dict[str, Any], evaluation_actions: str, seed: int) -> Any:
    """Observations -> actions of PPO agents in validation or evaluation: drawn from their
    policies with a generator seeded by ``seed`` (``sampled``), or their most likely actions."""
    acting = PolicyActing(models)
    if evaluation_actions == "most_likely":
        return acting.act
    generator = th.Generator().manual_seed(int(seed))
    return lambda observations: acting.sample_with(observations, generator)
