"""PPO agents: decision rollouts worked out by hand, learning on a fake env, a short SUMO run with
checkpoints, resume and evaluation, and the configuration (DQN configurations unchanged)."""

from __future__ import annotations

import csv
import json
import pickle

import numpy as np
import pytest
import torch as th
from fake_env import AGENTS, FakeSignalEnv
from gymnasium import spaces
from stable_baselines3 import PPO

from sb3_tsc.errors import ConfigError
from sb3_tsc.learners import DecisionRolloutBuffer, DecisionStream, LearnerConfig, LockstepPPO, PERConfig, PolicyActing, PPOConfig, make_ppo
from sb3_tsc.runner import EnvFactory, TrainConfig, checkpoint_config, evaluate, load_config, train
from sb3_tsc.runner.checkpoint import latest_checkpoint, load_learners, load_runner_state
from sb3_tsc.runner.config import nested_to_dict

OBS = spaces.Box(0.0, 100.0, (2,), np.float32)
ACT = spaces.Discrete(2)


class FavouredStageEnv(FakeSignalEnv):
    """The fake env where stage 1 always earns 1 and stage 0 nothing (observed as the last reward)."""

    def step(self, actions):
        _obs, _rewards, terms, truncs, infos = super().step(actions)
        self.last_rewards = {a: float(actions[a] == 1) for a in AGENTS}
        return self._obs(), dict(self.last_rewards), terms, truncs, infos


def ppo_config(**changes) -> TrainConfig:
    settings = dict(scheme="idql", algorithm="ppo", episodes=12, seed=3, env={"episode_s": 400.0})
    ppo = {"n_steps": 16, "batch_size": 8, "n_epochs": 4, "learning_rate": 3e-3, "ent_coef": 0.0, **changes.pop("ppo", {})}
    return TrainConfig().with_overrides(**{**settings, **changes}, ppo=ppo)


def test_independent_ppo_agents_learn_the_better_stage(tmp_path):
    factory = EnvFactory(env_class=FavouredStageEnv, warmup_controller=None)
    cfg = ppo_config()
    spaces_ = factory.training(cfg, tmp_path / "spaces").spaces()
    obs = {a: np.array([1.0, k / 2, 1.0], np.float32) for k, a in enumerate(AGENTS)}  # after stage 1 on an odd step
    fresh = PolicyActing({a: make_ppo(*spaces_[a], cfg.ppo, cfg.learner_seed(k)) for k, a in enumerate(AGENTS)}).probabilities(obs)
    run = tmp_path / "run"
    train(cfg, run, progress=False, echo=False, factory=factory)  # 12 x 20 control steps: 15 updates per agent
    models = load_learners(latest_checkpoint(run), spaces_, load_buffers=False)
    assert all(isinstance(m, PPO) for m in models.values())
    learned = PolicyActing(models).probabilities(obs)
    for a in AGENTS:
        assert abs(fresh[a][1] - 0.5) < 0.05 and learned[a][1] > 0.85, (fresh[a], learned[a])
    with (run / "episodes.csv").open() as f:
        table = list(csv.DictReader(f))
    assert float(table[-1]["reward_sum"]) > 1.5 * float(table[0]["reward_sum"]) and table[0]["epsilon"] == ""


def test_one_shared_ppo_learns_the_better_stage_for_every_agent(tmp_path):
    factory = EnvFactory(env_class=FavouredStageEnv, warmup_controller=None)
    cfg = ppo_config(learners="shared", agent_id_feature=True)
    run = tmp_path / "run"
    train(cfg, run, progress=False, echo=False, factory=factory)
    state = load_runner_state(latest_checkpoint(run))
    # one learner, one rollout per agent (one simulation)
    assert state["mode"] == "shared" and set(state["rollouts"]) == {"shared"} and len(state["rollouts"]["shared"]) == len(AGENTS)
    spaces_ = factory.training(cfg, tmp_path / "spaces").spaces()
    assert len({s[0].shape for s in spaces_.values()}) == 1  # padded alike, the agent id appended
    model = load_learners(latest_checkpoint(run), {"shared": next(iter(spaces_.values()))}, load_buffers=False)["shared"]
    obs = {a: np.concatenate([[1.0, k / 2, 1.0], np.eye(len(AGENTS))[k]]).astype(np.float32) for k, a in enumerate(AGENTS)}
    learned = PolicyActing({a: model for a in AGENTS}).probabilities(obs)
    assert all(learned[a][1] > 0.85 for a in AGENTS), learned


