"""Reproduction: run sets generated from the plan, % improvement by hand, a quick end-to-end run."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from sb3_tsc.reproduce import experiment_runs, load_plan, plan_runs, scale_from_plan
from sb3_tsc.reproduce.tables import improvement_pct, intersection_table, mean_spread

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "experiments" / "configs" / "reproduce.toml"


@pytest.fixture(scope="module")
def plan():
    return load_plan(PLAN)


def test_weights_runs(plan):
    scale = scale_from_plan(plan, "reduced")
    runs = experiment_runs("weights", scale, plan)
    trains = [r for r in runs if r.kind == "train"]
    evals = [r for r in runs if r.kind == "evaluate"]
    assert sorted(r.params["self_weight"] for r in trains) == sorted([0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 100.0, 1000.0] * 5)  # every seed
    assert {r.params["scheme"] for r in trains} == {"s2r2l"}
    assert {r.params["seed"] for r in trains} == {0, 1, 2, 3, 4} and {r.params["seed"] for r in runs if r.kind != "train"} == set(scale.test_seeds)
    baselines = {(r.params["controller"], r.params["seed"]): r.key for r in runs if r.kind == "controller"}
    # shared with testing: the same test episodes
    assert baselines == {(c, t): f"testing/controllers/{c}/seed{t}" for c in ("max-pressure", "fixed-time", "random") for t in scale.test_seeds}
    assert len(evals) == 45 and all(e.needs == (e.params["checkpoint"],) for e in evals)
    assert {e.params["checkpoint"] for e in evals} == {t.key for t in trains}
    assert all(t.params["episodes"] == 8 and t.params["episode_s"] == 3000.0 for t in trains)
    assert all(e.params["seconds"] == 10000.0 for e in evals)


def test_sensitivity_and_testing_runs(plan):
    scale = scale_from_plan(plan, "reduced")
    sens = experiment_runs("sensitivity", scale, plan)
    greens = sorted(r.params["max_green_s"] for r in sens if r.kind == "evaluate")
    assert greens == [30.0, 40.0, 50.0, 60.0]
    mp = sorted(r.params["max_green_s"] for r in sens if r.kind == "controller")
    assert mp == sorted([30.0, 40.0, 50.0, 60.0] * 3) and {r.params["controller"] for r in sens if r.kind == "controller"} == {"max-pressure", "fixed-time", "random"}
    testing = experiment_runs("testing", scale, plan)
    evals = [r for r in testing if r.kind == "evaluate"]
    assert len(evals) == 2 * 3 * 5  # configs x schemes x seeds
    controllers = sorted((r.params["controller"], r.params["seed"]) for r in testing if r.kind == "controller")
    assert controllers == [(c, s) for c in ("fixed-time", "max-pressure", "max-pressure-lane", "random") for s in (7101, 7102, 7103, 7104, 7105)]
    # every run carries how it reads the demand (the calibrated default of the plan)
    assert {(r.params["reading"], r.params["demand_scale"]) for r in testing} == {("per_origin", plan.scenario.demand_scale)}
    training = experiment_runs("training", scale, plan)
    assert len([r for r in training if r.kind == "train"]) == 30
    baselines = [r for r in training if r.kind == "controller"]
    # the baselines run the validation episodes: train demand, the training's length and validation seed
    from sb3_tsc.runner import TrainConfig

    assert {(r.params["demand"], r.params["seconds"]) for r in baselines} == {("train", 3000.0)}
    assert sorted({r.params["seed"] for r in baselines}) == sorted(TrainConfig(seed=s).validation_seed for s in (0, 1, 2, 3, 4))
    assert {r.key.rsplit("/", 1)[1] for r in baselines} == {f"seed{s}" for s in (0, 1, 2, 3, 4)}  # named by training seed


def test_all_is_ordered_and_deduplicated(plan):
    scale = scale_from_plan(plan, "reduced")
    runs = plan_runs(["all"], scale, plan)
    keys = [r.key for r in runs]
    # 16 of the calibration (8 settings x 2 validation seeds); testing: 30 trainings, 30 tests, 4 controllers x 5 test seeds;
    # 3 baselines x 5 seeds on the validation episodes; sensitivity: 4 tests and 3 controllers x 4 greens (first seed);
    # t-SNE: 1 test; weights: 9 x 5 trainings and tests (its baselines are the testing ones);
    # and 4 generated networks x 5 seeds x (their inputs + 7 controllers)
    assert len(keys) == len(set(keys)) == 16 + 80 + 15 + 16 + 1 + 90 + 4 * 5 * 8
    position = {k: i for i, k in enumerate(keys)}
    for run in runs:
        for need in run.needs:
            assert position[need] < position[run.key]
    first_learned = min(i for i, r in enumerate(runs) if r.kind not in ("controller", "network"))
    assert all(r.kind in ("controller", "network") for r in runs[:first_learned])
    with pytest.raises(Exception, match="unknown scale"):
        scale_from_plan(plan, "huge")


def _summary(delays, queues, network_delay, network_queue):
    return {
        "mean_avg_delay_s": network_delay,
        "mean_queue_veh": network_queue,
        "intersections": {a: {"delay_s": d, "queue_veh": q} for a, d, q in zip(("X11", "X12"), delays, queues)},
    }


def test_improvement_over_max_pressure_by_hand():
    assert improvement_pct(200.0, 150.0) == 25.0
    assert improvement_pct(100.0, 120.0) == -20.0
    groups = {
        "max-pressure": [_summary([100, 50], [10, 20], 80, 30), _summary([120, 70], [14, 20], 100, 34)],
        "s2r2l": [_summary([80, 60], [9, 25], 70, 34), _summary([70, 80], [11, 25], 60, 36)],
    }
    rows = {r["intersection"]: r for r in intersection_table(groups, "delay_s")}
    # X11: MP mean 110, S2R2L mean 75 -> (110 - 75) / 110 = 31.818 %
    assert rows["X11"]["max-pressure"] == 110 and rows["X11"]["s2r2l"] == 75
    assert rows["X11"]["s2r2l_vs_max-pressure_pct"] == pytest.approx(35 / 110 * 100)
    # X12: MP 60, S2R2L 70 -> -16.667 %
    assert rows["X12"]["s2r2l_vs_max-pressure_pct"] == pytest.approx(-10 / 60 * 100)
    # Network: MP 90, S2R2L 65 -> 27.78 %; sample sd of MP network delay = 14.142
    assert rows["Network"]["s2r2l_vs_max-pressure_pct"] == pytest.approx(25 / 90 * 100)
    assert rows["Network"]["max-pressure_sd"] == pytest.approx(14.1421356)
    queue = {r["intersection"]: r for r in intersection_table(groups, "queue_veh")}
    assert queue["Network"]["s2r2l_vs_max-pressure_pct"] == pytest.approx((32 - 35) / 32 * 100)
    assert mean_spread([1.0, float("nan"), 3.0]) == (2.0, pytest.approx(1.4142136), 2)


def quick_testing_command(tmp_path: Path, plan_text: str) -> tuple[list[str], Path]:
    """``run.py reproduce testing --scale quick`` with the plan ``plan_text``; and its results root."""
    plan = tmp_path / "plan.toml"
    plan.write_text(plan_text)
    out = tmp_path / "results"
    return [sys.executable, str(ROOT / "experiments" / "run.py"), "reproduce", "testing", "--scale", "quick", "--out", str(out), "--plan", str(plan)], out


def test_quick_testing_end_to_end(tmp_path):
    text = PLAN.read_text().replace('[testing]           # 5.6.3', '[testing]  # one config for the test\n# 5.6.3')
    text = text.replace('schemes = ["idql", "s2rl", "s2r2l"]\nconfigs = ["thesis", "tuned"]\ncontrollers', 'schemes = ["idql", "s2rl", "s2r2l"]\nconfigs = ["thesis"]\ncontrollers')
    cmd, out = quick_testing_command(tmp_path, text)
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "note: at this scale 3 of the trainings never start learning" in proc.stdout  # so the equal numbers are explained
    for name in (
        "summary.csv",
        "summary.md",
        "table4_delay_thesis.csv",
        "table4_delay_thesis.md",
        "table5_queue_thesis.csv",
        "table5_queue_thesis.md",
        "fig18_test_timeseries_thesis.png",
        "fig19_normalised_thesis.png",
        "headline.csv",
        "headline.md",
    ):
        assert (out / "testing" / name).is_file(), name
    table = (out / "testing" / "table4_delay_thesis.md").read_text()
    assert "scale 'quick'" in table and "| X44 |" in table and "| Network |" in table
    for run in ("training/thesis/s2r2l/seed0", "testing/thesis/s2r2l/seed7001", "testing/controllers/max-pressure/seed7001"):
        assert (out / run / "run.json").is_file()
    again = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert again.returncode == 0 and "10 run(s) already finished, 0 to go" in again.stdout  # 3 trainings, 3 tests, 4 controllers


def test_a_failed_run_is_reported_and_the_others_finish(tmp_path):
    text = PLAN.read_text().replace('configs = ["thesis", "tuned"]\ncontrollers = ["max-pressure", "max-pressure-lane", "fixed-time", "random"]', 'configs = ["no-such-config"]\ncontrollers = ["max-pressure"]')
    assert 'configs = ["no-such-config"]' in text
    text = text.replace('schemes = ["idql", "s2rl", "s2r2l"]\nconfigs = ["no-such-config"]', 'schemes = ["s2r2l"]\nconfigs = ["no-such-config"]')
    cmd, out = quick_testing_command(tmp_path, text)
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert proc.returncode == 1
    assert "FAILED training/no-such-config/s2r2l/seed0" in proc.stdout
    assert "skipped testing/no-such-config/s2r2l/seed7001" in proc.stdout
    assert (out / "testing" / "controllers" / "max-pressure" / "seed7001" / "summary.json").is_file()


def test_calibration_runs_on_the_train_schedule_and_validation_seeds(plan):
    runs = plan_runs(["calibration"], scale_from_plan(plan, "quick"), plan)
    assert len(runs) == 16 and {r.params["seconds"] for r in runs} == {600.0}
    assert all(r.kind == "controller" and r.params["controller"] == "max-pressure" and r.params["demand"] == "train" for r in runs)
    settings = {(r.params["reading"], r.params["demand_scale"]) for r in runs}
    assert settings == {("per_origin", f) for f in (0.75, 0.9, 1.0, 1.25, 1.5, 2.0)} | {("per_pair", 0.3), ("per_pair", 0.4)}
    assert {r.params["seed"] for r in runs} == {2001, 2002} == set(plan.search.validation_seeds)
    assert "calibration/per_origin/x0.75/seed2001" in {r.key for r in runs}
    reduced = plan_runs(["calibration"], scale_from_plan(plan, "reduced"), plan)
    assert {r.params["seconds"] for r in reduced} == {r.params["seconds"] for r in plan_runs(["calibration"], scale_from_plan(plan, "paper"), plan)} == {20000.0}
    assert plan.calibration.describe(scale_from_plan(plan, "reduced")) == (
        "scale 'reduced': Max Pressure, episodes of 20000 s of the train schedule on validation seeds [2001, 2002], "
        "readings per_origin x0.75, x0.9, x1, x1.25, x1.5, x2; per_pair x0.3, x0.4"
    )


# crafted summaries: (reading, scale) -> per seed (queue, fuel, entry_wait_over_limit_share or None for a summary without it)
CRAFTED = {
    ("per_origin", 0.75): [(120.0, 300.0, 0.0), (120.0, 300.0, 0.0)],
    ("per_origin", 1.0): [(150.0, 380.0, 0.01), (160.0, 390.0, 0.03)],  # mean share 0.02: under 0.05
    ("per_origin", 1.25): [(165.0, 395.0, None), (165.0, 395.0, None)],  # no share: never the light level
    ("per_origin", 1.5): [(170.0, 400.0, 0.0), (176.0, 410.0, 0.1)],  # mean share exactly 0.05: not under
    ("per_origin", 2.0): [(250.0, 500.0, 0.3), (250.0, 500.0, 0.3)],
    ("per_pair", 0.4): [(172.0, 404.0, 0.0), (172.0, 404.0, 0.0)],  # closest to the thesis, but not per_origin
}


def write_crafted(root: Path) -> None:
    import json

    for (reading, factor), per_seed in CRAFTED.items():
        for seed, (queue, fuel, share) in zip((2001, 2002), per_seed):
            folder = root / "calibration" / reading / f"x{factor:g}" / f"seed{seed}"
            folder.mkdir(parents=True)
            summary = {
                "mean_queue_veh": queue, "mean_fuel_ml_s": fuel, "mean_avg_delay_s": 90.0, "trip_delay_s": 120.0,
                "throughput_veh_h": 3000.0, "loaded": 100, "departed": 80, "dropped": 0, "intersections": {},
                "mean_avg_delay_incl_entering_s": 100.0 + seed - 2001,
            }  # fmt: skip
            if share is not None:
                summary["entry_wait_over_limit_share"] = share
            (folder / "summary.json").write_text(json.dumps(summary))
    old = root / "calibration" / "per_origin" / "x1" / "seed0"  # a run of an older plan beside them: not read
    old.mkdir()
    (old / "summary.json").write_text(json.dumps({"mean_queue_veh": 1e6, "mean_fuel_ml_s": 1e6, "entry_wait_over_limit_share": 1.0, "intersections": {}}))


def test_the_two_choices_of_the_calibration_by_hand(tmp_path, plan):
    import csv
    import json
    from dataclasses import replace

    from sb3_tsc.reproduce.calibration import report_calibration
    from sb3_tsc.reproduce.sections import CalibrationPlan

    readings = {"per_origin": [0.75, 1.0, 1.25, 1.5, 2.0], "per_pair": [0.4]}
    small = replace(plan, calibration=CalibrationPlan(readings=readings, episode_s={"quick": 600.0}, seeds=[2001, 2002]))
    write_crafted(tmp_path)
    report_calibration(tmp_path, scale_from_plan(plan, "quick"), small)
    with (tmp_path / "calibration" / "summary.csv").open() as f:
        rows = {(r["reading"], float(r["scale"])): r for r in csv.DictReader(f)}
    x1 = rows[("per_origin", 1.0)]
    # means over the two seeds only: queue 155, fuel 385, share 0.02, delay incl. entering (100 + 101) / 2
    assert (float(x1["mean_queue_veh"]), float(x1["mean_fuel_ml_s"]), float(x1["seeds"])) == (155.0, 385.0, 2)
    assert float(x1["entry_wait_over_limit_share"]) == pytest.approx(0.02) and float(x1["mean_avg_delay_incl_entering_s"]) == 100.5
    # |155 / 171.4 - 1| + |385 / 403.7 - 1| = 0.09568 + 0.04632; per_pair x0.4: |172 / 171.4 - 1| + |404 / 403.7 - 1| = 0.00350 + 0.00074
    assert float(x1["distance"]) == pytest.approx(0.1420, abs=1e-4)
    assert float(rows[("per_pair", 0.4)]["distance"]) == pytest.approx(0.0042, abs=1e-4)
    assert rows[("per_origin", 1.25)]["entry_wait_over_limit_share"] == ""  # no share in its summaries
    chosen = json.loads((tmp_path / "calibration" / "chosen.json").read_text())
    assert chosen["thesis_match"]["reading"] == "per_pair" and chosen["thesis_match"]["demand_scale"] == 0.4
    assert chosen["thesis_match"]["distance"] == pytest.approx(172 / 171.4 - 1 + 404 / 403.7 - 1)
    # x1.5's mean share is 0.05 (not under), x1.25 has none, x2 is over: the largest under 0.05 is x1
    assert chosen["light"] == {"reading": "per_origin", "demand_scale": 1.0, "entry_wait_over_limit_share": pytest.approx(0.02)}
    assert chosen["demand"] == "train" and chosen["seeds"] == [2001, 2002]
    text = (tmp_path / "calibration" / "summary.md").read_text()
    assert "Thesis match, chosen by the rule (smallest |queue error| + |fuel error|): **per_pair x0.4**" in text
    assert "is under 0.05): **per_origin x1**" in text and "on the train schedule" in text
    header = text.splitlines()[2]
    for column in ("queue (veh)", "fuel (ml/s)", "delay (s)", "trip delay (s)", "throughput (veh/h)", "loaded", "departed", "entry wait > 120 s share", "delay incl. entering (s)"):
        assert f"| {column} |" in header, column
    assert "| per_origin | 1.000 | 2 | 155.000 |" in text


def test_no_light_level_when_every_share_is_over(tmp_path, plan):
    import json
    from dataclasses import replace

    from sb3_tsc.reproduce.calibration import report_calibration
    from sb3_tsc.reproduce.sections import CalibrationPlan

    small = replace(plan, calibration=CalibrationPlan(readings={"per_origin": [2.0]}, episode_s={"quick": 600.0}, seeds=[2001, 2002]))
    write_crafted(tmp_path)
    report_calibration(tmp_path, scale_from_plan(plan, "quick"), small)
    chosen = json.loads((tmp_path / "calibration" / "chosen.json").read_text())
    assert chosen["light"] is None and chosen["thesis_match"]["demand_scale"] == 2.0
    assert "none (no per_origin scale has a share under 0.05)" in (tmp_path / "calibration" / "summary.md").read_text()


def test_networks_made_with_sumo_tools_end_to_end(tmp_path, plan):
    """reproduce networks: inputs made with netgenerate and randomTrips.py, every controller on
    them, the table; inputs that are gone are made again without rerunning the controllers."""
    import json
    import shutil

    text = PLAN.read_text().split("[networks]")[0] + (
        '[networks]\nseconds = 600.0\nseeds = "all"\ncontrollers = ["max-pressure-lane", "fixed-time", "sumo-static"]\n'
        '[networks.nets.tiny]\nnetgenerate = ["--grid", "--grid.number", "3", "--grid.length", "150", "--default.lanenumber", "2", '
        '"--turn-lanes", "1", "--turn-lanes.length", "40", "--tls.guess", "true"]\ntrip_period_s = 3.0\n'
    )
    (tmp_path / "plan.toml").write_text(text)
    out = tmp_path / "results"
    cmd = [sys.executable, str(ROOT / "experiments" / "run.py"), "reproduce", "networks", "--scale", "quick", "--out", str(out), "--plan", str(tmp_path / "plan.toml")]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    table = (out / "networks" / "summary.md").read_text()
    assert "| tiny | max-pressure-lane | 1 |" in table and "| tiny | sumo-static | 1 |" in table and "tiny: max-pressure-lane" in table
    summary = json.loads((out / "networks" / "tiny" / "fixed-time" / "seed0" / "summary.json").read_text())
    assert summary["arrived"] > 0
    shutil.rmtree(out / "networks" / "tiny" / "inputs" / "seed0" / "sumo", ignore_errors=True)
    (out / "networks" / "tiny" / "inputs" / "seed0" / "net.net.xml").unlink()
    again = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert again.returncode == 0 and "3 run(s) already finished, 1 to go" in again.stdout
    assert (out / "networks" / "tiny" / "inputs" / "seed0" / "net.net.xml").is_file()


def test_reproduce_on_your_own_sumocfg(tmp_path, own_sumocfg):
    """reproduce testing --sumocfg: training, test and baselines all on the user's files."""
    import json

    cfg = own_sumocfg()
    text = PLAN.read_text().replace(
        'schemes = ["idql", "s2rl", "s2r2l"]\nconfigs = ["thesis", "tuned"]\ncontrollers = ["max-pressure", "max-pressure-lane", "fixed-time", "random"]',
        'schemes = ["idql"]\nconfigs = ["thesis"]\ncontrollers = ["max-pressure"]',
        1,
    )
    assert 'schemes = ["idql"]\nconfigs = ["thesis"]' in text
    cmd, out = quick_testing_command(tmp_path, text)
    proc = subprocess.run([*cmd, "--sumocfg", str(cfg)], capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    trained = json.loads((out / "training" / "thesis" / "idql" / "seed0" / "config.json").read_text())["train"]
    assert trained["scenario"]["sumocfg"] == str(cfg)
    for run in ("testing/thesis/idql/seed7001", "testing/controllers/max-pressure/seed7001"):
        saved = json.loads((out / run / "config.json").read_text())
        assert saved["eval"]["scenario"]["sumocfg"] == str(cfg), run
    assert "| thesis | idql | 1 |" in (out / "testing" / "headline.md").read_text()
