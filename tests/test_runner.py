"""The runner on a fake env (no SUMO): the lockstep loop, the shared mode, resume, the factory.

Expected values are worked out from the fake env's rules (tests/fake_env.py) and the schedules:
20 control steps per episode ((400 - 300) s / 5 s), learning whenever the learner's step count
t >= 4 is even, epsilon = 0.995 ** (control steps).
"""

from __future__ import annotations

import csv
import json
import pickle
from pathlib import Path

import numpy as np
import pytest
import torch as th
from fake_env import AGENTS, FakeSignalEnv, target_action

from sb3_tsc.errors import WorkerError
from sb3_tsc.learners import make_learner
from sb3_tsc.runner import EnvFactory, TrainConfig, checkpoint_config, evaluate, train
from sb3_tsc.runner.checkpoint import latest_checkpoint, load_learners, load_runner_state
from sb3_tsc.runner.monitor import SUMMARY_KEY, episode_seed

FAKE = EnvFactory(env_class=FakeSignalEnv, warmup_controller=None)
STEPS = 20


@pytest.fixture(scope="module", autouse=True)
def loaded_libraries(tmp_path_factory):
    """torch, SB3 and TensorBoard load once per process, so each test below times the runner alone."""
    from torch.utils.tensorboard import SummaryWriter

    SummaryWriter(log_dir=str(tmp_path_factory.mktemp("tb"))).close()
    env = FakeSignalEnv(None, None)
    make_learner(env.observation_space("a"), env.action_space("a"), TrainConfig().learner, 0, 1)


def config(**changes) -> TrainConfig:
    settings = dict(
        scheme="idql",
        episodes=3,
        seed=4,
        save_replay_buffers=True,
        env={"episode_s": 400.0},
        learner={"learning_starts": 4, "train_freq": 2, "batch_size": 4, "buffer_size": 200, "target_update_interval": 10, "n_steps": 2},
    )
    return TrainConfig().with_overrides(**{**settings, **changes})


def rows(run: Path) -> list[dict[str, str]]:
    with (run / "episodes.csv").open() as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]


def buffers(run: Path) -> dict:
    out = {}
    for path in sorted((latest_checkpoint(run) / "buffers").glob("*.pkl")):
        with path.open("rb") as f:
            out[path.stem] = pickle.load(f)
    return out


def weights(run: Path, spaces: dict) -> dict[str, list[th.Tensor]]:
    return {a: [p.detach().clone() for p in m.q_net.parameters()] for a, m in load_learners(latest_checkpoint(run), spaces, load_buffers=False).items()}


def fake_spaces(cfg: TrainConfig, tmp_path: Path) -> dict:
    return FAKE.training(cfg, tmp_path).spaces()


def test_lockstep_counts_seeds_and_schedules(tmp_path):
    run = tmp_path / "run"
    summaries = train(config(), run, progress=False, echo=False, factory=FAKE)
    table = rows(run)
    assert [r["episode"] for r in table] == ["0", "1", "2"]
    assert [int(r["global_step"]) for r in table] == [20, 40, 60]
    for r, k in zip(table, range(3)):
        assert float(r["epsilon"]) == pytest.approx(0.995 ** (STEPS * (k + 1)))
        assert int(r["sumo_seed"]) == int(np.random.default_rng(episode_seed(4, k)).integers(0, 2**31 - 1))
    assert [s["episode"] for s in summaries] == [0, 1, 2]
    models = load_learners(latest_checkpoint(run), fake_spaces(config(), tmp_path), load_buffers=False)
    # t = 4, 6, ..., 60: 29 learning steps of 60 transitions
    assert {m.num_timesteps for m in models.values()} == {60}
    assert {m.learning_steps for m in models.values()} == {29}
    assert (latest_checkpoint(run)).name == "episode-0003"


