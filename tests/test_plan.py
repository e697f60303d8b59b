"""The experiment plan: one typed, checked object; a bad plan, or run folders made under another
plan, refused in one line before any run starts."""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce import Plan, Scale, load_plan, plan_runs, scale_from_plan
from sb3_tsc.reproduce.executor import Schedule, check_folders, run_config
from sb3_tsc.reproduce.specs import RunSpec

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "experiments" / "configs" / "reproduce.toml"
CONFIGS = ROOT / "experiments" / "configs"
TEXT = PLAN.read_text()


def edited(old: str, new: str, text: str = TEXT) -> str:
    """The committed plan with the first ``old`` (a regular expression) replaced by ``new``."""
    changed, count = re.subn(old, new, text, count=1, flags=re.MULTILINE)
    assert count == 1, old
    return changed


def write_plan(folder: Path, text: str) -> Path:
    path = folder / "plan.toml"
    path.write_text(text)
    return path


# (plan text, what the one-line message must say)
BAD_PLANS = {
    "unknown key in [scales.quick]": (edited(r"^seeds = \[0\]$", "seeds = [0]\nepisodes = 3"), "unknown [scales.quick] setting(s) episodes; valid: eval_episode_s, seeds, test_seeds, train_episode_s, train_episodes"),
    "quoted number": (edited(r"^train_episode_s = 600.0$", 'train_episode_s = "600"'), '[scales.quick] train_episode_s = "600" is text, not a number; write e.g. train_episode_s = 600.0'),
    "no training episodes": (edited(r"^train_episodes = 2$", "train_episodes = 0"), "[scales.quick] train_episodes = 0 is below 1; write e.g. train_episodes = 2"),
    "negative seed": (edited(r"^seeds = \[0\]$", "seeds = [-1]"), "[scales.quick] seeds = [-1]: -1 is below 0; write e.g. seeds = [0, 1, 2]"),
    "nan": (edited(r"^train_episode_s = 600.0$", "train_episode_s = nan"), "[scales.quick] train_episode_s = nan is not a finite number; write e.g. train_episode_s = 600.0"),
    "inf": (edited(r"^eval_episode_s = 600.0$", "eval_episode_s = inf"), "[scales.quick] eval_episode_s = inf is not a finite number"),
    "unknown controller": (
        edited(r'^controllers = \["max-pressure", "max-pressure-lane", "fixed-time", "random"\]', 'controllers = ["max-pressure", "max-presure"]'),
        '[testing] controllers = ["max-pressure", "max-presure"]: "max-presure" is not a known controller (known: max-pressure, max-pressure-lane',
    ),
    "scales = 5": ("scales = 5\n" + TEXT[TEXT.index("[scenario]") :], "scales = 5 is not a table of scales; write one [scales.<name>] table per scale"),
}

MORE_BAD_PLANS = {
    "unknown table": (TEXT + "\n[testting]\nconfigs = []\n", "unknown plan setting(s) testting; valid: calibration"),
    "unknown key in [testing]": (edited(r"^(\[testing\].*)$", '\\1\nscheme = "s2r2l"'), "unknown [testing] setting(s) scheme; valid: configs, controllers, schemes, seeds"),
    "missing key": (edited(r'^(\[tsne\].*)\nconfigs = \["tuned"\]$', "\\1"), "[tsne] has no configs; add it"),
    "seed choice": (edited(r'^(\[tsne\].*\nconfigs = \["tuned"\]\n)seeds = "first"', '\\1seeds = "some"'), '[tsne] seeds = "some" is not a choice of the scale\'s seeds'),
    "unknown scheme": (edited(r'^schemes = \["idql", "s2rl", "s2r2l"\]', 'schemes = ["idql", "s2rll"]'), '[training] schemes = ["idql", "s2rll"]: "s2rll" is not a known scheme'),
    "negative self weight": (edited(r"^self_weights = \[0.0,", "self_weights = [-1.0,"), "[weights] self_weights = [-1.0,"),
    "repeated seed": (edited(r"^seeds = \[0, 1, 2, 3, 4\]", "seeds = [0, 1, 1, 3, 4]"), "[scales.reduced] seeds = [0, 1, 1, 3, 4] repeats 1; give each seed once"),
    "bool for a count": (edited(r"^train_episodes = 2$", "train_episodes = true"), "[scales.quick] train_episodes = true is not a whole number"),
    "zero max green": (edited(r"^max_green_s = \[30.0,", "max_green_s = [0.0,"), "[sensitivity] max_green_s = [0.0, 40.0, 50.0, 60.0]: 0.0 is not above 0"),
    "unknown reading": (edited(r'^reading = "per_origin"', 'reading = "per_lane"'), '[scenario] reading = "per_lane" is unknown; choose one of per_pair, per_origin'),
    "per-scale table names no scale of the plan": (edited(r"paper = 50 \}", "papr = 50 }"), "[sim2real] train_episodes names scale(s) papr the plan does not have; use quick, reduced, paper"),
    "search path": (edited(r'^"learner.learning_rate" =', '"learner.learing_rate" ='), "[search.space] learner.learing_rate is not a setting of a training configuration"),
    "search range": (edited(r"\{ low = 1e-4, high = 3e-3, log = true \}", "{ low = 1e-4, high = 3e-3, log = true, step = 1 }"), "[search.space] learner.learning_rate: unknown range key(s) step"),
    "reality": (edited(r"^(sigma = 0.8 .*)$", "\\1\nsigmaa = 0.9"), "[sim2real.reality]: unknown reality setting(s) sigmaa"),
    "fine-tuning seed": (TEXT + "\n[sim2real.fine_tune]\nseed = 3\n", "[sim2real.fine_tune] cannot set seed"),
    "network key": (edited(r"^trip_period_s = 0.6$", "trip_period = 0.6"), "unknown [networks.nets.grid-turn-lanes] setting(s) trip_period; valid: netgenerate, trip_period_s"),
}


