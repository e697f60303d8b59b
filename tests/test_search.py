"""The search for the tuned configuration: its plan, its runs (validation only), its score by hand."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce import load_plan, scale_from_plan
from sb3_tsc.reproduce.executor import run_config
from sb3_tsc.reproduce.search import Search, SearchPlan, distribution, overrides, trial_score

pytest.importorskip("optuna")

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "experiments" / "configs" / "reproduce.toml"
CONFIGS = ROOT / "experiments" / "configs"


@pytest.fixture(scope="module")
def plan():
    return load_plan(PLAN)


def test_dotted_paths_become_nested_overrides():
    got = overrides({"learner.exploration.decay": 0.99, "learner.learning_rate": 1e-3, "reward_scale": 0.1})
    assert got == {"learner": {"exploration": {"decay": 0.99}, "learning_rate": 1e-3}, "reward_scale": 0.1}


@pytest.mark.parametrize("spec", [{"low": 0.0, "high": 1.0, "log": True}, {"low": 2.0, "high": 1.0}, "fast", [], {"low": float("nan"), "high": 1.0}])
def test_a_malformed_space_entry_is_refused(spec):
    with pytest.raises(ConfigError, match="search.space"):
        distribution("learner.learning_rate", spec)


def test_score_by_hand():
    mp = [{"mean_avg_delay_s": 100.0, "trip_delay_s": 200.0, "throughput_veh_h": 1000.0}, {"mean_avg_delay_s": 50.0, "trip_delay_s": 100.0, "throughput_veh_h": 2000.0}]
    trial = [{"mean_avg_delay_s": 80.0, "trip_delay_s": 220.0, "throughput_veh_h": 980.0}, {"mean_avg_delay_s": 50.0, "trip_delay_s": 100.0, "throughput_veh_h": 2100.0}]
    # seed 1: (0.8 + 1.1) / 2 + 10 * (0.99 - 0.98) = 1.05; seed 2: (1 + 1) / 2 + 0 = 1.0 (more throughput is not rewarded)
    assert trial_score(trial, mp, 10.0) == pytest.approx((1.05 + 1.0) / 2)
    assert trial_score(mp, mp, 10.0) == pytest.approx(1.0)


def test_trials_train_and_validate_on_the_train_demand_only(plan, tmp_path):
    search = Search(plan, scale_from_plan(plan, "reduced"), tmp_path, CONFIGS, workers=2)
    params = {"learner.learning_rate": 3e-4, "learner.n_steps": 3, "reward_scale": 0.05}
    train, *evals = search.trial_runs("trial-007", params, 1007)
    assert train.key == "search/trial-007/train" and train.params["seed"] == 1007
    assert all(e.params["demand"] == "train" and e.needs == (train.key,) for e in evals)
    assert [e.params["seed"] for e in evals] == list(search.plan.validation_seeds)
    assert set(search.plan.validation_seeds).isdisjoint({1007, *scale_from_plan(plan, "reduced").seeds})
    assert all(r.params["demand"] == "train" for r in search.reference_runs())
    config = run_config(train, tmp_path, CONFIGS)
    assert (config.learner.learning_rate, config.learner.n_steps, config.reward_scale) == (3e-4, 3, 0.05)
    assert config.learner.exploration.unit == "control_steps"  # [search.fixed]
    assert config.validation_every == 0 and config.train_demand == "train" and config.scheme == "s2r2l"


def test_proposals_depend_only_on_the_finished_trials(plan, tmp_path):
    search = Search(plan, scale_from_plan(plan, "reduced"), tmp_path, CONFIGS, workers=2)
    first = search.propose([], 2)
    assert first == search.propose([], 2) and first[0] != first[1]
    space = SearchPlan.from_plan(plan).space
    for proposal in first:
        assert set(proposal) == set(space)
        assert proposal["learner.train_freq"] in space["learner.train_freq"]
        assert space["reward_scale"]["low"] <= proposal["reward_scale"] <= space["reward_scale"]["high"]
    history = [{"number": i, "params": p, "score": 1.0 + i} for i, p in enumerate(first)]
    assert search.propose(history, 1) == search.propose(history, 1)


def test_the_plan_needs_a_search_section():
    with pytest.raises(ConfigError, match=r"\[search\]"):
        SearchPlan.from_plan({"scales": {}})


def test_tuned_config_holds_the_chosen_values():
    """experiments/configs/tuned.toml carries what the committed search chose."""
    from sb3_tsc.runner import load_config

    chosen = json.loads((ROOT / "results" / "search" / "chosen.json").read_text())
    tuned = load_config(CONFIGS / "tuned.toml").to_dict()
    for path, value in chosen["settings"].items():
        node = tuned
        for part in path.split("."):
            node = node[part]
        assert node == pytest.approx(value) if isinstance(value, float) else node == value, path


def test_cli_refuses_a_plan_without_a_search_section(tmp_path):
    import subprocess
    import sys

    plan = tmp_path / "plan.toml"
    plan.write_text(PLAN.read_text().split("[search]")[0])
    proc = subprocess.run([sys.executable, str(ROOT / "experiments" / "run.py"), "reproduce", "search", "--plan", str(plan), "--out", str(tmp_path / "r")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0 and "[search]" in proc.stderr
    assert not (tmp_path / "r").exists()
