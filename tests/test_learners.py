"""The learners: sum tree, prioritized n-step replay, and the n-step Double DQN of thesis Algorithm 7.

No SUMO. Expected numbers are worked out by hand (written literally below) or come from an
independent route (empirical frequencies against hand probabilities, snapshots of the networks).
"""

from __future__ import annotations

import csv
import math

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from hypothesis import given, settings
from hypothesis import strategies as st
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_tsc.errors import ConfigError
from sb3_tsc.learners import (
    ExplorationConfig,
    LearnerConfig,
    LockstepLearner,
    PERConfig,
    PrioritizedDQN,
    PrioritizedNStepReplayBuffer,
    SharedPrioritizedBuffer,
    SpacesOnlyEnv,
    SumTree,
    make_learner,
)
from sb3_tsc.learners.buffers import PrioritizedSamples

th.set_num_threads(1)

DISCRETE2 = gym.spaces.Discrete(2)


def box(dim: int) -> gym.spaces.Box:
    return gym.spaces.Box(-np.inf, np.inf, (dim,), np.float32)


def learner(obs_dim: int = 2, seed: int = 0, beta_anneal_steps: int = 100, **config) -> PrioritizedDQN:
    return make_learner(box(obs_dim), DISCRETE2, LearnerConfig(**config), seed, beta_anneal_steps)


def observe(model: PrioritizedDQN, *transition, **kwargs) -> bool:
    """Feed one transition as the lockstep runner does."""
    return LockstepLearner(model).observe(*transition, **kwargs)


def act(model: PrioritizedDQN, obs: np.ndarray, deterministic: bool = False) -> int:
    """The learner's (epsilon-greedy) action for one observation, through SB3's ``predict``."""
    return int(model.predict(obs, deterministic=deterministic)[0])


def per_buffer(buffer_size: int = 8, n_steps: int = 1, gamma: float = 0.99, **kwargs) -> PrioritizedNStepReplayBuffer:
    return PrioritizedNStepReplayBuffer(buffer_size, box(1), DISCRETE2, device="cpu", n_steps=n_steps, gamma=gamma, **kwargs)


def add_steps(buffer, rewards, terminal=(), truncated=(), start=0):
    """Transitions with obs = step index and next_obs = 100 + step index (so a next_obs names its step)."""
    for k, r in enumerate(rewards):
        t = start + k
        done = t in terminal or t in truncated
        buffer.add(
            np.array([[t]], dtype=np.float32),
            np.array([[100 + t]], dtype=np.float32),
            np.array([[t % 2]]),
            np.array([r], dtype=np.float32),
            np.array([done]),
            [{"TimeLimit.truncated": t in truncated}],
        )


def one_hot(k: int, n: int) -> np.ndarray:
    v = np.zeros(n, dtype=np.float32)
    v[k] = 1.0
    return v


def params(module: th.nn.Module) -> list[th.Tensor]:
    return [p.detach().clone() for p in module.parameters()]


def same(a: list[th.Tensor], b: list[th.Tensor]) -> bool:
    return all(th.equal(x, y) for x, y in zip(a, b, strict=True))


# ---------------------------------------------------------------------------------------------
# 1. SumTree
# ---------------------------------------------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(
    capacity=st.integers(1, 70),
    # priorities are 0 or at least the buffer's priority_eps (1e-6): a subnormal total times a
    # quantile rounds back to the total, and no leaf's interval can hold that mass
    writes=st.lists(st.lists(st.tuples(st.integers(0, 69), st.one_of(st.just(0.0), st.floats(1e-6, 1e3))), min_size=1, max_size=12), min_size=1, max_size=6),
    quantiles=st.lists(st.floats(0.0, 1.0, exclude_max=True), min_size=1, max_size=10),
)
def test_sum_tree_matches_sums_worked_out_from_its_leaves(capacity, writes, quantiles):
    """Batches of writes (duplicates too) against a plain array; every inner node is the sum of its
    leaves added pairwise, and find gives the leaf whose cumulative interval holds each mass."""
    tree, leaves = SumTree(capacity), np.zeros(capacity)
    for batch in writes:
        indices = np.array([i % capacity for i, _ in batch])
        values = np.array([v for _, v in batch])
        tree.update(indices, values)
        for i, v in zip(indices, values):
            leaves[i] = v  # the last write of an index wins
    level = np.zeros(tree.leaves)
    level[:capacity] = leaves
    while level.size > 1:  # pairwise sums, level by level, as an independent route to each node
        np.testing.assert_array_equal(tree.tree[level.size : 2 * level.size], level)
        level = level[0::2] + level[1::2]
    assert tree.total == level[0]
    if tree.total > 0:
        masses = np.array(quantiles) * tree.total
        found = tree.find(masses)
        assert np.all(leaves[found] > 0)
        # the found leaf's interval holds the mass: mass minus the masses before it lies in [0, its own)
        before = np.array([tree.tree[tree.leaves : tree.leaves + int(k)].sum() for k in found])
        assert np.all(masses - before >= -1e-9 * tree.total) and np.all(masses - before < leaves[found] + 1e-9 * tree.total)


def test_sum_tree_totals_find_updates_and_sampling_frequencies():
    tree = SumTree(6)  # 6 leaves, padded to 8
    tree.update(np.arange(6), np.array([1.0, 2.0, 3.0, 4.0, 0.0, 10.0]))
    assert tree.total == 20.0
    # inner nodes 1..7: root, (1+2+3+4, 0+10+0+0), (1+2, 3+4, 0+10, 0+0)
    np.testing.assert_array_equal(tree.tree[1:8], [20, 10, 10, 3, 7, 10, 0])
    np.testing.assert_array_equal(tree[np.arange(6)], [1, 2, 3, 4, 0, 10])
    # cumulative masses: leaf 0 holds [0,1), 1 [1,3), 2 [3,6), 3 [6,10), 4 nothing, 5 [10,20)
    masses = np.array([0.0, 0.99, 1.0, 2.99, 3.0, 5.99, 6.0, 9.99, 10.0, 19.99])
    np.testing.assert_array_equal(tree.find(masses), [0, 0, 1, 1, 2, 2, 3, 3, 5, 5])

    tree.update(np.array([1, 5]), np.array([7.0, 0.5]))
    assert tree.total == 15.5
    np.testing.assert_array_equal(tree.tree[1:8], [15.5, 15, 0.5, 8, 7, 0.5, 0])
    np.testing.assert_array_equal(tree.find(np.array([0.5, 1.0, 7.99, 8.0, 15.0, 15.49])), [0, 1, 1, 2, 5, 5])
    # duplicate indices: the last write wins, as documented
    tree.update(np.array([2, 2]), np.array([5.0, 9.0]))
    assert tree[2] == 9.0 and tree.total == 21.5
    with pytest.raises(ValueError):
        tree.update(np.array([0]), np.array([-1.0]))

    # set_one (the per-insert path) keeps the same sums, also when it lowers a leaf
    tree = SumTree(6)
    for i, v in enumerate([1.0, 2.0, 3.0, 4.0, 0.0, 10.0]):
        tree.set_one(i, v)
    np.testing.assert_array_equal(tree.tree[1:8], [20, 10, 10, 3, 7, 10, 0])
    tree.set_one(5, 0.5)
    tree.set_one(1, 7.0)
    np.testing.assert_array_equal(tree.tree[1:8], [15.5, 15, 0.5, 8, 7, 0.5, 0])
    np.testing.assert_array_equal(tree[np.arange(6)], [1, 7, 3, 4, 0, 0.5])
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError):
            tree.set_one(0, bad)
    assert tree.total == 15.5

    # sampling: frequencies within 5 standard errors of p_i / sum p, zero leaf never drawn
    tree = SumTree(6)
    p = np.array([1.0, 2.0, 3.0, 4.0, 0.0, 10.0])
    tree.update(np.arange(6), p)
    n = 200_000
    drawn = tree.find(np.random.default_rng(1234).uniform(0.0, tree.total, size=n))
    counts = np.bincount(drawn, minlength=8)
    assert counts[4] == 0 and counts[6:].sum() == 0
    expected = np.array([0.05, 0.10, 0.15, 0.20, 0.0, 0.50])
    freq = counts[:6] / n
    se = np.sqrt(expected * (1 - expected) / n)
    assert np.all(np.abs(freq - expected) <= 5 * se + 1e-12), (freq, expected)