@pytest.mark.parametrize("case", [*BAD_PLANS, *MORE_BAD_PLANS])
def test_a_bad_plan_is_refused_in_one_line_naming_the_key(tmp_path, case):
    text, message = {**BAD_PLANS, **MORE_BAD_PLANS}[case]
    with pytest.raises(ConfigError) as err:
        load_plan(write_plan(tmp_path, text))
    assert message in str(err.value) and "\n" not in str(err.value)
    assert str(err.value).startswith(f"experiment plan '{tmp_path / 'plan.toml'}': ")  # which file


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "experiments" / "run.py"), *args], capture_output=True, text=True, cwd=ROOT, timeout=300)


def assert_refused(proc: subprocess.CompletedProcess, *parts: str) -> None:
    """Exit code 2, one line on stderr holding every part, no traceback."""
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr and proc.stderr.strip().count("\n") == 0, proc.stderr
    for part in parts:
        assert part in proc.stderr, (part, proc.stderr)


@pytest.mark.parametrize("case", list(BAD_PLANS))
def test_the_cli_refuses_a_bad_plan_before_any_run(tmp_path, case):
    text, message = BAD_PLANS[case]
    out = tmp_path / "results"
    proc = run_cli("reproduce", "testing", "--scale", "quick", "--plan", str(write_plan(tmp_path, text)), "--out", str(out))
    assert_refused(proc, message)
    assert not out.exists() and proc.stdout == ""


def test_an_unknown_scale_names_the_known_ones(tmp_path):
    plan = load_plan(PLAN)
    with pytest.raises(ConfigError, match=r"unknown scale 'huge'; choose one of quick, reduced, paper"):
        scale_from_plan(plan, "huge")
    out = tmp_path / "results"
    assert_refused(run_cli("reproduce", "testing", "--scale", "huge", "--out", str(out)), "unknown scale 'huge'; choose one of quick, reduced, paper")
    assert not out.exists()


def test_the_plan_is_typed_and_frozen():
    plan = load_plan(PLAN)
    assert isinstance(plan, Plan) and plan.scales["quick"] == Scale("quick", 600.0, 2, 600.0, (0,), (7001,))
    assert plan.testing.schemes == ("idql", "s2rl", "s2r2l") and plan.sensitivity.max_green_s == (30.0, 40.0, 50.0, 60.0)
    assert plan.sim2real.train_episodes_at(plan.scale("reduced")) == 24 and plan.calibration.episode_s_at(plan.scale("quick")) == 600.0
    assert plan.search.space["learner.train_freq"] == (2, 4, 8) and plan.networks.nets["spider"].trip_period_s == 0.6
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.testing = None
    with pytest.raises(TypeError):
        plan.scales["huge"] = plan.scales["paper"]  # read-only
    with pytest.raises(ConfigError, match=r"\[scales.quick\] train_episodes = 0 is below 1"):
        dataclasses.replace(plan.scales["quick"], train_episodes=0)  # a changed copy is checked too
    with pytest.raises(ConfigError, match=r"the plan has no \[tsne\] section"):
        plan_runs(["tsne"], plan.scale("quick"), dataclasses.replace(plan, tsne=None))