def test_a_resumed_run_learns_as_an_uninterrupted_one(tmp_path):
    """Rollouts in progress and the random states are checkpointed: resuming changes nothing."""
    factory = EnvFactory(env_class=FavouredStageEnv, warmup_controller=None)
    cfg = ppo_config(episodes=3, ppo={"n_steps": 12, "batch_size": 6})  # rollouts end mid-episode and span episodes
    straight, resumed = tmp_path / "straight", tmp_path / "resumed"
    train(cfg, straight, progress=False, echo=False, factory=factory)
    train(cfg.with_overrides(episodes=2), resumed, progress=False, echo=False, factory=factory)
    train(None, resumed, resume=True, episodes=3, progress=False, echo=False, factory=factory)
    spaces_ = factory.training(cfg, tmp_path / "spaces").spaces()
    a, b = (load_learners(latest_checkpoint(run), spaces_, load_buffers=False) for run in (straight, resumed))
    for agent in AGENTS:
        assert all(th.equal(x, y) for x, y in zip(a[agent].policy.parameters(), b[agent].policy.parameters()))
    with (straight / "episodes.csv").open() as f1, (resumed / "episodes.csv").open() as f2:
        strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]  # noqa: E731
        assert strip(csv.DictReader(f1)) == strip(csv.DictReader(f2))


def stream_of(n_steps: int, gamma: float, gae_lambda: float = 1.0) -> DecisionStream:
    return DecisionStream(DecisionRolloutBuffer(n_steps, OBS, ACT, "cpu", gae_lambda=gae_lambda, gamma=gamma), gamma)


def test_rollouts_hold_decisions_with_discounted_reward_sums():
    stream = stream_of(4, gamma=0.5)
    value_of = lambda _obs: 10.0  # noqa: E731  the bootstrap value of truncations and of the full rollout
    # (reward, had_choice, decision, truncated) per control step; the observation is [step, value]
    steps = [(1, False, False, False), (2, False, True, False),  # before the first decision: not stored
             (1, True, False, False), (2, False, False, False), (4, False, True, False),  # decision 0: 1 + 2/2 + 4/4
             (2, True, True, False),  # decision 1: one step
             (2, True, False, False), (4, False, False, True),  # decision 2: 2 + 4/2, cut by the time limit
             (1, True, True, False)]  # fmt: skip  # decision 3 opens the next episode and fills the rollout
    values = {2: 1.0, 5: 2.0, 6: 3.0, 8: 4.0}
    ready = []
    for t, (reward, had_choice, decision, truncated) in enumerate(steps):
        obs = np.array([t, values.get(t, 0.0)], np.float32)
        ready.append(
            stream.add(obs, t % 2, values.get(t, 0.0), -0.1 * t, reward, obs + [1, 0], False, truncated, value_of, had_choice, decision)
        )
    assert ready == [False] * 8 + [True]
    buf = stream.buffer
    np.testing.assert_array_equal(buf.observations[:, 0, 0], [2, 5, 6, 8])
    np.testing.assert_array_equal(buf.actions[:, 0, 0], [0, 1, 0, 0])
    np.testing.assert_allclose(buf.log_probs[:, 0], [-0.2, -0.5, -0.6, -0.8], rtol=1e-6)
    # a truncation adds gamma ** steps x the value of its last observation: 4 + 0.25 x 10
    np.testing.assert_allclose(buf.rewards[:, 0], [3.0, 2.0, 6.5, 1.0])
    np.testing.assert_allclose(buf.discounts[:, 0], [0.125, 0.5, 0.25, 0.5])
    np.testing.assert_array_equal(buf.episode_starts[:, 0], [1, 0, 0, 1])
    # GAE (lambda 1) backwards; the last decision bootstraps from value_of (10), decision 2 ends its episode
    a3 = 1 + 0.5 * 10 - 4
    a2 = 6.5 - 3
    a1 = 2 + 0.5 * 3 - 2 + 0.5 * a2
    a0 = 3 + 0.125 * 2 - 1 + 0.125 * a1
    np.testing.assert_allclose(buf.advantages[:, 0], [a0, a1, a2, a3], rtol=1e-6)
    np.testing.assert_allclose(buf.returns[:, 0], [a0 + 1, a1 + 2, a2 + 3, a3 + 4], rtol=1e-6)
    stream.clear()
    assert buf.pos == 0 and not stream.ready and stream.pending is None


