"""The recheck of an evaluation folder: a rerun from its own config.json, compared number by number."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from sb3_tsc.env import EnvConfig
from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce.recheck import Difference, compare_metrics, compare_summaries, locate_checkpoint, main, recheck, recorded_code, rerun_config
from sb3_tsc.runner import EvalConfig, ScenarioConfig, evaluate

ROOT = Path(__file__).resolve().parents[1]
COMMAND = [sys.executable, "-m", "sb3_tsc.reproduce.recheck"]


@pytest.fixture(scope="module")
def made(tmp_path_factory) -> Path:
    """A short Max Pressure evaluation (300 s, 100 s of them warm-up) as run.py evaluate makes it."""
    folder = tmp_path_factory.mktemp("recheck") / "max-pressure"
    config = EvalConfig(env=EnvConfig(episode_s=300.0, warmup_s=100.0, seed=5), scenario=ScenarioConfig(demand="test"), controller="max-pressure")
    evaluate(config, folder, progress=False)
    return folder


@pytest.fixture
def copy(made, tmp_path) -> Path:
    """A copy of the evaluation folder to change."""
    target = tmp_path / "copy"
    shutil.copytree(made, target, ignore=shutil.ignore_patterns("sumo"))
    return target


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*COMMAND, *args], capture_output=True, text=True, cwd=ROOT, timeout=300)


def run_main(capsys, *args: str) -> tuple[int, str, str]:
    """The command in this process (a fresh interpreter per call would import torch each time)."""
    try:
        code = main(list(args))
    except SystemExit as exc:  # the parser's own errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_an_unchanged_folder_is_identical(copy):
    assert recheck(copy) == []


def test_a_changed_summary_number_is_named(copy):
    summary = json.loads((copy / "summary.json").read_text())
    summary["mean_queue_veh"] += 1.0
    (copy / "summary.json").write_text(json.dumps(summary))
    differences = recheck(copy)
    assert len(differences) == 1
    d = differences[0]
    assert (d.file, d.key, d.row, d.new) == ("summary.json", "mean_queue_veh", None, summary["mean_queue_veh"] - 1.0)
    assert d.committed == summary["mean_queue_veh"]


def change_cell(folder: Path, row: int, column: str, value: str) -> str:
    """Write ``value`` into data row ``row`` (1: the first) of ``column``; return the old text."""
    with (folder / "metrics.csv").open(newline="") as f:
        rows = list(csv.reader(f))
    at = rows[0].index(column)
    old, rows[row][at] = rows[row][at], value
    with (folder / "metrics.csv").open("w", newline="") as f:
        csv.writer(f).writerows(rows)
    return old


def test_a_changed_metrics_cell_is_named_by_the_command(copy):
    old = change_cell(copy, 7, "queue_veh", "12345.5")
    proc = run_cli(str(copy))
    assert proc.returncode == 1, proc.stderr
    assert "run.json names no commit" in proc.stdout
    assert f"metrics.csv column 'queue_veh', row 7 (time_s " in proc.stdout
    assert f"committed 12345.5, new {float(old)!r}" in proc.stdout
    assert "1 value(s) differ" in proc.stdout


def test_the_command_says_identical_and_prints_the_recorded_commit(copy, capsys):
    code = {"sb3_tsc": "0.1.0", "commit": "0123456789abcdef0123456789abcdef01234567", "modified": False}
    (copy / "run.json").write_text(json.dumps({"status": "finished", "kind": "controller", "params": {}, "code": code}))
    exit_code, out, err = run_main(capsys, str(copy))
    assert exit_code == 0, out + err
    assert "made by commit 0123456789abcdef0123456789abcdef01234567 (tree unmodified)" in out
    assert "identical" in out
    assert recorded_code(copy) == {"commit": code["commit"], "modified": False}


def test_unusable_folders_are_one_line_errors(tmp_path, made, capsys):
    training = tmp_path / "training"
    training.mkdir()
    for name in ("summary.json", "metrics.csv"):
        shutil.copy(made / name, training / name)
    (training / "config.json").write_text(json.dumps({"train": {}}))
    unfinished = tmp_path / "unfinished"
    unfinished.mkdir()
    shutil.copy(made / "config.json", unfinished / "config.json")
    cases = ((tmp_path / "nowhere", "holds no config.json"), (training, "not an evaluation"), (unfinished, "did not finish"))
    for folder, words in cases:
        exit_code, out, err = run_main(capsys, str(made), str(folder))
        assert exit_code == 2 and out == "" and "Traceback" not in err  # refused before any rerun
        assert len(err.strip().splitlines()) == 1 and words in err
    exit_code, _out, err = run_main(capsys)
    assert exit_code == 2 and len(err.strip().splitlines()) == 1


def test_comparisons_by_hand(tmp_path):
    assert compare_summaries({"a": 1, "b": {"c": float("nan")}}, {"a": 1, "b": {"c": float("nan")}}) == []
    found = compare_summaries({"a": 1, "t": {"X11": {"q": 2.0}}}, {"a": 1, "t": {"X11": {"q": 2.5}}, "z": 0})
    assert found == [Difference("summary.json", "t.X11.q", None, 2.0, 2.5), Difference("summary.json", "z", None, "missing", 0)]
    assert found[1].one_sided and not found[0].one_sided
    (tmp_path / "a.csv").write_text("time_s,q\n5,1.0\n10,2\n")
    (tmp_path / "b.csv").write_text("time_s,q\n5,1\n10,3\n15,4\n")
    assert compare_metrics(tmp_path / "a.csv", tmp_path / "b.csv") == [
        Difference("metrics.csv", "rows", None, 2, 3),
        Difference("metrics.csv", "q", 2, 2.0, 3.0, 10.0),
    ]


def test_a_checkpoint_saved_elsewhere_is_found_under_the_folders_parents(tmp_path):
    results = tmp_path / "results"
    checkpoint = results / "sim" / "training" / "checkpoints" / "episode-0004"
    checkpoint.mkdir(parents=True)
    folder = results / "sim" / "test"
    folder.mkdir()
    saved = "/elsewhere/results/sim/training/checkpoints/episode-0004"
    assert locate_checkpoint(saved, folder) == checkpoint.resolve()
    with pytest.raises(ConfigError, match="neither there nor under"):
        locate_checkpoint("/elsewhere/results/other/checkpoints/episode-0004", folder)


def test_the_rerun_config_is_the_saved_one(made):
    saved = json.loads((made / "config.json").read_text())["eval"]
    assert rerun_config(made).to_dict() == EvalConfig.from_dict(saved).to_dict()


def test_a_committed_calibration_run_rechecks_identically(tmp_path):
    """A committed result folder, rerun by today's code from its saved settings, gives the same
    numbers (Max Pressure, 20000 s of the light train demand: about 10 s)."""
    folder = ROOT / "results" / "calibration" / "per_origin" / "x0.75" / "seed2001"
    assert recorded_code(folder)["modified"] is False  # made by a committed, unmodified tree
    assert recheck(folder, out=tmp_path / "rerun") == []
