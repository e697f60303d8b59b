"""The chapter-6 run set: which runs it declares, and its curves table from a crafted results tree."""

import json
from dataclasses import replace
from pathlib import Path

import pytest

from sb3_tsc.reproduce import Scale, load_plan, plan_runs, scale_from_plan
from sb3_tsc.reproduce.sim2real import curve_rows, report_sim2real
from sb3_tsc.runner.sim_to_real import real_evaluation_seed

PLAN = Path(__file__).resolve().parents[1] / "experiments" / "configs" / "reproduce.toml"


@pytest.fixture(scope="module")
def plan():
    return load_plan(PLAN)


def test_every_seed_trains_twice_and_compares_like_with_like(plan):
    scale = scale_from_plan(plan, "reduced")
    runs = {r.key: r for r in plan_runs(["sim2real"], scale, plan)}
    sec = plan.sim2real
    per_seed = 2 + 2 + 2 * len(sec.controllers) + len(sec.methods) + 1
    assert len(runs) == per_seed * len(scale.seeds)
    base = "sim_to_real/seed1"
    sim_train, dr_train = runs[f"{base}/training/sim"], runs[f"{base}/training/randomised"]
    assert sim_train.params["config"] == "ppo" and "randomise" not in sim_train.params
    assert dr_train.params["randomise"] == sec.randomise
    # the reality's settings reach every "real" run and no simulated one
    real = [r for k, r in runs.items() if k.startswith(f"{base}/real/")]
    assert real and all(r.params["reality"] == sec.reality for r in real)
    assert all("reality" not in r.params for k, r in runs.items() if "/sim/" in k or "/training/" in k)
    # the controllers' episodes in sim and in real are the learners' real evaluation episode
    e = real_evaluation_seed(1)
    assert runs[f"{base}/real/max-pressure"].params["seed"] == e == runs[f"{base}/sim/max-pressure"].params["seed"] == runs[f"{base}/sim/ppo"].params["seed"]
    # PPO on the scheme comparison's own test episode (training seed 1's test seed, the testing length)
    test_seed = dict(scale.pairs())[1]
    assert test_seed in scale.test_seeds and test_seed not in scale.seeds
    assert runs[f"{base}/sim/ppo-test"].params["seed"] == test_seed and runs[f"{base}/sim/ppo-test"].params["seconds"] == scale.eval_episode_s
    assert runs[f"{base}/real/importance"].needs == (f"{base}/training/sim",)
    assert runs[f"{base}/real/randomised"].needs == (f"{base}/training/randomised",)
    assert runs[f"{base}/real/randomised"].params["method"] == "zero-shot"


def point(delay, trip, throughput, episodes):
    return {"real_episodes": episodes, "mean_avg_delay_s": delay, "trip_delay_s": trip, "throughput_veh_h": throughput}


def test_the_curves_table_averages_the_seeds_by_hand(tmp_path, plan):
    scale = replace(scale_from_plan(plan, "quick"), seeds=(0, 1), test_seeds=(7001, 7002))  # the report reads the scale's seeds
    for seed, shift in ((0, 0.0), (1, 10.0)):
        base = tmp_path / "sim_to_real" / f"seed{seed}"
        curve = [point(100.0 + shift, 200.0, 5000.0, 0), point(90.0 + shift, 190.0, 5100.0, 1)]
        (base / "real" / "importance").mkdir(parents=True)
        (base / "real" / "importance" / "curve.json").write_text(json.dumps({"curve": curve}))
        (base / "real" / "max-pressure").mkdir(parents=True)
        (base / "real" / "max-pressure" / "summary.json").write_text(json.dumps(point(95.0 + shift, 205.0, 5050.0, None)))
    rows = {(r["controller"], r["real_episodes"]): r for r in curve_rows(tmp_path, (0, 1), ["importance"], ["max-pressure"])}
    assert rows[("importance", "0")]["mean_avg_delay_s"] == pytest.approx(105.0)
    assert rows[("importance", "1")]["mean_avg_delay_s"] == pytest.approx(95.0)
    # t(0.975, 1) * sd / sqrt(2) = 12.706 * 7.071 / 1.414
    assert rows[("importance", "1")]["mean_avg_delay_s_ci95"] == pytest.approx(12.7062 * 7.0711 / 1.4142, rel=1e-3)
    assert rows[("max-pressure (real)", "-")]["throughput_veh_h"] == pytest.approx(5050.0) and rows[("max-pressure (real)", "-")]["seeds"] == 2
    plan = replace(plan, sim2real=replace(plan.sim2real, methods=["importance"], controllers=["max-pressure"]))
    for seed, test_seed, delay in ((0, 7001, 80.0), (1, 7002, 90.0)):  # the scheme comparison's Max Pressure on the same test episodes
        (tmp_path / "testing" / "controllers" / "max-pressure" / f"seed{test_seed}").mkdir(parents=True)
        (tmp_path / "testing" / "controllers" / "max-pressure" / f"seed{test_seed}" / "summary.json").write_text(json.dumps(point(delay, 200.0, 5000.0, None)))
        (tmp_path / "sim_to_real" / f"seed{seed}" / "sim" / "ppo-test").mkdir(parents=True)
        (tmp_path / "sim_to_real" / f"seed{seed}" / "sim" / "ppo-test" / "summary.json").write_text(json.dumps(point(delay + 4.0, 210.0, 4900.0, None)))
    written = report_sim2real(tmp_path, scale, plan)
    assert [p.name for p in written] == ["curves.csv", "ppo_in_simulation.md", "curves.md", "curves.png"]
    table = (tmp_path / "sim_to_real" / "ppo_in_simulation.md").read_text()
    assert "| PPO agents (sim/ppo-test) | 2 | 89.0 |" in table and "| Max Pressure | 2 | 85.0 |" in table
    assert "| importance | 1 |" in (tmp_path / "sim_to_real" / "curves.md").read_text()