def test_one_step_decisions_give_sb3s_returns():
    """Every control step a decision: the per-transition discounts are SB3's single gamma."""
    ours, sb3 = stream_of(5, 0.9, 0.8), DecisionRolloutBuffer(5, OBS, ACT, "cpu", gae_lambda=0.8, gamma=0.9)
    sb3_class_buffer = super(DecisionRolloutBuffer, sb3)
    rng = np.random.default_rng(0)
    for t in range(5):
        obs, value, reward = rng.random(2).astype(np.float32), float(rng.random()), float(rng.random())
        ours.add(obs, 1, value, -0.5, reward, obs, False, False, lambda _obs: 0.7)
        sb3.add(obs[None], np.array([1]), np.array([reward]), np.array([t == 0]), th.tensor([value]), th.tensor([-0.5]))
    sb3_class_buffer.compute_returns_and_advantage(th.tensor([0.7]), np.array([False]))
    np.testing.assert_allclose(ours.buffer.advantages, sb3.advantages, rtol=1e-5)
    np.testing.assert_allclose(ours.buffer.returns, sb3.returns, rtol=1e-5)


def test_lockstep_ppo_keeps_one_rollout_per_simulation_and_trains_when_full():
    agent = LockstepPPO(make_ppo(OBS, ACT, PPOConfig(n_steps=4, batch_size=2, n_epochs=1), seed=0), streams=2)
    obs = np.zeros(2, np.float32)
    full = [agent.store(obs, 1, 0.0, -0.7, 1.0, obs, False, stream=t % 2, had_choice=t % 4 < 2, decision=True) for t in range(16)]
    # stream 0 decides at t = 0, 4, 8, 12 and stream 1 at t = 1, 5, 9, 13: both fill on their fourth decision
    assert [t for t, f in enumerate(full) if f] == [12, 13]
    for stream in (0, 1):
        agent.learn(stream)
        assert agent.streams[stream].buffer.pos == 0
    assert agent.updates == 2 and {"loss", "approx_kl", "value_loss"} <= set(agent.stats)
    with pytest.raises(ValueError, match="2 simulations"):
        LockstepPPO(agent.model, streams=1).load_state(pickle.loads(pickle.dumps(agent.state())))


def test_short_sumo_run_checkpoints_resumes_and_evaluates(tmp_path):
    cfg = TrainConfig().with_overrides(
        rows=2, cols=2, algorithm="ppo", episodes=2, validation_every=2,
        env={"episode_s": 400.0, "warmup_s": 100.0}, ppo={"n_steps": 8, "batch_size": 4, "n_epochs": 2},
    )  # fmt: skip
    run = tmp_path / "run"
    first = train(cfg, run, progress=False, echo=False)
    assert [s["episode"] for s in first] == [0, 1] and (run / "best" / "best.json").is_file()
    state = load_runner_state(latest_checkpoint(run))
    assert state["algorithm"] == "ppo" and set(state["rollouts"]) == set(state["agents"]) and len(state["agents"]) == 4
    saved = json.loads((run / "config.json").read_text())["train"]
    assert saved["algorithm"] == "ppo" and saved["ppo"]["n_steps"] == 8
    more = train(None, run, resume=True, progress=False, echo=False, episodes=3)
    assert [s["episode"] for s in more] == [2] and latest_checkpoint(run).name == "episode-0003"
    summary = evaluate(checkpoint_config(run, demand="train", env={"episode_s": 400.0}), tmp_path / "eval", progress=False)
    assert summary["control_steps"] == 60 and summary["throughput_veh_h"] > 0
    assert json.loads((tmp_path / "eval" / "config.json").read_text())["train"]["algorithm"] == "ppo"


def test_short_sumo_run_of_a_shared_ppo_evaluates(tmp_path):
    cfg = TrainConfig().with_overrides(
        rows=2, cols=2, algorithm="ppo", learners="shared", episodes=1, validation_every=1,
        env={"episode_s": 300.0, "warmup_s": 100.0}, ppo={"n_steps": 8, "batch_size": 4, "n_epochs": 2},
    )  # fmt: skip
    run = tmp_path / "run"
    train(cfg, run, progress=False, echo=False)
    assert sorted(p.name for p in (latest_checkpoint(run) / "learners").iterdir()) == ["shared.zip"]
    summary = evaluate(checkpoint_config(run, demand="train", env={"episode_s": 300.0}), tmp_path / "eval", progress=False)
    assert summary["control_steps"] == 40 and summary["throughput_veh_h"] > 0


