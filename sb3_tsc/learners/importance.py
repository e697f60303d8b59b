"""Fine-tuning a simulation-trained policy for a "real" network by importance sampling.

The scheme (an outlook of the thesis, its equations 6.3 to 6.6): a policy ``pi_theta`` trained in
simulation is deployed as the real controller ``pi_theta'``, with parameters fixed for one real
episode. That episode's trajectory estimates the *real* advantage ``A^theta'(s, a)``; then many
simulated samples ``(s, a) ~ pi_theta`` update ``theta'`` through the per-step importance ratio

    J(theta' | theta) = E_{(s, a) ~ pi_theta} [ pi_theta'(a | s) / pi_theta(a | s) * A^theta'(s, a) ]

(the state distributions of simulation and reality are taken as equal, 6.5), and the update stops
when the ratio leaves a trust range, as PPO does. This module holds the pieces, each a named
choice where the thesis leaves one open:

* **real advantage** (:class:`RealCritic`): an action-value network fitted by regression to the
  real episode's discounted returns of each decision (Monte Carlo targets: one fixed-policy
  episode, no bootstrapping from a critic that has not seen reality); the advantage of ``a`` is
  ``Q(s, a) - sum_b pi_theta'(b | s) Q(s, b)``, so it is zero on average under the real policy;
* **surrogate** (:func:`clipped_surrogate`): the importance-weighted advantage, clipped to
  ``[1 - eps, 1 + eps]`` as in PPO, so one sample cannot pull the policy far;
* **trust range** (:func:`importance_update`): the epochs over the simulated samples stop once
  the estimated KL divergence between ``pi_theta`` and ``pi_theta'`` exceeds ``target_kl``
  (estimator ``E[(r - 1) - log r]``, never negative).

The policy is any SB3 ``ActorCriticPolicy`` (PPO's): only its ``evaluate_actions`` and
``get_distribution`` are used.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import torch as th
from torch import nn


def discounted_returns(rewards: Sequence[float], discounts: Sequence[float], last_value: float = 0.0) -> np.ndarray:
    """``G_t = r_t + d_t * G_{t+1}``, with ``G`` after the last step equal to ``last_value``.

    Parameters
    ----------
    rewards:
        Reward of each decision (already summed over the control steps until the next one).
    discounts:
        Discount from each decision to the next (``gamma ** steps``; 0 where the episode ends).
    last_value:
        Value of the state after the last decision (0 for a terminal end).
    """
    returns = np.zeros(len(rewards))
    following = float(last_value)
    for t in range(len(rewards) - 1, -1, -1):
        following = float(rewards[t]) + float(discounts[t]) * following
        returns[t] = following
    return returns


def importance_ratios(new_log_prob: th.Tensor, old_log_prob: th.Tensor) -> th.Tensor:
    """``pi_theta'(a | s) / pi_theta(a | s)`` from the two log-probabilities."""
    return th.exp(new_log_prob - old_log_prob)


def clipped_surrogate(ratio: th.Tensor, advantage: th.Tensor, clip_range: float) -> th.Tensor:
    """Mean of ``min(r A, clip(r, 1 - eps, 1 + eps) A)``: the objective to maximise."""
    clipped = th.clamp(ratio, 1.0 - clip_range, 1.0 + clip_range)
    return th.min(ratio * advantage, clipped * advantage).mean()


def approximate_kl(ratio: th.Tensor) -> th.Tensor:
    """Estimate of ``KL(pi_theta || pi_theta')`` from samples of ``pi_theta``: ``E[(r - 1) - log r]``."""
    return ((ratio - 1.0) - th.log(ratio)).mean()


class RealCritic(nn.Module):
    """``Q(s, .)``: one value per action, fitted to the real episode's returns.

    Parameters
    ----------
    obs_size, n_actions:
        Observation length and number of actions.
    hidden:
        Widths of the hidden layers (ReLU).
    """

    def __init__(self, obs_size: int, n_actions: int, hidden: Sequence[int] = (64, 64)) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        width = obs_size
        for h in hidden:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        layers.append(nn.Linear(width, n_actions))
        self.net = nn.Sequential(*layers)

    def forward(self, obs: th.Tensor) -> th.Tensor:
        return self.net(obs)


