"""Run folders and checkpoints survive kills, concurrent runs and crafted files (mostly on the fake
env: no SUMO). Kills are real (SIGKILL of a child process) or simulated by an exception raised
at the moment a kill would stop the run."""

from __future__ import annotations

import base64
import json
import os
import pickle
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch as th
from fake_env import FakeSignalEnv

from sb3_tsc.errors import CheckpointError, ConfigError, OutputError, ScenarioError
from sb3_tsc.runner import EnvFactory, ScenarioConfig, TrainConfig, checkpoint_config, evaluate, train
from sb3_tsc.runner import state_codec
from sb3_tsc.runner.checkpoint import latest_checkpoint, load_learners, load_runner_state, load_weights
from sb3_tsc.runner.folders import folder_run, run_folder
from sb3_tsc.runner.training import train_or_continue
from sb3_tsc.runner.validation import Validator

ROOT = Path(__file__).resolve().parents[1]
RUN = [sys.executable, str(ROOT / "experiments" / "run.py")]
FAKE = EnvFactory(env_class=FakeSignalEnv, warmup_controller=None)
COMMITTED = ROOT / "results" / "literal" / "short_training" / "idql" / "train"


def config(**changes) -> TrainConfig:
    settings = dict(scheme="idql", episodes=2, seed=1, env={"episode_s": 400.0})
    learner = {"learning_starts": 4, "train_freq": 2, "batch_size": 4, "buffer_size": 100, **changes.pop("learner", {})}
    return TrainConfig().with_overrides(**{**settings, **changes}, learner=learner)


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*RUN, *args], capture_output=True, text=True, cwd=ROOT, timeout=600)


def one_line_exit_2(proc: subprocess.CompletedProcess, message: str) -> None:
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and message in lines[0], proc.stderr