def test_each_agent_stores_its_own_transitions_in_order(tmp_path):
    run = tmp_path / "run"
    train(config(), run, progress=False, echo=False, factory=FAKE)
    stored = buffers(run)
    reward_total = 0.0
    for k, agent in enumerate(AGENTS):
        buf = stored[agent]
        assert buf.size() == 3 * STEPS
        for p in range(3 * STEPS):
            step = p % STEPS
            action = int(buf.actions[p, 0, 0])
            assert buf.observations[p, 0, 0] == step % 2 and buf.observations[p, 0, 1] == pytest.approx(k / 2)
            assert buf.rewards[p, 0] == float(action == target_action(step, k))  # the reward of this agent's own action
            assert buf.next_observations[p, 0, 2] == buf.rewards[p, 0]
            assert bool(buf.dones[p, 0]) == (step == STEPS - 1) and bool(buf.timeouts[p, 0]) == (step == STEPS - 1)
            if step < STEPS - 1:
                np.testing.assert_array_equal(buf.observations[p + 1, 0], buf.next_observations[p, 0])
        reward_total += float(buf.rewards[: 3 * STEPS, 0].sum())
    assert sum(float(r["reward_sum"]) for r in rows(run)) == pytest.approx(reward_total)


def test_rewards_are_scaled_for_the_learners_only(tmp_path):
    run = tmp_path / "run"
    train(config(reward_scale=0.5), run, progress=False, echo=False, factory=FAKE)
    stored = sum(float(b.rewards[: 3 * STEPS, 0].sum()) for b in buffers(run).values())
    logged = sum(float(r["reward_sum"]) for r in rows(run))
    assert logged > 0 and stored == pytest.approx(0.5 * logged)


class CrashingEnv(FakeSignalEnv):
    """Fails in the middle of the third episode, as a killed simulation would."""

    def step(self, actions):
        self.total_steps = getattr(self, "total_steps", 0) + 1
        if self.total_steps == 2 * STEPS + 7:
            raise RuntimeError("simulated crash")
        return super().step(actions)


CRASHED = (RuntimeError, WorkerError)  # raised in this process, or reported by the simulation's worker


@pytest.mark.parametrize("pipelined", [True, False])
def test_resume_after_a_crash_continues_exactly(tmp_path, pipelined):
    straight, crashed = tmp_path / "straight", tmp_path / "crashed"
    train(config(pipelined=pipelined), straight, progress=False, echo=False, factory=FAKE)
    with pytest.raises(CRASHED, match="simulated crash"):
        train(config(pipelined=pipelined), crashed, progress=False, echo=False, factory=EnvFactory(env_class=CrashingEnv, warmup_controller=None))
    assert latest_checkpoint(crashed).name == "episode-0002" and len(rows(crashed)) == 2
    train(None, crashed, resume=True, progress=False, echo=False, factory=FAKE)
    assert rows(straight) == rows(crashed)
    spaces = fake_spaces(config(), tmp_path)
    a, b = weights(straight, spaces), weights(crashed, spaces)
    assert all(torch_equal(x, y) for agent in a for x, y in zip(a[agent], b[agent]))


def test_a_run_resumed_without_its_replay_buffers_refills_them_before_learning(tmp_path):
    # buffers not checkpointed: after the resume each learner stores learning_starts (4) control
    # steps before it learns again. Learning every 2nd step from step 4 on: 29 updates in 60
    # steps straight; resumed after 40 steps, 19 before and 9 after (steps 44, 46, ..., 60).
    straight, crashed = tmp_path / "straight", tmp_path / "crashed"
    train(config(save_replay_buffers=False), straight, progress=False, echo=False, factory=FAKE)
    with pytest.raises(CRASHED, match="simulated crash"):
        train(config(save_replay_buffers=False), crashed, progress=False, echo=False, factory=EnvFactory(env_class=CrashingEnv, warmup_controller=None))
    assert not (latest_checkpoint(crashed) / "buffers").exists()
    train(None, crashed, resume=True, progress=False, echo=False, factory=FAKE)
    spaces = fake_spaces(config(), tmp_path)
    updates = {name: {a: m._n_updates for a, m in load_learners(latest_checkpoint(run), spaces, load_buffers=False).items()} for name, run in (("straight", straight), ("crashed", crashed))}
    assert updates == {"straight": dict.fromkeys(AGENTS, 29), "crashed": dict.fromkeys(AGENTS, 28)}
    assert len(rows(crashed)) == 3