def fit_real_critic(
    obs: np.ndarray,
    actions: np.ndarray,
    returns: np.ndarray,
    n_actions: int,
    hidden: Sequence[int] = (64, 64),
    epochs: int = 200,
    learning_rate: float = 1e-3,
    batch_size: int = 64,
    seed: int = 0,
) -> RealCritic:
    """Regress ``Q(s_t, a_t)`` on the real returns ``G_t`` (mean squared error, Adam).

    Parameters
    ----------
    obs, actions, returns:
        The real episode's decisions: observations ``(T, obs_size)``, actions ``(T,)`` and
        discounted returns ``(T,)`` (:func:`discounted_returns`).
    n_actions:
        Actions of the agent.
    hidden, epochs, learning_rate, batch_size:
        Network widths and the regression's schedule.
    seed:
        Seed of the initial weights and of the minibatch order.
    """
    generator = th.Generator().manual_seed(int(seed))
    with th.random.fork_rng(devices=[]):
        th.manual_seed(int(seed))
        critic = RealCritic(obs.shape[1], n_actions, hidden)
    x = th.as_tensor(obs, dtype=th.float32)
    a = th.as_tensor(actions, dtype=th.long).reshape(-1)
    g = th.as_tensor(returns, dtype=th.float32).reshape(-1)
    optimizer = th.optim.Adam(critic.parameters(), lr=learning_rate)
    for _ in range(epochs):
        order = th.randperm(len(x), generator=generator)
        for start in range(0, len(x), batch_size):
            k = order[start : start + batch_size]
            q = critic(x[k]).gather(1, a[k, None]).squeeze(1)
            loss = ((q - g[k]) ** 2).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
    return critic


def action_probabilities(policy: Any, obs: th.Tensor) -> th.Tensor:
    """``pi(. | s)`` of a discrete SB3 policy, one row per observation."""
    return policy.get_distribution(obs).distribution.probs


def real_advantages(critic: RealCritic, policy: Any, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """``A(s, a) = Q(s, a) - sum_b pi(b | s) Q(s, b)`` under the real policy ``policy``."""
    with th.no_grad():
        x = th.as_tensor(obs, dtype=th.float32)
        q = critic(x)
        baseline = (action_probabilities(policy, x) * q).sum(dim=1)
        chosen = q.gather(1, th.as_tensor(actions, dtype=th.long).reshape(-1, 1)).squeeze(1)
    return (chosen - baseline).numpy()


@dataclass
class UpdateStats:
    """What one importance-sampled update did."""

    epochs: int
    stopped_by_kl: bool
    kl: float
    clip_fraction: float
    surrogate: float


def importance_update(
    policy: Any,
    obs: np.ndarray,
    actions: np.ndarray,
    old_log_prob: np.ndarray,
    advantages: np.ndarray,
    clip_range: float = 0.2,
    target_kl: float | None = 0.02,
    epochs: int = 10,
    batch_size: int = 64,
    learning_rate: float = 3e-4,
    max_grad_norm: float = 0.5,
    seed: int = 0,
) -> UpdateStats:
    """Update ``policy`` (``theta'``) from samples of ``pi_theta`` weighted by the importance ratio.

    Parameters
    ----------
    policy:
        The real controller's SB3 ``ActorCriticPolicy``; changed in place.
    obs, actions, old_log_prob:
        Simulated samples and ``log pi_theta(a | s)`` of the policy that drew them.
    advantages:
        The real advantage of each sample (:func:`real_advantages`).
    clip_range:
        PPO's epsilon.
    target_kl:
        Trust range: stop once the estimated KL exceeds it (None: run every epoch).
    epochs, batch_size, learning_rate, max_grad_norm:
        The optimisation's schedule (Adam over the policy's parameters).
    seed:
        Seed of the minibatch order.
    """
    x = th.as_tensor(obs, dtype=th.float32)
    a = th.as_tensor(actions, dtype=th.long).reshape(-1)
    old = th.as_tensor(old_log_prob, dtype=th.float32).reshape(-1)
    adv = th.as_tensor(advantages, dtype=th.float32).reshape(-1)
    generator = th.Generator().manual_seed(int(seed))
    optimizer = th.optim.Adam(policy.parameters(), lr=learning_rate)
    policy.set_training_mode(True)
    done, stopped = 0, False
    try:
        for _ in range(epochs):
            order = th.randperm(len(x), generator=generator)
            for start in range(0, len(x), batch_size):
                k = order[start : start + batch_size]
                _values, log_prob, _entropy = policy.evaluate_actions(x[k], a[k])
                loss = -clipped_surrogate(importance_ratios(log_prob, old[k]), adv[k], clip_range)
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(policy.parameters(), max_grad_norm)
                optimizer.step()
            done += 1
            if target_kl is not None and _kl_and_clip(policy, x, a, old, clip_range)[0] > target_kl:
                stopped = True
                break
    finally:
        policy.set_training_mode(False)
    kl, clip_fraction = _kl_and_clip(policy, x, a, old, clip_range)
    with th.no_grad():
        _values, log_prob, _entropy = policy.evaluate_actions(x, a)
        surrogate = float(clipped_surrogate(importance_ratios(log_prob, old), adv, clip_range))
    return UpdateStats(epochs=done, stopped_by_kl=stopped, kl=kl, clip_fraction=clip_fraction, surrogate=surrogate)


def _kl_and_clip(policy: Any, x: th.Tensor, a: th.Tensor, old: th.Tensor, clip_range: float) -> tuple[float, float]:
    with th.no_grad():
        _values, log_prob, _entropy = policy.evaluate_actions(x, a)
        ratio = importance_ratios(log_prob, old)
        return float(approximate_kl(ratio)), float(((ratio - 1.0).abs() > clip_range).float().mean())
