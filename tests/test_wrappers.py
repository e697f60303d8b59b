"""Communication-scheme wrappers (IDQL, S2RL, S2R2L; thesis 4.1-4.3) on a tiny fake grid env.

No SUMO: a deterministic 3x3 PettingZoo ParallelEnv whose observations and rewards encode the
agent, so every expected array and reward below is written out by hand.
"""

from __future__ import annotations

import functools

import gymnasium
import numpy as np
import pytest
import supersuit
from pettingzoo import ParallelEnv
from pettingzoo.test import parallel_api_test

from sb3_tsc.errors import ConfigError
from sb3_tsc.wrappers import SharedObservations, SharedRewards, apply_scheme, weighted_reward

F32 = np.float32

AGENTS = ["X11", "X12", "X13", "X21", "X22", "X23", "X31", "X32", "X33"]

# Xrc: row r (1 = north), column c (1 = west); neighbours clockwise from north (N, E, S, W).
NEIGHBOURS = {
    "X11": ["X12", "X21"],  # E, S
    "X12": ["X13", "X22", "X11"],  # E, S, W
    "X13": ["X23", "X12"],  # S, W
    "X21": ["X11", "X22", "X31"],  # N, E, S
    "X22": ["X12", "X23", "X32", "X21"],  # N, E, S, W
    "X23": ["X13", "X33", "X22"],  # N, S, W
    "X31": ["X21", "X32"],  # N, E
    "X32": ["X22", "X33", "X31"],  # N, E, W
    "X33": ["X23", "X32"],  # N, W
}

# Local reward of each agent at step 1; at step t it is t times this. Deliberately not linear in
# the position, so that no agent's neighbour mean equals its own reward.
#   4  -2   0
#   6   9   3
#   1   5  -8
REWARD_STEP1 = {
    "X11": 4.0, "X12": -2.0, "X13": 0.0,
    "X21": 6.0, "X22": 9.0, "X23": 3.0,
    "X31": 1.0, "X32": 5.0, "X33": -8.0,
}  # fmt: skip

# S2R2L reward at step 1 with n = 2, worked by hand: (2 r_i + sum_j r_j) / (2 + |J(i)|)
S2R2L_N2_STEP1 = {
    "X11": 3.0,  # (2*4 + (-2 + 6)) / 4 = 12/4
    "X12": 1.8,  # (2*(-2) + (0 + 9 + 4)) / 5 = 9/5
    "X13": 0.25,  # (2*0 + (3 - 2)) / 4 = 1/4
    "X21": 5.2,  # (2*6 + (4 + 9 + 1)) / 5 = 26/5
    "X22": 5.0,  # (2*9 + (-2 + 3 + 5 + 6)) / 6 = 30/6
    "X23": 1.4,  # (2*3 + (0 - 8 + 9)) / 5 = 7/5
    "X31": 3.25,  # (2*1 + (6 + 5)) / 4 = 13/4
    "X32": 2.4,  # (2*5 + (9 - 8 + 1)) / 5 = 12/5
    "X33": -2.0,  # (2*(-8) + (3 + 5)) / 4 = -8/4
}


class FakeGrid(ParallelEnv):
    """3x3 grid; obs of Xrc at step t is [r/10, c/10, t/10]; reward of Xrc is t * REWARD_STEP1.

    All agents truncate at ``max_steps``; an agent in ``terminate_at`` terminates at that step.
    """

    metadata = {"name": "fake_grid_v0", "render_modes": [], "is_parallelizable": True}
    render_mode = None

    def __init__(self, max_steps: int = 3, terminate_at: dict[str, int] | None = None) -> None:
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self.neighbours = {a: list(n) for a, n in NEIGHBOURS.items()}
        self.max_steps = max_steps
        self.terminate_at = dict(terminate_at or {})
        self.t = 0
        self.actions_seen: list[dict] = []

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent):
        return gymnasium.spaces.Box(0.0, 1.0, (3,), np.float32)

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent):
        return gymnasium.spaces.Discrete(2)

    def _obs(self, agent):
        r, c = int(agent[1]), int(agent[2])
        return np.array([r / 10, c / 10, self.t / 10], dtype=np.float32)

    def reset(self, seed=None, options=None):
        self.t = 0
        self.agents = list(self.possible_agents)
        return {a: self._obs(a) for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions):
        self.actions_seen.append(dict(actions))
        self.t += 1
        live = list(self.agents)
        obs = {a: self._obs(a) for a in live}
        rewards = {a: self.t * REWARD_STEP1[a] for a in live}
        terms = {a: self.terminate_at.get(a, 10**9) <= self.t for a in live}
        truncs = {a: self.t >= self.max_steps for a in live}
        infos = {a: {} for a in live}
        self.agents = [a for a in live if not (terms[a] or truncs[a])]
        return obs, rewards, terms, truncs, infos


