"""Rollouts of decisions: SB3's rollout buffer with one discount per transition, and the stream
that gathers an agent's control steps into decisions (a semi-MDP).

An agent's request only matters where it has a choice (past the minimum green, before the
maximum). :class:`DecisionStream` keeps one transition per such decision point: its observation,
action, value and log-probability, and the rewards of the control steps until the agent's next
decision (or the episode's end), discounted within it: ``R = sum_k gamma^k r_k``. The next
decision's value is discounted by ``gamma ** steps``, so :class:`DecisionRolloutBuffer` stores that
discount beside each transition and uses it in place of SB3's single ``gamma`` in GAE:

    delta_t = R_t + d_t * V_{t+1} * (1 - done) - V_t
    A_t     = delta_t + d_t * lambda * (1 - done) * A_{t+1}

With one control step per transition this is SB3's computation. As in SB3's rollouts, a
time-limit truncation adds the discounted value of the last observation to the transition's
reward and ends it as done. Control steps before an episode's first decision point are not stored:
no choice of the agent led to them.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import torch as th
from stable_baselines3.common.buffers import RolloutBuffer


class DecisionRolloutBuffer(RolloutBuffer):
    """SB3's ``RolloutBuffer`` whose transitions each carry their own discount ``gamma ** steps``."""

    discounts: np.ndarray

    def reset(self) -> None:
        self.discounts = np.full((self.buffer_size, self.n_envs), self.gamma, dtype=np.float32)
        super().reset()

    def add(self, *args, discount: float | np.ndarray | None = None, **kwargs) -> None:
        """SB3's ``add`` (same arguments), and the transition's discount (default ``gamma``)."""
        index = self.pos
        super().add(*args, **kwargs)
        self.discounts[index] = self.gamma if discount is None else discount

    def compute_returns_and_advantage(self, last_values: th.Tensor, dones: np.ndarray) -> None:
        """SB3's GAE(lambda) and TD(lambda) returns with the per-transition discounts (module doc)."""
        last_values = last_values.clone().cpu().numpy().flatten()
        last_gae_lam = 0.0
        for step in reversed(range(self.buffer_size)):
            if step == self.buffer_size - 1:
                next_non_terminal = 1.0 - dones.astype(np.float32)
                next_values = last_values
            else:
                next_non_terminal = 1.0 - self.episode_starts[step + 1]
                next_values = self.values[step + 1]
            discount = self.discounts[step]
            delta = self.rewards[step] + discount * next_values * next_non_terminal - self.values[step]
            last_gae_lam = delta + discount * self.gae_lambda * next_non_terminal * last_gae_lam
            self.advantages[step] = last_gae_lam
        self.returns = self.advantages + self.values


class PendingTransition:
    """A decision being gathered: what the agent saw and did, and the rewards since."""

    def __init__(self, obs: np.ndarray, action: int, value: float, log_prob: float) -> None:
        self.obs = np.array(obs)
        self.action = int(action)
        self.value = float(value)
        self.log_prob = float(log_prob)
        self.reward = 0.0
        self.discount = 1.0
        self.steps = 0


ValueOf = Callable[[np.ndarray], float]
"""The agent's value of one observation (asked only to bootstrap a truncation or a full rollout)."""


class DecisionStream:
    """One agent's rollout from one simulation: control steps in, decisions into its buffer.

    Parameters
    ----------
    buffer:
        The rollout buffer (``n_envs=1``); the stream is ready to learn when it is full.
    gamma:
        Discount per control step.
    """

    def __init__(self, buffer: DecisionRolloutBuffer, gamma: float) -> None:
        self.buffer = buffer
        self.gamma = float(gamma)
        self.pending: PendingTransition | None = None
        self.episode_start = True  # the next stored decision is an episode's first
        self.ready = False  # full, returns computed: learn, then :meth:`clear`

    def add(
        self,
        obs: np.ndarray,
        action: int,
        value: float,
        log_prob: float,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
        truncated: bool,
        value_of: ValueOf,
        had_choice: bool = True,
        decision: bool = True,
    ) -> bool:
        """Take one control step; True when the buffer has just filled (returns computed).

        ``value`` and ``log_prob`` are the policy's at ``obs`` for ``action``; ``had_choice``
        says the action decided this step, ``decision`` that the agent has a choice at
        ``next_obs`` (both true: every control step is a decision).
        """
        if had_choice:
            if self.pending is not None:  # a decision the flags never closed ends where the next begins
                self.close(obs, False, False, lambda _obs: value)
            self.pending = PendingTransition(obs, action, value, log_prob)
        pending = self.pending
        if pending is None:
            return False
        pending.reward += pending.discount * float(reward)
        pending.discount *= self.gamma
        pending.steps += 1
        if decision or terminated or truncated:
            self.close(next_obs, terminated, truncated, value_of)
        return self.ready

    def close(self, next_obs: np.ndarray, terminated: bool, truncated: bool, value_of: ValueOf) -> None:
        """Store the pending decision, which ends at ``next_obs``."""
        pending, self.pending = self.pending, None
        done = terminated or truncated
        reward = pending.reward
        if truncated and not terminated:  # a time limit is not an end of the task: bootstrap, as SB3 does
            reward += pending.discount * value_of(next_obs)
        self.buffer.add(
            pending.obs[None],
            np.array([pending.action]),
            np.array([reward], dtype=np.float32),
            np.array([self.episode_start]),
            th.tensor([pending.value]),
            th.tensor([pending.log_prob]),
            discount=pending.discount,
        )
        self.episode_start = done
        if self.buffer.full:
            last_value = 0.0 if done else value_of(next_obs)
            self.buffer.compute_returns_and_advantage(th.tensor([last_value]), np.array([done]))
            self.ready = True

    def clear(self) -> None:
        """Empty the buffer after learning from it (the pending decision carries on)."""
        self.buffer.reset()
        self.ready = False