def test_algorithm_and_ppo_settings_are_validated():
    with pytest.raises(ConfigError, match="unknown algorithm 'sac'; choose one of dqn, ppo"):
        TrainConfig(algorithm="sac")
    with pytest.raises(ConfigError, match="unknown ppo setting|clip"):
        TrainConfig.from_dict({"algorithm": "ppo", "ppo": {"clip": 0.1}})
    for bad in ({"n_steps": 1}, {"gae_lambda": 1.5}, {"target_kl": 0.0}, {"net_arch": [0]}, {"ent_coef": -1.0}, {"batch_size": "8"}):
        with pytest.raises(ConfigError):
            PPOConfig.from_dict(bad)
    assert PPOConfig.from_dict({"target_kl": 0.02, "net_arch": [32]}).to_dict()["net_arch"] == [32]
    # PPO without prioritized replay may run K workers
    no_per = LearnerConfig(per=PERConfig(enabled=False))
    assert TrainConfig(algorithm="ppo", sim_workers=2, episodes=4, learner=no_per).sim_workers == 2
    with pytest.raises(ConfigError, match="prioritized replay"):
        TrainConfig(sim_workers=2, episodes=4, learner=no_per)


def test_dqn_configurations_save_as_before():
    for cfg in (TrainConfig(), load_config("experiments/configs/thesis.toml"), load_config("experiments/configs/tuned.toml")):
        d = cfg.to_dict()
        assert "algorithm" not in d and "ppo" not in d
        full = nested_to_dict(cfg, ("env", "learner"))
        assert d == {k: v for k, v in full.items() if k not in ("algorithm", "ppo")} | {"scenario": None}
        assert TrainConfig.from_dict(d) == cfg
    ppo = load_config("experiments/configs/ppo.toml")
    assert ppo.algorithm == "ppo" and ppo.learners == "independent" and ppo.env == TrainConfig().env  # every vehicle kept, as elsewhere
    assert TrainConfig.from_dict(ppo.to_dict()) == ppo and ppo.to_dict()["ppo"] == PPOConfig().to_dict()


def test_two_simulation_workers_feed_one_rollout_each(tmp_path):
    factory = EnvFactory(env_class=FavouredStageEnv, warmup_controller=None)
    cfg = ppo_config(episodes=4, sim_workers=2, ppo={"n_steps": 30, "batch_size": 10})
    train(cfg, tmp_path / "run", progress=False, echo=False, factory=factory)
    state = load_runner_state(latest_checkpoint(tmp_path / "run"))
    # each worker simulated 2 episodes of 20 decisions: its rollout trained once and holds the other 10
    assert state["global_step"] == 80
    for streams in state["rollouts"].values():
        assert [s.buffer.pos for s in streams] == [10, 10]
    with (tmp_path / "run" / "episodes.csv").open() as f:
        assert [r["episode"] for r in csv.DictReader(f)] == ["0", "1", "2", "3"]


def test_evaluation_samples_with_its_own_seeded_generator():
    from sb3_tsc.learners import evaluation_acting

    model = make_ppo(OBS, ACT, PPOConfig(), seed=0)
    with th.no_grad():  # a policy that prefers stage 1 at 0.7 whatever it sees
        model.policy.action_net.weight.zero_()
        model.policy.action_net.bias.copy_(th.tensor([0.0, float(np.log(0.7 / 0.3))]))
    obs = {"a": np.zeros(2, np.float32)}

    def actions(mode, seed, n=400):
        act = evaluation_acting({"a": model}, mode, seed)
        return [act(obs)["a"] for _ in range(n)]

    assert actions("most_likely", 0) == [1] * 400
    drawn = actions("sampled", 5)
    assert drawn == actions("sampled", 5) and drawn != actions("sampled", 6)
    assert abs(np.mean(drawn) - 0.7) < 0.07
    state = th.random.get_rng_state()
    actions("sampled", 5, n=10)
    assert th.equal(state, th.random.get_rng_state())  # the training's generators are not touched
    with pytest.raises(ConfigError, match="unknown ppo evaluation_actions 'best'"):
        PPOConfig(evaluation_actions="best")