def all_actions(env):
    return {a: 0 for a in env.agents}


def o(r, c, t):
    """Fake observation of Xrc at step t, written as literals."""
    return [r / 10, c / 10, t / 10]


# -- the fake env itself -------------------------------------------------------------------------


def test_fake_env_behaves_as_described():
    env = FakeGrid()
    obs, _ = env.reset()
    np.testing.assert_array_equal(obs["X23"], np.array([0.2, 0.3, 0.0], F32))
    obs, rew, terms, truncs, _ = env.step(all_actions(env))
    np.testing.assert_array_equal(obs["X23"], np.array([0.2, 0.3, 0.1], F32))
    assert rew["X33"] == -8.0 and rew["X22"] == 9.0
    env.step(all_actions(env))
    obs, rew, terms, truncs, _ = env.step(all_actions(env))
    assert rew["X33"] == -24.0
    assert env.agents == []
    assert all(truncs.values()) and len(truncs) == 9
    assert not any(terms.values())


# -- IDQL ----------------------------------------------------------------------------------------


def test_idql_leaves_observations_rewards_and_spaces_unchanged():
    base = FakeGrid()
    env = apply_scheme(base, "idql")
    for a in AGENTS:
        assert env.observation_space(a) is base.observation_space(a)
        assert env.action_space(a) is base.action_space(a)
    obs, infos = env.reset()
    np.testing.assert_array_equal(obs["X13"], np.array([0.1, 0.3, 0.0], F32))
    assert infos == {a: {} for a in AGENTS}
    obs, rew, terms, truncs, infos = env.step(all_actions(env))
    np.testing.assert_array_equal(obs["X22"], np.array([0.2, 0.2, 0.1], F32))
    assert {a: obs[a].shape for a in AGENTS} == {a: (3,) for a in AGENTS}
    assert rew == REWARD_STEP1
    assert env.agents == AGENTS
    obs, rew, terms, truncs, infos = env.step(all_actions(env))
    assert rew["X11"] == 8.0 and rew["X33"] == -16.0
    assert infos == {a: {} for a in AGENTS}


# -- S2RL ----------------------------------------------------------------------------------------


def test_s2rl_observation_sizes_by_position():
    env = apply_scheme(FakeGrid(), "s2rl")
    obs, _ = env.reset()
    sizes = {a: obs[a].shape for a in AGENTS}
    assert sizes == {
        "X11": (9,), "X13": (9,), "X31": (9,), "X33": (9,),  # corners: self + 2
        "X12": (12,), "X21": (12,), "X23": (12,), "X32": (12,),  # edges: self + 3
        "X22": (15,),  # inner: self + 4
    }  # fmt: skip


def test_s2rl_concatenates_self_then_neighbours_clockwise_from_north():
    env = apply_scheme(FakeGrid(), "s2rl")
    env.reset()
    obs, *_ = env.step(all_actions(env))
    t = 1
    # X22: self, north X12, east X23, south X32, west X21
    np.testing.assert_array_equal(
        obs["X22"], np.array(o(2, 2, t) + o(1, 2, t) + o(2, 3, t) + o(3, 2, t) + o(2, 1, t), F32)
    )
    np.testing.assert_array_equal(
        obs["X22"],
        np.array([0.2, 0.2, 0.1, 0.1, 0.2, 0.1, 0.2, 0.3, 0.1, 0.3, 0.2, 0.1, 0.2, 0.1, 0.1], F32),
    )
    # corner X11: self, east X12, south X21
    np.testing.assert_array_equal(obs["X11"], np.array([0.1, 0.1, 0.1, 0.1, 0.2, 0.1, 0.2, 0.1, 0.1], F32))
    # corner X33: self, north X23, west X32
    np.testing.assert_array_equal(obs["X33"], np.array([0.3, 0.3, 0.1, 0.2, 0.3, 0.1, 0.3, 0.2, 0.1], F32))
    # edge X23: self, north X13, south X33, west X22
    np.testing.assert_array_equal(
        obs["X23"], np.array([0.2, 0.3, 0.1, 0.1, 0.3, 0.1, 0.3, 0.3, 0.1, 0.2, 0.2, 0.1], F32)
    )
    # edge X12: self, east X13, south X22, west X11
    np.testing.assert_array_equal(
        obs["X12"], np.array([0.1, 0.2, 0.1, 0.1, 0.3, 0.1, 0.2, 0.2, 0.1, 0.1, 0.1, 0.1], F32)
    )


