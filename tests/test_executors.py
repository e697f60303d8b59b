"""Run-set executors: local processes and Ray give the same results; finished runs are skipped."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce import RunSpec, execute
from sb3_tsc.reproduce.backends import make_backend

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "experiments" / "configs"


def tiny_sweep() -> list[RunSpec]:
    """Two short controller runs; the second also needs the first, to exercise ordering."""
    mp = RunSpec("sweep/max-pressure", "controller", {"controller": "max-pressure", "seconds": 400.0, "seed": 3})
    ft = RunSpec("sweep/fixed-time", "controller", {"controller": "fixed-time", "seconds": 400.0, "seed": 3}, needs=(mp.key,))
    return [mp, ft]


def summaries(root: Path) -> dict[str, dict]:
    out = {}
    for run in tiny_sweep():
        data = json.loads((root / run.key / "summary.json").read_text())
        out[run.key] = {k: v for k, v in data.items() if isinstance(v, (int, float)) and "wall" not in k}
    return out


@pytest.fixture(scope="module")
def local_results(tmp_path_factory):
    root = tmp_path_factory.mktemp("local")
    status = execute(tiny_sweep(), root, CONFIGS, workers=2, echo=False)
    assert status == {"sweep/max-pressure": "finished", "sweep/fixed-time": "finished"}
    return root


def test_a_finished_run_records_the_code_that_made_it(local_results):
    import subprocess

    import sb3_tsc

    code = json.loads((local_results / "sweep/max-pressure/run.json").read_text())["code"]
    assert code["sb3_tsc"] == sb3_tsc.__version__
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True)
    if head.returncode != 0:
        assert code["commit"] is None and code["modified"] is None  # not a git checkout
    else:
        assert code["commit"] == head.stdout.strip()
        assert isinstance(code["modified"], bool)


def test_the_code_recorded_is_the_code_the_run_started_with(tmp_path, monkeypatch):
    import sb3_tsc.reproduce.executor as executor

    ran = []  # a commit made while the run runs must not be recorded as the run's code
    monkeypatch.setattr(executor, "code_version", lambda: {"commit": "after" if ran else "before"})
    real_evaluate = executor.evaluate
    monkeypatch.setattr(executor, "evaluate", lambda *args, **kwargs: ran.append(1) or real_evaluate(*args, **kwargs))
    run = tiny_sweep()[0]
    executor.execute_run(run, str(tmp_path), str(CONFIGS))
    assert ran and json.loads((tmp_path / run.key / "run.json").read_text())["code"] == {"commit": "before"}


def test_ray_runs_the_sweep_like_local_processes(local_results, tmp_path):
    import ray  # the [ray] extra, which the test command installs

    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR")
    try:
        bad = RunSpec("sweep/broken", "controller", {"controller": "no-such-controller", "seconds": 400.0, "seed": 3})
        status = execute([*tiny_sweep(), bad], tmp_path, CONFIGS, echo=False, executor="ray")
        assert status["sweep/max-pressure"] == "finished"
        assert status["sweep/fixed-time"] == "finished"
        # a failed run is reported with its own error, not Ray's wrapper, and the others finish
        assert status["sweep/broken"].startswith("failed: unknown controller 'no-such-controller'")
        assert json.loads((tmp_path / "sweep/broken/run.json").read_text())["status"] == "failed"
        # same seeds, same SUMO: every metric equals the local run's
        assert summaries(tmp_path) == summaries(local_results)
        again = execute(tiny_sweep(), tmp_path, CONFIGS, echo=False, executor="ray")
        assert set(again.values()) == {"skipped (finished)"}
    finally:
        ray.shutdown()


def test_unknown_executor_and_stray_address_are_config_errors():
    with pytest.raises(ConfigError, match="unknown executor 'slurm'"):
        make_backend("slurm")
    with pytest.raises(ConfigError, match="--address is for --executor ray"):
        make_backend("local", address="auto")


def _finished_training(root: Path, learning_rate: float) -> tuple[RunSpec, RunSpec]:
    """A finished training run folder (as the executor leaves it) and a finished evaluation of it."""
    from sb3_tsc.reproduce.executor import run_config

    train = RunSpec("t/train", "train", {"config": "tuned", "scheme": "idql", "seed": 0, "episodes": 1, "episode_s": 600.0})
    folder = root / train.key
    folder.mkdir(parents=True)
    saved = run_config(train, root, CONFIGS).with_overrides(learner={"learning_rate": learning_rate}).to_dict()
    (folder / "config.json").write_text(json.dumps({"train": saved}))
    (folder / "run.json").write_text(json.dumps({"status": "finished", "kind": "train", "params": train.params}))
    test = RunSpec("t/test", "evaluate", {"checkpoint": train.key, "seconds": 600.0, "seed": 0}, (train.key,))
    (root / test.key).mkdir(parents=True)
    (root / test.key / "run.json").write_text(json.dumps({"status": "finished", "kind": "evaluate", "params": test.params}))
    return train, test


def test_a_training_made_with_an_edited_config_is_not_taken_for_finished(tmp_path):
    from sb3_tsc.reproduce.executor import Schedule, run_config, run_status

    same = run_config(RunSpec("x", "train", {"config": "tuned", "scheme": "idql", "seed": 0, "episodes": 1, "episode_s": 600.0}), tmp_path, CONFIGS)
    train, test = _finished_training(tmp_path / "same", same.learner.learning_rate)
    assert run_status(tmp_path / "same", train, CONFIGS) == "finished"
    schedule = Schedule([train, test], tmp_path / "same", echo=False, configs_dir=CONFIGS)
    assert not schedule.pending
    train, test = _finished_training(tmp_path / "edited", same.learner.learning_rate * 2)
    with pytest.raises(ConfigError, match=r"tuned\.toml gives now \(learner\)"):
        run_status(tmp_path / "edited", train, CONFIGS)


def test_the_runs_needing_a_rerun_run_again(tmp_path):
    from sb3_tsc.reproduce.executor import Schedule
    from sb3_tsc.runner import load_config

    # the settings tuned.toml gives: an interrupted training made with others is refused (it would resume with them)
    train, test = _finished_training(tmp_path, load_config(CONFIGS / "tuned.toml").learner.learning_rate)
    (tmp_path / train.key / "run.json").unlink()  # the training is to run again
    schedule = Schedule([train, test], tmp_path, echo=False, configs_dir=CONFIGS)
    assert set(schedule.pending) == {train.key, test.key}


def test_an_evaluation_whose_activations_are_not_on_disk_runs_again(tmp_path):
    """The t-SNE evaluations' activations are not committed: in a fresh clone they run again."""
    from sb3_tsc.reproduce.executor import run_status

    run = RunSpec("tsne/s2r2l", "evaluate", {"checkpoint": "t/train", "seconds": 600.0, "seed": 0, "record_activations": True})
    (tmp_path / run.key).mkdir(parents=True)
    (tmp_path / run.key / "run.json").write_text(json.dumps({"status": "finished", "kind": "evaluate", "params": run.params}))
    assert run_status(tmp_path, run) is None
    (tmp_path / run.key / "activations.npz").write_bytes(b"")
    assert run_status(tmp_path, run) == "finished"