def test_whole_numbers_for_lengths_make_the_same_runs(tmp_path):
    """``600`` and ``600.0`` are one setting: the runs' parameters (and so their folders' run.json) match."""
    text = edited(r"^train_episode_s = 600.0$", "train_episode_s = 600", edited(r"^max_green_s = \[30.0, 40.0, 50.0, 60.0\]", "max_green_s = [30, 40, 50, 60]"))
    plan, same = load_plan(PLAN), load_plan(write_plan(tmp_path, text))
    for name in ("testing", "sensitivity", "sim2real"):
        runs = [(r.key, json.dumps(r.params, sort_keys=True)) for r in plan_runs([name], plan.scale("quick"), plan)]
        assert runs == [(r.key, json.dumps(r.params, sort_keys=True)) for r in plan_runs([name], same.scale("quick"), same)]


# -- run folders made under another plan --------------------------------------------------------------

SMALL = 'schemes = ["idql"]\nconfigs = ["thesis"]\ncontrollers = ["max-pressure"]'


def small_plan(train_episode_s: float) -> str:
    """The plan with a testing experiment of one training, its test and Max Pressure, at ``train_episode_s``."""
    text = TEXT.replace('schemes = ["idql", "s2rl", "s2r2l"]\nconfigs = ["thesis", "tuned"]\ncontrollers = ["max-pressure", "max-pressure-lane", "fixed-time", "random"]', SMALL, 1)
    assert SMALL in text
    return edited(r"^train_episode_s = 600.0$", f"train_episode_s = {train_episode_s}", text)


def interrupted_training(root: Path, plan: Plan) -> Path:
    """The folder a training of ``plan`` leaves when killed after its first episode: its
    config.json, its checkpoints, no run.json."""
    train = next(r for r in plan_runs(["testing"], plan.scale("quick"), plan) if r.kind == "train")
    folder = root / train.key
    (folder / "checkpoints" / "episode_0001").mkdir(parents=True)
    config = run_config(train, root, CONFIGS)
    (folder / "config.json").write_text(json.dumps({"train": config.to_dict(), "planned_learning_steps": config.planned_learning_steps}))
    (folder / "run-state.json").write_text(json.dumps({"kind": "training", "state": "running"}))
    return folder


def tree(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() if p.is_file() else b"" for p in sorted(root.rglob("*"))}


def test_a_training_interrupted_under_another_plan_is_refused_before_anything_runs(tmp_path):
    out = tmp_path / "results"
    old = load_plan(write_plan(tmp_path, small_plan(600.0)))
    interrupted_training(out, old)
    before = tree(out)
    proc = run_cli("reproduce", "testing", "--scale", "quick", "--plan", str(write_plan(tmp_path, small_plan(900.0))), "--out", str(out))
    assert_refused(proc, "run 'training/thesis/idql/seed0'", "the plan gives now", "env.episode_s was 600.0, is now 900.0", "restore the plan's value, or choose another --out")
    assert proc.stdout == "" and tree(out) == before  # nothing run, nothing written
    # under the plan it was started with, it is not refused: the training resumes
    check_folders(plan_runs(["testing"], old.scale("quick"), old), out, CONFIGS)


def test_a_finished_run_under_another_plan_is_refused_and_the_same_plan_skips_it(tmp_path):
    out = tmp_path / "results"
    old = load_plan(write_plan(tmp_path, small_plan(600.0)))
    runs = plan_runs(["testing"], old.scale("quick"), old)
    for run in runs:  # every run of the set finished, as the executor leaves them
        (out / run.key).mkdir(parents=True, exist_ok=True)
        (out / run.key / "run.json").write_text(json.dumps({"status": "finished", "kind": run.kind, "params": run.params}))
    interrupted_training(out, old)  # and the training's config.json
    schedule = Schedule(runs, out, echo=False, configs_dir=CONFIGS)
    assert not schedule.pending and set(schedule.status.values()) == {"skipped (finished)"}
    new = load_plan(write_plan(tmp_path, edited(r"^eval_episode_s = 600.0$", "eval_episode_s = 700.0", small_plan(600.0))))
    with pytest.raises(ConfigError) as err:
        check_folders(plan_runs(["testing"], new.scale("quick"), new), out, CONFIGS)
    assert str(err.value) == (
        f"run 'testing/controllers/max-pressure/seed7001' in '{out}' was made with seconds = 600.0, but the plan now gives 700.0; "
        "restore the plan's value, or choose another --out"
    )