@pytest.fixture(scope="module")
def training(tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("runs") / "training"
    train(config(), run, progress=False, echo=False, factory=FAKE)
    return run


class Killed(BaseException):
    """Stands for SIGKILL: nothing of the run's own clean-up may count on it being caught."""


class MakesDir:
    """Unpickling this makes a folder: the proof that a file was unpickled."""

    def __init__(self, path: Path) -> None:
        self.path = str(path)

    def __reduce__(self):
        return os.mkdir, (self.path,)


STALLING_EVALUATION = """
import sys, time
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from fake_env import FakeSignalEnv
from sb3_tsc.runner import EnvFactory, checkpoint_config, evaluate

class Stalls(FakeSignalEnv):
    def step(self, actions):
        if self.steps == 5:
            Path(sys.argv[4]).touch()
            time.sleep(600)
        return super().step(actions)

evaluate(checkpoint_config(sys.argv[2], env={"episode_s": 400.0, "seed": 7}), sys.argv[3], progress=False, overwrite=True,
         factory=EnvFactory(env_class=Stalls, warmup_controller=None))
"""


def killed_overwrite(training: Path, out: Path, tmp_path: Path) -> int:
    """Start ``evaluate --overwrite`` into ``out`` in a child, SIGKILL it mid-episode; return its pid."""
    marker = tmp_path / "stalled"
    child = subprocess.Popen([sys.executable, "-c", STALLING_EVALUATION, str(ROOT / "tests"), str(training), str(out), str(marker)], cwd=ROOT)
    deadline = time.time() + 300
    while not marker.exists() and child.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    assert marker.exists(), "the evaluation never reached its stalling step"
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    return child.pid


def test_a_killed_overwrite_gives_the_old_run_back_to_the_next_run(tmp_path, training):
    out = tmp_path / "evaluation"
    evaluate(checkpoint_config(training, env={"episode_s": 400.0}), out, progress=False, factory=FAKE)
    before = snapshot(out)
    killed_overwrite(training, out, tmp_path)
    assert (tmp_path / ".evaluation.replaced").is_dir() and folder_run(out) == ("evaluation", "running")
    # the next overwrite fails: the old run must come back, not the killed one's half
    broken = EnvFactory(env_class=FailsAtReset, warmup_controller=None)
    with pytest.raises(ScenarioError, match="cut short"):
        evaluate(checkpoint_config(training, env={"episode_s": 400.0, "seed": 3}), out, progress=False, overwrite=True, factory=broken)
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["evaluation", "stalled"]


def test_a_run_into_the_folder_after_a_killed_overwrite_restores_the_old_run_first(tmp_path, training):
    out = tmp_path / "evaluation"
    evaluate(checkpoint_config(training, env={"episode_s": 400.0}), out, progress=False, factory=FAKE)
    before = snapshot(out)
    killed_overwrite(training, out, tmp_path)
    stale = (tmp_path / ".evaluation.lock").read_text().strip()  # the dead run's file; its lock went with the process
    with pytest.raises(OutputError, match="already holds a finished evaluation run"):
        train(config(), out, progress=False, echo=False, factory=FAKE)
    assert snapshot(out) == before and not (tmp_path / ".evaluation.replaced").exists()
    assert stale.isdigit() and sorted(p.name for p in tmp_path.iterdir()) == ["evaluation", "stalled"]


def test_an_overwrite_killed_after_it_finished_keeps_the_new_run(tmp_path, training):
    out, old = tmp_path / "evaluation", tmp_path / ".evaluation.replaced"
    evaluate(checkpoint_config(training, env={"episode_s": 400.0, "seed": 7}), out, progress=False, factory=FAKE)
    evaluate(checkpoint_config(training, env={"episode_s": 400.0, "seed": 0}), old, progress=False, factory=FAKE)
    new = snapshot(out)  # as a kill between the new run's finish and the removal of the old one leaves them
    with pytest.raises(OutputError, match="already holds a finished evaluation run"):
        evaluate(checkpoint_config(training, env={"episode_s": 400.0}), out, progress=False, factory=FAKE)
    assert snapshot(out) == new and not old.exists()


def test_overwrite_never_replaces_a_training(tmp_path, training):
    run = tmp_path / "training"
    shutil.copytree(training, run)
    before = snapshot(run)
    proc = cli("evaluate", "--checkpoint", str(COMMITTED), "--seconds", "400", "--overwrite", "--out", str(run), "--no-progress")
    one_line_exit_2(proc, f"'{run}' holds a training run; trainings are never replaced: choose another --out")
    assert snapshot(run) == before


def test_a_second_run_into_a_folder_in_use_is_refused(tmp_path, training):
    out = tmp_path / "busy"
    with run_folder(out, "evaluation"):
        before = snapshot(out)
        message = rf"'{out}' is in use by another run \(pid {os.getpid()}\); wait for it or choose another --out"
        with pytest.raises(OutputError, match=message):
            evaluate(checkpoint_config(training, env={"episode_s": 400.0}), out, progress=False, factory=FAKE)
        with pytest.raises(OutputError, match=message):
            train(config(), out, progress=False, echo=False, factory=FAKE)
        proc = cli("evaluate", "--checkpoint", str(COMMITTED), "--seconds", "400", "--out", str(out), "--no-progress")
        one_line_exit_2(proc, f"'{out}' is in use by another run (pid {os.getpid()}); wait for it or choose another --out")
        assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["busy"]  # the lock file goes with its run
    evaluate(checkpoint_config(training, env={"episode_s": 400.0}), out, progress=False, factory=FAKE, overwrite=True)
    assert folder_run(out) == ("evaluation", "finished")


def always_better(self, learners, episodes_done):
    """A validation that improves every time (so every one is kept as the best)."""
    return {"val_avg_delay_s": 1.0, "val_trip_delay_s": 100.0 - episodes_done, "val_queue_veh": 1.0, "val_throughput_veh_h": 1.0}


@pytest.mark.parametrize("episodes,lost", [(1, "no best/ at all"), (2, "best/ of an earlier episode")])
def test_best_follows_the_runner_state_after_a_kill_before_its_copy(tmp_path, monkeypatch, episodes, lost):
    monkeypatch.setattr(Validator, "run", always_better)
    keep = Validator.keep_best

    def killed_at_the_last(self, checkpoint):
        if checkpoint.name == f"episode-{episodes:04d}":
            raise Killed()
        keep(self, checkpoint)

    monkeypatch.setattr(Validator, "keep_best", killed_at_the_last)
    run = tmp_path / "run"
    with pytest.raises(Killed):
        train(config(episodes=episodes, validation_every=1), run, progress=False, echo=False, factory=FAKE)
    state = load_runner_state(latest_checkpoint(run))
    assert state["best_validation"]["episodes_done"] == episodes
    assert (run / "best").is_dir() == (episodes > 1), lost
    monkeypatch.setattr(Validator, "keep_best", keep)
    assert train(None, run, resume=True, progress=False, echo=False, factory=FAKE) == []
    assert json.loads((run / "best" / "best.json").read_text()) == state["best_validation"]
    assert snapshot(run / "best" / "learners") == snapshot(latest_checkpoint(run) / "learners")
    assert folder_run(run) == ("training", "finished")


class FailsAtReset(FakeSignalEnv):
    def reset(self, seed=None, options=None):
        raise ScenarioError("the .sumocfg is cut short; fix the file")


def test_a_training_that_failed_before_its_first_checkpoint_is_started_again(tmp_path):
    run = tmp_path / "run"
    with pytest.raises(ScenarioError):
        train(config(seed=5), run, progress=False, echo=False, factory=EnvFactory(env_class=FailsAtReset, warmup_controller=None))
    assert folder_run(run) == ("training", "failed") and latest_checkpoint(run) is None
    with pytest.raises(ConfigError, match="no checkpoint to resume .*train into it without --resume") as caught:
        train(None, run, resume=True, progress=False, echo=False, factory=FAKE)
    assert "pass --resume" not in str(caught.value)
    summaries = train(config(seed=6), run, progress=False, echo=False, factory=FAKE)
    assert [s["episode"] for s in summaries] == [0, 1] and folder_run(run) == ("training", "finished")
    assert json.loads((run / "config.json").read_text())["train"]["seed"] == 6
    assert (run / "episodes.csv").read_text().count("\n") == 3  # header and the two episodes of this run


class FailsInSecondEpisode(FakeSignalEnv):
    def reset(self, seed=None, options=None):
        if FailsInSecondEpisode.resets == 1:
            raise Killed()
        FailsInSecondEpisode.resets += 1
        return super().reset(seed=seed, options=options)


def test_the_main_job_continues_its_own_training(tmp_path):
    FailsInSecondEpisode.resets = 0
    run = tmp_path / "main" / "train"
    with pytest.raises(Killed):  # in this process: the fake's count of resets is this process's
        train(config(pipelined=False), run, progress=False, echo=False, factory=EnvFactory(env_class=FailsInSecondEpisode, warmup_controller=None))
    assert latest_checkpoint(run).name == "episode-0001"
    with pytest.raises(OutputError, match="holds a training of other settings"):
        train_or_continue(config(seed=2, pipelined=False), run, progress=False, factory=FAKE)
    summaries = train_or_continue(config(pipelined=False), run, progress=False, factory=FAKE)
    assert [s["episode"] for s in summaries] == [1] and latest_checkpoint(run).name == "episode-0002"
    assert train_or_continue(config(pipelined=False), run, progress=False, factory=FAKE) == []  # finished: the job goes on to its evaluations


def copied_checkpoint(training: Path, tmp_path: Path) -> tuple[Path, Path]:
    run = tmp_path / "copy"
    shutil.copytree(training, run)
    return run, latest_checkpoint(run)


def test_damaged_runner_states_and_pointers_are_one_line_errors(tmp_path, training):
    run, ckpt = copied_checkpoint(training, tmp_path)
    state = json.loads((ckpt / "runner_state.json").read_text())
    (ckpt / "runner_state.json").write_text(json.dumps({**state, "config": "s2r2l"}))
    with pytest.raises(CheckpointError, match="is not a runner state of sb3-tsc"):
        checkpoint_config(run)
    one_line_exit_2(cli("evaluate", "--checkpoint", str(run), "--out", str(tmp_path / "e")), "is not a runner state of sb3-tsc")
    (ckpt / "runner_state.json").write_text(json.dumps({**state, "random": {"__object__": "os.system", "fields": {}}}))
    with pytest.raises(CheckpointError, match="cannot be read"):
        load_runner_state(ckpt)
    (run / "checkpoints" / "LATEST").write_bytes(b"\x80\xff\x00\x9c junk")
    for args in (("evaluate", "--checkpoint", str(run), "--out", str(tmp_path / "e")), ("train", "--resume", str(run))):
        one_line_exit_2(cli(*args), "LATEST' does not name a checkpoint")
    bad = tmp_path / "threads.toml"
    bad.write_text("torch_threads = 0\n")
    one_line_exit_2(cli("train", "--config", str(bad), "--out", str(tmp_path / "t")), "torch_threads")
    assert not (tmp_path / "t").exists()


def test_crafted_files_run_no_code_on_evaluation(tmp_path, training):
    run, ckpt = copied_checkpoint(training, tmp_path)
    marker = tmp_path / "code-ran"
    zip_path = ckpt / "learners" / "a.zip"
    with zipfile.ZipFile(zip_path) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(entries["data"])
    data["note"] = {":type:": "<class 'object'>", ":serialized:": base64.b64encode(pickle.dumps(MakesDir(marker))).decode()}
    entries["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(zip_path, "w") as archive:
        for name, content in entries.items():
            archive.writestr(name, content)
    summary = evaluate(checkpoint_config(run, env={"episode_s": 400.0}), tmp_path / "e", progress=False, factory=FAKE)
    assert summary["control_steps"] == 20 and not marker.exists()
    for name in ("runner_state.json", "runner_state.npz"):
        (ckpt / name).unlink()
    (ckpt / "runner_state.pkl").write_bytes(pickle.dumps(MakesDir(marker)))
    with pytest.raises(CheckpointError, match=r"old format .*python -m sb3_tsc.runner.checkpoint convert"):
        evaluate(checkpoint_config(run, env={"episode_s": 400.0}), tmp_path / "e2", progress=False, factory=FAKE)
    assert not marker.exists()


def same(a, b) -> bool:
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
    if isinstance(a, th.Tensor):
        return a.dtype == b.dtype and th.equal(a, b)
    if hasattr(a, "__dict__") and not type(a).__module__.startswith("gymnasium"):
        return same(vars(a), vars(b))
    return a == b


def test_runner_states_keep_every_value_and_type(tmp_path):
    from sb3_tsc.learners import LockstepPPO, PPOConfig, make_ppo
    from fake_env import AGENTS

    env = FakeSignalEnv(None, None)
    agent = LockstepPPO(make_ppo(env.observation_space("a"), env.action_space("a"), PPOConfig(n_steps=4, batch_size=2), seed=0))
    obs = np.array([1.0, 0.5, 0.0], np.float32)
    for t in range(3):
        agent.store(obs, t % 2, 0.25, -0.7, 1.0, obs, False, had_choice=True, decision=t < 2)  # two decisions stored, one open
    state = {
        "random": {"numpy": np.random.get_state(), "torch": th.get_rng_state(), "python": __import__("random").getstate()},
        "space": np.random.default_rng(3).bit_generator.state, "agents": AGENTS, "odd": {1: (2.5, None), "__x": np.float32(0.1)},
        "best": {"val_trip_delay_s": float("nan")}, "rollouts": {"a": agent.state()},
    }  # fmt: skip
    text, arrays = state_codec.dump(state)
    back = state_codec.load(text, arrays)
    assert same({**state, "best": None}, {**back, "best": None}) and np.isnan(back["best"]["val_trip_delay_s"])
    stream = back["rollouts"]["a"][0]
    assert stream.buffer.pos == 2 and (stream.pending.action, stream.pending.reward, stream.pending.steps) == (0, 1.0, 1)
    (tmp_path / "a.npz").write_bytes(arrays)
    assert len(np.load(tmp_path / "a.npz", allow_pickle=False).files) > 3  # arrays only, nothing pickled
    with pytest.raises(TypeError):
        state_codec.dump({"model": agent})


@pytest.mark.parametrize("changes", [{}, {"learners": "shared", "scheme": "s2r2l", "agent_id_feature": True}, {"algorithm": "ppo", "ppo": {"n_steps": 8, "batch_size": 4}}])
def test_weights_alone_give_the_learners_sb3_load_gives(tmp_path, changes):
    cfg = config(episodes=1, **changes)
    train(cfg, tmp_path / "run", progress=False, echo=False, factory=FAKE)
    ckpt = latest_checkpoint(tmp_path / "run")
    env = FAKE.evaluation(cfg, None, cfg.env, tmp_path / "sumo")
    agents = list(env.unwrapped.possible_agents)
    names = ["shared"] if cfg.learners == "shared" else agents
    spaces = {n: (env.observation_space(agents[0] if n == "shared" else n), env.action_space(agents[0] if n == "shared" else n)) for n in names}
    start = (np.random.get_state(), th.get_rng_state())
    loaded = load_learners(ckpt, spaces, load_buffers=False)
    after_load = (np.random.get_state()[1].copy(), th.get_rng_state())
    np.random.set_state(start[0])
    th.set_rng_state(start[1])
    fresh = load_weights(ckpt, spaces, cfg)
    # the global generators end where SB3's load leaves them, so an evaluation draws the same numbers
    assert np.array_equal(np.random.get_state()[1], after_load[0]) and th.equal(th.get_rng_state(), after_load[1])
    for name in names:
        a, b = loaded[name].policy.state_dict(), fresh[name].policy.state_dict()
        assert a.keys() == b.keys() and all(th.equal(a[k], b[k]) for k in a)


def test_legacy_checkpoints_convert_once(tmp_path, training):
    run, ckpt = copied_checkpoint(training, tmp_path)
    state = load_runner_state(ckpt)
    for name in ("runner_state.json", "runner_state.npz"):
        (ckpt / name).unlink()
    (ckpt / "runner_state.pkl").write_bytes(pickle.dumps(state))
    with pytest.raises(CheckpointError, match="convert"):
        train(None, run, resume=True, episodes=3, progress=False, echo=False, factory=FAKE)
    proc = subprocess.run([sys.executable, "-m", "sb3_tsc.runner.checkpoint", "convert", str(tmp_path)], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0 and "1 checkpoint(s) converted" in proc.stdout, proc.stderr
    assert not (ckpt / "runner_state.pkl").exists() and same(load_runner_state(ckpt), state)
    assert [s["episode"] for s in train(None, run, resume=True, episodes=3, progress=False, echo=False, factory=FAKE)] == [2]


@pytest.mark.parametrize(
    "run,trip_delay_s,throughput",
    [("literal/short_training/idql/train", 166.62714412811386, 3996.0), ("sim_to_real/seed0/training/sim", 89.7333411903359, 4512.0)],
)
def test_committed_checkpoints_evaluate_as_before(tmp_path, run, trip_delay_s, throughput):
    """The numbers of a 900 s evaluation of the committed checkpoints as SB3's load gave them (each
    run's own drop rule: the literal run's 120 s limit, every vehicle kept in the PPO run)."""
    # the literal run saved no scenario: it was recorded at the grid's earlier default level
    scenario = ScenarioConfig(demand="test", reading="per_origin", demand_scale=2.0) if run.startswith("literal/") else None
    summary = evaluate(checkpoint_config(ROOT / "results" / run, scenario=scenario, env={"episode_s": 900.0}), tmp_path / "e", progress=False)
    assert summary["trip_delay_s"] == pytest.approx(trip_delay_s, rel=1e-12) and summary["throughput_veh_h"] == throughput


def test_evaluating_best_evaluates_the_best_learners_not_the_latest(tmp_path):
    run = tmp_path / "run"
    train(config(episodes=3, validation_every=1), run, progress=False, echo=False, factory=FAKE)
    best = json.loads((run / "best" / "best.json").read_text())
    assert snapshot(run / "best" / "learners") != snapshot(latest_checkpoint(run) / "learners")  # validation 1 was best
    # the same learners as an ordinary checkpoint folder: the latest one with best/'s learners in it
    kept = tmp_path / "copy" / "checkpoints" / "episode-0001"
    shutil.copytree(latest_checkpoint(run), kept)
    shutil.rmtree(kept / "learners")
    shutil.copytree(run / "best" / "learners", kept / "learners")
    summaries = {}
    for name, source in (("best", run / "best"), ("same", kept), ("latest", run)):
        cfg = checkpoint_config(source)
        summaries[name] = evaluate(cfg, tmp_path / name, progress=False, factory=FAKE)
        saved = json.loads((tmp_path / name / "config.json").read_text())
        summaries[name] = (saved["checkpoint"], saved["trained_episodes"], (tmp_path / name / "metrics.csv").read_text())
    assert summaries["best"][0] == str(run / "best") and summaries["best"][1] == best["episodes_done"]
    assert summaries["best"][2] == summaries["same"][2]  # the learners of the checkpoint best/ was copied from
    assert summaries["latest"][1] == 3
    (run / "best" / "best.json").unlink()
    proc = cli("evaluate", "--checkpoint", str(run / "best"), "--out", str(tmp_path / "x"))
    one_line_exit_2(proc, "holds no best learners")
