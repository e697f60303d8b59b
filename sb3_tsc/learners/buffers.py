"""Proportional prioritized experience replay on top of SB3's n-step replay buffer.

Stable-Baselines3's :class:`~stable_baselines3.common.buffers.NStepReplayBuffer` stores single
transitions and computes the n-step return when sampling (cut at episode ends, bootstrapped on
truncation). :class:`PrioritizedNStepReplayBuffer` keeps that unchanged and only decides *which*
indices are sampled: with probability ``P(i) = p_i^alpha / sum_k p_k^alpha`` (Schaul et al. 2016),
``p_i = |TD error| + eps``, new transitions entering at the current maximum priority. Importance
weights ``w_i = (N P(i))^-beta / max_j w_j`` correct the bias; beta is annealed towards 1 by the
learner.

:class:`SharedPrioritizedBuffer` gives one shared learner (parameter sharing) a buffer made of one
prioritized n-step buffer per agent, sampled jointly in proportion to priority; each agent's
transitions stay contiguous, so SB3's n-step windows never mix agents.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import NStepReplayBuffer

from sb3_tsc.learners.sum_tree import SumTree  # also where buffers pickled before find it


class PrioritizedSamples(NamedTuple):
    """A prioritized n-step batch: SB3's samples plus where they came from and their weights."""

    observations: th.Tensor
    actions: th.Tensor
    next_observations: th.Tensor
    dones: th.Tensor
    rewards: th.Tensor
    discounts: th.Tensor
    weights: th.Tensor
    indices: np.ndarray


class PendingDecision:
    """A transition being gathered from a decision point: its observation, action, discounted reward."""

    def __init__(self, obs: np.ndarray, action: np.ndarray) -> None:
        self.obs = obs
        self.action = action
        self.reward = 0.0
        self.discount = 1.0
        self.steps = 0