# ---------------------------------------------------------------------------------------------
# 2. PER sampling probabilities and the max-priority entry
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "alpha, leaves, probs",
    [
        # priorities |td| + 0.5 = [1, 2, 4, 0.5]; alpha = 1: P = p / 7.5
        (1.0, [1.0, 2.0, 4.0, 0.5], [0.13333333, 0.26666667, 0.53333333, 0.06666667]),
        # alpha = 0.5: sqrt(p) = [1, 1.41421356, 2, 0.70710678], sum 5.12132034
        (0.5, [1.0, 1.41421356, 2.0, 0.70710678], [0.19526215, 0.27614237, 0.39052429, 0.13807119]),
    ],
)
def test_per_sample_indices_frequencies_and_max_priority_entry(alpha, leaves, probs):
    buffer = per_buffer(buffer_size=8, alpha=alpha, priority_eps=0.5)
    add_steps(buffer, [0.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(buffer.tree[np.arange(8)], [1, 1, 1, 1, 0, 0, 0, 0])  # max priority 1 at first
    buffer.update_priorities(np.array([0, 1, 2, 3]), np.array([0.5, -1.5, 3.5, 0.0]))
    np.testing.assert_allclose(buffer.tree[np.arange(4)], leaves, rtol=1e-7)
    np.testing.assert_allclose(buffer.probabilities(np.arange(4)), probs, rtol=1e-6)

    rng = np.random.default_rng(7)
    batches, batch_size = 2000, 32
    drawn = np.concatenate([buffer.sample_indices(batch_size, rng) for _ in range(batches)])
    n = drawn.size
    counts = np.bincount(drawn, minlength=8)
    assert counts[4:].sum() == 0  # empty slots are never drawn
    freq = counts[:4] / n
    expected = np.array(probs)
    se = np.sqrt(expected * (1 - expected) / n)  # binomial bound; stratified sampling only does better
    assert np.all(np.abs(freq - expected) <= 5 * se), (freq, expected)

    # the max priority grew from 1 to 4 (= |3.5| + 0.5): the next transition enters with 4 ** alpha
    add_steps(buffer, [0.0], start=4)
    assert buffer.tree[4] == pytest.approx(4.0**alpha)  # 4 for alpha 1, 2 for alpha 0.5
    # a smaller TD error does not lower the max
    buffer.update_priorities(np.array([0]), np.array([0.1]))
    add_steps(buffer, [0.0], start=5)
    assert buffer.tree[5] == pytest.approx(4.0**alpha)
    # a larger one raises it: priority 10 + 0.5
    buffer.update_priorities(np.array([1]), np.array([-10.0]))
    add_steps(buffer, [0.0], start=6)
    assert buffer.tree[6] == pytest.approx(10.5**alpha)


# ---------------------------------------------------------------------------------------------
# 3. Importance weights
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "beta, expected",
    [
        # priorities [1, 2, 4, 0.5] -> P = p / 7.5, N = 4; (N P_i)^-b / (N P_min)^-b = (p_i / 0.5)^-b
        # = [2, 4, 8, 1]^-0.4
        (0.4, [0.75785828, 0.57434918, 0.43527528, 1.0]),
        (1.0, [0.5, 0.25, 0.125, 1.0]),
        (0.0, [1.0, 1.0, 1.0, 1.0]),
    ],
)
def test_importance_weights_by_hand(beta, expected):
    buffer = per_buffer(buffer_size=16, alpha=1.0, priority_eps=0.5)  # 4 of 16 slots filled
    add_steps(buffer, [0.0, 0.0, 0.0, 0.0])
    buffer.update_priorities(np.arange(4), np.array([0.5, 1.5, 3.5, 0.0]))
    np.testing.assert_allclose(buffer.importance_weights(np.arange(4), beta), expected, rtol=1e-6)
    # also through sample_prioritized: each row carries the weight of its index
    batch = buffer.sample_prioritized(64, beta, np.random.default_rng(3))
    np.testing.assert_allclose(batch.weights.numpy().ravel(), np.array(expected)[batch.indices], rtol=1e-6)


# ---------------------------------------------------------------------------------------------
# 4. n-step returns through the PER buffer
# ---------------------------------------------------------------------------------------------


def test_n_step_returns_dones_discounts_next_obs_by_hand():
    buffer = per_buffer(buffer_size=10, n_steps=3, gamma=0.5)
    # rewards 1..6; step 2 ends an episode (terminal), step 5 is a time-limit truncation
    add_steps(buffer, [1, 2, 3, 4, 5, 6], terminal={2}, truncated={5})
    assert buffer.pos == 6 and not buffer.full
    np.testing.assert_array_equal(buffer.dones[:6, 0], [0, 0, 1, 0, 0, 1])
    np.testing.assert_array_equal(buffer.timeouts[:6, 0], [0, 0, 0, 0, 0, 1])
    data = buffer._get_samples(np.arange(6))
    np.testing.assert_array_equal(data.observations.numpy().ravel(), [0, 1, 2, 3, 4, 5])
    # 0: 1 + .5*2 + .25*3 (stops at the terminal 2); 1: 2 + .5*3; 2: 3
    # 3: 4 + .5*5 + .25*6 (6 is the truncated step, included); 4: 5 + .5*6; 5: 6
    np.testing.assert_allclose(data.rewards.numpy().ravel(), [2.75, 3.5, 3.0, 8.0, 8.0, 6.0])
    # done only when the window ends at a real terminal; the truncation is bootstrapped
    np.testing.assert_array_equal(data.dones.numpy().ravel(), [1, 1, 1, 0, 0, 0])
    # gamma ** (steps used)
    np.testing.assert_allclose(data.discounts.numpy().ravel(), [0.125, 0.25, 0.5, 0.125, 0.25, 0.5])
    # next obs of the last step in the window (100 + step)
    np.testing.assert_array_equal(data.next_observations.numpy().ravel(), [102, 102, 102, 105, 105, 105])

    # the same through sample_prioritized, row by row via .indices
    batch = buffer.sample_prioritized(60, 0.4, np.random.default_rng(0))
    assert set(batch.indices.tolist()) == {0, 1, 2, 3, 4, 5}
    exp_r = np.array([2.75, 3.5, 3.0, 8.0, 8.0, 6.0])
    exp_next = np.array([102, 102, 102, 105, 105, 105])
    np.testing.assert_allclose(batch.rewards.numpy().ravel(), exp_r[batch.indices])
    np.testing.assert_array_equal(batch.next_observations.numpy().ravel(), exp_next[batch.indices])
    np.testing.assert_array_equal(batch.observations.numpy().ravel(), batch.indices)


def test_n_step_window_stops_at_newest_transition_and_never_wraps_into_old_data():
    # SB3's trick: in _get_samples the transition at pos-1 (the newest) is temporarily marked
    # truncated when it is not done, so no window runs past it into empty slots or, once the
    # buffer has wrapped, into the oldest data. The mark is undone after sampling.
    buffer = per_buffer(buffer_size=10, n_steps=3, gamma=0.5)
    add_steps(buffer, [1, 2, 3, 4, 5], terminal={2})  # step 4 is the newest and not done
    data = buffer._get_samples(np.array([3, 4]))
    # 3: 4 + .5*5 (stops at the newest, bootstrapped); without the trick it would read the empty slot 5
    np.testing.assert_allclose(data.rewards.numpy().ravel(), [6.5, 5.0])
    np.testing.assert_allclose(data.discounts.numpy().ravel(), [0.25, 0.5])
    np.testing.assert_array_equal(data.dones.numpy().ravel(), [0, 0])
    np.testing.assert_array_equal(data.next_observations.numpy().ravel(), [104, 104])
    assert buffer.timeouts[4, 0] == 0  # temporary mark reverted
    add_steps(buffer, [6], start=5)
    data = buffer._get_samples(np.array([3]))
    assert data.rewards.item() == pytest.approx(8.0)  # 4 + 2.5 + 1.5: the window now reaches step 5
    assert data.discounts.item() == pytest.approx(0.125)

    # wrapped buffer of 4 slots, 6 non-terminal steps: slots hold steps [4, 5, 2, 3], pos = 2
    buffer = per_buffer(buffer_size=4, n_steps=3, gamma=0.5)
    add_steps(buffer, [1, 2, 3, 4, 5, 6])
    assert buffer.full and buffer.pos == 2
    data = buffer._get_samples(np.array([2, 3, 0, 1]))  # steps 2, 3, 4, 5
    np.testing.assert_array_equal(data.observations.numpy().ravel(), [2, 3, 4, 5])
    # 2: 3 + .5*4 + .25*5; 3: 4 + .5*5 + .25*6; 4: 5 + .5*6 (stops at the newest, step 5); 5: 6
    np.testing.assert_allclose(data.rewards.numpy().ravel(), [6.25, 8.0, 8.0, 6.0])
    np.testing.assert_allclose(data.discounts.numpy().ravel(), [0.125, 0.125, 0.25, 0.5])
    np.testing.assert_array_equal(data.next_observations.numpy().ravel(), [104, 105, 105, 105])
    np.testing.assert_array_equal(data.dones.numpy().ravel(), [0, 0, 0, 0])


# ---------------------------------------------------------------------------------------------
# 5. Double DQN target on tiny nets with set weights
# ---------------------------------------------------------------------------------------------

# Online net: identity layers, so Q(s) = relu(s). Target net: last layer diag(0.5, 3).
# Transition A: s = [1, .5], a = 1, r = 1, s' = [2, 1], not done.
#   online Q(s') = [2, 1] -> argmax 0; target Q(s') = [1, 3] -> max at action 1.
#   Q(s, 1) = 0.5. Double target 1 + .9*1 = 1.9 -> (0.5 - 1.9)^2 = 1.96;
#   max target 1 + .9*3 = 3.7 -> (0.5 - 3.7)^2 = 10.24.
# Transition B: s = [0, 2], a = 0, r = -1, s' = [1, 3], terminal: Q(s, 0) = 0, target -1 -> 1.
A = dict(obs=[1.0, 0.5], action=1, reward=1.0, next_obs=[2.0, 1.0], done=False)
B = dict(obs=[0.0, 2.0], action=0, reward=-1.0, next_obs=[1.0, 3.0], done=True)


def tiny_model(double_q: bool, per: bool) -> PrioritizedDQN:
    model = learner(
        first_layer=2,
        hidden=(2,),
        dropout=0.0,
        n_steps=1,
        gamma=0.9,
        double_q=double_q,
        per=PERConfig(enabled=per),
        learning_starts=10**6,
        learning_rate=1e-9,
        decisions="every_step",  # without PER: SB3's own uniform n-step buffer
    )
    eye = th.eye(2)
    with th.no_grad():
        for net, last in ((model.q_net, eye), (model.q_net_target, th.diag(th.tensor([0.5, 3.0])))):
            first = next(m for m in net.features_extractor.net if isinstance(m, th.nn.Linear))
            layers = [first, net.q_net[0], net.q_net[2]]
            for layer, w in zip(layers, (eye, eye, last)):
                layer.weight.copy_(w)
                layer.bias.zero_()
    # independent check of the set weights
    np.testing.assert_allclose(model.q_values(np.array([A["next_obs"]])), [[2.0, 1.0]])
    with th.no_grad():
        np.testing.assert_allclose(model.q_net_target(th.tensor([A["next_obs"]])).numpy(), [[1.0, 3.0]])
    return model


def add_transition(model, t, info=None):
    model.replay_buffer.add(
        np.array([t["obs"]], dtype=np.float32),
        np.array([t["next_obs"]], dtype=np.float32),
        np.array([[t["action"]]]),
        np.array([t["reward"]], dtype=np.float32),
        np.array([t["done"]]),
        [info or {}],
    )


def fixed_batch(weights=None, discounts=(0.9, 0.9)):
    obs = th.tensor([A["obs"], B["obs"]])
    actions = th.tensor([[A["action"]], [B["action"]]])
    next_obs = th.tensor([A["next_obs"], B["next_obs"]])
    dones = th.tensor([[0.0], [1.0]])
    rewards = th.tensor([[A["reward"]], [B["reward"]]])
    if weights is None:
        return ReplayBufferSamples(obs, actions, next_obs, dones, rewards, None)
    return PrioritizedSamples(obs, actions, next_obs, dones, rewards, th.tensor([[discounts[0]], [discounts[1]]]), th.tensor(weights), np.array([0, 1]))


@pytest.mark.parametrize(
    "double_q, loss_a_only, loss_ab, loss_weighted, td_a, loss_3_step",
    [(True, 1.96, 1.48, 0.99, 1.4, 0.87761025), (False, 10.24, 5.62, 3.06, 3.2, 2.30499225)],
)
def test_double_dqn_target_and_loss_with_hand_weights(double_q, loss_a_only, loss_ab, loss_weighted, td_a, loss_3_step):
    # unpatched path: a buffer of copies of A, so any sample gives loss (Q - target)^2 of A
    model = tiny_model(double_q, per=False)
    for _ in range(3):
        add_transition(model, A)
    model.train(1, 4)
    assert model.stats["loss"] == pytest.approx(loss_a_only, rel=1e-5)

    # fixed batch {A, B}, uniform replay (weights 1): mean of A's term and B's 1
    model = tiny_model(double_q, per=False)
    add_transition(model, A)
    model.replay_buffer.sample = lambda batch_size, env=None: fixed_batch()
    model.train(1, 2)
    assert model.stats["loss"] == pytest.approx(loss_ab, rel=1e-5)

    # prioritized: importance weights [0.5, 1] -> mean(0.5 * A's term, 1 * 1)
    model = tiny_model(double_q, per=True)
    add_transition(model, A)
    add_transition(model, B)
    model.replay_buffer.sample_prioritized = lambda batch_size, beta, rng=None: fixed_batch([[0.5], [1.0]])
    model.train(1, 2)
    assert model.stats["loss"] == pytest.approx(loss_weighted, rel=1e-5)
    # priorities updated to |td| + 1e-6 (alpha 1): |0.5 - target_A| and |0 - (-1)|
    np.testing.assert_allclose(model.replay_buffer.tree[np.array([0, 1])], [td_a + 1e-6, 1.0 + 1e-6], rtol=1e-5)

    # the bootstrap uses the batch's n-step discount, not gamma: A's window took 3 steps (0.9**3)
    # double: 1 + .729*1 = 1.729 -> (0.5 - 1.729)^2 = 1.510441; max: 1 + .729*3 = 3.187 -> 7.219969
    # weighted mean with B's 1: (0.5*1.510441 + 1)/2 = 0.87761025, (0.5*7.219969 + 1)/2 = 2.30499225
    model = tiny_model(double_q, per=True)
    add_transition(model, A)
    add_transition(model, B)
    model.replay_buffer.sample_prioritized = lambda batch_size, beta, rng=None: fixed_batch([[0.5], [1.0]], (0.729, 0.9))
    model.train(1, 2)
    assert model.stats["loss"] == pytest.approx(loss_3_step, rel=1e-5)


# ---------------------------------------------------------------------------------------------
# 6. Dropout only in the fitting pass
# ---------------------------------------------------------------------------------------------


def test_dropout_off_when_acting_and_only_online_net_trains_with_dropout():
    model = learner(obs_dim=4, dropout=0.9, learning_starts=4, train_freq=1, batch_size=4, n_steps=2)
    obs = np.array([0.3, -1.2, 0.8, 2.0], dtype=np.float32)
    # sanity: with dropout 0.9 active, the outputs do vary (so identical outputs below mean "off")
    model.q_net.set_training_mode(True)
    with th.no_grad():
        noisy = {tuple(model.q_net(th.tensor(obs[None])).numpy().ravel()) for _ in range(20)}
    assert len(noisy) > 1
    # the net is left in training mode here: q_values / act must switch dropout off themselves

    first_q = model.q_values(obs[None])
    first_a = act(model, obs, deterministic=True)
    for _ in range(200):
        assert act(model, obs, deterministic=True) == first_a
        np.testing.assert_array_equal(model.q_values(obs[None]), first_q)

    dropout_online = next(m for m in model.q_net.features_extractor.net if isinstance(m, th.nn.Dropout))
    dropout_target = next(m for m in model.q_net_target.features_extractor.net if isinstance(m, th.nn.Dropout))
    assert isinstance(dropout_online, th.nn.Dropout) and isinstance(dropout_target, th.nn.Dropout)
    seen_online, seen_target = [], []
    dropout_online.register_forward_hook(lambda m, i, o: seen_online.append((m.training, th.is_grad_enabled())))
    dropout_target.register_forward_hook(lambda m, i, o: seen_target.append(m.training))
    rng = np.random.default_rng(0)
    for _ in range(6):
        o, n = rng.normal(size=4).astype(np.float32), rng.normal(size=4).astype(np.float32)
        observe(model, o, int(rng.integers(2)), float(rng.normal()), n, truncated=False)
        assert model.q_net.training is False and model.policy.training is False
    assert model.learning_steps == 3  # trained at steps 4, 5, 6
    # the forward pass with gradients (the fitted Q(s, a)) runs with dropout on ...
    assert [training for training, grad in seen_online if grad] == [True, True, True]
    # ... the Double-DQN action choice (no gradients) with dropout off
    assert [training for training, grad in seen_online if not grad] == [False, False, False]
    # the target net never is in training mode
    assert seen_target == [False, False, False]
    assert model.q_net_target.training is False
    np.testing.assert_array_equal(model.q_values(obs[None]), model.q_values(obs[None]))


# ---------------------------------------------------------------------------------------------
# 7. Truncation is not terminal
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "truncated, terminated, stored_timeout, sampled_done",
    [(True, False, 1, 0.0), (False, True, 0, 1.0), (True, True, 0, 1.0)],
)
def test_truncation_stored_with_timeout_and_bootstrapped(truncated, terminated, stored_timeout, sampled_done):
    model = learner(n_steps=3, gamma=0.9, learning_starts=10**6)
    observe(model, np.array([1.0, 2.0]), 1, 0.5, np.array([3.0, 4.0]), truncated=truncated, terminated=terminated)
    buf = model.replay_buffer
    assert buf.dones[0, 0] == 1
    assert buf.timeouts[0, 0] == stored_timeout
    batch = buf.sample_prioritized(4, 0.4, np.random.default_rng(0))
    np.testing.assert_array_equal(batch.indices, [0, 0, 0, 0])
    np.testing.assert_array_equal(batch.dones.numpy().ravel(), [sampled_done] * 4)
    np.testing.assert_allclose(batch.discounts.numpy().ravel(), [0.9] * 4)
    np.testing.assert_allclose(batch.rewards.numpy().ravel(), [0.5] * 4)
    np.testing.assert_array_equal(batch.next_observations.numpy(), [[3.0, 4.0]] * 4)


