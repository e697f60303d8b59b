"""Run folders: a finished folder or one of another kind never changes without --overwrite, and an
overwrite that fails gives the old contents back (on the fake env: no SUMO)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from fake_env import FakeSignalEnv

from sb3_tsc.errors import ConfigError, OutputError
from sb3_tsc.runner import EnvFactory, EvalConfig, TrainConfig, checkpoint_config, evaluate, train
from sb3_tsc.runner.folders import STATE_FILE, folder_run, run_folder

FAKE = EnvFactory(env_class=FakeSignalEnv, warmup_controller=None)


class BrokenEnv(FakeSignalEnv):
    """Fails in the middle of its episode, as SUMO stopping would."""

    def step(self, actions):
        if self.steps == 5:
            raise OutputError("the disk is full")
        return super().step(actions)


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def training_config() -> TrainConfig:
    return TrainConfig().with_overrides(
        scheme="idql", episodes=2, seed=1, env={"episode_s": 400.0},
        learner={"learning_starts": 4, "train_freq": 2, "batch_size": 4, "buffer_size": 100},
    )  # fmt: skip


@pytest.fixture(scope="module")
def finished_training(tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("runs") / "training"
    train(training_config(), run, progress=False, echo=False, factory=FAKE)
    return run


@pytest.fixture
def evaluation_config(finished_training):
    """A greedy evaluation of the finished training's learners (the fake env runs no rule-based controller)."""

    def make(seed: int = 0) -> EvalConfig:
        return checkpoint_config(finished_training, env={"episode_s": 400.0, "seed": seed})

    return make


def test_runs_record_their_kind_and_state(tmp_path, finished_training, evaluation_config):
    assert folder_run(finished_training) == ("training", "finished")
    evaluate(evaluation_config(), tmp_path / "e", progress=False, factory=FAKE)
    assert json.loads((tmp_path / "e" / STATE_FILE).read_text()) == {"kind": "evaluation", "state": "finished"}
    with pytest.raises(OutputError):
        evaluate(evaluation_config(), tmp_path / "failed", progress=False, factory=EnvFactory(env_class=BrokenEnv, warmup_controller=None))
    assert folder_run(tmp_path / "failed") == ("evaluation", "failed")
    # a failed evaluation may be run again without --overwrite
    evaluate(evaluation_config(), tmp_path / "failed", progress=False, factory=FAKE)
    assert folder_run(tmp_path / "failed") == ("evaluation", "finished")


def test_folders_of_another_kind_or_finished_are_refused(tmp_path, finished_training, evaluation_config):
    before = snapshot(finished_training)
    with pytest.raises(OutputError, match="lies inside --out"):
        evaluate(evaluation_config(), finished_training, progress=False, factory=FAKE, overwrite=True)
    assert snapshot(finished_training) == before
    import shutil

    other = tmp_path / "other-training"
    shutil.copytree(finished_training, other)
    before = snapshot(other)
    for overwrite in (False, True):  # a training is never replaced, --overwrite or not
        with pytest.raises(OutputError, match="holds a training run; trainings are never replaced: choose another --out"):
            evaluate(evaluation_config(), other, progress=False, factory=FAKE, overwrite=overwrite)
    assert snapshot(other) == before
    done = tmp_path / "evaluation"
    evaluate(evaluation_config(), done, progress=False, factory=FAKE)
    kept = snapshot(done)
    with pytest.raises(OutputError, match="already holds a finished evaluation run; choose another --out"):
        train(training_config(), done, progress=False, echo=False, factory=FAKE)
    with pytest.raises(OutputError, match="already holds a finished evaluation run; choose another --out or pass --overwrite"):
        evaluate(evaluation_config(), done, progress=False, factory=FAKE)
    assert snapshot(done) == kept
    legacy = tmp_path / "legacy"  # written before run folders had a state file
    legacy.mkdir()
    (legacy / "summary.json").write_text("{}")
    assert folder_run(legacy) == ("evaluation", "finished")
    with pytest.raises(OutputError, match="finished evaluation"):
        evaluate(evaluation_config(), legacy, progress=False, factory=FAKE)


def test_a_failed_overwrite_gives_the_old_run_back(tmp_path, evaluation_config):
    out = tmp_path / "evaluation"
    evaluate(evaluation_config(0), out, progress=False, factory=FAKE)
    before = snapshot(out)
    broken = EnvFactory(env_class=BrokenEnv, warmup_controller=None)
    with pytest.raises(OutputError, match="disk is full"):
        evaluate(evaluation_config(7), out, progress=False, overwrite=True, factory=broken)
    assert snapshot(out) == before
    assert [p.name for p in tmp_path.iterdir()] == ["evaluation"]  # nothing left aside
    evaluate(evaluation_config(7), out, progress=False, overwrite=True, factory=FAKE)
    assert json.loads((out / "config.json").read_text())["env"]["seed"] == 7
    assert [p.name for p in tmp_path.iterdir()] == ["evaluation"]


def test_a_resume_never_shrinks_or_rewrites_a_run(tmp_path, finished_training):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(finished_training, run)
    config_before = (run / "config.json").read_bytes()
    with pytest.raises(ConfigError, match="has trained 2 episodes already; give --episodes 2 or more"):
        train(None, run, resume=True, episodes=1, progress=False, echo=False, factory=FAKE)
    assert (run / "config.json").read_bytes() == config_before
    assert train(None, run, resume=True, progress=False, echo=False, factory=FAKE) == []  # nothing left to train
    assert (run / "config.json").read_bytes() == config_before
    train(None, run, resume=True, episodes=3, progress=False, echo=False, factory=FAKE)
    assert json.loads((run / "config.json").read_text())["train"]["episodes"] == 3
    with pytest.raises(OutputError, match="pass --resume to continue it"):
        train(training_config(), run, progress=False, echo=False, factory=FAKE)


def test_a_folder_of_other_files_is_never_replaced(tmp_path, evaluation_config):
    mine = tmp_path / "my-notes"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    for overwrite in (False, True):
        with pytest.raises(OutputError, match="not a run of sb3-tsc"):
            evaluate(evaluation_config(), mine, progress=False, overwrite=overwrite, factory=FAKE)
    assert (mine / "notes.txt").read_text() == "keep me" and [p.name for p in mine.iterdir()] == ["notes.txt"]
    partial = tmp_path / "partial"  # what an older run that failed early left
    (partial / "sumo").mkdir(parents=True)
    assert folder_run(partial) == ("partial", "failed")
    evaluate(evaluation_config(), partial, progress=False, factory=FAKE)
    assert folder_run(partial) == ("evaluation", "finished")


def test_run_folder_refuses_a_file_and_unknown_state(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="is a file"):
        with run_folder(tmp_path / "file", "evaluation"):
            pass
    odd = tmp_path / "odd"
    odd.mkdir()
    (odd / STATE_FILE).write_text("not json")
    with pytest.raises(OutputError, match="not a run state file"):
        folder_run(odd)