class PrioritizedNStepReplayBuffer(NStepReplayBuffer):
    """SB3's n-step replay buffer sampled in proportion to priority.

    Parameters
    ----------
    buffer_size, observation_space, action_space, device, n_envs:
        As for SB3's replay buffers; only ``n_envs=1`` (one agent's stream) is supported, use
        :class:`SharedPrioritizedBuffer` for several.
    n_steps, gamma:
        n-step return length and discount (handled by SB3).
    alpha:
        Priority exponent (thesis Table 3: 1).
    priority_eps:
        Added to |TD error| so no transition gets zero probability.
    decision_points:
        Store one transition per decision of the agent, not per control step (see :meth:`add`).
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        n_steps: int = 3,
        gamma: float = 0.99,
        alpha: float = 1.0,
        priority_eps: float = 1e-6,
        decision_points: bool = False,
    ) -> None:
        if n_envs != 1:
            raise ValueError("PrioritizedNStepReplayBuffer holds one stream; use SharedPrioritizedBuffer for several")
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=1,
            optimize_memory_usage=optimize_memory_usage,
            handle_timeout_termination=handle_timeout_termination,
            n_steps=n_steps,
            gamma=gamma,
        )
        self.alpha = float(alpha)
        self.priority_eps = float(priority_eps)
        self.tree = SumTree(self.buffer_size)
        self.max_priority = 1.0
        self.decision_points = bool(decision_points)
        self.durations = np.ones((self.buffer_size, 1), dtype=np.float32)  # control steps per transition
        self.has_durations = False
        self.pending: PendingDecision | None = None

    def add(self, obs, next_obs, action, reward, done, infos: list[dict[str, Any]]) -> None:
        """Store a transition; with ``had_choice`` / ``decision`` in ``infos``, one per decision.

        Steps whose infos say whether the agent had a choice (``had_choice``) and has one at the
        next observation (``decision``) are gathered into one transition from a decision point to
        the next (or to the episode's end): the first step's observation and action, the rewards
        discounted within it, and the number of control steps it spans (its discount is
        ``gamma ** steps``, and n-step returns count decisions). Steps before the first decision
        point of an episode are not stored: no choice of the agent led to them.
        """
        info = infos[0]
        if not self.decision_points or "had_choice" not in info:
            self.store(obs, next_obs, action, reward, done, infos, 1.0)
            return
        if info["had_choice"]:
            self.pending = PendingDecision(np.array(obs), np.array(action))
        pending = self.pending
        if pending is None:
            return
        pending.reward += pending.discount * float(np.asarray(reward).ravel()[0])
        pending.discount *= self.gamma
        pending.steps += 1
        if info.get("decision", True) or bool(np.asarray(done).ravel()[0]):
            reward_sum = np.array([pending.reward], dtype=np.float32)
            self.store(pending.obs, next_obs, pending.action, reward_sum, done, infos, float(pending.steps))
            self.pending = None

    def store(self, obs, next_obs, action, reward, done, infos: list[dict[str, Any]], steps: float) -> None:
        """Write one transition spanning ``steps`` control steps at the maximum priority."""
        index = self.pos
        super().add(obs, next_obs, action, reward, done, infos)
        self.durations[index] = steps
        self.has_durations = self.has_durations or steps != 1.0
        self.tree.set_one(index, self.max_priority**self.alpha)

    def _get_samples(self, batch_inds: np.ndarray, env=None):
        """SB3's n-step samples; when transitions span several control steps, discounts follow them.

        Within the n-step window the reward of transition j is discounted by
        ``gamma ** (steps of the transitions before j)`` and the bootstrap by ``gamma ** (all its
        steps)``; with one control step per transition this is SB3's computation.
        """
        data = super()._get_samples(batch_inds, env)
        return self._with_durations(batch_inds, data) if getattr(self, "has_durations", False) else data

    def _with_durations(self, batch_inds: np.ndarray, data):
        """Recompute the n-step returns and bootstrap discounts of ``data`` from the durations."""
        last_valid = self.pos - 1
        saved = self.timeouts[last_valid].copy()
        self.timeouts[last_valid] = np.logical_or(saved, np.logical_not(self.dones[last_valid]))
        indices = (batch_inds[:, None] + np.arange(self.n_steps).reshape(1, -1)) % self.buffer_size
        rewards = self.rewards[indices, 0]
        ended = np.logical_or(self.dones[indices, 0], self.timeouts[indices, 0])
        end = np.where(ended.any(axis=1), ended.argmax(axis=1), self.n_steps - 1)
        mask = np.arange(self.n_steps).reshape(1, -1) <= end[:, None]
        steps = self.durations[indices, 0] * mask
        before = np.cumsum(steps, axis=1) - steps  # control steps before each transition of the window
        self.timeouts[last_valid] = saved
        returns = (rewards * self.gamma**before * mask).sum(axis=1, keepdims=True).astype(np.float32)
        bootstrap = (self.gamma ** steps.sum(axis=1, keepdims=True)).astype(np.float32)
        return data._replace(rewards=self.to_torch(returns), discounts=self.to_torch(bootstrap))

    def probabilities(self, indices: np.ndarray) -> np.ndarray:
        """P(i) of the given indices."""
        return self.tree[indices] / self.tree.total

    def sample_indices(self, batch_size: int, rng: np.random.Generator | None = None) -> np.ndarray:
        """Indices drawn in proportion to priority, one from each of ``batch_size`` equal slices."""
        rng = rng or np.random.default_rng(np.random.randint(2**31))
        total = self.tree.total
        if total <= 0:
            raise ValueError("cannot sample from an empty buffer")
        bounds = np.linspace(0.0, total, batch_size + 1)
        masses = rng.uniform(bounds[:-1], bounds[1:])
        return self.tree.find(np.minimum(masses, np.nextafter(total, 0)))

    def importance_weights(self, indices: np.ndarray, beta: float) -> np.ndarray:
        """``(N P(i))^-beta`` normalised by the largest possible weight (that of the smallest P)."""
        n = self.size()
        probs = self.probabilities(indices)
        weights = (n * probs) ** (-beta)
        min_prob = self.tree.min_positive(n) / self.tree.total
        return weights / ((n * min_prob) ** (-beta))

    def sample_prioritized(self, batch_size: int, beta: float, rng: np.random.Generator | None = None) -> PrioritizedSamples:
        """A batch drawn by priority, with n-step returns from SB3 and importance weights."""
        indices = self.sample_indices(batch_size, rng)
        data = self._get_samples(indices)
        weights = self.importance_weights(indices, beta).astype(np.float32).reshape(-1, 1)
        return PrioritizedSamples(*data[:5], data.discounts, self.to_torch(weights), indices)

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray) -> None:
        """Set priorities from the absolute TD errors of the last fitting pass."""
        priorities = np.abs(np.asarray(td_errors, dtype=np.float64)).ravel() + self.priority_eps
        self.max_priority = max(self.max_priority, float(priorities.max()))
        self.tree.update(indices, priorities**self.alpha)


class SharedPrioritizedBuffer:
    """One :class:`PrioritizedNStepReplayBuffer` per agent, sampled jointly by priority.

    It takes SB3's replay-buffer constructor arguments, so SB3 can build it for a vectorised
    env of ``n_envs`` agents; each agent gets ``buffer_size // n_envs`` slots, like SB3's own buffers.
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        **kwargs: Any,
    ) -> None:
        per_agent = max(buffer_size // n_envs, 1)
        self.buffers = [
            PrioritizedNStepReplayBuffer(
                per_agent, observation_space, action_space, device, 1, optimize_memory_usage, handle_timeout_termination, **kwargs
            )
            for _ in range(n_envs)
        ]
        self.n_envs = n_envs
        self.buffer_size = per_agent
        self.device = self.buffers[0].device

    def size(self) -> int:
        return sum(b.size() for b in self.buffers)

    def add(self, obs, next_obs, action, reward, done, infos: list[dict[str, Any]]) -> None:
        for k, buffer in enumerate(self.buffers):
            buffer.add(obs[k : k + 1], next_obs[k : k + 1], action[k : k + 1], reward[k : k + 1], done[k : k + 1], [infos[k]])

    def sample_prioritized(self, batch_size: int, beta: float, rng: np.random.Generator | None = None) -> PrioritizedSamples:
        rng = rng or np.random.default_rng(np.random.randint(2**31))
        totals = np.array([b.tree.total for b in self.buffers])
        grand = totals.sum()
        # stratified over the concatenated priorities of every agent's buffer
        bounds = np.linspace(0.0, grand, batch_size + 1)
        masses = np.minimum(rng.uniform(bounds[:-1], bounds[1:]), np.nextafter(grand, 0))
        edges = np.concatenate([[0.0], np.cumsum(totals)])
        owner = np.clip(np.searchsorted(edges, masses, side="right") - 1, 0, self.n_envs - 1)
        n_all = self.size()
        min_prob = min(b.tree.min_positive(b.size()) for b in self.buffers if b.size() > 0) / grand
        parts, indices = [], np.zeros((batch_size, 2), dtype=np.int64)
        weights = np.zeros(batch_size, dtype=np.float64)
        for k in np.unique(owner):
            rows = np.flatnonzero(owner == k)
            buffer = self.buffers[k]
            local = buffer.tree.find(masses[rows] - edges[k])
            parts.append((rows, buffer._get_samples(local)))
            indices[rows, 0], indices[rows, 1] = k, local
            weights[rows] = (n_all * buffer.tree[local] / grand) ** (-beta) / ((n_all * min_prob) ** (-beta))
        order = np.concatenate([rows for rows, _ in parts])
        inverse = np.argsort(order)
        fields = [th.cat([getattr(data, name) for _, data in parts])[inverse] for name in ("observations", "actions", "next_observations", "dones", "rewards", "discounts")]
        w = th.as_tensor(weights.astype(np.float32).reshape(-1, 1), device=self.device)
        return PrioritizedSamples(*fields, w, indices)

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray) -> None:
        td_errors = np.asarray(td_errors).ravel()
        for k in np.unique(indices[:, 0]):
            rows = indices[:, 0] == k
            self.buffers[k].update_priorities(indices[rows, 1], td_errors[rows])
        # new transitions of every agent enter at the maximum priority of the whole memory
        top = max(b.max_priority for b in self.buffers)
        for b in self.buffers:
            b.max_priority = top
