"""Test seeds: their own, used for nothing else, paired with the training seeds (the k-th training
seed tested on the k-th test seed), the same for every controller of a section; a plan that
mixes them with any other seed is refused in one line."""

from __future__ import annotations

import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce import Scale, load_plan, plan_runs
from sb3_tsc.reproduce.specs import validation_seed

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "experiments" / "configs" / "reproduce.toml"
TEXT = PLAN.read_text()
REDUCED_TESTS = "test_seeds = [7101, 7102, 7103, 7104, 7105]"


@pytest.fixture(scope="module")
def plan():
    return load_plan(PLAN)


def edited(old: str, new: str, text: str = TEXT) -> str:
    """The committed plan with the first ``old`` (a regular expression) replaced by ``new``."""
    changed, count = re.subn(old, new, text, count=1, flags=re.MULTILINE)
    assert count == 1, old
    return changed


def reduced_tests(seeds: str) -> str:
    return edited(re.escape(REDUCED_TESTS), f"test_seeds = {seeds}")


V0 = validation_seed(0)

# (plan text, what the one-line message must say)
REFUSED = {
    "a training seed": (reduced_tests("[7101, 3, 7103, 7104, 7105]"), "[scales.reduced] test_seeds = [7101, 3, 7103, 7104, 7105]: 3 is a training seed of [scales.reduced]; test on seeds no other part of the plan uses, e.g. test_seeds = [7101, 7106, 7103, 7104, 7105]"),
    "a training seed of another scale": (edited(r"^test_seeds = \[7001\]$", "test_seeds = [4]"), "[scales.quick] test_seeds = [4]: 4 is a training seed of [scales.reduced]"),
    "a training's validation seed": (edited(r"^test_seeds = \[7001\]$", f"test_seeds = [{V0}]"), f"[scales.quick] test_seeds = [{V0}]: {V0} is the validation seed of training seed 0 of [scales.quick]"),
    "a search validation seed": (reduced_tests("[7101, 7102, 2002, 7104, 7105]"), "2002 is a validation seed of [search]"),
    "a search recheck seed": (reduced_tests("[1101, 7102, 7103, 7104, 7105]"), "1101 is a recheck seed of [search]"),
    "a search trial's training seed": (reduced_tests("[7101, 1029, 7103, 7104, 7105]"), "1029 is the training seed of a [search] trial"),
    "a calibration seed": (edited(r"^seeds = \[2001, 2002\]", "seeds = [2001, 2003]", reduced_tests("[7101, 7102, 7103, 7104, 2003]")), "2003 is a seed of [calibration]"),
    "a resco test seed": (edited(r"^test_seeds = \[7201, 7202, 7203\]$", "test_seeds = [7201, 9002, 7203]"), "[scales.paper] test_seeds = [7201, 9002, 7203]: 9002 is a test seed of [resco]"),
    "a resco-search training seed": (reduced_tests("[7101, 7102, 7103, 2000, 7105]"), "2000 is a training seed of [resco-search]"),
    "fewer test seeds than training seeds": (reduced_tests("[7101, 7102]"), "[scales.reduced] test_seeds = [7101, 7102] has 2 seed(s) for 5 training seed(s); give one test seed per training seed, e.g. test_seeds = [7101, 7102, 7103, 7104, 7105]"),
    "a repeated test seed": (reduced_tests("[7101, 7101, 7103, 7104, 7105]"), "[scales.reduced] test_seeds = [7101, 7101, 7103, 7104, 7105] repeats 7101; give each seed once"),
    "no test seeds": (edited(r"^test_seeds = \[7001\]\n", ""), "[scales.quick] has no test_seeds; give one SUMO seed per training seed that no other part of the plan uses"),
    "an empty list": (edited(r"^test_seeds = \[7001\]$", "test_seeds = []"), "[scales.quick] test_seeds = [] is empty; give one SUMO seed per training seed"),
    "a negative test seed": (edited(r"^test_seeds = \[7001\]$", "test_seeds = [-1]"), "[scales.quick] test_seeds = [-1]: -1 is below 0"),
    "calibration seeds as a choice": (edited(r"^seeds = \[2001, 2002\]", 'seeds = "all"'), '[calibration] seeds = "all" is not a list; write e.g. seeds = [2001, 2002]'),
}


