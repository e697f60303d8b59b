"""What the neighbours' rewards add to S2R2L: the parts, the statistics, and the episode they come from."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from sb3_tsc.env import EnvConfig
from sb3_tsc.reproduce.neighbours import RewardLog, decision_points, main, record_training, statistics
from sb3_tsc.runner import TrainConfig, train

SELF_WEIGHT = 2.0


def crafted_log() -> RewardLog:
    """Three agents in a row (A - B - C), four control steps."""
    log = RewardLog({"A": ["B"], "B": ["A", "C"], "C": ["B"]}, SELF_WEIGHT, gamma=0.5)
    log.rewards = [{"A": 1.0, "B": -2.0, "C": 0.5}, {"A": -1.0, "B": 3.0, "C": 0.0}, {"A": 2.0, "B": 1.0, "C": -4.0}, {"A": 0.5, "B": -1.0, "C": 2.0}]
    log.deciding = [{"A": True, "B": False, "C": True}, {"A": False, "B": True, "C": False}, {"A": True, "B": True, "C": False}, {"A": False, "B": False, "C": True}]
    return log


def test_the_parts_of_a_crafted_record_by_hand():
    points = decision_points(crafted_log(), "step")
    got = [(p.agent, p.step, p.own, p.others, p.deciding) for p in points]
    assert got == [
        ("A", 0, 2.0, -2.0, (False,)),
        ("A", 2, 4.0, 1.0, (True,)),
        ("B", 1, 6.0, -1.0, (False, False)),
        ("B", 2, 2.0, -2.0, (True, False)),
        ("C", 0, 1.0, -2.0, (False,)),
        ("C", 3, 4.0, -1.0, (False,)),
    ]


def test_transitions_are_discounted_to_the_next_decision():
    points = {(p.agent, p.step): p for p in decision_points(crafted_log(), "transition")}
    assert points["A", 0].own == 2 * (1.0 + 0.5 * -1.0) and points["A", 0].others == -2.0 + 0.5 * 3.0
    assert points["A", 2].own == 2 * (2.0 + 0.5 * 0.5) and points["A", 2].others == 1.0 + 0.5 * -1.0
    assert points["B", 1].own == 6.0 and points["B", 1].others == -1.0  # the next decision follows at once
    assert points["B", 2].own == 2 * (1.0 + 0.5 * -1.0) and points["B", 2].others == -2.0 + 0.5 * 2.5
    assert points["C", 0].own == 2 * (0.5 + 0.5 * 0.0 + 0.25 * -4.0) and points["C", 0].others == -2.0 + 0.5 * 3.0 + 0.25 * 1.0
    assert len(points) == 6


def numpy_statistics(own: np.ndarray, others: np.ndarray) -> dict[str, float]:
    total = own + others
    return {
        "std_ratio": np.std(others) / np.std(own),
        "neighbour_variance_share": np.cov(others, total, bias=True)[0, 1] / np.var(total),
        "correlation": np.corrcoef(own, others)[0, 1],
        "opposite_sign_share": np.mean(np.sign(own) * np.sign(others) < 0),
    }


def test_the_statistics_of_a_crafted_record_agree_with_numpy():
    points = decision_points(crafted_log(), "step")
    stats = statistics(points)
    own, others = np.array([2.0, 4.0, 6.0, 2.0, 1.0, 4.0]), np.array([-2.0, 1.0, -1.0, -2.0, -2.0, -1.0])
    for name, value in numpy_statistics(own, others).items():
        assert stats[name] == pytest.approx(value, rel=1e-12), name
    assert stats["opposite_sign_share"] == 5 / 6
    assert stats["overlap_share"] == 2 / 6  # A at step 2 (B decides) and B at step 2 (A decides)
    assert stats["neighbours_deciding_share"] == pytest.approx((1 + 0.5) / 6)
    assert stats["decision_points"] == 6
    assert math.isnan(statistics([])["std_ratio"])


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    """Two S2R2L episodes of 400 s (300 s after the warm-up) that never learn, validated after the second."""
    folder = tmp_path_factory.mktemp("neighbours") / "s2r2l"
    config = TrainConfig(scheme="s2r2l", episodes=2, seed=3, pipelined=False, validation_every=2, env=EnvConfig(episode_s=400.0, warmup_s=100.0))
    train(config, folder, progress=False, echo=False)
    return folder


@pytest.fixture(scope="module")
def recorded(trained, tmp_path_factory):
    return record_training(trained, tmp_path_factory.mktemp("episode") / "run")


def test_the_episode_is_the_trainings_validation_episode(trained, recorded):
    # the same learners (the last checkpoint is the validated one), demand and seed
    assert (recorded.episode / "metrics.csv").read_text() == (trained / "validation" / "episode-0002" / "metrics.csv").read_text()
    assert recorded.train.validation_seed == TrainConfig(seed=3).validation_seed and recorded.trained_episodes == 2


def test_the_parts_are_the_wrappers(recorded):
    log, n = recorded.log, recorded.train.self_weight
    assert sorted(log.neighbours["X22"]) == ["X12", "X21", "X23", "X32"] and sorted(log.neighbours["X11"]) == ["X12", "X21"]
    points = decision_points(log, "step")
    assert len(points) > 100 and len(log.rewards) == 60  # 300 s of 5 s control steps
    for p in points:
        neighbours = log.neighbours[p.agent]
        assert p.own == n * log.rewards[p.step][p.agent]
        assert p.others == pytest.approx(sum(log.rewards[p.step][j] for j in neighbours), abs=1e-9)
        assert (p.own + p.others) / (n + len(neighbours)) == pytest.approx(log.shared[p.step][p.agent], abs=1e-9)
        assert log.deciding[p.step][p.agent] and p.deciding == tuple(log.deciding[p.step][j] for j in neighbours)
    decided = sum(d[a] for d in log.deciding for a in d)
    assert len(points) == decided


def test_the_command_writes_the_statistics(trained, recorded, tmp_path, capsys):
    assert main([str(trained), "--out", str(tmp_path / "report")]) == 0
    with (tmp_path / "report" / "neighbours.csv").open() as f:
        rows = {(r["training"], r["basis"]): r for r in csv.DictReader(f)}
    assert set(rows) == {(str(trained), "step"), (str(trained), "transition"), ("pooled", "step"), ("pooled", "transition")}
    for basis in ("step", "transition"):
        points = decision_points(recorded.log, basis)
        own, others = np.array([p.own for p in points]), np.array([p.others for p in points])
        for name, value in numpy_statistics(own, others).items():
            assert float(rows[str(trained), basis][name]) == pytest.approx(value, rel=1e-9), (basis, name)
            assert float(rows["pooled", basis][name]) == pytest.approx(value, rel=1e-9)
        overlap = np.mean([any(p.deciding) for p in points])
        assert float(rows[str(trained), basis]["overlap_share"]) == pytest.approx(overlap)
    text = (tmp_path / "report" / "neighbours.md").read_text()
    assert "| pooled | step |" in text and "python -m sb3_tsc.reproduce.neighbours" in text


def test_a_folder_without_learners_is_a_one_line_error(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert main([str(tmp_path / "empty"), "--out", str(tmp_path / "report")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "checkpoint" in err and not (tmp_path / "report").exists()
