"""K simulation workers feeding one set of learners: streams kept apart, seeds and schedules kept."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest

from sb3_tsc.errors import ConfigError
from sb3_tsc.runner import EnvFactory, train
from sb3_tsc.runner.checkpoint import latest_checkpoint
from sb3_tsc.runner.config import load_config

ROOT = Path(__file__).resolve().parents[1]
CONTROL_STEPS = 10  # 50 s after the 300 s warm-up


def small_config(**changes):
    config = load_config(ROOT / "experiments" / "configs" / "tuned.toml")
    settings = dict(
        scheme="s2r2l",
        episodes=2,
        seed=5,
        save_replay_buffers=True,
        env={"episode_s": 350.0},
        # every control step stored, so that a stream can be replayed step by step below
        learner={"learning_starts": 4, "train_freq": 3, "batch_size": 4, "decisions": "every_step"},
    )
    return config.with_overrides(**{**settings, **changes})


@pytest.fixture(scope="module")
def two_worker_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("k2") / "run"
    summaries = train(small_config(sim_workers=2), run, progress=False, echo=False)
    buffers = {}
    for path in sorted((latest_checkpoint(run) / "buffers").glob("*.pkl")):
        with path.open("rb") as f:
            buffers[path.stem] = pickle.load(f)
    return run, summaries, buffers


@pytest.fixture(scope="module")
def one_worker_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("k1") / "run"
    return run, train(small_config(), run, progress=False, echo=False)


def test_each_worker_runs_the_episode_seed_of_a_single_process_run(two_worker_run, one_worker_run):
    _run, summaries, _buffers = two_worker_run
    _single, single_summaries = one_worker_run
    assert [s["episode"] for s in summaries] == [0, 1]
    assert [s["sumo_seed"] for s in summaries] == [s["sumo_seed"] for s in single_summaries]
    assert len(set(s["sumo_seed"] for s in summaries)) == 2


def test_schedules_count_transitions_as_with_one_worker(two_worker_run, one_worker_run, tmp_path):
    run, _summaries, buffers = two_worker_run
    from sb3_tsc.runner.checkpoint import load_learners

    # 2 episodes x 10 control steps = 20 transitions per agent; learning at t = 6, 9, 12, 15, 18
    assert all(b.n_envs == 2 and [s.size() for s in b.buffers] == [CONTROL_STEPS, CONTROL_STEPS] for b in buffers.values())
    spaces = EnvFactory().training(small_config(), tmp_path).spaces()
    learners = load_learners(latest_checkpoint(run), spaces, load_buffers=False)
    assert {m.num_timesteps for m in learners.values()} == {20}
    assert {m.learning_steps for m in learners.values()} == {5}
    # the same run with one simulation learns exactly as often
    single, _ = one_worker_run
    one = load_learners(latest_checkpoint(single), spaces, load_buffers=False)
    assert {m.learning_steps for m in one.values()} == {5}
    assert {m.exploration_rate for m in one.values()} == {m.exploration_rate for m in learners.values()}


@pytest.mark.parametrize("stream", [0, 1])
def test_a_stream_replays_exactly_in_a_fresh_env(two_worker_run, tmp_path, stream):
    """Driving a fresh env of that episode with the stored actions gives the stored observations
    and rewards: every transition sits in its own worker's stream, beside the action taken on it."""
    _run, _summaries, buffers = two_worker_run
    stack = EnvFactory().training(small_config(), tmp_path, first_episode=stream)
    base, env = stack.base, stack.top
    obs, _ = env.reset()
    try:
        for t in range(CONTROL_STEPS):
            for a in base.possible_agents:
                np.testing.assert_array_equal(buffers[a].buffers[stream].observations[t, 0], obs[a])
            actions = {a: int(buffers[a].buffers[stream].actions[t, 0, 0]) for a in base.possible_agents}
            obs, rewards, _terms, _truncs, _ = env.step(actions)
            for a in base.possible_agents:
                stored = buffers[a].buffers[stream]
                np.testing.assert_allclose(stored.rewards[t, 0], rewards[a], rtol=1e-6)
                np.testing.assert_array_equal(stored.next_observations[t, 0], obs[a])
        assert not base.agents
    finally:
        env.close()


def test_bad_worker_settings_are_config_errors():
    with pytest.raises(ConfigError, match="not a multiple of sim_workers=2"):
        small_config(episodes=3, sim_workers=2)
    with pytest.raises(ConfigError, match="independent learners only"):
        small_config(learners="shared", sim_workers=2)
    with pytest.raises(ConfigError, match="must be at least 1"):
        small_config(sim_workers=0)


def test_workers_store_one_transition_per_decision(tmp_path):
    run = tmp_path / "run"
    config = small_config(sim_workers=2)
    config = config.with_overrides(learner={"decisions": "choice_points"})
    train(config, run, progress=False, echo=False)
    for path in sorted((latest_checkpoint(run) / "buffers").glob("*.pkl")):
        with path.open("rb") as f:
            streams = pickle.load(f).buffers
        for stream in streams:
            n = stream.size()
            steps = stream.durations[:n, 0]
            # decisions only: no more transitions than control steps, together no more steps than
            # the episode's 10, and the episode's end closes the last one
            assert 1 <= n <= CONTROL_STEPS and steps.sum() <= CONTROL_STEPS and stream.dones[n - 1, 0] == 1


def test_one_pipelined_simulation_runs_in_its_own_process_and_learns_as_often(one_worker_run, tmp_path):
    """Pipelined (the default) one simulation runs in a worker process, SUMO working in
    workers/0/; in the learners' process otherwise. Either way the same seeds and schedules."""
    from sb3_tsc.runner.checkpoint import load_learners

    run, summaries = one_worker_run
    assert small_config().pipelined and (run / "workers" / "0" / "sumo").is_dir() and not (run / "sumo").exists()
    in_process = tmp_path / "in-process"
    sequential = train(small_config(pipelined=False), in_process, progress=False, echo=False)
    assert (in_process / "sumo").is_dir() and not (in_process / "workers").exists()
    assert [s["sumo_seed"] for s in sequential] == [s["sumo_seed"] for s in summaries]
    spaces = EnvFactory().training(small_config(), tmp_path / "spaces").spaces()
    for folder in (run, in_process):
        learners = load_learners(latest_checkpoint(folder), spaces, load_buffers=False)
        assert {m.num_timesteps for m in learners.values()} == {20} and {m.learning_steps for m in learners.values()} == {5}


def test_a_saved_configuration_without_the_pipelined_setting_resumes_as_it_trained():
    from sb3_tsc.runner import TrainConfig

    saved = small_config().to_dict()
    del saved["pipelined"]
    assert TrainConfig.from_saved(saved).pipelined is False  # one simulation in the learners' process
    assert TrainConfig.from_saved({**saved, "sim_workers": 2}).pipelined is True  # K workers always overlapped
    assert TrainConfig.from_saved({**saved, "pipelined": False, "sim_workers": 2}).pipelined is False
    assert TrainConfig.from_dict(saved).pipelined is True  # a new run: the default