def test_s2rl_reset_observation_is_shared_too():
    env = apply_scheme(FakeGrid(), "s2rl")
    obs, _ = env.reset()
    # X31 at t = 0: self, north X21, east X32
    np.testing.assert_array_equal(obs["X31"], np.array([0.3, 0.1, 0.0, 0.2, 0.1, 0.0, 0.3, 0.2, 0.0], F32))


def test_s2rl_observation_space_shape_identity_and_containment():
    env = apply_scheme(FakeGrid(), "s2rl")
    expected = {"X11": 9, "X12": 12, "X22": 15, "X33": 9, "X32": 12}
    for agent, n in expected.items():
        space = env.observation_space(agent)
        assert isinstance(space, gymnasium.spaces.Box)
        assert space.shape == (n,)
        assert space.dtype == np.float32
        np.testing.assert_array_equal(space.low, np.zeros(n, F32))
        np.testing.assert_array_equal(space.high, np.ones(n, F32))
        assert env.observation_space(agent) is space
    obs, _ = env.reset()
    for step in range(4):
        for a in obs:
            assert env.observation_space(a).contains(obs[a]), (step, a)
        if not env.agents:
            break
        obs, *_ = env.step(all_actions(env))
    assert step == 3


def test_s2rl_rewards_stay_local():
    env = apply_scheme(FakeGrid(), "s2rl")
    env.reset()
    _, rew, *_ = env.step(all_actions(env))
    assert rew == REWARD_STEP1
    _, rew, *_ = env.step(all_actions(env))
    assert rew["X22"] == 18.0 and rew["X12"] == -4.0


def test_s2rl_departed_neighbour_contributes_its_last_observation():
    env = SharedObservations(FakeGrid(terminate_at={"X12": 1}))
    env.reset()
    env.step(all_actions(env))
    assert "X12" not in env.agents
    obs, *_ = env.step(all_actions(env))
    assert "X12" not in obs
    # X11 at t = 2: self (t=2), east X12 frozen at t=1, south X21 (t=2)
    np.testing.assert_array_equal(obs["X11"], np.array([0.1, 0.1, 0.2, 0.1, 0.2, 0.1, 0.2, 0.1, 0.2], F32))


def test_s2rl_passes_actions_through():
    base = FakeGrid()
    env = apply_scheme(base, "s2rl")
    env.reset()
    env.step({a: (1 if a == "X22" else 0) for a in AGENTS})
    assert base.actions_seen[-1]["X22"] == 1 and base.actions_seen[-1]["X11"] == 0


def test_s2rl_rejects_non_flat_observation_space():
    class ImageGrid(FakeGrid):
        @functools.lru_cache(maxsize=None)
        def observation_space(self, agent):
            return gymnasium.spaces.Box(0.0, 1.0, (2, 2), np.float32)

    with pytest.raises(TypeError):
        SharedObservations(ImageGrid())


def test_scheme_needs_a_neighbours_mapping():
    class NoNeighbours(FakeGrid):
        def __init__(self):
            super().__init__()
            del self.neighbours

    with pytest.raises(TypeError, match="neighbours"):
        apply_scheme(NoNeighbours(), "s2rl")


# -- S2R2L ---------------------------------------------------------------------------------------