# ---------------------------------------------------------------------------------------------
# 8. Epsilon and beta schedules
# ---------------------------------------------------------------------------------------------


def test_epsilon_control_steps_default():
    model = learner(learning_starts=10**6)
    assert ExplorationConfig().unit == "control_steps"
    expected = {0: 1.0, 1: 0.995, 100: 0.6057704364907279, 1000: 0.05}  # 0.995**1000 = 0.00665 < 0.05
    z = np.zeros(2, dtype=np.float32)
    for k in range(1001):
        if k in expected:
            assert model.exploration_rate == pytest.approx(expected[k], rel=1e-12), k
        observe(model, z, 0, 0.0, z, truncated=False)


def test_epsilon_learning_steps_unit_advances_only_with_training():
    model = learner(
        learning_starts=4, train_freq=4, batch_size=4, n_steps=1, exploration=ExplorationConfig(unit="learning_steps")
    )
    z = np.zeros(2, dtype=np.float32)
    trains = 0
    for k in range(1, 14):
        observe(model, z, 0, 0.0, z, truncated=False)
        trains += k % 4 == 0
        assert model.learning_steps == trains
        if k % 4 != 0:  # control steps between learning steps: t = learning steps done
            assert model.exploration_rate == pytest.approx(0.995**trains, rel=1e-12), k
    assert trains == 3 and model.exploration_rate == pytest.approx(0.985074875)  # 0.995**3
    model.on_episode_end()  # episodes are not this unit's clock
    assert model.exploration_rate == pytest.approx(0.985074875)


