"""Training end to end: every scheme and both learner modes, files written, kill and resume."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RUN = [sys.executable, str(ROOT / "experiments" / "run.py")]


def cli(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([*RUN, *args], capture_output=True, text=True, cwd=ROOT, timeout=timeout)


@pytest.fixture(scope="module")
def quick_config(tmp_path_factory) -> Path:
    """The thesis configuration, learning from the 32nd control step so short runs learn."""
    text = (ROOT / "experiments" / "configs" / "thesis.toml").read_text()
    assert "learning_starts = 256" in text
    path = tmp_path_factory.mktemp("cfg") / "quick.toml"
    path.write_text(text.replace("learning_starts = 256", "learning_starts = 32"))
    return path


def episodes_csv(run: Path) -> list[dict[str, str]]:
    with (run / "episodes.csv").open() as f:
        return list(csv.DictReader(f))


def tb_tags(run: Path) -> set[str]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tags: set[str] = set()
    for events in (run / "tb").glob("events.out.tfevents.*"):
        acc = EventAccumulator(str(events))
        acc.Reload()
        tags |= set(acc.Tags()["scalars"])
    return tags


@pytest.mark.parametrize(
    "scheme,mode",
    [("idql", "independent"), ("s2rl", "independent"), ("s2r2l", "independent"), ("s2r2l", "shared")],
)
def test_two_episodes_write_checkpoints_tensorboard_and_csv(tmp_path, quick_config, scheme, mode):
    run = tmp_path / f"{scheme}-{mode}"
    args = ["train", "--config", str(quick_config), "--scheme", scheme, "--learners", mode, "--episodes", "2", "--seconds", "700", "--out", str(run), "--no-progress"]
    if mode == "shared":
        args.append("--agent-id")
    proc = cli(*args)
    assert proc.returncode == 0, proc.stderr
    assert "episode 2/2" in proc.stdout
    rows = episodes_csv(run)
    assert [r["episode"] for r in rows] == ["0", "1"]
    assert [int(r["global_step"]) for r in rows] == [80, 160]  # (700 - 300) / 5 control steps per episode
    assert float(rows[0]["epsilon"]) == pytest.approx(0.995**80)
    assert (run / "checkpoints" / "LATEST").read_text().strip() == "episode-0002"
    learners = sorted(p.stem for p in (run / "checkpoints" / "episode-0002" / "learners").glob("*.zip"))
    assert learners == (["shared"] if mode == "shared" else sorted(f"X{r}{c}" for r in range(1, 5) for c in range(1, 5)))
    saved = json.loads((run / "config.json").read_text())["train"]
    assert saved["scheme"] == scheme and saved["learners"] == mode and saved["env"]["episode_s"] == 700.0
    tags = tb_tags(run)
    for tag in ("episode/avg_delay_s", "episode/queue_veh", "episode/fuel_ml_s", "episode/throughput_veh_h", "episode/reward_sum"):
        assert tag in tags
    agent = "shared" if mode == "shared" else "X22"
    for tag in (f"losses/{agent}/loss", f"losses/{agent}/td_error_abs", f"charts/{agent}/q_mean", f"charts/{agent}/epsilon", f"charts/{agent}/per_beta"):
        assert tag in tags

    # greedy evaluation of the trained learners on the test demand
    ev = cli("evaluate", "--checkpoint", str(run), "--seconds", "500", "--max-green-s", "40", "--out", str(tmp_path / "eval"), "--no-progress")
    assert ev.returncode == 0, ev.stderr
    summary = json.loads((tmp_path / "eval" / "summary.json").read_text())
    config = json.loads((tmp_path / "eval" / "config.json").read_text())
    assert summary["controller"] == scheme and summary["control_steps"] == 40
    assert config["env"]["timing"]["max_green_s"] == 40.0 and config["trained_episodes"] == 2
    assert config["scenario"]["demand"] == "test"
    assert f"tensorboard --logdir {run}" in proc.stdout  # the run's own folder: its tb/ and nothing else

    if mode == "independent" and scheme == "idql":  # a checkpoint with a learner file gone says so
        (run / "checkpoints" / "episode-0002" / "learners" / "X23.zip").unlink()
        ev = cli("evaluate", "--checkpoint", str(run), "--seconds", "400", "--out", str(tmp_path / "eval2"), "--no-progress")
        assert ev.returncode == 2 and "lacks the learner file(s) learners/X23.zip" in ev.stderr, ev.stderr


# A 2-episode S2R2L training as the code wrote it before its runner was reorganised (SUMO 1.28.0,
# torch 2.13.0 CPU), with the settings of that time (gradients clipped at 10, dropout after the
# first layer, a transition every control step, learners one after another acting after learning in
# the simulation's process). The episode rows are exact: SUMO is deterministic
# and the learners' greedy choices do not move with rounding. The weights are compared to a
# tolerance: their last bits depend on the CPU's kernels (measured: 2.4e-7 of a tensor's norm
# between torch's AVX2 and default kernels), while a 0.1 % change of the learning rate moves them
# by 1e-4 of the norm. The fingerprints were recorded with ``weight_fingerprints`` below.
PINNED_VERSIONS = {"eclipse-sumo": "1.28.0", "torch": "2.13.0"}
PINNED_FINGERPRINTS = Path(__file__).resolve().parent / "data" / "pinned_training_fingerprints.json"
FINGERPRINT_TOLERANCE = 1e-5  # of each tensor's norm
PINNED_ROWS = [
    {"episode": "0", "sumo_seed": "1639907278", "mean_avg_delay_s": "60.34705992822791", "mean_queue_veh": "248.4",
     "mean_fuel_ml_s": "627.1967453433693", "throughput_veh_h": "6526.285714285714", "arrived": "1269", "dropped": "1936",
     "backlog_end": "1253", "reward_sum": "-15055.716666666665", "epsilon": "0.6696478204705641", "global_step": "80"},
    {"episode": "1", "sumo_seed": "1183472115", "mean_avg_delay_s": "79.57925428252187", "mean_queue_veh": "311.8375",
     "mean_fuel_ml_s": "680.0572199352208", "throughput_veh_h": "5857.714285714285", "arrived": "1139", "dropped": "2132",
     "backlog_end": "1269", "reward_sum": "-23950.749999999996", "epsilon": "0.44842820346097695", "global_step": "160"},
]  # fmt: skip
"""Training episodes read the fuel rate once a simulated minute: their fuel means are over those steps."""


def weight_fingerprints(run: Path) -> dict[str, list[float]]:
    """Per learner tensor: its norm, its sum and three fixed random-sign projections (float64).

    A change of the weights by a fraction f of a tensor's norm moves the projections by about f
    of that norm, whichever elements change.
    """
    import io
    import zipfile
    import zlib

    import numpy as np
    import torch

    prints: dict[str, list[float]] = {}
    checkpoint = run / "checkpoints" / (run / "checkpoints" / "LATEST").read_text().strip()
    for path in sorted((checkpoint / "learners").glob("*.zip")):
        state = torch.load(io.BytesIO(zipfile.ZipFile(path).read("policy.pth")), weights_only=True)
        for key, tensor in state.items():
            w = tensor.double().numpy().ravel()
            signs = np.random.default_rng(zlib.crc32(key.encode())).choice([-1.0, 1.0], size=(3, w.size))
            prints[f"{path.stem}/{key}"] = [float(np.linalg.norm(w)), float(w.sum()), *(float(v) for v in signs @ w)]
    return prints


def fingerprint_mismatches(got: dict[str, list[float]], pinned: dict[str, list[float]], tolerance: float) -> list[str]:
    """The tensors whose fingerprints differ from the pinned ones by more than ``tolerance`` of their norm."""
    if got.keys() != pinned.keys():
        return [f"tensors differ: {sorted(got.keys() ^ pinned.keys())[:4]}"]
    return [key for key, ref in pinned.items() if max(abs(a - b) for a, b in zip(got[key], ref)) > tolerance * ref[0] + 1e-12]


def test_fingerprints_tell_a_real_change_from_rounding():
    pinned = {"a/w": [2.0, 1.0, 0.5, -0.25, 1.5], "a/b": [1.0, -1.0, 0.0, 0.0, 1.0]}
    rounding = {"a/w": [2.0 + 4e-7, 1.0 - 4e-7, 0.5, -0.25, 1.5], "a/b": [1.0, -1.0, 0.0, 1e-6, 1.0]}
    assert fingerprint_mismatches(rounding, pinned, FINGERPRINT_TOLERANCE) == []
    changed = {**rounding, "a/w": [2.0, 1.0, 0.5 + 4e-4, -0.25, 1.5]}  # 2e-4 of the norm
    assert fingerprint_mismatches(changed, pinned, FINGERPRINT_TOLERANCE) == ["a/w"]
    assert fingerprint_mismatches({"a/w": pinned["a/w"]}, pinned, FINGERPRINT_TOLERANCE) == ["tensors differ: ['a/b']"]


def test_training_gives_the_pinned_rows_and_weights(tmp_path, quick_config):
    from importlib.metadata import version

    installed = {"eclipse-sumo": version("eclipse-sumo"), "torch": version("torch").split("+")[0]}
    if installed != PINNED_VERSIONS:
        pytest.skip(f"pinned outputs were recorded with {PINNED_VERSIONS}, not {installed}")
    text = quick_config.read_text()
    assert "max_grad_norm = inf" in text and 'dropout_at = "input"' in text and 'decisions = "choice_points"' in text
    legacy = tmp_path / "legacy.toml"
    legacy_text = text.replace("max_grad_norm = inf", "max_grad_norm = 10.0").replace('dropout_at = "input"', 'dropout_at = "hidden"')
    legacy_text = legacy_text.replace('train_demand = "train"', 'train_demand = "train-literal"')
    legacy_text = legacy_text.replace('decisions = "choice_points"', 'decisions = "every_step"\nbatched_updates = false')
    # the rows were recorded with a 120 s drop limit
    legacy_text = legacy_text.replace("# max_depart_delay_s: unset", "max_depart_delay_s = 120.0\n# unset")
    assert "pipelined = false" in legacy_text  # in this process, acting after learning, as then
    legacy.write_text(legacy_text)
    run = tmp_path / "run"
    proc = cli("train", "--config", str(legacy), "--scheme", "s2r2l", "--episodes", "2", "--seconds", "700", "--out", str(run), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    assert [{k: r[k] for k in PINNED_ROWS[0]} for r in episodes_csv(run)] == PINNED_ROWS
    pinned = json.loads(PINNED_FINGERPRINTS.read_text())
    assert fingerprint_mismatches(weight_fingerprints(run), pinned, FINGERPRINT_TOLERANCE) == []


def _strip(rows):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def test_kill_and_resume_matches_an_uninterrupted_run(tmp_path, quick_config):
    common = ["--config", str(quick_config), "--scheme", "s2r2l", "--episodes", "3", "--seconds", "1300", "--save-replay-buffers", "--no-progress"]
    straight = tmp_path / "straight"
    proc = cli("train", *common, "--out", str(straight))
    assert proc.returncode == 0, proc.stderr

    killed = tmp_path / "killed"
    child = subprocess.Popen([*RUN, "train", *common, "--out", str(killed)], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    latest = killed / "checkpoints" / "LATEST"
    deadline = time.time() + 300
    while time.time() < deadline and not (latest.is_file() and latest.read_text().strip() == "episode-0001"):
        time.sleep(0.05)
    # well inside the second episode: half as long as the uninterrupted run's took on this machine
    time.sleep(0.5 * float(episodes_csv(straight)[1]["wall_s"]))
    assert child.poll() is None, "the run finished before it could be killed"
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    assert latest.read_text().strip() == "episode-0001"
    # a row written after the last checkpoint (a kill just before episode-0002's) is taken back on resume
    assert len(episodes_csv(killed)) in (1, 2)

    resumed = cli("train", "--resume", str(killed), "--no-progress")
    assert resumed.returncode == 0, resumed.stderr
    assert "episode 2/3" in resumed.stdout and "episode 1/3" not in resumed.stdout
    a, b = episodes_csv(straight), episodes_csv(killed)
    assert [r["episode"] for r in b] == ["0", "1", "2"]
    # schedules (epsilon, control steps), demand draws and learning continue exactly where they were
    assert _strip(a) == _strip(b)


def test_train_bad_input(tmp_path):
    for args, message in (
        (["train", "--scheme", "s3rl"], "unknown scheme"),
        (["train", "--learners", "pooled"], "unknown learner mode"),
        (["train", "--self-weight", "-1"], "self_weight"),
        (["train", "--config", str(tmp_path / "nope.toml")], "does not exist"),
        (["train", "--resume", str(tmp_path)], "no checkpoint"),
        (["evaluate", "--checkpoint", str(tmp_path)], "no checkpoint"),
    ):
        proc = cli(*args, "--out", str(tmp_path / "o")) if "--resume" not in args else cli(*args)
        assert proc.returncode == 2, (args, proc.stderr)
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], proc.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text("episodes = [oops")
    proc = cli("train", "--config", str(bad), "--out", str(tmp_path / "o2"))
    assert proc.returncode == 2 and "not valid TOML" in proc.stderr
    unknown = tmp_path / "unknown.toml"
    unknown.write_text("episodes = 2\n[learner]\nbatchsize = 3\n")
    proc = cli("train", "--config", str(unknown), "--out", str(tmp_path / "o3"))
    assert proc.returncode == 2 and "batchsize" in proc.stderr


def test_shared_learner_resumes_after_a_kill(tmp_path, quick_config):
    run = tmp_path / "shared"
    args = ["train", "--config", str(quick_config), "--learners", "shared", "--episodes", "3", "--seconds", "1300", "--no-progress"]
    child = subprocess.Popen([*RUN, *args, "--out", str(run)], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    latest = run / "checkpoints" / "LATEST"
    deadline = time.time() + 300
    while time.time() < deadline and not (latest.is_file() and latest.read_text().strip() == "episode-0001"):
        time.sleep(0.05)
    time.sleep(1.5)
    assert child.poll() is None
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    resumed = cli("train", "--resume", str(run), "--no-progress")
    assert resumed.returncode == 0, resumed.stderr
    rows = episodes_csv(run)
    assert [r["episode"] for r in rows] == ["0", "1", "2"]
    # the schedules continued: three episodes of 200 control steps each
    assert [int(r["global_step"]) for r in rows] == [200, 400, 600]
    assert float(rows[2]["epsilon"]) == pytest.approx(max(0.995**600, 0.05))
    assert latest.read_text().strip() == "episode-0003"


@pytest.mark.parametrize("mode", ["independent", "shared"])
def test_validation_episodes_on_sumo(tmp_path, quick_config, mode):
    """Independent: the training simulation is closed and validation runs on libsumo; shared: the
    vector env's simulation is live, so validation runs through TraCI beside it."""
    run = tmp_path / mode
    proc = cli("train", "--config", str(quick_config), "--learners", mode, "--episodes", "1", "--seconds", "400", "--validation-every", "1", "--out", str(run), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    (row,) = episodes_csv(run)
    assert float(row["val_trip_delay_s"]) > 0 and float(row["val_throughput_veh_h"]) > 0
    summary = json.loads((run / "validation" / "episode-0001" / "summary.json").read_text())
    assert summary["control_steps"] == 20 and summary["trip_delay_s"] == pytest.approx(float(row["val_trip_delay_s"]), abs=1e-3)
    saved = json.loads((run / "validation" / "episode-0001" / "config.json").read_text())
    assert saved["env"]["seed"] != 0 and saved["env"]["backend"] == ("libsumo" if mode == "independent" else "traci")
    assert json.loads((run / "best" / "best.json").read_text())["episode"] == 0