def test_s2r2l_weighted_reward_n2_by_hand():
    env = apply_scheme(FakeGrid(), "s2r2l", self_weight=2)
    env.reset()
    _, rew, *_ = env.step(all_actions(env))
    assert rew["X11"] == pytest.approx(3.0)  # corner: (2*4 + (-2) + 6) / (2 + 2)
    assert rew["X12"] == pytest.approx(1.8)  # edge: (2*(-2) + 0 + 9 + 4) / (2 + 3)
    assert rew["X22"] == pytest.approx(5.0)  # inner: (2*9 + (-2) + 3 + 5 + 6) / (2 + 4)
    assert set(rew) == set(AGENTS)
    for a in AGENTS:
        assert rew[a] == pytest.approx(S2R2L_N2_STEP1[a]), a
    # step 2: every local reward doubles, so the weighted one does too
    _, rew, *_ = env.step(all_actions(env))
    assert rew["X11"] == pytest.approx(6.0)
    assert rew["X12"] == pytest.approx(3.6)
    assert rew["X22"] == pytest.approx(10.0)
    assert rew["X33"] == pytest.approx(-4.0)


def test_s2r2l_default_self_weight_is_the_thesis_value_2():
    env = apply_scheme(FakeGrid(), "s2r2l")
    env.reset()
    _, rew, *_ = env.step(all_actions(env))
    assert rew["X12"] == pytest.approx(1.8)
    assert rew["X33"] == pytest.approx(-2.0)


def test_s2r2l_observations_are_the_s2rl_ones():
    env = apply_scheme(FakeGrid(), "s2r2l")
    assert env.observation_space("X22").shape == (15,)
    assert env.observation_space("X13").shape == (9,)
    env.reset()
    obs, *_ = env.step(all_actions(env))
    np.testing.assert_array_equal(obs["X11"], np.array([0.1, 0.1, 0.1, 0.1, 0.2, 0.1, 0.2, 0.1, 0.1], F32))


def test_s2r2l_selfless_n0_is_the_mean_of_neighbours():
    env = apply_scheme(FakeGrid(), "s2r2l", self_weight=0)
    env.reset()
    _, rew, *_ = env.step(all_actions(env))
    assert rew["X11"] == pytest.approx(2.0)  # (-2 + 6) / 2
    assert rew["X12"] == pytest.approx(13 / 3)  # (0 + 9 + 4) / 3
    assert rew["X22"] == pytest.approx(3.0)  # (-2 + 3 + 5 + 6) / 4, own reward 9 ignored
    assert rew["X33"] == pytest.approx(4.0)  # (3 + 5) / 2


def test_s2r2l_selfish_large_n_approaches_the_local_reward():
    env = apply_scheme(FakeGrid(), "s2r2l", self_weight=1e9)
    env.reset()
    _, rew, *_ = env.step(all_actions(env))
    assert abs(rew["X11"] - 4.0) < 1e-6
    assert abs(rew["X12"] - (-2.0)) < 1e-6
    assert abs(rew["X22"] - 9.0) < 1e-6
    assert abs(rew["X33"] - (-8.0)) < 1e-6


def test_s2r2l_keeps_local_reward_in_infos():
    env = apply_scheme(FakeGrid(), "s2r2l")
    env.reset()
    _, rew, _, _, infos = env.step(all_actions(env))
    assert {a: infos[a]["local_reward"] for a in AGENTS} == REWARD_STEP1
    assert rew["X22"] == pytest.approx(5.0)
    _, _, _, _, infos = env.step(all_actions(env))
    assert infos["X22"]["local_reward"] == 18.0
    assert infos["X33"]["local_reward"] == -16.0


def test_s2r2l_ignores_neighbours_that_left_the_episode():
    env = SharedRewards(SharedObservations(FakeGrid(terminate_at={"X12": 1})), self_weight=2)
    env.reset()
    _, rew, *_ = env.step(all_actions(env))
    assert rew["X12"] == pytest.approx(1.8)  # still present at step 1
    _, rew, *_ = env.step(all_actions(env))
    assert "X12" not in rew
    # X22 at step 2: (2*18 + X23 6 + X32 10 + X21 12) / (2 + 3) = 64/5
    assert rew["X22"] == pytest.approx(12.8)
    # X11 at step 2: (2*8 + X21 12) / (2 + 1) = 28/3
    assert rew["X11"] == pytest.approx(28 / 3)


@pytest.mark.parametrize("bad", [-1.0, -1e-9, float("nan")])
def test_s2r2l_rejects_invalid_self_weight(bad):
    with pytest.raises(ConfigError, match="self_weight"):
        apply_scheme(FakeGrid(), "s2r2l", self_weight=bad)