def test_a_controller_run_made_under_other_env_defaults_is_refused(tmp_path):
    """The plan does not name every env setting (a drop limit, say): a controller run made when
    the default was another is not today's run, though its run.json's parameters match."""
    from sb3_tsc.reproduce.executor import execute_run

    out = tmp_path / "results"
    plan = load_plan(write_plan(tmp_path, small_plan(600.0)))
    runs = [r for r in plan_runs(["testing"], plan.scale("quick"), plan) if r.kind == "controller"]
    assert [r.key for r in runs] == ["testing/controllers/max-pressure/seed7001"]
    execute_run(runs[0], str(out), str(CONFIGS))  # a real 600 s episode, as reproduce runs it
    assert Schedule(runs, out, echo=False, configs_dir=CONFIGS).status == {runs[0].key: "skipped (finished)"}
    config_file = out / runs[0].key / "config.json"
    saved = json.loads(config_file.read_text())
    assert saved["eval"]["env"]["max_depart_delay_s"] is None  # today's default: no vehicle dropped
    saved["eval"]["env"]["max_depart_delay_s"] = 120.0  # as made under an earlier default
    config_file.write_text(json.dumps(saved))
    with pytest.raises(ConfigError) as err:
        check_folders(runs, out, CONFIGS)
    assert str(err.value) == (
        f"run '{runs[0].key}' in '{out}' was made with env.max_depart_delay_s = 120.0, but today's defaults give None; "
        "remove the folder to run it again (or choose another --out)"
    )


def test_a_finished_training_is_skipped_whatever_json_holds_its_infinite_settings(tmp_path):
    """thesis.toml does not clip gradients (max_grad_norm = inf): a config.json written by the
    toolkit (null in strict JSON) or before (Infinity) is the same setting, so the run is skipped."""
    from sb3_tsc.metrics import write_json

    out = tmp_path / "results"
    plan = load_plan(write_plan(tmp_path, small_plan(600.0)))
    runs = [r for r in plan_runs(["testing"], plan.scale("quick"), plan) if r.kind == "train"]
    folder = interrupted_training(out, plan)
    assert json.loads((folder / "config.json").read_text())["train"]["learner"]["max_grad_norm"] == float("inf")
    write_json(folder / "run.json", {"status": "finished", "kind": "train", "params": runs[0].params})
    assert set(Schedule(runs, out, echo=False, configs_dir=CONFIGS).status.values()) == {"skipped (finished)"}
    write_json(folder / "config.json", json.loads((folder / "config.json").read_text()))  # as the toolkit writes it now
    assert set(Schedule(runs, out, echo=False, configs_dir=CONFIGS).status.values()) == {"skipped (finished)"}


def test_a_training_is_compared_on_the_settings_its_algorithm_uses(tmp_path):
    """A DQN run's learner settings count; a PPO run's DQN learner settings, unused, do not."""
    out = tmp_path / "results"
    plan = load_plan(write_plan(tmp_path, small_plan(600.0)))
    runs = [r for r in plan_runs(["testing"], plan.scale("quick"), plan) if r.kind == "train"]
    folder = interrupted_training(out, plan)
    saved = json.loads((folder / "config.json").read_text())
    saved["train"]["learner"]["batch_size"] += 1
    (folder / "config.json").write_text(json.dumps(saved))
    with pytest.raises(ConfigError, match="learner.batch_size was 65, is now 64"):
        check_folders(runs, out, CONFIGS)
    ppo = RunSpec(runs[0].key, "train", {**runs[0].params, "config": "ppo"})
    expected = run_config(ppo, out, CONFIGS).to_dict()
    assert expected["algorithm"] == "ppo"
    (folder / "config.json").write_text(json.dumps({"train": {**expected, "learner": saved["train"]["learner"]}}))
    check_folders([ppo], out, CONFIGS)  # not refused
    (folder / "config.json").write_text(json.dumps({"train": {**expected, "ppo": {**expected["ppo"], "n_epochs": 3}}}))
    with pytest.raises(ConfigError, match="ppo.n_epochs was 3"):
        check_folders([ppo], out, CONFIGS)