def test_epsilon_learning_steps_unit_is_current_right_after_a_learning_step():
    # After the observe() call that ran a learning step, the exploration rate used by the next
    # act() must already count that step, as it does for 'control_steps' and 'episodes'.
    model = learner(
        learning_starts=4, train_freq=4, batch_size=4, n_steps=1, exploration=ExplorationConfig(unit="learning_steps")
    )
    z = np.zeros(2, dtype=np.float32)
    for _ in range(4):
        observe(model, z, 0, 0.0, z, truncated=False)
    assert model.learning_steps == 1
    assert model.exploration_rate == pytest.approx(0.995)


def test_epsilon_episodes_unit():
    model = learner(learning_starts=2, train_freq=1, batch_size=2, n_steps=1, exploration=ExplorationConfig(unit="episodes"))
    z = np.zeros(2, dtype=np.float32)
    for _ in range(5):
        observe(model, z, 0, 0.0, z, truncated=False)
    assert model.learning_steps == 4 and model.exploration_rate == 1.0  # steps and training do not count
    model.on_episode_end()
    assert model.exploration_rate == pytest.approx(0.995)
    model.on_episode_end()
    assert model.exploration_rate == pytest.approx(0.990025)
    observe(model, z, 0, 0.0, z, truncated=False)
    assert model.exploration_rate == pytest.approx(0.990025)


def test_beta_rises_linearly_over_learning_steps():
    model = learner(learning_starts=1, train_freq=1, batch_size=2, n_steps=1, beta_anneal_steps=10)
    z = np.zeros(2, dtype=np.float32)
    assert model.beta == pytest.approx(0.4)
    expected_used = [0.4, 0.46, 0.52, 0.58, 0.64, 0.70, 0.76, 0.82, 0.88, 0.94, 1.0, 1.0]
    for k in range(1, 13):
        observe(model, z, 0, 0.0, z, truncated=False)
        assert model.learning_steps == k
        assert model.stats["per_beta"] == pytest.approx(expected_used[k - 1])  # beta of that learning step
    assert model.beta == 1.0
    model5 = learner(learning_starts=1, train_freq=1, batch_size=2, n_steps=1, beta_anneal_steps=10)
    for _ in range(5):
        observe(model5, z, 0, 0.0, z, truncated=False)
    assert model5.beta == pytest.approx(0.7)


# ---------------------------------------------------------------------------------------------
# 9. Target network sync
# ---------------------------------------------------------------------------------------------


