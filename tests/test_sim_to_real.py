"""Fine-tuning for a "real" network: the decision recorder by hand, and a short run of each method."""

import json

import numpy as np
import pytest
import torch as th

from sb3_tsc.env import EnvConfig
from sb3_tsc.errors import ConfigError
from sb3_tsc.runner import ScenarioConfig
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.decisions import DecisionRecorder
from sb3_tsc.runner.sim_to_real import METHODS, FineTuneConfig, fine_tune


class Scripted:
    """A two-agent env whose decision flags and rewards follow a script."""

    possible_agents = ["a", "b"]
    metadata: dict = {}

    def __init__(self, script):
        self.script = script  # per step: ({agent: reward}, {agent: decision at the new obs})

    def observation_space(self, agent):
        return None

    def action_space(self, agent):
        return None

    def reset(self, seed=None, options=None):
        self.agents, self.t = list(self.possible_agents), 0
        return {a: np.array([0.0]) for a in self.agents}, {"a": {"decision": True}, "b": {"decision": False}}

    def step(self, actions):
        rewards, deciding = self.script[self.t]
        self.t += 1
        obs = {a: np.array([float(self.t)]) for a in self.agents}
        return obs, rewards, {a: False for a in self.agents}, {a: False for a in self.agents}, {a: {"decision": deciding[a]} for a in self.agents}


def test_decisions_gather_the_discounted_rewards_until_the_next_decision():
    script = [
        ({"a": 1.0, "b": 5.0}, {"a": False, "b": True}),
        ({"a": 2.0, "b": 6.0}, {"a": True, "b": False}),
        ({"a": 4.0, "b": 7.0}, {"a": True, "b": False}),
    ]
    log_probs: dict[str, float] = {}
    env = DecisionRecorder(Scripted(script), gamma=0.5, log_probs=log_probs)
    env.reset()
    for step in range(3):
        log_probs.update(a=-0.1 * (step + 1), b=-0.2)
        env.step({"a": step % 2, "b": 1})
    a, b = env.decisions["a"], env.decisions["b"]
    # a decides at steps 0, 2 and 3 (obs 0, 2, 3): rewards 1 + 0.5 * 2, then 4; discount 0.25 to its next decision
    assert a.actions == [0, 0] and [float(o[0]) for o in a.obs] == [0.0, 2.0]
    np.testing.assert_allclose(a.rewards, [2.0, 4.0])
    np.testing.assert_allclose(a.discounts, [0.25, 0.0])
    np.testing.assert_allclose(a.log_prob, [-0.1, -0.3])
    # b decides once, at obs 1: 6 + 0.5 * 7
    np.testing.assert_allclose(b.rewards, [9.5])
    np.testing.assert_allclose(a.returns(), [2.0 + 0.25 * 4.0, 4.0])


def test_fine_tune_settings_are_checked():
    with pytest.raises(ConfigError, match="unknown fine-tuning method 'magic'"):
        FineTuneConfig(method="magic")
    with pytest.raises(ConfigError, match="unknown"):
        FineTuneConfig.from_dict({"method": "importance", "rounds": 3})


@pytest.mark.parametrize("method", METHODS)
def test_a_short_run_of_each_method(tmp_path, method):
    from stable_baselines3.common.policies import ActorCriticPolicy

    from sb3_tsc.runner.envs import EnvFactory

    th.manual_seed(0)
    train_cfg = TrainConfig(scheme="idql", rows=2, cols=2)
    env_cfg = EnvConfig(episode_s=300.0, warmup_s=60.0)
    sim = ScenarioConfig(rows=2, cols=2, demand="test")
    real = ScenarioConfig(rows=2, cols=2, demand="test", reality={"seed": 1, "demand_level": 1.5, "sigma": 0.9})
    probe = EnvFactory().evaluation(train_cfg, sim, env_cfg, tmp_path / "probe")
    policies = {
        a: ActorCriticPolicy(probe.observation_space(a), probe.action_space(a), lambda _: 3e-4, net_arch=dict(pi=[16], vf=[16]))
        for a in probe.possible_agents
    }
    probe.close()
    before = {a: [p.detach().clone() for p in policy.parameters()] for a, policy in policies.items()}
    config = FineTuneConfig(method=method, real_episodes=2, sim_episodes=1, epochs=2, critic_epochs=5, learning_rate=1e-2, target_kl=None)
    curve = fine_tune(policies, train_cfg, sim, real, env_cfg, config, tmp_path / method)
    expected_points = 1 if method == "zero-shot" else 3
    assert [p["real_episodes"] for p in curve] == list(range(expected_points))
    assert all(p["throughput_veh_h"] > 0 for p in curve)
    saved = json.loads((tmp_path / method / "curve.json").read_text())
    assert len(saved["curve"]) == expected_points and saved["config"]["method"] == method
    moved = any(not th.equal(b, p) for a, policy in policies.items() for b, p in zip(before[a], policy.parameters()))
    assert moved == (method != "zero-shot")
    if method != "zero-shot":
        stats = json.loads((tmp_path / method / "round1" / "update.json").read_text())
        assert stats and all(s["epochs"] == 2 for s in stats.values())
        # the sampled real episode and the simulated one ran where they should
        assert (tmp_path / method / "round1" / "real" / "summary.json").is_file()
        assert (tmp_path / method / "round1" / "sim0" / "summary.json").is_file() == (method == "importance")


def test_simulated_episodes_in_worker_processes_give_the_same_decisions(tmp_path):
    from stable_baselines3.common.policies import ActorCriticPolicy

    from sb3_tsc.runner.decisions import simulate
    from sb3_tsc.runner.envs import EnvFactory

    th.manual_seed(1)
    train_cfg = TrainConfig(scheme="idql", rows=2, cols=2)
    env_cfg = EnvConfig(episode_s=200.0, warmup_s=60.0)
    sim = ScenarioConfig(rows=2, cols=2, demand="test")
    probe = EnvFactory().evaluation(train_cfg, sim, env_cfg, tmp_path / "probe")
    policies = {a: ActorCriticPolicy(probe.observation_space(a), probe.action_space(a), lambda _: 3e-4, net_arch=dict(pi=[8], vf=[8])) for a in probe.possible_agents}
    probe.close()
    runs = {}
    for workers in (1, 2):
        jobs = [(tmp_path / f"w{workers}" / f"sim{n}", 100 + n) for n in range(2)]
        runs[workers] = simulate(policies, train_cfg, sim, env_cfg, jobs, 0.99, workers, EnvFactory())
    for one, two in zip(runs[1], runs[2]):
        for a in policies:
            assert one[a].actions == two[a].actions and one[a].rewards == two[a].rewards and one[a].log_prob == two[a].log_prob
    assert runs[1][0]["X11"].actions != runs[1][1]["X11"].actions or runs[1][0]["X11"].rewards != runs[1][1]["X11"].rewards