def test_unknown_scheme_lists_the_valid_names():
    with pytest.raises(ConfigError) as excinfo:
        apply_scheme(FakeGrid(), "foo")
    msg = str(excinfo.value)
    assert "\n" not in msg
    assert "'foo'" in msg
    for name in ("idql", "s2rl", "s2r2l"):
        assert name in msg


def test_weighted_reward_edge_cases_by_hand():
    assert weighted_reward(5.0, [], 0) == 5.0  # nothing to weigh: own reward
    assert weighted_reward(-3.5, [], 0.0) == -3.5
    assert weighted_reward(7.0, [], 2.0) == 7.0  # (2*7)/2
    assert weighted_reward(3.0, [1.0, 2.0], 2.0) == 2.25  # (2*3 + 1 + 2) / (2 + 2) = 9/4
    assert weighted_reward(3.0, [1.0, 2.0], 0.0) == 1.5  # (1 + 2) / 2
    assert weighted_reward(3.0, [1.0, 2.0], 1.0) == 2.0  # (3 + 3) / 3
    assert isinstance(weighted_reward(3, [1, 2], 1), float)


# -- PettingZoo API ------------------------------------------------------------------------------


@pytest.mark.parametrize("scheme", ["idql", "s2rl", "s2r2l"])
def test_parallel_api_test_passes_for_each_scheme(scheme):
    parallel_api_test(apply_scheme(FakeGrid(), scheme), num_cycles=10)


def test_parallel_api_test_passes_for_the_fake_env():
    parallel_api_test(FakeGrid(), num_cycles=10)


# -- SuperSuit composition -----------------------------------------------------------------------


def test_supersuit_clip_reward_on_top_of_s2r2l():
    # clip_reward_v0(env, lower_bound, upper_bound): reward -> max(min(r, upper), lower)
    env = supersuit.clip_reward_v0(apply_scheme(FakeGrid(), "s2r2l"), lower_bound=-1, upper_bound=3)
    obs, _ = env.reset()
    assert obs["X22"].shape == (15,)
    obs, rew, terms, truncs, infos = env.step(all_actions(env))
    assert dict(rew) == pytest.approx(
        {
            "X11": 3.0,  # 3.0 (at the bound)
            "X12": 1.8,
            "X13": 0.25,
            "X21": 3.0,  # 5.2 clipped
            "X22": 3.0,  # 5.0 clipped
            "X23": 1.4,
            "X31": 3.0,  # 3.25 clipped
            "X32": 2.4,
            "X33": -1.0,  # -2.0 clipped
        }
    )
    assert infos["X33"]["local_reward"] == -8.0
    np.testing.assert_array_equal(obs["X11"], np.array([0.1, 0.1, 0.1, 0.1, 0.2, 0.1, 0.2, 0.1, 0.1], F32))
    _, rew, *_ = env.step(all_actions(env))
    # step 2 weighted rewards 6, 3.6, 0.5, 10.4, 10, 2.8, 6.5, 4.8, -4
    assert dict(rew) == pytest.approx(
        {"X11": 3.0, "X12": 3.0, "X13": 0.5, "X21": 3.0, "X22": 3.0, "X23": 2.8, "X31": 3.0, "X32": 3.0, "X33": -1.0}
    )
    _, _, _, truncs, _ = env.step(all_actions(env))
    assert all(truncs.values()) and env.agents == []


def test_supersuit_pad_observations_on_top_of_s2r2l():
    env = supersuit.pad_observations_v0(apply_scheme(FakeGrid(), "s2r2l"))
    for a in AGENTS:
        assert env.observation_space(a).shape == (15,)
    obs, _ = env.reset()
    assert {a: obs[a].shape for a in AGENTS} == {a: (15,) for a in AGENTS}
    obs, rew, *_ = env.step(all_actions(env))
    assert {a: obs[a].shape for a in AGENTS} == {a: (15,) for a in AGENTS}
    # corner X11: its 9 values, then 6 zeros of padding
    np.testing.assert_array_equal(
        obs["X11"], np.array([0.1, 0.1, 0.1, 0.1, 0.2, 0.1, 0.2, 0.1, 0.1, 0, 0, 0, 0, 0, 0], F32)
    )
    assert rew["X22"] == pytest.approx(5.0)
    assert rew["X33"] == pytest.approx(-2.0)
