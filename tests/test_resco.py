"""reproduce resco: the plan's [resco] checked in one line, its runs and their configurations under
each map's protocol, and the report worked out by hand from small run folders."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce import load_plan, plan_runs
from sb3_tsc.reproduce.resco_plan import RescoPlan
from sb3_tsc.reproduce.resco_report import headline, published, report_resco, targets
from sb3_tsc.reproduce.resco_search import ROOT as SEARCH_ROOT
from sb3_tsc.reproduce.run_configs import run_config
from sb3_tsc.runner import EvalConfig, ScenarioConfig, TrainConfig
from sb3_tsc.scenario.benchmark_maps import MAX_GREEN_S

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "experiments" / "configs" / "reproduce.toml"
CONFIGS = ROOT / "experiments" / "configs"
TEXT = PLAN.read_text()
VALIDATION_SEED_0 = TrainConfig(seed=0).validation_seed


def with_resco(table: str, text: str = TEXT) -> str:
    """The committed plan with its [resco] table replaced by ``table`` (the last table of the plan)."""
    head = text[: text.index("\n[resco]")]
    return f"{head}\n[resco]\n{table}\n"


BAD = {
    "unknown map": ('maps = ["grid5x5"]', '[resco] maps = ["grid5x5"]: "grid5x5" is not a known benchmark map (known: grid4x4, arterial4x4'),
    "too few test seeds": ("test_seeds = [9001, 9002]", "[resco] test_seeds = [9001, 9002] has 2 seed(s); give at least 3 for a 95 % interval"),
    "a validation seed": (f"test_seeds = [9001, 9002, {VALIDATION_SEED_0}]", f"{VALIDATION_SEED_0} is the validation seed of training seed 0; choose test seeds no training uses"),
    "a training seed": ("test_seeds = [0, 9002, 9003]", "[resco] test_seeds = [0, 9002, 9003]: 0 is a training seed"),
    "unknown key": ("test_seed = [9001, 9002, 9003]", "unknown [resco] setting(s) test_seed; valid: configs, controllers, episode_s, maps, test_seeds, train_episodes, train_seeds, validation_every"),
    "episode length": ('episode_s = "day"', '[resco] episode_s = "day" is neither a length in s nor "hour"'),
    "unknown scale": ("train_episodes = { quik = 2 }", "[resco] train_episodes names scale(s) quik the plan does not have"),
    "unknown controller": ('controllers = ["greedy"]', '[resco] controllers = ["greedy"]: "greedy" is not a known controller'),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_resco_table_is_refused_in_one_line(tmp_path, case):
    table, message = BAD[case]
    path = tmp_path / "plan.toml"
    path.write_text(with_resco(table))
    with pytest.raises(ConfigError) as err:
        load_plan(path)
    assert message in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_the_committed_table_and_its_defaults():
    sec = load_plan(PLAN).resco
    assert sec.maps[:2] == ("cologne1", "ingolstadt1") and sorted(sec.maps) == sorted(RescoPlan().maps)  # all eight, the quickest first
    assert sec.controllers[0] == "max-wave" and len(sec.controllers) == 7 and sec.configs == ("resco-dqn", "resco-dqn-pressure")
    assert RescoPlan() == replace(sec, maps=RescoPlan().maps, configs=("resco-dqn",), train_episodes=100, episode_s="hour", validation_every={})  # the file writes the defaults out


SMALL = RescoPlan(maps=["cologne1"], controllers=["max-wave", "fixed-time"], train_episodes={"quick": 2, "reduced": 100}, episode_s={"quick": 600.0}, validation_every={"quick": 1})


@pytest.fixture(scope="module")
def small():
    return replace(load_plan(PLAN), resco=SMALL)


def test_the_runs_of_one_map(small):
    runs = {r.key: r for r in plan_runs(["resco"], small.scale("quick"), small)}
    base = "resco/cologne1/resco-dqn/seed0"
    tests = [f"{base}/{t}/seed{k}" for t in ("test-best", "test-final") for k in (9001, 9002, 9003)]
    assert sorted(runs) == sorted([*(f"resco/cologne1/controllers/{c}/seed{k}" for c in ("max-wave", "fixed-time") for k in (9001, 9002, 9003)), f"{base}/train", *tests])
    assert runs["resco/cologne1/controllers/max-wave/seed9002"].params == {"controller": "max-wave", "seconds": 600.0, "seed": 9002, "map": "cologne1"}
    assert runs[f"{base}/train"].params == {"config": "resco-dqn", "seed": 0, "episodes": 2, "episode_s": 600.0, "map": "cologne1", "overrides": {"validation_every": 1}}
    best, final = runs[f"{base}/test-best/seed9001"], runs[f"{base}/test-final/seed9003"]
    assert best.params == {"checkpoint": f"{base}/train/best", "seconds": 600.0, "seed": 9001, "map": "cologne1"} and best.needs == (f"{base}/train",)
    assert final.params["checkpoint"] == f"{base}/train" and final.kind == "evaluate"
    reduced = {r.key: r for r in plan_runs(["resco"], small.scale("reduced"), small)}
    assert reduced[f"{base}/train"].params == {"config": "resco-dqn", "seed": 0, "episodes": 100, "episode_s": "hour", "map": "cologne1"}


def test_run_configs_simulate_the_map_under_its_protocol(small, tmp_path):
    runs = {r.key: r for r in plan_runs(["resco"], small.scale("reduced"), small)}
    control = run_config(runs["resco/cologne1/controllers/fixed-time/seed9001"], tmp_path, CONFIGS)
    assert isinstance(control, EvalConfig) and control.scenario == ScenarioConfig(benchmark_map="cologne1") and control.controller == "fixed-time"
    env = control.env
    assert (env.episode_s, env.seed, env.warmup_s, env.max_depart_delay_s, env.time_to_teleport_s) == (3600.0, 9001, 0.0, None, -1.0)  # the map's hour
    assert (env.timing.control_step_s, env.timing.yellow_s, env.timing.min_green_s, env.timing.max_green_s) == (10.0, 3.0, 10.0, MAX_GREEN_S)
    quick = {r.key: r for r in plan_runs(["resco"], small.scale("quick"), small)}
    train = run_config(quick["resco/cologne1/resco-dqn/seed0/train"], tmp_path, CONFIGS)
    assert isinstance(train, TrainConfig) and train.scenario == ScenarioConfig(benchmark_map="cologne1")
    assert (train.seed, train.episodes, train.validation_every, train.env.episode_s, train.env.warmup_s) == (0, 2, 1, 600.0, 0.0)
    assert train.env.max_depart_delay_s is None and train.env.timing.control_step_s == 10.0 and train.env.observation == "lanes"  # resco-dqn.toml's MDP kept
    arterial = replace(small, resco=replace(SMALL, maps=["arterial4x4"], configs=[]))
    run = next(r for r in plan_runs(["resco"], arterial.scale("quick"), arterial) if r.kind == "controller")
    timing = run_config(run, tmp_path, CONFIGS).env.timing
    assert (timing.control_step_s, timing.yellow_s, timing.min_green_s) == (5.0, 2.0, 5.0)


# -- the report, from hand-made run folders ---------------------------------------------------------

T = 4.302652729749462  # Student t, 97.5 % quantile, 2 degrees of freedom


def write(folder: Path, **files: object) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name, content in files.items():
        (folder / name.replace("_json", ".json").replace("_csv", ".csv")).write_text(content if isinstance(content, str) else json.dumps(content))


def summary(trip_delay: float, throughput: float = 1000.0, waiting: int = 0) -> dict:
    return {"trip_delay_s": trip_delay, "throughput_veh_h": throughput, "trips_waiting_to_enter": waiting, "dropped": 0}


def fake_runs(root: Path) -> None:
    """grid4x4: three controllers and resco-dqn with two training seeds, three test seeds each."""
    env = {"episode_s": 3600.0, "timing": {"control_step_s": 10.0, "yellow_s": 3.0, "max_green_s": 60.0}}
    table = {"max-wave": ([30, 32, 34], [1000, 1100, 1200], [0, 1, 2]), "max-pressure-lane": ([50, 54, 58], [900] * 3, [3] * 3), "fixed-time": ([70] * 3, [800] * 3, [5] * 3)}
    for controller, (delays, throughputs, waiting) in table.items():
        for k, d, t, w in zip((9001, 9002, 9003), delays, throughputs, waiting):
            write(root / f"resco/grid4x4/controllers/{controller}/seed{k}", summary_json=summary(d, t, w), config_json={"env": env})
    tests = {"test-best": {0: [27, 29, 31], 1: [31, 33, 35]}, "test-final": {0: [40] * 3, 1: [40] * 3}}
    curves = {0: ["", "50", "20", "40"], 1: ["", "60", "", "44"]}  # episode 2 validated by one seed only: not on the averaged curve
    for s, wall in ((0, 600.0), (1, 1200.0)):  # the episodes' walls; run.json's (a resumed training's last part) is not counted
        rows = "\n".join(f"{e},{v},{wall / 4}" for e, v in enumerate(curves[s]))
        write(root / f"resco/grid4x4/resco-dqn/seed{s}/train", episodes_csv=f"episode,val_trip_delay_s,wall_s\n{rows}\n", run_json={"status": "finished", "wall_s": 1.0})
        for test, delays in tests.items():
            for k, d in zip((9001, 9002, 9003), delays[s]):
                saved = {"env": env, "train": {"learners": "independent"}, "trained_episodes": 4 if test == "test-final" else 2 + 2 * s}
                write(root / f"resco/grid4x4/resco-dqn/seed{s}/{test}/seed{k}", summary_json=summary(d), config_json=saved)


def test_the_report_by_hand(tmp_path, small):
    fake_runs(tmp_path)
    plan = replace(small, resco=RescoPlan(maps=["grid4x4", "cologne1"], controllers=["max-wave", "max-pressure-lane", "fixed-time"], train_seeds=[0, 1]))
    written = report_resco(tmp_path, plan.scale("reduced"), plan)
    assert [p.name for p in written] == ["summary.csv", "README.md"]
    with (tmp_path / "resco" / "summary.csv").open() as f:
        rows = {r["controller"]: r for r in csv.DictReader(f)}
    # max-wave 30, 32, 34: mean 32, sd 2, half-width t * 2 / sqrt(3) = 4.9683
    assert float(rows["max-wave"]["trip_delay_s"]) == 32 and float(rows["max-wave"]["trip_delay_ci95"]) == pytest.approx(T * 2 / 3**0.5, abs=1e-4)
    assert float(rows["max-wave"]["throughput_veh_h"]) == 1100 and float(rows["max-wave"]["trips_waiting_to_enter"]) == 1 and rows["max-wave"]["published_s"] == "34.32"
    assert float(rows["fixed-time"]["trip_delay_ci95"]) == 0 and rows["fixed-time"]["resco"] == "Fixed" and rows["fixed-time"]["published_s"] == ""  # "-" in the source
    # best learners, per test seed the mean over training seeds: 29, 31, 33 -> 31 +- t * 2 / sqrt(3) (pooling the six would give another interval)
    best = rows["resco-dqn (best)"]
    assert float(best["trip_delay_s"]) == 31 and float(best["trip_delay_ci95"]) == pytest.approx(T * 2 / 3**0.5, abs=1e-4) and best["runs"] == "6" and best["test_seeds"] == "3"
    assert best["resco"] == "IDQN" and best["published_s"] == "32.95" and best["trained_episodes"] == "2-4"
    # the averaged validation curve: episode 1 (55), episode 3 (42); its lowest is 42 after 4 episodes; walls 600 and 1200 s
    assert float(best["resco_statistic_s"]) == 42 and best["statistic_after_episodes"] == "4" and float(best["train_wall_min"]) == 15
    assert float(rows["resco-dqn (final)"]["trip_delay_s"]) == 40 and rows["resco-dqn (final)"]["trained_episodes"] == "4"
    text = (tmp_path / "resco" / "README.md").read_text()
    assert "100 training episodes of the map's hour" in text and "test seeds [9001, 9002, 9003]" in text and "## cologne1" not in text  # no runs there
    assert "Episodes of 3600 s, control step 10 s, yellow 3 s, maximum green 60 s" in text and "30.0 min for 2 training(s)" in text
    assert "| resco-dqn (best) | IDQN | 6 | 31.0 | 5.0 |" in text
    said = re.search(r"\*\*Targets\*\*: (.*)\.$", text, re.MULTILINE).group(1)
    # 31 against IDQN 32.95: -5.9 %; max-wave 32 is beaten; lane MP 54 against 52.55 (+2.8 %) and Greedy 34.32 (+57.3 %)
    assert "RESCO's best learner (IDQN 32.95 s) reached (-5.9 %)" in said and "(max-wave 32.0 s) beaten" in said
    assert "max-pressure-lane 54.0 s vs RESCO MaxPressure 52.55 s: +2.8 % (at or below: missed), vs RESCO Greedy 34.32 s: +57.3 % (within 10 %: missed)" in said
    assert "A search map" not in text  # the committed search maps are cologne3 and ingolstadt7
    # grid4x4 only has learners; 31 <= 32.95 (IDQN) and 31 < 32 (max-wave)
    assert "- resco-dqn: tested on 1 of 1 maps; at or below RESCO's best published learner on 1 of the 1 of them with published numbers, and below our best rule-based controller on 1 of 1." in text
    searched = replace(plan, resco_search=replace(plan.resco_search, maps=("grid4x4", "cologne3")))
    report_resco(tmp_path, searched.scale("reduced"), searched)
    assert "## grid4x4\n\nA search map: the learner configuration was chosen on its validation episodes" in (tmp_path / "resco" / "README.md").read_text()
    # the search's choice is named; a configuration with no test runs says so
    (tmp_path / SEARCH_ROOT).mkdir(parents=True)
    (tmp_path / SEARCH_ROOT / "chosen.json").write_text(json.dumps({"candidate": "resco-dqn"}))
    both = replace(plan, resco=replace(plan.resco, configs=("other", "resco-dqn")))
    report_resco(tmp_path, both.scale("reduced"), both)
    text = (tmp_path / "resco" / "README.md").read_text()
    assert "- resco-dqn (the search's choice): tested on 1 of 1 maps;" in text and "- other: tested on 0 of 1 maps." in text
    assert text.index("- resco-dqn (the search's choice)") < text.index("- other:")


def test_the_published_numbers():
    refs = published()
    assert set(refs) == {"grid4x4", "arterial4x4", "cologne8", "ingolstadt21"}  # the other four: not measured from RESCO's result files
    assert refs["grid4x4"]["Fixed"] is None and refs["arterial4x4"]["FMA2C"] == 654.1 and refs["ingolstadt21"]["IDQN"] == 59.64


def test_controllers_on_one_map_end_to_end(tmp_path):
    """reproduce resco --scale quick on cologne1, one controller, no training: the protocol in the
    runs' files, and the report's numbers from them."""
    plan = tmp_path / "plan.toml"
    plan.write_text(with_resco('maps = ["cologne1"]\ncontrollers = ["max-wave"]\nconfigs = []\nepisode_s = { quick = 300.0 }'))
    out = tmp_path / "results"
    cmd = [sys.executable, str(ROOT / "experiments" / "run.py"), "reproduce", "resco", "--scale", "quick", "--plan", str(plan), "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    delays = []
    for k in (9001, 9002, 9003):
        folder = out / f"resco/cologne1/controllers/max-wave/seed{k}"
        env = json.loads((folder / "config.json").read_text())["env"]
        assert (env["episode_s"], env["seed"], env["warmup_s"], env["timing"]["control_step_s"]) == (300.0, k, 0.0, 10.0)
        delays.append(json.loads((folder / "summary.json").read_text())["trip_delay_s"])
    text = (out / "resco" / "README.md").read_text()
    assert f"| max-wave | Greedy | 3 | {sum(delays) / 3:.1f} |" in text and "not published as numbers (RESCO's repository shows this map's results only in a figure)" in text
    refused = subprocess.run([*cmd, "--sumocfg", "my.sumocfg"], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert refused.returncode == 2 and "reproduce resco runs RESCO's own maps" in refused.stderr


def test_lane_max_pressure_meets_its_targets_below_or_slightly_above():
    rows = [{"kind": "controller", "controller": "max-pressure-lane", "trip_delay_s": 37.0}]
    line = targets(rows, {"MaxPressure": 52.55, "Greedy": 34.32})
    # (37 - 52.55) / 52.55 = -29.6 %: at or below RESCO's MP; (37 - 34.32) / 34.32 = +7.8 %: within 10 % of its Greedy
    assert "vs RESCO MaxPressure 52.55 s: -29.6 % (at or below: met), vs RESCO Greedy 34.32 s: +7.8 % (within 10 %: met)" in line
    rows[0]["trip_delay_s"] = 38.0  # +10.7 % above Greedy
    assert "(within 10 %: missed)" in targets(rows, {"MaxPressure": 52.55, "Greedy": 34.32})


def test_a_map_without_learners_names_its_best_rule_based_controller():
    rows = [{"kind": "controller", "controller": c, "trip_delay_s": d} for c, d in (("max-wave", 18.5), ("fixed-time", 35.9))]
    assert targets(rows, {}) == "no learner finished yet; our best rule-based controller max-wave 18.5 s"


def test_the_targets_judge_the_first_configurations_best_learners_not_the_lowest_test_row():
    rows = [
        {"kind": "controller", "controller": "max-wave", "trip_delay_s": 30.0},
        {"kind": "learner", "controller": "chosen (best)", "trip_delay_s": 33.0},
        {"kind": "learner", "controller": "chosen (final)", "trip_delay_s": 29.0},
        {"kind": "learner", "controller": "other (best)", "trip_delay_s": 20.0},
    ]
    assert headline(rows)["controller"] == "chosen (best)"
    assert targets(rows, {}) == "learner chosen (best) 33.0 s; our best rule-based controller (max-wave 30.0 s) NOT beaten"