def test_the_changes_are_paired_by_seed_by_hand(tmp_path):
    from sb3_tsc.reproduce.sim2real import change_rows, seed_points

    for seed, (zero, tuned) in enumerate(((100.0, 90.0), (110.0, 88.0))):  # -10 % and -20 % after one real episode
        base = tmp_path / "sim_to_real" / f"seed{seed}" / "real"
        for method, curve in (("zero-shot", [point(zero, 200.0, 5000.0, 0)]), ("importance", [point(zero, 200.0, 5000.0, 0), point(tuned, 180.0, 5000.0, 1)])):
            (base / method).mkdir(parents=True)
            (base / method / "curve.json").write_text(json.dumps({"curve": curve}))
        (base / "max-pressure").mkdir()
        (base / "max-pressure" / "summary.json").write_text(json.dumps(point(zero * 1.25, 250.0, 4000.0, None)))
    rows = {r["compared"]: r for r in change_rows(seed_points(tmp_path, (0, 1), ["zero-shot", "importance"], ["max-pressure"]), ["zero-shot", "importance"], 1)}
    assert set(rows) == {"importance after 1", "zero-shot after 0"}  # nothing without its baseline
    # mean -15 %, half-width t(0.975, 1) * sd / sqrt(2) = 12.706 * 7.071 / 1.414 = 63.5
    assert rows["importance after 1"]["mean_avg_delay_s"] == "-15.0 % [-78.5, +48.5]" and rows["importance after 1"]["seeds"] == 2
    assert rows["importance after 1"]["trip_delay_s"] == "-10.0 % [-10.0, -10.0]"
    assert rows["zero-shot after 0"]["against"] == "max-pressure (real)" and rows["zero-shot after 0"]["mean_avg_delay_s"] == "-20.0 % [-20.0, -20.0]"
    assert rows["zero-shot after 0"]["throughput_veh_h"] == "+25.0 % [+25.0, +25.0]"


def test_a_tiny_run_set_trains_fine_tunes_and_reports(tmp_path, plan):
    """Every run type of the experiment, with episodes of 400 s (Max Pressure's 300 s warm-up, then 20 control steps)."""
    from sb3_tsc.reproduce import execute
    from sb3_tsc.reproduce.sim2real import report_sim2real

    configs = tmp_path / "configs"
    configs.mkdir()
    text = (PLAN.parent / "ppo.toml").read_text().replace("n_steps = 256", "n_steps = 8").replace("batch_size = 64", "batch_size = 4")
    (configs / "ppo.toml").write_text(text.replace("validation_every = 5", "validation_every = 0"))
    tiny = replace(
        plan,
        scales={**plan.scales, "tiny": Scale("tiny", 400.0, 1, 400.0, (0,), test_seeds=(7001,))},
        sim2real=replace(
            plan.sim2real, train_episodes=1, real_episode_s=400.0, real_episodes=1, sim_episodes=1,
            methods=["importance"], controllers=["max-pressure"], fine_tune={"epochs": 1, "critic_epochs": 2},
        ),
    )  # fmt: skip
    scale = scale_from_plan(tiny, "tiny")
    runs = plan_runs(["sim2real"], scale, tiny)
    status = execute(runs, tmp_path / "results", configs, workers=2, echo=False)
    assert set(status.values()) == {"finished"}, status
    curve = json.loads((tmp_path / "results" / "sim_to_real" / "seed0" / "real" / "importance" / "curve.json").read_text())["curve"]
    assert [p["real_episodes"] for p in curve] == [0, 1]
    # the "real" episodes ran on the perturbed demand: the reality's drivers are in their route file
    routes = next((tmp_path / "results" / "sim_to_real" / "seed0" / "real" / "max-pressure").rglob("*.rou.xml")).read_text()
    assert 'vTypeDistribution id="car"' in routes and "tau=" in routes
    trained = json.loads((tmp_path / "results" / "sim_to_real" / "seed0" / "training" / "randomised" / "config.json").read_text())
    assert trained["train"]["scenario"]["randomise"] == plan.sim2real.randomise
    written = report_sim2real(tmp_path / "results", scale, tiny)
    assert (tmp_path / "results" / "sim_to_real" / "curves.md") in written