def test_a_shared_run_resumed_without_its_replay_buffer_learns_again_after_refilling_it(tmp_path):
    from sb3_tsc.learners import PrioritizedDQN

    def updates(run: Path) -> int:
        return PrioritizedDQN.load(latest_checkpoint(run) / "learners" / "shared.zip")._n_updates

    counts = {}
    for kept in (True, False):
        run = tmp_path / f"kept-{kept}"
        cfg = config(learners="shared", save_replay_buffers=kept)
        with pytest.raises(RuntimeError, match="simulated crash"):
            train(cfg, run, progress=False, echo=False, factory=EnvFactory(env_class=CrashingEnv, warmup_controller=None))
        at_checkpoint = updates(run)
        train(None, run, resume=True, progress=False, echo=False, factory=FAKE)
        counts[kept] = (at_checkpoint, updates(run))
    # the same run up to the checkpoint; after it, the one without its buffer waits to refill it
    assert counts[True][0] == counts[False][0] < counts[False][1] < counts[True][1]


def torch_equal(x: th.Tensor, y: th.Tensor) -> bool:
    return bool(th.equal(x, y))


def test_learner_factory_is_called_once_per_agent_with_its_seed(tmp_path):
    calls = []

    def recording_factory(obs_space, act_space, learner, seed, beta_steps):
        calls.append((obs_space.shape, act_space.n, seed, beta_steps))
        return make_learner(obs_space, act_space, learner, seed, beta_steps)

    cfg = config(episodes=1, scheme="s2rl")
    train(cfg, tmp_path / "run", progress=False, echo=False, factory=FAKE, learner_factory=recording_factory)
    # S2RL: own 3 values plus 3 per neighbour (a: b; b: a, c; c: b)
    assert calls == [((6,), 2, cfg.learner_seed(0), 10), ((9,), 2, cfg.learner_seed(1), 10), ((6,), 2, cfg.learner_seed(2), 10)]


def test_shared_mode_logs_and_checkpoints_between_episodes(tmp_path):
    run = tmp_path / "shared"
    cfg = config(learners="shared", agent_id_feature=True, scheme="s2r2l", episodes=2)
    summaries = train(cfg, run, progress=False, echo=False, factory=FAKE)
    table = rows(run)
    assert [int(r["global_step"]) for r in table] == [20, 40]
    assert [float(r["epsilon"]) for r in table] == pytest.approx([0.995**20, 0.995**40])
    assert [s["episode"] for s in summaries] == [0, 1]
    ckpt = latest_checkpoint(run)
    assert ckpt.name == "episode-0002" and [p.name for p in (ckpt / "learners").iterdir()] == ["shared.zip"]
    with (ckpt / "buffers" / "shared.pkl").open("rb") as f:
        shared = pickle.load(f)
    # the checkpoint holds every transition of both episodes, the last one included
    assert [b.size() for b in shared.buffers] == [2 * STEPS] * 3
    assert load_runner_state(ckpt)["global_step"] == 40


def test_evaluation_of_a_checkpoint_on_the_fake_env(tmp_path):
    run = tmp_path / "run"
    train(config(episodes=1), run, progress=False, echo=False, factory=FAKE)
    evaluation = checkpoint_config(run, env={"episode_s": 350.0, "seed": 2})
    assert evaluation.env.episode_s == 350.0 and evaluation.env.seed == 2 and evaluation.name == "idql"
    summary = evaluate(evaluation, tmp_path / "eval", progress=False, factory=FAKE)
    assert summary["controller"] == "idql" and summary["control_steps"] == 10


