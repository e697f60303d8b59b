"""The choice of the benchmark maps' learner configuration (reproduce resco-search), and
configuration files that start from another (``base``)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce import load_plan, plan_runs
from sb3_tsc.reproduce.resco_plan import RescoSearchPlan
from sb3_tsc.reproduce.resco_search import candidate_scores, report_resco_search
from sb3_tsc.reproduce.run_configs import run_config
from sb3_tsc.runner import EvalConfig, TrainConfig, load_config

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "experiments" / "configs" / "reproduce.toml"
CONFIGS = ROOT / "experiments" / "configs"


# -- base = "<name>" -------------------------------------------------------------------------------
def test_a_configuration_starts_from_its_base_and_overrides_key_by_key(tmp_path):
    (tmp_path / "a.toml").write_text('scheme = "s2rl"\nepisodes = 7\n[learner]\nbatch_size = 16\nlearning_rate = 0.01\n')
    (tmp_path / "b.toml").write_text('base = "a"\nepisodes = 9\n[learner]\nbatch_size = 8\n')
    (tmp_path / "c.toml").write_text('base = "b"\nseed = 3\n')
    c = load_config(tmp_path / "c.toml")
    assert (c.scheme, c.episodes, c.seed, c.learner.batch_size, c.learner.learning_rate) == ("s2rl", 9, 3, 8, 0.01)


@pytest.mark.parametrize(
    "files, message",
    [
        ({"x.toml": 'base = "x"\n'}, "leads back to a file that names it"),
        ({"x.toml": 'base = "y"\n', "y.toml": 'base = "x"\n'}, "leads back to a file that names it"),
        ({"x.toml": 'base = "missing"\n'}, "missing.toml' (the base of"),
        ({"x.toml": 'base = "y.toml"\n'}, "is not a configuration's name"),
        ({"x.toml": "base = 3\n"}, "is not a configuration's name"),
        ({"x.toml": 'base = "y"\n', "y.toml": "episodes = [\n"}, "is not valid TOML"),
        ({"x.toml": 'base = "y"\n', "y.toml": "epsiodes = 3\n"}, "epsiodes"),
    ],
)
def test_a_bad_base_is_one_line(tmp_path, files, message):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    with pytest.raises(ConfigError) as err:
        load_config(tmp_path / "x.toml")
    assert message in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_the_pressure_candidate_is_resco_dqn_on_mplights_state_and_reward():
    dqn, pressure = load_config(CONFIGS / "resco-dqn.toml"), load_config(CONFIGS / "resco-dqn-pressure.toml")
    assert (pressure.env.observation, pressure.env.reward, pressure.reward_scale) == ("pressure", "pressure", 0.1)
    assert replace(pressure, env=dqn.env, reward_scale=dqn.reward_scale) == dqn


@pytest.mark.parametrize("algorithm", ["dqn", "ppo"])
def test_the_shared_candidates_are_their_independent_configuration_with_one_learner(algorithm):
    independent = load_config(CONFIGS / f"resco-{algorithm}.toml")
    shared = load_config(CONFIGS / f"resco-{algorithm}-shared.toml")
    assert (shared.learners, shared.agent_id_feature) == ("shared", True)
    assert replace(shared, learners="independent", agent_id_feature=False) == independent


# -- the plan and its runs -------------------------------------------------------------------------
def test_the_committed_search_and_its_runs():
    plan = load_plan(PLAN)
    sec = plan.resco_search
    assert sec.maps == ("cologne3", "ingolstadt7") and not set(sec.maps) & {"grid4x4", "arterial4x4", "cologne8", "ingolstadt21"}  # published maps stay honest
    assert sec.candidates == ("resco-dqn", "resco-ppo", "resco-dqn-shared", "resco-ppo-shared", "resco-dqn-pressure")
    v = TrainConfig(seed=2000).validation_seed
    assert sec.validation_seed == v and v not in plan.resco.test_seeds
    runs = {r.key: r for r in plan_runs(["resco-search"], plan.scale("quick"), plan)}
    expected = {f"resco-search/{m}/reference/max-wave/val-seed{v}" for m in sec.maps}
    expected |= {f"resco-search/{m}/{c}/train" for m in sec.maps for c in sec.candidates}
    assert set(runs) == expected
    train = run_config(runs["resco-search/cologne3/resco-ppo-shared/train"], Path("/unused"), CONFIGS)
    assert isinstance(train, TrainConfig)
    assert (train.algorithm, train.learners, train.seed, train.episodes, train.validation_every) == ("ppo", "shared", 2000, 2, 1)
    assert train.validation_seed == v and train.scenario.benchmark_map == "cologne3" and train.env.episode_s == 600.0
    reference = run_config(runs[f"resco-search/ingolstadt7/reference/max-wave/val-seed{v}"], Path("/unused"), CONFIGS)
    assert isinstance(reference, EvalConfig)
    assert (reference.controller, reference.env.seed, reference.scenario.benchmark_map) == ("max-wave", v, "ingolstadt7")
    assert reference.env.timing.control_step_s == train.env.timing.control_step_s == 10.0  # both under the map's protocol


def test_a_search_on_a_test_seed_is_refused(tmp_path):
    plan = load_plan(PLAN)
    v = TrainConfig(seed=2000).validation_seed
    clashing = replace(plan, resco=replace(plan.resco, test_seeds=(9001, 9002, v)))
    with pytest.raises(ConfigError, match=f"the validation seed of train_seed 2000 is {v}, a test seed of \\[resco\\]"):
        plan_runs(["resco-search"], plan.scale("quick"), clashing)
    with pytest.raises(ConfigError, match="train_seed is 9001, a test seed"):
        plan_runs(["resco-search"], plan.scale("quick"), replace(plan, resco_search=replace(plan.resco_search, train_seed=9001)))


@pytest.mark.parametrize(
    "table, message",
    [
        ('maps = ["grid5x5"]', '"grid5x5" is not a known benchmark map'),
        ("maps = []", "maps = [] is empty or repeats a name"),
        ('candidates = ["resco-dqn", "resco-dqn"]', "repeats a name"),
        ('reference = "greedy"', 'reference = "greedy" is unknown'),
        ("train_seed = -1", "train_seed = -1"),
        ("train_episodes = 0", "train_episodes = 0"),
        ("candidate = []", "unknown [resco-search] setting(s) candidate"),
    ],
)
def test_a_bad_search_table_is_refused_in_one_line(tmp_path, table, message):
    text = PLAN.read_text()
    head = text[: text.index("\n[resco-search]")]
    path = tmp_path / "plan.toml"
    path.write_text(f"{head}\n[resco-search]\n{table}\n")
    with pytest.raises(ConfigError) as err:
        load_plan(path)
    assert message in str(err.value) and "\n" not in str(err.value), str(err.value)


# -- the scores, by hand ---------------------------------------------------------------------------
SEC = RescoSearchPlan(maps=["cologne3", "ingolstadt7"], candidates=["resco-dqn", "resco-ppo"], train_episodes=10)


def fake_search(root: Path, ppo_second_map: bool = True) -> None:
    v = SEC.validation_seed
    for m, delay in (("cologne3", 20.0), ("ingolstadt7", 40.0)):
        folder = root / f"resco-search/{m}/reference/max-wave/val-seed{v}"
        folder.mkdir(parents=True)
        (folder / "summary.json").write_text(json.dumps({"trip_delay_s": delay}))
    curves = {("cologne3", "resco-dqn"): ["", "30", "", "22"], ("ingolstadt7", "resco-dqn"): ["", "60", "", "50"], ("cologne3", "resco-ppo"): ["", "18", "", "24"]}
    if ppo_second_map:
        curves[("ingolstadt7", "resco-ppo")] = ["", "80", "", "52"]
    for (m, c), curve in curves.items():
        folder = root / f"resco-search/{m}/{c}/train"
        folder.mkdir(parents=True)
        (folder / "episodes.csv").write_text("episode,val_trip_delay_s\n" + "".join(f"{e},{x}\n" for e, x in enumerate(curve)))


def test_the_scores_and_the_choice_by_hand(tmp_path):
    fake_search(tmp_path)
    rows = {r["candidate"]: r for r in candidate_scores(tmp_path, SEC)}
    # dqn: 22 / 20 and 50 / 40 -> sqrt(1.1 * 1.25) = 1.17260; ppo: 18 / 20 and 52 / 40 -> sqrt(0.9 * 1.3) = 1.08167
    assert rows["resco-dqn"]["score"] == pytest.approx(1.17260, abs=1e-5) and rows["resco-ppo"]["score"] == pytest.approx(1.08167, abs=1e-5)
    assert rows["resco-ppo"]["cologne3_best_s"] == 18.0 and rows["resco-ppo"]["cologne3_last_s"] == 24.0
    plan = replace(load_plan(PLAN), resco_search=SEC)
    written = report_resco_search(tmp_path, plan.scale("reduced"), plan)
    assert {p.name for p in written} == {"candidates.csv", "chosen.json", "summary.md"}
    chosen = json.loads((tmp_path / "resco-search/chosen.json").read_text())
    assert chosen["candidate"] == "resco-ppo" and chosen["score"] == pytest.approx(1.08167, abs=1e-5) and chosen["validation_seed"] == SEC.validation_seed
    text = (tmp_path / "resco-search/summary.md").read_text()
    assert "Chosen: `resco-ppo` (score 1.082)" in text and "cologne3 20.0 s, ingolstadt7 40.0 s" in text


def test_no_choice_until_every_candidate_validated_on_every_map(tmp_path):
    fake_search(tmp_path, ppo_second_map=False)
    plan = replace(load_plan(PLAN), resco_search=SEC)
    written = report_resco_search(tmp_path, plan.scale("reduced"), plan)
    assert "chosen.json" not in {p.name for p in written} and not (tmp_path / "resco-search/chosen.json").exists()
    assert "Not chosen yet: 1 candidate(s)" in (tmp_path / "resco-search/summary.md").read_text()