@pytest.mark.parametrize("case", list(REFUSED))
def test_a_test_seed_used_elsewhere_is_refused_in_one_line(tmp_path, case):
    text, message = REFUSED[case]
    path = tmp_path / "plan.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_plan(path)
    assert message in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_the_cli_refuses_it_before_any_run(tmp_path):
    text, message = REFUSED["a training seed"]
    (tmp_path / "plan.toml").write_text(text)
    out = tmp_path / "results"
    cmd = [sys.executable, str(ROOT / "experiments" / "run.py"), "reproduce", "testing", "--scale", "quick", "--plan", str(tmp_path / "plan.toml"), "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 2 and message in proc.stderr and proc.stderr.strip().count("\n") == 0, proc.stderr
    assert not out.exists() and proc.stdout == ""


def test_a_scale_built_without_test_seeds_cannot_test(plan):
    tiny = replace(plan, scales={**plan.scales, "tiny": Scale("tiny", 400.0, 1, 400.0, (0,))})  # built in code: accepted
    with pytest.raises(ConfigError, match=r"\[scales.tiny\] test_seeds = \[\] has 0 seed\(s\) for 1 training seed\(s\); give one test seed per training seed, e.g. test_seeds = \[7001\]"):
        plan_runs(["testing"], tiny.scale("tiny"), tiny)
    assert plan_runs(["training"], tiny.scale("tiny"), tiny)  # validation only: no test seed needed


def test_the_committed_seeds(plan):
    assert [(s.seeds, s.test_seeds) for s in plan.scales.values()] == [
        ((0,), (7001,)),
        ((0, 1, 2, 3, 4), (7101, 7102, 7103, 7104, 7105)),
        ((0, 1, 2), (7201, 7202, 7203)),
    ]
    assert plan.weights.seeds == plan.fullscale.seeds == plan.testing.seeds == "all" and plan.calibration.seeds == (2001, 2002)
    assert plan.scale("reduced").describe().endswith("training seeds [0, 1, 2, 3, 4], test seeds [7101, 7102, 7103, 7104, 7105]")


def learner_tests(runs: list) -> dict[str, tuple[int, int]]:
    """Test folder -> (training seed of its checkpoint, seed of its test episode)."""
    trained = {r.key: r.params["seed"] for r in runs if r.kind == "train"}
    return {r.key: (trained[r.params["checkpoint"]], r.params["seed"]) for r in runs if r.kind == "evaluate"}


@pytest.mark.parametrize("section, scale", [("testing", "reduced"), ("weights", "reduced"), ("fullscale", "paper"), ("testing", "quick")])
def test_training_seed_k_is_tested_on_test_seed_k_beside_every_controller(plan, section, scale):
    sc = plan.scale(scale)
    runs = plan_runs([section], sc, plan)
    pairs = dict(zip(sc.seeds, sc.test_seeds))
    tests = learner_tests(runs)
    assert tests and all(pairs[train] == test and key.split("/")[-1 if section != "weights" else -2] == f"seed{test}" for key, (train, test) in tests.items())
    assert {train for train, _test in tests.values()} == set(sc.seeds)  # seeds = "all"
    assert all(r.key.endswith(f"/seed{r.params['seed']}") for r in runs if r.kind == "train" and section != "weights")  # by training seed
    controllers = [r for r in runs if r.kind == "controller"]
    for name in {r.params["controller"] for r in controllers}:  # every controller on the learners' test episodes
        mine = [r for r in controllers if r.params["controller"] == name]
        assert sorted(r.params["seed"] for r in mine) == sorted(sc.test_seeds)
        assert {r.key for r in mine} == {f"testing/controllers/{name}/seed{t}" for t in sc.test_seeds}
        assert {(r.params["seconds"], r.params.get("demand", "test")) for r in mine} == {(sc.eval_episode_s, "test")}


@pytest.mark.parametrize("section", ["sensitivity", "tsne"])
def test_seeds_first_is_the_first_training_seed_on_the_first_test_seed(plan, section):
    sc = plan.scale("reduced")
    runs = plan_runs([section], sc, plan)
    assert {r.params["seed"] for r in runs if r.kind == "train"} == {0}
    assert set(learner_tests(runs).values()) == {(0, 7101)}
    assert {r.params["seed"] for r in runs if r.kind == "controller"} <= {7101}
    assert all("/seed7101" in r.key for r in runs if r.kind != "train")


def test_the_validation_episodes_stay_on_each_trainings_own_seed(plan):
    sc = plan.scale("reduced")
    runs = [r for r in plan_runs(["training"], sc, plan) if r.kind == "controller"]
    assert {(r.key.rsplit("/", 1)[1], r.params["seed"], r.params["demand"]) for r in runs} == {(f"seed{s}", validation_seed(s), "train") for s in sc.seeds}


@pytest.mark.parametrize("scale", ["quick", "reduced", "paper"])
def test_no_test_demand_episode_is_off_the_test_seeds_and_no_other_run_is_on_them(plan, scale):
    sc = plan.scale(scale)
    runs = plan_runs(["all"], sc, plan)
    on_test_demand = [r for r in runs if r.kind in ("evaluate", "controller") and r.params.get("demand", "test") == "test" and "net" not in r.params]
    assert on_test_demand and {r.params["seed"] for r in on_test_demand} == set(sc.test_seeds)
    others = [r for r in runs if r not in on_test_demand]
    assert not {r.params.get("seed") for r in others} & set(sc.test_seeds)


def test_a_section_at_another_demand_level(plan, tmp_path):
    """``Plan.at_demand`` (and a plan file with another [scenario]) runs every run at that level, in the same folders."""
    sc = plan.scale("reduced")
    light = plan.at_demand(demand_scale=0.9)
    runs = plan_runs(["testing"], sc, light)
    assert {(r.params["reading"], r.params["demand_scale"]) for r in runs} == {("per_origin", 0.9)}
    assert [r.key for r in runs] == [r.key for r in plan_runs(["testing"], sc, plan)]
    path = tmp_path / "plan.toml"
    path.write_text(edited(r"^demand_scale = [0-9.]+", "demand_scale = 0.9"))
    assert plan_runs(["testing"], sc, load_plan(path)) == runs
    assert plan.at_demand() is plan and plan.at_demand(reading="per_pair").scenario.demand() == {"reading": "per_pair", "demand_scale": plan.scenario.demand_scale}
    with pytest.raises(ConfigError, match="applies to the built-in grid, not to your own files"):
        plan.on_files(sumocfg="my.sumocfg").at_demand(demand_scale=0.9)