def test_target_network_hard_update_every_interval_of_control_steps():
    # target_update_interval counts the agent's control steps (observe() calls). SB3 syncs in
    # _on_step, i.e. inside observe() *before* that step's training, as Algorithm 7 does
    # (theta- <- theta, then the gradient step). With training every step the target right after
    # call 5k therefore equals the online weights at the end of call 5k-1, and differs from the
    # online weights at every call's end.
    model = learner(
        target_update_interval=5, learning_starts=1, train_freq=1, batch_size=4, n_steps=1, learning_rate=0.1, dropout=0.0
    )
    online_after = {0: params(model.q_net)}
    assert same(params(model.q_net_target), online_after[0])
    rng = np.random.default_rng(5)
    for c in range(1, 13):
        o, n = rng.normal(size=2).astype(np.float32), rng.normal(size=2).astype(np.float32)
        observe(model, o, int(rng.integers(2)), float(rng.normal()), n, truncated=False)
        online_after[c] = params(model.q_net)
        assert not same(online_after[c], online_after[c - 1])  # training changed the online net
        target = params(model.q_net_target)
        last_sync = 5 * (c // 5)
        expected = online_after[last_sync - 1] if last_sync else online_after[0]
        assert same(target, expected), c
        assert not same(target, online_after[c]), c

    # with no training at step 5 (train_freq 2), the target equals the online net right after call 5
    model = learner(target_update_interval=5, learning_starts=1, train_freq=2, batch_size=4, n_steps=1, learning_rate=0.1)
    for c in range(1, 6):
        observe(model, rng.normal(size=2).astype(np.float32), 1, 1.0, rng.normal(size=2).astype(np.float32), truncated=False)
        if c == 4:
            assert not same(params(model.q_net_target), params(model.q_net))
    assert same(params(model.q_net_target), params(model.q_net))


# ---------------------------------------------------------------------------------------------
# 10. Solving tiny MDPs
# ---------------------------------------------------------------------------------------------


def test_learner_solves_contextual_bandit():
    # state 0: action 1 pays +1; state 1: action 0 pays +1; everything else 0; one-step episodes
    # dropout after the first layer: dropping one of two one-hot inputs would blank the state
    model = learner(
        seed=3, optimizer="adam", learning_rate=1e-2, n_steps=1, batch_size=32, learning_starts=32, train_freq=1,
        first_layer=16, hidden=(16,), buffer_size=2000, dropout_at="hidden",
    )  # fmt: skip
    rng = np.random.default_rng(3)
    for _ in range(1500):
        s = int(rng.integers(2))
        obs = one_hot(s, 2)
        a = act(model, obs)
        r = 1.0 if a == 1 - s else 0.0
        observe(model, obs, a, r, obs, truncated=False, terminated=True)
    assert act(model, one_hot(0, 2), deterministic=True) == 1
    assert act(model, one_hot(1, 2), deterministic=True) == 0
    q = model.q_values(np.stack([one_hot(0, 2), one_hot(1, 2)]))
    # loose: 1500 steps with dropout 0.4 in the fitting pass do not fully converge
    np.testing.assert_allclose([q[0, 1], q[0, 0], q[1, 0], q[1, 1]], [1.0, 0.0, 1.0, 0.0], atol=0.3)


def test_learner_with_n_step_returns_takes_the_delayed_reward_path():
    # chain of 4 states, random start; action 1 moves right (reward 0) and from state 3 ends with +1;
    # action 0 ends the episode at once with +0.1. gamma 0.9: Q*(s, 1) = 0.9 ** (3 - s)
    # = [0.729, 0.81, 0.9, 1] > Q*(s, 0) = 0.1, so the greedy policy is "always right".
    model = learner(
        obs_dim=4, seed=1, optimizer="adam", learning_rate=1e-2, n_steps=3, gamma=0.9, batch_size=32, learning_starts=32,
        train_freq=1, first_layer=16, hidden=(16,), buffer_size=3000, dropout_at="hidden",
    )  # fmt: skip
    rng = np.random.default_rng(1)
    s = int(rng.integers(4))
    for _ in range(2000):
        obs = one_hot(s, 4)
        a = act(model, obs)
        if a == 0:
            observe(model, obs, a, 0.1, obs, truncated=False, terminated=True)
            s = int(rng.integers(4))
        elif s == 3:
            observe(model, obs, a, 1.0, obs, truncated=False, terminated=True)
            s = int(rng.integers(4))
        else:
            observe(model, obs, a, 0.0, one_hot(s + 1, 4), truncated=False)
            s += 1
    assert model.replay_buffer.n_steps == 3
    assert [act(model, one_hot(k, 4), deterministic=True) for k in range(4)] == [1, 1, 1, 1]
    q = model.q_values(np.eye(4, dtype=np.float32))
    # values are loose (off-policy n-step returns under exploration underestimate the far states)
    assert q[3, 1] == pytest.approx(1.0, abs=0.25)
    np.testing.assert_allclose(q[:, 0], [0.1, 0.1, 0.1, 0.1], atol=0.12)
    assert np.all(np.diff(q[:, 1]) > 0)  # the value of going right grows towards the reward


# ---------------------------------------------------------------------------------------------
# 11. Config validation
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "build",
    [
        lambda: ExplorationConfig(unit="hours"),
        lambda: ExplorationConfig(decay=0.0),
        lambda: ExplorationConfig(final=1.5),
        lambda: LearnerConfig(loss="l1"),
        lambda: LearnerConfig(gamma=1.5),
        lambda: LearnerConfig(gamma=0.0),
        lambda: LearnerConfig(dropout=1.0),
        lambda: LearnerConfig(dropout=-0.1),
        lambda: LearnerConfig(batch_size=0),
        lambda: LearnerConfig(n_steps=0),
        lambda: LearnerConfig(learning_rate=0.0),
        lambda: LearnerConfig(learning_starts=-1),
        lambda: PERConfig(alpha=-1.0),
        lambda: PERConfig(beta_initial=1.5),
        lambda: LearnerConfig.from_dict({"exploration": {"unit": "hours"}}),
        lambda: LearnerConfig.from_dict({"bogus": 1}),
        lambda: LearnerConfig.from_dict({"exploration": {"bogus": 1}}),
        lambda: LearnerConfig.from_dict({"per": {"bogus": 1}}),
        lambda: learner(optimizer="rmsprop"),
        lambda: LearnerConfig(batched_updates="yes"),
    ],
)
def test_config_validation_raises_config_error(build):
    with pytest.raises(ConfigError):
        build()


def test_learner_config_round_trip():
    assert LearnerConfig.from_dict(LearnerConfig().to_dict()) == LearnerConfig()
    custom = LearnerConfig(
        hidden=(8, 4), exploration=ExplorationConfig(unit="episodes", decay=0.9), per=PERConfig(alpha=0.6, enabled=False),
        optimizer="adam", optimizer_kwargs={"eps": 1e-5},
    )  # fmt: skip
    d = custom.to_dict()
    assert d["hidden"] == [8, 4] and d["exploration"]["unit"] == "episodes" and d["per"]["alpha"] == 0.6
    back = LearnerConfig.from_dict(d)
    assert back == custom and back.hidden == (8, 4) and isinstance(back.exploration, ExplorationConfig)
    assert LearnerConfig.from_dict({}) == LearnerConfig()


# ---------------------------------------------------------------------------------------------
# 12. Table 2 network and Table 3 defaults
# ---------------------------------------------------------------------------------------------


def test_network_matches_table_2_and_defaults_match_table_3():
    model = learner(obs_dim=55)
    for net in (model.q_net, model.q_net_target):
        leaves = [m for m in net.modules() if not list(m.children())]
        kinds = [type(m) for m in leaves if not isinstance(m, th.nn.Flatten)]
        assert kinds == [th.nn.Dropout, th.nn.Linear, th.nn.ReLU, th.nn.Linear, th.nn.ReLU, th.nn.Linear]  # dropout on the input
        linears = [m for m in leaves if isinstance(m, th.nn.Linear)]
        assert [(m.in_features, m.out_features) for m in linears] == [(55, 64), (64, 32), (32, 2)]
        assert [m.p for m in leaves if isinstance(m, th.nn.Dropout)] == [0.4]
    opt = model.policy.optimizer
    assert type(opt) is th.optim.SGD
    assert [g["lr"] for g in opt.param_groups] == [1e-4]
    assert opt.param_groups[0]["momentum"] == 0
    optimised = {id(p) for g in opt.param_groups for p in g["params"]}
    assert optimised == {id(p) for p in model.q_net.parameters()}  # the target net is not optimised
    # Table 3
    assert model.batch_size == 64 and model.buffer_size == 100_000 and model.gamma == 0.99
    assert model.target_update_interval == 100
    assert isinstance(model.replay_buffer, PrioritizedNStepReplayBuffer)
    assert model.replay_buffer.n_steps == 16 and model.replay_buffer.gamma == 0.99 and model.replay_buffer.alpha == 1.0
    assert model.exploration_rate == 1.0


# ---------------------------------------------------------------------------------------------
# 13. Shared buffer of several agents
# ---------------------------------------------------------------------------------------------

# 3 agents, 5 steps, obs = [agent, step], next_obs = [agent, 100 + step], reward 10*agent + step,
# agent 1's episode ends (terminal) at step 2; n = 3, gamma = 0.5; step 4 is the newest (not done).
SHARED_EXPECTED = {  # (agent, index): (n-step return, discount, done, next step)
    (0, 0): (1.0, 0.125, 0, 2), (0, 1): (2.75, 0.125, 0, 3), (0, 2): (4.5, 0.125, 0, 4),
    (0, 3): (5.0, 0.25, 0, 4), (0, 4): (4.0, 0.5, 0, 4),
    (1, 0): (18.5, 0.125, 1, 2), (1, 1): (17.0, 0.25, 1, 2), (1, 2): (12.0, 0.5, 1, 2),
    (1, 3): (20.0, 0.25, 0, 4), (1, 4): (14.0, 0.5, 0, 4),
    (2, 0): (36.0, 0.125, 0, 2), (2, 1): (37.75, 0.125, 0, 3), (2, 2): (39.5, 0.125, 0, 4),
    (2, 3): (35.0, 0.25, 0, 4), (2, 4): (24.0, 0.5, 0, 4),
}  # fmt: skip


def shared_buffer_filled() -> SharedPrioritizedBuffer:
    buffer = SharedPrioritizedBuffer(30, box(2), DISCRETE2, device="cpu", n_envs=3, n_steps=3, gamma=0.5)
    agents = np.arange(3, dtype=np.float32)
    for t in range(5):
        obs = np.stack([agents, np.full(3, t, np.float32)], axis=1)
        next_obs = np.stack([agents, np.full(3, 100 + t, np.float32)], axis=1)
        buffer.add(
            obs, next_obs, np.array([[0], [1], [0]]), (10 * agents + t).astype(np.float32),
            np.array([False, t == 2, False]), [{}, {}, {}],
        )  # fmt: skip
    return buffer