def test_factory_layers_and_summary_in_infos(tmp_path):
    stack = FAKE.training(config(reward_scale=0.5, scheme="s2r2l"), tmp_path)
    assert stack.monitor.env is stack.scheme and stack.scheme.unwrapped is stack.base
    assert stack.top.__class__.__name__ == "ScaledRewards" and stack.top.env is stack.monitor  # above the monitor
    assert FAKE.training(config(), tmp_path).top.__class__.__name__ == "EpisodeMonitor"  # scale 1: nothing above it
    obs, _ = stack.top.reset()
    for step in range(STEPS):
        obs, rewards, _terms, truncs, infos = stack.top.step({a: 0 for a in AGENTS})
        assert all(SUMMARY_KEY in i for i in infos.values()) == (step == STEPS - 1)
    summary = infos["a"][SUMMARY_KEY]
    assert summary["episode"] == 0 and summary["control_steps"] == STEPS


def test_scaled_rewards_step_as_supersuits_reward_lambda(tmp_path):
    """The reward scale steps exactly as SuperSuit's reward_lambda_v0 (through PettingZoo's AEC
    conversion) does: the same observations, rewards, ends and infos, in the same order."""
    import supersuit

    from sb3_tsc.runner.envs import scale_rewards

    def episode(wrap):
        stack = FAKE.training(config(scheme="s2r2l"), tmp_path / wrap.__name__)
        top = wrap(stack.monitor, 0.37)
        obs, infos = top.reset()
        seen = [(list(obs), [o.tobytes() for o in obs.values()], repr(infos))]
        for step in range(STEPS):
            obs, rewards, terms, truncs, infos = top.step({a: (step + k) % 2 for k, a in enumerate(AGENTS)})
            seen.append((list(obs), [o.tobytes() for o in obs.values()], list(rewards.items()), list(terms.items()), list(truncs.items()), repr(infos)))
        return seen

    def reward_lambda(env, scale):
        return supersuit.reward_lambda_v0(env, lambda r: r * scale)

    ours, theirs = episode(scale_rewards), episode(reward_lambda)
    assert ours == theirs and any(r != 0 for _a, r in ours[-1][2])


def test_validation_records_curves_keeps_the_best_and_changes_no_training(tmp_path):
    plain, validated = tmp_path / "plain", tmp_path / "validated"
    train(config(), plain, progress=False, echo=False, factory=FAKE)
    train(config(validation_every=1), validated, progress=False, echo=False, factory=FAKE)
    training_columns = [k for k in rows(plain)[0] if not k.startswith("val_")]
    assert [{k: r[k] for k in training_columns} for r in rows(plain)] == [{k: r[k] for k in training_columns} for r in rows(validated)]
    spaces = fake_spaces(config(), tmp_path)
    a, b = weights(plain, spaces), weights(validated, spaces)
    assert all(torch_equal(x, y) for agent in a for x, y in zip(a[agent], b[agent]))  # validating draws no training randomness
    table = rows(validated)
    assert all(r["val_trip_delay_s"] != "" for r in table) and all(r["val_trip_delay_s"] == "" for r in rows(plain))
    # independent route: evaluating the last checkpoint on the train demand with the validation seed
    again = evaluate(checkpoint_config(validated, demand="train", env={"seed": config().validation_seed}), tmp_path / "again", progress=False, factory=FAKE)
    assert float(table[-1]["val_trip_delay_s"]) == pytest.approx(again["trip_delay_s"], abs=1e-4)
    assert float(table[-1]["val_avg_delay_s"]) == pytest.approx(again["mean_avg_delay_s"], abs=1e-4)
    best = json.loads((validated / "best" / "best.json").read_text())
    delays = [float(r["val_trip_delay_s"]) for r in table]
    assert best["episode"] == delays.index(min(delays))
    assert sorted(p.stem for p in (validated / "best" / "learners").glob("*.zip")) == AGENTS


def test_validation_every_k_episodes_and_in_the_shared_mode(tmp_path):
    train(config(validation_every=2, episodes=4), tmp_path / "every2", progress=False, echo=False, factory=FAKE)
    assert [r["val_trip_delay_s"] != "" for r in rows(tmp_path / "every2")] == [False, True, False, True]
    shared = tmp_path / "shared"
    train(config(learners="shared", episodes=2, validation_every=1), shared, progress=False, echo=False, factory=FAKE)
    assert all(r["val_trip_delay_s"] != "" for r in rows(shared))
    assert (shared / "best" / "learners" / "shared.zip").is_file()


