"""Importance-sampled fine-tuning: hand-worked ratios, surrogate, KL, returns and advantages."""

import math

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import ActorCriticPolicy

from sb3_tsc.learners.importance import (
    RealCritic,
    approximate_kl,
    clipped_surrogate,
    discounted_returns,
    fit_real_critic,
    importance_ratios,
    importance_update,
    real_advantages,
)


def tiny_policy(logits: tuple[float, float]) -> ActorCriticPolicy:
    """A policy over 2 actions whose logits are the given constants (the one input is 0 or 1 and
    the weight on it is 0)."""
    policy = ActorCriticPolicy(spaces.Box(0.0, 1.0, (1,), np.float32), spaces.Discrete(2), lambda _: 1e-3, net_arch=dict(pi=[], vf=[]))
    with th.no_grad():
        policy.action_net.weight.zero_()
        policy.action_net.bias.copy_(th.tensor(logits))
    return policy


def test_returns_by_hand():
    # G2 = 3 + 0.5 * 4 = 5, G1 = 2 + 0.5 * 5 = 4.5, G0 = 1 + 0.5 * 4.5 = 3.25
    np.testing.assert_allclose(discounted_returns([1, 2, 3], [0.5, 0.5, 0.5], last_value=4.0), [3.25, 4.5, 5.0])
    # a zero discount cuts the episode: nothing flows back across it
    np.testing.assert_allclose(discounted_returns([1, 2], [0.9, 0.0], last_value=100.0), [2.8, 2.0])


def test_ratio_surrogate_and_kl_by_hand():
    old = tiny_policy((0.0, 0.0))  # (0.5, 0.5)
    new = tiny_policy((math.log(0.8), math.log(0.2)))  # (0.8, 0.2)
    obs = th.zeros((2, 1))
    actions = th.tensor([0, 1])
    _, old_lp, _ = old.evaluate_actions(obs, actions)
    _, new_lp, _ = new.evaluate_actions(obs, actions)
    ratio = importance_ratios(new_lp, old_lp)
    np.testing.assert_allclose(ratio.detach().numpy(), [1.6, 0.4], rtol=1e-6)
    # A = +1 on action 0: min(1.6, 1.2) = 1.2; A = +1 on action 1: min(0.4, 0.8) = 0.4 -> mean 0.8
    assert float(clipped_surrogate(ratio, th.tensor([1.0, 1.0]), 0.2).detach()) == pytest.approx(0.8, rel=1e-6)
    # A = -1 on both: min(-1.6, -1.2) = -1.6, min(-0.4, -0.8) = -0.8 -> mean -1.2 (pessimistic side)
    assert float(clipped_surrogate(ratio, th.tensor([-1.0, -1.0]), 0.2).detach()) == pytest.approx(-1.2, rel=1e-6)
    # (r - 1) - log r: 0.6 - log 1.6 and -0.6 - log 0.4, averaged
    expected = ((0.6 - math.log(1.6)) + (-0.6 - math.log(0.4))) / 2
    assert float(approximate_kl(ratio).detach()) == pytest.approx(expected, rel=1e-6)
    # the exact KL(old || new) over the two actions agrees with the sampled estimate's expectation
    assert 0.5 * math.log(0.5 / 0.8) + 0.5 * math.log(0.5 / 0.2) == pytest.approx(expected, rel=1e-6)


def test_real_advantage_is_q_minus_its_mean_under_the_real_policy():
    critic = RealCritic(1, 2, hidden=())
    with th.no_grad():
        critic.net[0].weight.zero_()
        critic.net[0].bias.copy_(th.tensor([1.0, 3.0]))
    policy = tiny_policy((math.log(0.25), math.log(0.75)))
    # V = 0.25 * 1 + 0.75 * 3 = 2.5; A(0) = -1.5, A(1) = 0.5
    np.testing.assert_allclose(real_advantages(critic, policy, np.zeros((2, 1)), np.array([0, 1])), [-1.5, 0.5], rtol=1e-6)


def test_the_critic_recovers_an_action_value_it_was_fitted_to():
    rng = np.random.default_rng(0)
    obs = rng.uniform(0, 1, (400, 1)).astype(np.float32)
    actions = rng.integers(0, 2, 400)
    returns = 2.0 * obs[:, 0] + np.where(actions == 1, 1.0, -1.0)
    critic = fit_real_critic(obs, actions, returns, 2, hidden=(16,), epochs=300, seed=0)
    with th.no_grad():
        q = critic(th.tensor([[0.5]])).numpy()[0]
    np.testing.assert_allclose(q, [0.0, 2.0], atol=0.1)


def test_update_moves_towards_the_real_advantage_and_stops_in_the_trust_range():
    obs = np.zeros((256, 1), np.float32)
    actions = np.tile([0, 1], 128)
    old_log_prob = np.full(256, math.log(0.5), np.float32)
    advantages = np.where(actions == 1, 1.0, -1.0)  # reality says action 1 is better
    def p_better(clip_range: float) -> tuple[float, object]:
        policy = tiny_policy((0.0, 0.0))
        stats = importance_update(policy, obs, actions, old_log_prob, advantages, clip_range=clip_range, target_kl=None, epochs=5, learning_rate=0.02)
        return float(policy.get_distribution(th.zeros((1, 1))).distribution.probs[0, 1].detach()), stats

    clipped, stats = p_better(0.2)
    unclipped, _ = p_better(100.0)
    assert stats.epochs == 5 and not stats.stopped_by_kl
    # both move towards action 1; clipping stops the samples paying once the ratio leaves 1 +- 0.2
    assert 0.55 < clipped < unclipped
    held = tiny_policy((0.0, 0.0))
    stats = importance_update(held, obs, actions, old_log_prob, advantages, clip_range=10.0, target_kl=1e-4, epochs=50, learning_rate=0.05)
    assert stats.stopped_by_kl and stats.epochs < 50 and stats.kl > 1e-4