def test_shared_buffer_rows_windows_weights_and_priorities():
    buffer = shared_buffer_filled()
    assert len(buffer.buffers) == 3 and buffer.buffer_size == 10 and buffer.size() == 15
    for k, sub in enumerate(buffer.buffers):
        assert sub.pos == 5
        np.testing.assert_array_equal(sub.observations[:5, 0], [[k, t] for t in range(5)])
        np.testing.assert_array_equal(sub.rewards[:5, 0], [10 * k + t for t in range(5)])
        np.testing.assert_array_equal(sub.actions[:5, 0, 0], [[0, 1, 0][k]] * 5)
        np.testing.assert_array_equal(sub.dones[:5, 0], [0, 0, 1 if k == 1 else 0, 0, 0])

    def check_rows(batch):
        obs, nxt = batch.observations.numpy(), batch.next_observations.numpy()
        for row, (k, i) in enumerate(batch.indices.tolist()):
            ret, disc, done, next_step = SHARED_EXPECTED[(k, i)]
            assert obs[row].tolist() == [k, i]
            assert nxt[row].tolist() == [k, 100 + next_step]  # same agent: windows never mix agents
            assert batch.rewards[row].item() == pytest.approx(ret)
            assert batch.discounts[row].item() == pytest.approx(disc)
            assert batch.dones[row].item() == done
            assert batch.actions[row].item() == [0, 1, 0][k]

    batch = buffer.sample_prioritized(300, 0.4, np.random.default_rng(0))
    assert batch.indices.shape == (300, 2)
    assert {tuple(ix) for ix in batch.indices.tolist()} == set(SHARED_EXPECTED)
    check_rows(batch)
    np.testing.assert_allclose(batch.weights.numpy(), 1.0)  # equal priorities

    # routing of priority updates to the right sub-buffer
    buffer.update_priorities(np.array([[2, 3], [0, 1], [1, 4]]), np.array([5.0, -2.0, 0.25]))
    eps = 1e-6
    np.testing.assert_allclose(buffer.buffers[0].tree[np.arange(5)], [1, 2 + eps, 1, 1, 1])
    np.testing.assert_allclose(buffer.buffers[1].tree[np.arange(5)], [1, 1, 1, 1, 0.25 + eps])
    np.testing.assert_allclose(buffer.buffers[2].tree[np.arange(5)], [1, 1, 1, 5 + eps, 1])
    # new transitions of every agent enter at the maximum over the whole shared memory: 5 + eps
    assert [b.max_priority for b in buffer.buffers] == pytest.approx([5 + eps] * 3)

    # joint sampling in proportion to priority: totals 6, 4.25, 9 of 19.25
    n_batches, size = 200, 64
    rng = np.random.default_rng(11)
    batches = [buffer.sample_prioritized(size, 0.4, rng) for _ in range(n_batches)]
    check_rows(batches[0])
    indices = np.concatenate([b.indices for b in batches])
    n = len(indices)
    for (k, i), p in {(2, 3): 5.0, (0, 1): 2.0, (1, 4): 0.25, (1, 0): 1.0}.items():
        expected = p / 19.25
        freq = np.mean((indices[:, 0] == k) & (indices[:, 1] == i))
        assert abs(freq - expected) <= 5 * math.sqrt(expected * (1 - expected) / n), (k, i, freq, expected)
    owners = np.bincount(indices[:, 0], minlength=3) / n
    np.testing.assert_allclose(owners, [6 / 19.25, 4.25 / 19.25, 9 / 19.25], atol=0.01)
    # importance weights (P_i / P_min)^-0.4 with P_min the priority 0.25 of (1, 4)
    hand = {(2, 3): 0.30170882, (0, 1): 0.43527528, (1, 4): 1.0}  # 20^-.4, 8^-.4, 1
    for b in batches[:5]:
        for row, (k, i) in enumerate(b.indices.tolist()):
            assert b.weights[row].item() == pytest.approx(hand.get((k, i), 0.57434918), rel=1e-4)  # 4^-.4


def test_shared_buffer_survives_save_and_load_replay_buffer(tmp_path):
    # The parameter-sharing runner resumes with model.load_replay_buffer(...) (runner/shared.py),
    # which must accept the SharedPrioritizedBuffer it saved.
    vec = DummyVecEnv([lambda: SpacesOnlyEnv(box(2), DISCRETE2)] * 3)
    model = PrioritizedDQN("MlpPolicy", vec, learner=LearnerConfig(buffer_size=30, n_steps=3), shared_buffer=True, seed=0)
    assert isinstance(model.replay_buffer, SharedPrioritizedBuffer)
    model.replay_buffer = shared_buffer_filled()
    model.save_replay_buffer(tmp_path / "shared.pkl")
    model.replay_buffer = None
    model.load_replay_buffer(tmp_path / "shared.pkl")
    assert isinstance(model.replay_buffer, SharedPrioritizedBuffer) and model.replay_buffer.size() == 15


def test_batched_greedy_matches_each_learner_and_its_random_stream():
    import gymnasium as gym

    from sb3_tsc.learners import LearnerConfig, make_learner
    from sb3_tsc.learners.batched import BatchedGreedy

    dims = [33, 44, 44, 55, 33]  # three groups of equal observation size
    learners = {
        f"a{k}": make_learner(gym.spaces.Box(0, 1, (d,), np.float32), gym.spaces.Discrete(2), LearnerConfig(), k, 100)
        for k, d in enumerate(dims)
    }
    batched = BatchedGreedy(learners)
    assert sorted(len(agents) for agents, _ in batched.groups) == [1, 2, 2]
    rng = np.random.default_rng(4)
    for _ in range(20):
        obs = {a: rng.random(d, dtype=np.float32) for a, d in zip(learners, dims)}
        q = batched.q_values(obs)
        for a, m in learners.items():
            np.testing.assert_allclose(q[a], m.q_values(obs[a][None])[0], rtol=1e-5, atol=1e-6)
        assert batched.act(obs) == {a: act(m, obs[a], deterministic=True) for a, m in learners.items()}
    # epsilon-greedy: same draws in the same order as each learner's own predict, agent by agent
    for m, eps in zip(learners.values(), (0.0, 0.3, 0.6, 0.9, 1.0)):
        m.exploration_rate = eps
    obs = {a: rng.random(d, dtype=np.float32) for a, d in zip(learners, dims)}
    states = [m.action_space.np_random.bit_generator.state for m in learners.values()]
    np.random.seed(11)
    one_by_one = [{a: act(m, obs[a]) for a, m in learners.items()} for _ in range(50)]
    for m, state in zip(learners.values(), states):
        m.action_space.np_random.bit_generator.state = state
    np.random.seed(11)
    assert [batched.epsilon_greedy(obs) for _ in range(50)] == one_by_one


def test_batched_greedy_takes_a_new_snapshot_after_learning():
    import gymnasium as gym
    import torch as th

    from sb3_tsc.learners import LearnerConfig, make_learner
    from sb3_tsc.learners.batched import BatchedGreedy

    m = make_learner(gym.spaces.Box(0, 1, (11,), np.float32), gym.spaces.Discrete(2), LearnerConfig(), 0, 100)
    batched = BatchedGreedy({"a": m})
    obs = {"a": np.full(11, 0.5, np.float32)}
    before = batched.q_values(obs)["a"]
    with th.no_grad():
        for p in m.q_net.parameters():
            p.add_(0.1)
    m.learning_steps += 1
    batched.sync()
    after = batched.q_values(obs)["a"]
    assert not np.allclose(before, after)
    np.testing.assert_allclose(after, m.q_values(obs["a"][None])[0], rtol=1e-5, atol=1e-6)


def test_thesis_network_drops_input_features_and_does_not_clip_gradients():
    model = learner(obs_dim=11)
    layers = list(model.q_net.features_extractor.net)
    assert [type(m).__name__ for m in layers] == ["Flatten", "Dropout", "Linear", "ReLU"]  # Table 2: dropout on the input
    assert layers[1].p == 0.4 and layers[2].in_features == 11 and layers[2].out_features == 64
    assert [type(m).__name__ for m in model.q_net.q_net] == ["Linear", "ReLU", "Linear"]
    assert model.q_net.q_net[0].out_features == 32 and model.q_net.q_net[2].out_features == 2
    assert math.isinf(model.max_grad_norm)
    hidden = learner(obs_dim=11, dropout_at="hidden", max_grad_norm=10.0)
    assert [type(m).__name__ for m in hidden.q_net.features_extractor.net] == ["Flatten", "Linear", "ReLU", "Dropout"]
    with pytest.raises(ConfigError, match="dropout_at"):
        LearnerConfig(dropout_at="output")
    with pytest.raises(ConfigError, match="max_grad_norm"):
        LearnerConfig(max_grad_norm=float("nan"))