class ChoiceEveryThirdStep(FakeSignalEnv):
    decision_every = 3


def test_lockstep_stores_one_transition_per_decision(tmp_path):
    run = tmp_path / "run"
    train(config(episodes=1), run, progress=False, echo=False, factory=EnvFactory(env_class=ChoiceEveryThirdStep, warmup_controller=None))
    for k, agent in enumerate(AGENTS):
        buf = buffers(run)[agent]
        # decisions at steps 0, 3, ..., 18 of 20: six of 3 control steps, the last of 2 (the episode ends)
        assert buf.size() == 7
        np.testing.assert_array_equal(buf.durations[:7, 0], [3, 3, 3, 3, 3, 3, 2])
        np.testing.assert_array_equal(buf.observations[:7, 0, 0], [0, 1, 0, 1, 0, 1, 0])  # step parity at steps 0, 3, ...
        for d in range(7):
            action = int(buf.actions[d, 0, 0])
            span = range(3 * d, min(3 * d + 3, STEPS))
            # the fake env pays 1 when an action equals the target; the stored action is the one
            # chosen at the decision, the later (forced) steps' rewards follow the actions taken then
            assert buf.rewards[d, 0] >= float(action == target_action(3 * d, k))
            assert buf.rewards[d, 0] <= sum(0.99**j for j in range(len(span))) + 1e-6
    models = load_learners(latest_checkpoint(run), fake_spaces(config(), tmp_path), load_buffers=False)
    assert {m.num_timesteps for m in models.values()} == {20}  # the schedules still count control steps


@pytest.mark.parametrize(
    "change,message",
    [
        ({"save_replay_buffers": "no"}, "save_replay_buffers='no' is not true or false"),
        ({"episodes": "fifty"}, "episodes='fifty' is not a whole number"),
        ({"learner": {"batch_size": "64"}}, "batch_size='64' is not a whole number"),
        ({"learner": {"hidden": 32}}, "hidden=32 is not a list"),
        ({"learner": {"hidden": [32, 0]}}, "layer sizes >= 1"),
        ({"learner": {"learning_rate": float("nan")}}, "learning_rate=nan is not a finite number"),
        ({"learner": {"optimizer_kwargs": float("nan")}}, "optimizer_kwargs=nan is not a table"),
        ({"learner": {"optimizer_kwargs": {"betas": [0.9, float("inf")]}}}, "holds a value that is not a finite number"),
        ({"env": {"timing": {"max_green_s": float("nan")}}}, "max_green_s=nan"),
        ({"reward_scale": float("inf")}, "reward_scale=inf is not a finite number"),
    ],
)
def test_toml_values_of_the_wrong_type_are_refused_before_anything_runs(tmp_path, change, message):
    from sb3_tsc.errors import ConfigError
    from sb3_tsc.runner.config import load_config, merged

    base = load_config(Path(__file__).resolve().parents[1] / "experiments" / "configs" / "tuned.toml").to_dict()
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("(", r"\(")):
        TrainConfig.from_dict(merged(base, change))
    assert TrainConfig.from_dict(base).learner.max_grad_norm == 10.0


