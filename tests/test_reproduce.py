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
    assert sorted(r.params["self_weight"] for r in trains) == [0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 100.0, 1000.0]
    assert {r.params["scheme"] for r in trains} == {"s2r2l"}
    assert {r.params["seed"] for r in runs} == {0}  # the first seed only
    baselines = {r.params["controller"]: r.key for r in runs if r.kind == "controller"}
    assert baselines == {c: f"testing/controllers/{c}/seed0" for c in ("max-pressure", "fixed-time", "random")}  # shared with testing
    assert len(evals) == 9 and all(e.needs == (e.params["checkpoint"],) for e in evals)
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
    assert len(evals) == 2 * 3 * 3  # configs x schemes x seeds
    controllers = sorted((r.params["controller"], r.params["seed"]) for r in testing if r.kind == "controller")
    assert controllers == [(c, s) for c in ("fixed-time", "max-pressure", "max-pressure-lane", "random") for s in (0, 1, 2)]
    # every run carries how it reads the demand (the calibrated default of the plan)
    assert {(r.params["reading"], r.params["demand_scale"]) for r in testing} == {("per_origin", 2.0)}
    training = experiment_runs("training", scale, plan)
    assert len([r for r in training if r.kind == "train"]) == 18
    baselines = [r for r in training if r.kind == "controller"]
    # the baselines run the validation episodes: train demand, the training's length and validation seed
    from sb3_tsc.runner import TrainConfig

    assert {(r.params["demand"], r.params["seconds"]) for r in baselines} == {("train", 3000.0)}
    assert sorted({r.params["seed"] for r in baselines}) == sorted(TrainConfig(seed=s).validation_seed for s in (0, 1, 2))


def test_all_is_ordered_and_deduplicated(plan):
    scale = scale_from_plan(plan, "reduced")
    runs = plan_runs(["all"], scale, plan)
    keys = [r.key for r in runs]
    # 80 of section 5.6 (random and fixed time beside MP, in the max-green study too), 24 of the calibration,
    # Max Pressure on lanes beside the test baselines (3 seeds), 3 baselines x 3 seeds on the validation episodes,
    # and 4 generated networks x 3 seeds x (their inputs + 7 controllers)
    assert len(keys) == len(set(keys)) == 104 + 3 + 9 + 4 * 3 * 8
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
    for run in ("training/thesis/s2r2l/seed0", "testing/thesis/s2r2l/seed0", "testing/controllers/max-pressure/seed0"):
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
    assert "skipped testing/no-such-config/s2r2l/seed0" in proc.stdout
    assert (out / "testing" / "controllers" / "max-pressure" / "seed0" / "summary.json").is_file()


def test_calibration_runs_and_the_rule_of_choice_by_hand(tmp_path, plan):
    import json
    from dataclasses import replace

    from sb3_tsc.reproduce.calibration import report_calibration
    from sb3_tsc.reproduce.sections import CalibrationPlan

    quick = scale_from_plan(plan, "quick")
    runs = plan_runs(["calibration"], quick, plan)
    assert len(runs) == 8 and {r.params["seconds"] for r in runs} == {600.0}
    assert {(r.params["reading"], r.params["demand_scale"]) for r in runs} >= {("per_pair", 1.0), ("per_origin", 2.0)}
    assert all(r.kind == "controller" and r.params["controller"] == "max-pressure" and r.params["demand"] == "test" for r in runs)
    small = replace(plan, calibration=CalibrationPlan(readings={"per_pair": [1.0], "per_origin": [2.0]}, episode_s={"quick": 600.0}))
    for key, queue, fuel in (("per_pair/x1", 250.0, 692.0), ("per_origin/x2", 180.0, 400.0)):
        folder = tmp_path / "calibration" / key / "seed0"
        folder.mkdir(parents=True)
        summary = {"mean_queue_veh": queue, "mean_fuel_ml_s": fuel, "mean_avg_delay_s": 90.0, "loaded": 100, "departed": 80, "dropped": 20, "intersections": {}}
        (folder / "summary.json").write_text(json.dumps(summary))
    report_calibration(tmp_path, quick, small)
    with (tmp_path / "calibration" / "summary.csv").open() as f:
        import csv

        rows = {r["reading"]: r for r in csv.DictReader(f)}
    # |250 / 171.4 - 1| + |692 / 403.7 - 1| = 0.4586 + 0.7142; |180 / 171.4 - 1| + |400 / 403.7 - 1| = 0.0502 + 0.0092 (csv: 4 decimals)
    assert float(rows["per_pair"]["distance"]) == pytest.approx(1.1728, abs=1e-4)
    assert float(rows["per_origin"]["distance"]) == pytest.approx(0.0593, abs=1e-4)
    assert float(rows["per_origin"]["dropped_share"]) == pytest.approx(0.2)
    assert "**per_origin x2**" in (tmp_path / "calibration" / "summary.md").read_text()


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
    for run in ("testing/thesis/idql/seed0", "testing/controllers/max-pressure/seed0"):
        saved = json.loads((out / run / "config.json").read_text())
        assert saved["eval"]["scenario"]["sumocfg"] == str(cfg), run
    assert "| thesis | idql | 1 |" in (out / "testing" / "headline.md").read_text()