def test_large_gradients_are_not_clipped_without_a_norm():
    # one SGD step of lr 1 on a loss with a huge gradient moves the weights by far more than a clip at 10 would allow
    moved = {}
    for norm in (float("inf"), 10.0):
        model = learner(learning_starts=4, train_freq=4, batch_size=4, n_steps=1, learning_rate=1.0, dropout=0.0, max_grad_norm=norm)
        before = [p.detach().clone() for p in model.q_net.parameters()]
        for _ in range(4):
            observe(model, np.ones(2, dtype=np.float32), 0, 1e4, np.ones(2, dtype=np.float32), truncated=False, terminated=True)
        step = th.sqrt(sum(((p.detach() - b) ** 2).sum() for p, b in zip(model.q_net.parameters(), before)))
        moved[norm] = float(step)
    assert moved[10.0] == pytest.approx(10.0, rel=1e-3)  # SGD with lr 1: the step is the clipped gradient
    assert moved[float("inf")] > 100.0


# ---------------------------------------------------------------------------------------------
# Decision points (thesis Algorithm 8): one transition from a decision to the next
# ---------------------------------------------------------------------------------------------


def add_decision_steps(buffer, had_choice, decision, done_at=None):
    """Control step t: obs [t], action t % 2, reward t + 1, next_obs [100 + t]."""
    for t, (h, d) in enumerate(zip(had_choice, decision)):
        done = t == done_at
        buffer.add(
            np.array([[t]], dtype=np.float32), np.array([[100 + t]], dtype=np.float32), np.array([[t % 2]]),
            np.array([t + 1.0], dtype=np.float32), np.array([done]), [{"had_choice": h, "decision": d, "TimeLimit.truncated": False}],
        )  # fmt: skip


def test_decision_transitions_gather_the_forced_steps_by_hand():
    # steps 0..6: no choice at step 0 (min green after the warm-up: not stored); decisions at steps
    # 1, 4 and 5; step 6 ends the episode (terminal). gamma 0.5, rewards t + 1:
    #   decision at 1 spans steps 1-3: 2 + 0.5 * 3 + 0.25 * 4 = 4.5, 3 control steps, next obs of step 3
    #   decision at 4 spans step 4:    5,                              1 control step,  next obs of step 4
    #   decision at 5 spans steps 5-6: 6 + 0.5 * 7 = 9.5,              2 control steps, next obs of step 6, done
    buffer = per_buffer(buffer_size=8, n_steps=2, gamma=0.5, decision_points=True)
    add_decision_steps(buffer, had_choice=[False, True, False, False, True, True, False], decision=[True, False, False, True, True, False, False], done_at=6)
    assert buffer.size() == 3
    np.testing.assert_array_equal(buffer.observations[:3, 0, 0], [1, 4, 5])
    np.testing.assert_array_equal(buffer.actions[:3, 0, 0], [1, 0, 1])
    np.testing.assert_allclose(buffer.rewards[:3, 0], [4.5, 5.0, 9.5])
    np.testing.assert_array_equal(buffer.next_observations[:3, 0, 0], [103, 104, 106])
    np.testing.assert_array_equal(buffer.durations[:3, 0], [3, 1, 2])
    np.testing.assert_array_equal(buffer.dones[:3, 0], [0, 0, 1])
    # n = 2 decisions: returns and bootstrap discounts count control steps
    batch = buffer.sample_prioritized(3, 0.4, np.random.default_rng(0))
    got = {int(o): (r, g, d, int(n)) for o, r, g, d, n in zip(batch.observations.numpy().ravel(), batch.rewards.numpy().ravel(), batch.discounts.numpy().ravel(), batch.dones.numpy().ravel(), batch.next_observations.numpy().ravel())}
    assert got[1] == pytest.approx((4.5 + 0.125 * 5.0, 0.0625, 0.0, 104))  # 0.5 ** 3 before the second, 0.5 ** 4 to bootstrap
    assert got[4] == pytest.approx((5.0 + 0.5 * 9.5, 0.125, 1.0, 106))  # ends at the terminal step
    assert got[5] == pytest.approx((9.5, 0.25, 1.0, 106))


def test_every_step_reading_stores_each_control_step():
    buffer = per_buffer(buffer_size=8, n_steps=2, gamma=0.5, decision_points=False)
    add_decision_steps(buffer, had_choice=[False, True, False], decision=[True, False, False])
    assert buffer.size() == 3 and not buffer.has_durations
    with pytest.raises(ConfigError, match="unknown decisions"):
        LearnerConfig(decisions="sometimes")
    # without PER, decisions are still gathered (and sampled uniformly)
    uniform = learner(per=PERConfig(enabled=False))
    assert isinstance(uniform.replay_buffer, PrioritizedNStepReplayBuffer) and uniform.replay_buffer.decision_points
    assert uniform.replay_buffer.alpha == 0.0  # every priority ** 0 = 1: uniform
    for _ in range(8):
        observe(uniform, np.zeros(2, np.float32), 0, 1.0, np.zeros(2, np.float32), truncated=False, had_choice=True, decision=True)
    uniform.train(1, 4)
    assert uniform.stats["loss"] >= 0 and math.isnan(uniform.stats["per_beta"])
    assert type(learner(per=PERConfig(enabled=False), decisions="every_step").replay_buffer).__name__ == "NStepReplayBuffer"


# ---------------------------------------------------------------------------------------------
# Batched learning steps: the independent route is each learner's own train, one after another
# ---------------------------------------------------------------------------------------------


def filled_learners(dims: list[int], actions: list[int] | None = None, **config) -> list[PrioritizedDQN]:
    """Learners of input sizes ``dims`` and action counts ``actions`` (default 2 each; seeds 0, 1,
    ...) whose buffers hold 80 random steps each, the same for the same arguments: decisions at two
    steps of three, an episode end every 30."""
    models = []
    for k, dim in enumerate(dims):
        n_actions = actions[k] if actions else 2
        model = make_learner(box(dim), gym.spaces.Discrete(n_actions), LearnerConfig(learning_starts=10**9, **config), k, 100)
        feeder = LockstepLearner(model)
        rng = np.random.default_rng(100 + k)
        for t in range(80):
            obs, next_obs = rng.random(dim, dtype=np.float32), rng.random(dim, dtype=np.float32)
            feeder.store(obs, int(rng.integers(n_actions)), float(rng.normal()), next_obs, truncated=t % 30 == 29, had_choice=True, decision=t % 3 != 1)
        models.append(model)
    return models


def learning_round(models: list[PrioritizedDQN], batched: bool, seed: int) -> tuple:
    """One learning step of every model from seeded global generators; their states afterwards."""
    from sb3_tsc.learners.batched_update import train_together

    th.manual_seed(seed)
    np.random.seed(seed)
    if batched:
        train_together(models)
    else:
        for model in models:
            model.train(model.gradient_steps, model.batch_size)
    return th.get_rng_state(), np.random.get_state()[1].copy()


def assert_learned_alike(sequential: list[PrioritizedDQN], batched: list[PrioritizedDQN]) -> None:
    for a, b in zip(sequential, batched, strict=True):
        for p, q in zip(a.q_net.parameters(), b.q_net.parameters(), strict=True):
            np.testing.assert_allclose(q.detach().numpy(), p.detach().numpy(), rtol=0, atol=1e-6)
        state_a, state_b = a.policy.optimizer.state_dict()["state"], b.policy.optimizer.state_dict()["state"]
        assert state_b.keys() == state_a.keys()  # each learner's own optimizer state, none where SGD keeps none
        for index, entries in state_a.items():
            for key, value in entries.items():
                np.testing.assert_allclose(state_b[index][key].numpy(), value.numpy(), rtol=1e-5, atol=1e-7)
        assert b.stats == pytest.approx(a.stats, rel=1e-5, nan_ok=True)
        assert (b.learning_steps, b._n_updates, b.exploration_rate) == (a.learning_steps, a._n_updates, a.exploration_rate)
        assert dict(b.logger.name_to_value) == pytest.approx(dict(a.logger.name_to_value), rel=1e-5)
        assert b.per_rng.bit_generator.state == a.per_rng.bit_generator.state
        n = a.replay_buffer.size()
        if hasattr(a.replay_buffer, "tree"):
            np.testing.assert_allclose(b.replay_buffer.tree[np.arange(n)], a.replay_buffer.tree[np.arange(n)], rtol=1e-5)
            assert b.replay_buffer.max_priority == pytest.approx(a.replay_buffer.max_priority, rel=1e-5)


def refuse_own_train(models: list[PrioritizedDQN], monkeypatch) -> None:
    """Make sure the batched path trains them (it falls back to ``train`` only for networks it cannot stack)."""
    for model in models:
        monkeypatch.setattr(model, "train", lambda *args: pytest.fail("trained one by one"))