def test_damaged_checkpoints_are_one_line_errors(tmp_path):
    import shutil

    from sb3_tsc.errors import CheckpointError

    good = tmp_path / "good"
    train(config(episodes=1), good, progress=False, echo=False, factory=FAKE)
    for damage, message in (("runner_state.json", "runner_state.json' cannot be read"), ("runner_state.npz", "runner_state.json' cannot be read"), ("learners/a.zip", "learner file")):
        run = tmp_path / damage.replace("/", "-")
        shutil.copytree(good, run)
        target = latest_checkpoint(run) / damage
        target.write_bytes(target.read_bytes()[: len(target.read_bytes()) // 3])  # truncated, as by a full disk
        with pytest.raises(CheckpointError, match=message) as caught:
            if damage.startswith("runner_state"):
                train(None, run, resume=True, episodes=2, progress=False, echo=False, factory=FAKE)
            else:
                evaluate(checkpoint_config(run, env={"episode_s": 350.0}), tmp_path / f"eval-{run.name}", progress=False, factory=FAKE)
        assert "\n" not in str(caught.value)


def test_a_simulation_worker_dying_is_one_line(tmp_path):
    from fake_env import DyingSignalEnv

    from sb3_tsc.errors import WorkerError

    dying = EnvFactory(env_class=DyingSignalEnv, warmup_controller=None)
    with pytest.raises(WorkerError, match=r"simulation worker \d exited unexpectedly \(exit code 9\).*train --resume"):
        train(config(episodes=2, sim_workers=2), tmp_path / "run", progress=False, echo=False, factory=dying)


def test_a_row_cut_short_in_episodes_csv_is_dropped_on_resume(tmp_path):
    from sb3_tsc.runner.logging import RunLogger

    run = tmp_path / "run"
    train(config(episodes=2), run, progress=False, echo=False, factory=FAKE)
    text = (run / "episodes.csv").read_text()
    header, first, second = text.splitlines()[:3]
    (run / "episodes.csv").write_text(f"{header}\n{first}\n{second[:3]}")  # killed while the last row was written
    RunLogger(run, first_episode=2).close()
    assert (run / "episodes.csv").read_text().splitlines() == [header, first]


def test_an_episode_trained_again_after_a_kill_is_plotted_once(tmp_path, monkeypatch):
    """Killed while its checkpoint was written, an episode is trained again on resume: its
    TensorBoard point is written after the checkpoint, so it appears once."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    import sb3_tsc.runner.rounds as lockstep_module
    from sb3_tsc.runner.logging import EPISODE_TAGS

    real_save = lockstep_module.save_checkpoint
    calls = []

    def dying_save(run_dir, episodes_done, *args, **kwargs):
        calls.append(episodes_done)
        if episodes_done == 2 and calls.count(2) == 1:
            raise KeyboardInterrupt  # the kill, inside the checkpoint write
        return real_save(run_dir, episodes_done, *args, **kwargs)

    monkeypatch.setattr(lockstep_module, "save_checkpoint", dying_save)
    run = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        train(config(episodes=3), run, progress=False, echo=False, factory=FAKE)
    train(None, run, resume=True, progress=False, echo=False, factory=FAKE)
    tag = next(iter(EPISODE_TAGS.values()))
    steps = []
    for events in sorted((run / "tb").glob("events.out.tfevents.*")):
        acc = EventAccumulator(str(events))
        acc.Reload()
        if tag in acc.Tags()["scalars"]:
            steps += [e.step for e in acc.Scalars(tag)]
    assert sorted(steps) == [0, 1, 2]
    assert [r["episode"] for r in rows(run)] == ["0", "1", "2"]


def test_learner_points_are_means_over_ten_learning_steps_and_an_episode_end_writes_the_rest(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from sb3_tsc.runner.logging import RunLogger

    logger = RunLogger(tmp_path)
    for update in range(1, 26):  # learning steps at control steps 2, 4, ..., 50
        logger.learner("X11", {"loss": float(update), "td_error_abs": 1.0, "q_mean": -update, "per_beta": float("nan")}, 0.5, 2 * update)
    logger.episode({"episode": 0})
    logger.close()
    (events,) = (tmp_path / "tb").glob("events.out.tfevents.*")
    acc = EventAccumulator(str(events))
    acc.Reload()
    loss = [(e.step, e.value) for e in acc.Scalars("losses/X11/loss")]
    assert loss == [(20, 5.5), (40, 15.5), (50, 23.0)]  # means of 1..10, 11..20 and 21..25
    assert [e.value for e in acc.Scalars("charts/X11/q_mean")] == [-5.5, -15.5, -23.0]
    assert "charts/X11/per_beta" not in acc.Tags()["scalars"]  # PER off: no beta to plot