BATCHED_CASES = {
    # thesis Table 2 and 3 shapes of settings: dropout 0.4 on the inputs, SGD, MSE, no clipping
    "thesis": dict(n_steps=3, batch_size=16, learning_rate=0.05),
    # the tuned reading: Adam, Huber, dropout after the first layer, gradients clipped, two gradient steps
    "tuned": dict(
        n_steps=2, batch_size=16, learning_rate=0.01, optimizer="adam", loss="huber", dropout_at="hidden", max_grad_norm=0.05, gradient_steps=2
    ),
}


@pytest.mark.parametrize("actions", [None, [2, 3, 2, 4, 2]], ids=["two actions", "two to four actions"])
@pytest.mark.parametrize("case", sorted(BATCHED_CASES))
def test_batched_rounds_match_sequential_rounds_with_dropout_per_and_two_input_sizes(case, actions, monkeypatch):
    import sb3_tsc.learners.batched_update as batched_update

    config = BATCHED_CASES[case]
    dims = [4, 6, 4, 6, 6]  # interleaved sizes: the dropout masks of all come from one generator in this order
    sequential, batched = filled_learners(dims, actions, **config), filled_learners(dims, actions, **config)
    before = [params(m.q_net) for m in sequential]
    refuse_own_train(batched, monkeypatch)
    groups = []  # networks of other input and action counts stack padded: one group of five
    real_group = batched_update._train_group
    monkeypatch.setattr(batched_update, "_train_group", lambda plans, *args: groups.append(len(plans)) or real_group(plans, *args))
    for seed in range(3):  # Adam's moments exist from the second round on: optimizers step together then
        states = learning_round(sequential, False, seed)
        batched_states = learning_round(batched, True, seed)
        assert th.equal(states[0], batched_states[0])  # as many dropout draws from torch's generator
        assert_learned_alike(sequential, batched)
        if seed == 0:
            first_round = [params(m.q_net) for m in batched]
    assert groups == [5, 5, 5]
    assert all(not same(params(m.q_net), b) for m, b in zip(sequential, before))
    assert all(m.replay_buffer.tree[np.arange(m.replay_buffer.size())].std() > 0 for m in sequential)  # priorities were set
    # the comparison sees the masks: the same first round with another seed's masks gives other weights
    other = filled_learners(dims, actions, **config)
    learning_round(other, True, 99)
    differs = max(float((p - q).abs().max()) for m, b in zip(other, first_round) for p, q in zip(params(m.q_net), b))
    assert differs > 1e-4


@pytest.mark.parametrize(
    "decisions, n_steps, dropout",
    [("every_step", 1, 0.0), ("choice_points", 2, 0.4)],  # SB3's uniform buffer (numpy's global generator); ours with alpha 0
)
def test_batched_rounds_match_without_per_and_double_q_and_with_mse(decisions, n_steps, dropout, monkeypatch):
    config = dict(
        per=PERConfig(enabled=False), double_q=False, loss="mse", decisions=decisions, n_steps=n_steps, dropout=dropout,
        batch_size=8, learning_rate=0.05, gradient_steps=3,
    )  # fmt: skip
    dims = [4, 6, 4]
    sequential, batched = filled_learners(dims, **config), filled_learners(dims, **config)
    assert ("NStep" not in type(sequential[0].replay_buffer).__name__) == (decisions == "every_step")  # one-step SB3 buffer: gamma
    refuse_own_train(batched, monkeypatch)
    for seed in range(2):
        assert [s.tolist() for s in learning_round(sequential, False, seed)] == [s.tolist() for s in learning_round(batched, True, seed)]
        assert_learned_alike(sequential, batched)
    assert all(math.isnan(m.stats["per_beta"]) for m in batched)


def test_step_optimizers_matches_each_optimizers_own_step(monkeypatch):
    import torch.optim.adam as torch_adam

    from sb3_tsc.learners.optimizers import step_optimizers

    def optimizers(seed: int) -> list[th.optim.Optimizer]:
        gen = th.Generator().manual_seed(seed)
        made = []
        for kind, settings in ((th.optim.Adam, {"lr": 0.1}), (th.optim.Adam, {"lr": 0.1}), (th.optim.Adam, {"lr": 0.2}), (th.optim.SGD, {"lr": 0.1, "momentum": 0.9})):
            made.append(kind([th.nn.Parameter(th.randn(3, 2, generator=gen)), th.nn.Parameter(th.randn(2, generator=gen))], **settings))
        return made

    alone, together = optimizers(0), optimizers(0)
    calls = []  # (parameters, foreach) of each call of torch's functional adam, which Adam.step calls too
    real_adam = torch_adam.adam
    monkeypatch.setattr(torch_adam, "adam", lambda params, *args, **kwargs: calls.append((len(params), kwargs["foreach"])) or real_adam(params, *args, **kwargs))
    gen = th.Generator().manual_seed(1)
    for _ in range(3):  # the first step creates the state, the next ones share a foreach call where settings agree
        grads = [[th.randn(p.shape, generator=gen) for p in opt.param_groups[0]["params"]] for opt in alone]
        for opts in (alone, together):
            for opt, gs in zip(opts, grads):
                for p, g in zip(opt.param_groups[0]["params"], gs):
                    p.grad = g.clone()
        for opt in alone:
            opt.step()
        calls.clear()
        step_optimizers(together)
        for a, b in zip(alone, together):
            for p, q in zip(a.param_groups[0]["params"], b.param_groups[0]["params"]):
                np.testing.assert_allclose(q.detach().numpy(), p.detach().numpy(), rtol=1e-6, atol=1e-7)
                for key, value in a.state[p].items():
                    np.testing.assert_allclose(b.state[q][key].numpy(), value.numpy(), rtol=1e-6, atol=1e-7)
    assert calls == [(4, True), (2, True)]  # the two Adams of lr 0.1 in one call, the third alone
    assert float(together[0].state[together[0].param_groups[0]["params"][0]]["step"]) == 3.0


def test_lockstep_training_with_batched_updates_matches_one_learner_after_another(tmp_path, monkeypatch):
    from fake_env import FakeSignalEnv

    import sb3_tsc.runner.lockstep as lockstep
    from sb3_tsc.learners.batched_update import train_together
    from sb3_tsc.runner import EnvFactory, TrainConfig, train
    from sb3_tsc.runner.checkpoint import latest_checkpoint, load_learners

    factory = EnvFactory(env_class=FakeSignalEnv, warmup_controller=None)
    calls = []
    monkeypatch.setattr(lockstep, "train_together", lambda models: calls.append(len(models)) or train_together(models))

    rows, models = {}, {}
    for batched in (False, True):
        config = TrainConfig().with_overrides(
            scheme="s2rl", episodes=2, seed=4, env={"episode_s": 400.0},  # 20 control steps per episode
            learner={"learning_starts": 4, "train_freq": 2, "batch_size": 8, "buffer_size": 200, "target_update_interval": 10,
                     "n_steps": 2, "optimizer": "adam", "learning_rate": 0.01, "batched_updates": batched},
        )  # fmt: skip
        run = tmp_path / str(batched)
        train(config, run, progress=False, echo=False, factory=factory)
        with (run / "episodes.csv").open() as f:
            rows[batched] = [{k: v for k, v in row.items() if k != "wall_s"} for row in csv.DictReader(f)]
        spaces = factory.training(config, tmp_path / f"spaces-{batched}").spaces()
        models[batched] = load_learners(latest_checkpoint(run), spaces, load_buffers=False)
    assert calls == [3] * 19  # every learner learns at t = 4, 6, ..., 40, the three together
    assert len(rows[True]) == 2 and rows[False] == rows[True]  # the same actions, rewards and epsilon
    sequential, batched = models[False], models[True]
    assert {a: m.observation_space.shape for a, m in batched.items()} == {"a": (6,), "b": (9,), "c": (6,)}  # two groups
    for agent, model in sequential.items():
        assert model.learning_steps == batched[agent].learning_steps == 19
        for p, q in zip(model.q_net.parameters(), batched[agent].q_net.parameters(), strict=True):
            np.testing.assert_allclose(q.detach().numpy(), p.detach().numpy(), rtol=0, atol=1e-5)
    fresh = make_learner(sequential["b"].observation_space, sequential["b"].action_space, config.learner, config.learner_seed(1), 1)
    assert not same(params(fresh.q_net), params(sequential["b"].q_net))  # training moved the weights
