"""The command line: runs write their files; bad input gives one line and exit code 2."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from sb3_tsc.sumo_tools import run_tool

ROOT = Path(__file__).resolve().parents[1]


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(ROOT / "experiments" / "run.py"), *args],
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        timeout=600,
    )


def test_evaluate_writes_metrics_and_summary(tmp_path):
    out = tmp_path / "mp"
    proc = run_cli("evaluate", "--controller", "max-pressure", "--seconds", "500", "--out", str(out), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    assert "max-pressure" in proc.stdout
    with (out / "metrics.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == (500 - 300) // 5
    for column in ("time_s", "avg_delay_s", "queue_veh", "fuel_ml_s", "in_network", "arrived", "backlog", "X11_delay_s", "X44_queue_veh"):
        assert column in rows[0]
    assert [float(r["time_s"]) for r in rows[:2]] == [305.0, 310.0]
    summary = json.loads((out / "summary.json").read_text())
    mean_queue = sum(float(r["queue_veh"]) for r in rows) / len(rows)
    assert summary["mean_queue_veh"] == pytest.approx(mean_queue, rel=1e-6)
    assert summary["arrived"] == int(float(rows[-1]["arrived"]))
    assert set(summary["intersections"]) == {f"X{r}{c}" for r in range(1, 5) for c in range(1, 5)}
    for key in ("trip_delay_s", "throughput_veh_h", "dropped", "backlog_end"):
        assert key in summary
    config = json.loads((out / "config.json").read_text())
    assert config["controller"] == "max-pressure" and config["env"]["episode_s"] == 500.0
    assert config["scenario"]["probabilities"] == [0.15, 0.03, 0.25, 0.18]
    assert isinstance(config["sumo_seed"], int)

    # a second run into the same folder is refused and leaves the first intact
    before = (out / "summary.json").read_text()
    again = run_cli("evaluate", "--seconds", "500", "--out", str(out), "--no-progress")
    assert again.returncode == 2 and "--overwrite" in again.stderr
    assert (out / "summary.json").read_text() == before


def test_compare_writes_a_table(tmp_path):
    proc = run_cli("compare", "--seconds", "400", "--out", str(tmp_path / "cmp"), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    table = (tmp_path / "cmp" / "comparison.md").read_text()
    assert "max-pressure" in table and "fixed-time" in table and "throughput" in table
    assert (tmp_path / "cmp" / "fixed-time" / "summary.json").is_file()


@pytest.fixture(scope="module")
def no_tls_net(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("notls")
    (folder / "a.nod.xml").write_text('<nodes><node id="a" x="0" y="0"/><node id="b" x="100" y="0"/></nodes>')
    (folder / "a.edg.xml").write_text('<edges><edge id="ab" from="a" to="b"/></edges>')
    run_tool("netconvert", ["-n", "a.nod.xml", "-e", "a.edg.xml", "-o", "a.net.xml"], cwd=folder)
    return folder / "a.net.xml"


BAD_INPUTS = [
    (["evaluate", "--net", "does/not/exist.net.xml"], "does not exist"),
    (["evaluate", "--controller", "greedy"], "unknown controller"),
    (["evaluate", "--demand", "rush"], "unknown demand"),
    (["evaluate", "--probabilities", "0.1", "1.5"], "outside [0, 1]"),
    (["evaluate", "--probabilities", "-0.2"], "outside [0, 1]"),
    (["evaluate", "--min-green-s", "70"], "above max_green_s"),
    (["evaluate", "--control-step-s", "2"], "transition"),
    (["evaluate", "--seconds", "0"], "not positive"),
    (["evaluate", "--seconds", "-5"], "not positive"),
    (["evaluate", "--max-green-s", "0"], "not positive"),
    (["evaluate", "--routes", "x.rou.xml"], "--routes needs --net"),
    (["evaluate", "--max-depart-delay-s", "soon"], "not a number"),
    (["evaluate", "--backend", "carrier-pigeon"], "unknown backend"),
    (["evaluate", "--net", "x.net.xml", "--reading", "per_pair"], "--reading apply to the built-in grid"),
    (["evaluate", "--sumocfg", "x.sumocfg", "--rows", "3"], "--rows apply to the built-in grid"),
    # NaN passes every comparison, and infinities never end an episode
    (["evaluate", "--min-green-s", "nan"], "min_green_s=nan is not a finite number"),
    (["evaluate", "--yellow-s", "nan"], "yellow_s=nan is not a finite number"),
    (["evaluate", "--warmup-s", "nan"], "warmup_s=nan is not a finite number"),
    (["evaluate", "--max-depart-delay-s", "nan"], "max_depart_delay_s=nan is not a finite number"),
    (["evaluate", "--control-step-s", "nan"], "control_step_s=nan is not a finite number"),
    (["evaluate", "--seconds", "nan"], "episode_s=nan is not a finite number"),
    (["evaluate", "--seconds", "inf"], "episode_s=inf is not a finite number"),
    (["train", "--max-green-s", "nan", "--episodes", "1"], "max_green_s=nan is not a finite number"),
    (["evaluate", "--seed", "-1"], "seed=-1 is outside"),
    (["train", "--seed", "-3", "--episodes", "1"], "seed=-3 is outside"),
    (["train", "--agent-id", "--episodes", "1"], "is for shared learners"),
    (["evaluate", "--reality", "no/such/reality.toml"], "--reality file 'no/such/reality.toml' does not exist"),
    (["train", "--randomise", "no/such/ranges.toml", "--episodes", "1"], "--randomise file 'no/such/ranges.toml' does not exist"),
    (["frobnicate"], "invalid choice"),
    (["reproduce", "testing", "--address", "auto"], "--address is for --executor ray"),
    (["reproduce", "testing", "--executor", "slurm"], "invalid choice"),
    (["evaluate", "--rows", "1000"], "is above the built-in grid's 30x30"),
    (["evaluate", "--control-step-s", "2.5", "--yellow-s", "1"], "is not a whole number of SUMO's 1 s steps"),
]


@pytest.mark.parametrize("args,message", BAD_INPUTS)
def test_bad_input_is_one_line_exit_2(args, message, tmp_path):
    proc = run_cli(*args, "--out", str(tmp_path / "o")) if args[0] in ("evaluate", "train") else run_cli(*args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr


def test_unwritable_outputs_are_one_line_exit_2(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    for out, message in ((blocker / "sub", "Not a directory"), (blocker, "is a file")):
        proc = run_cli("evaluate", "--seconds", "400", "--out", str(out), "--no-progress")
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and message in lines[0], proc.stderr


def test_an_address_ray_cannot_parse_is_one_line_exit_2(tmp_path):
    pytest.importorskip("ray")
    proc = run_cli("reproduce", "testing", "--executor", "ray", "--address", "host:xyz", "--out", str(tmp_path / "r"))
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and "cannot reach the Ray cluster at 'host:xyz'" in lines[-1] and "Traceback" not in proc.stderr, proc.stderr


def test_debug_shows_the_traceback(tmp_path):
    proc = run_cli("evaluate", "--seed", "-1", "--out", str(tmp_path / "o"), "--debug")
    assert proc.returncode != 0 and "Traceback" in proc.stderr and "seed=-1 is outside" in proc.stderr


def test_bad_network_files(tmp_path, no_tls_net):
    text = tmp_path / "notes.net.xml"
    text.write_text("this is not xml")
    routes = tmp_path / "r.rou.xml"
    routes.write_text("<routes/>")
    wrong_root = tmp_path / "wrong.net.xml"
    wrong_root.write_text("<routes/>")
    for net, message in ((text, "not SUMO XML"), (wrong_root, "root element"), (no_tls_net, "no traffic lights")):
        proc = run_cli("evaluate", "--net", str(net), "--routes", str(routes), "--seconds", "400", "--out", str(tmp_path / "o"))
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], proc.stderr


def test_own_network_and_routes(tmp_path, grid_net):
    routes = tmp_path / "own.rou.xml"
    routes.write_text(
        '<routes>\n  <vType id="car" length="5" minGap="2"/>\n'
        '  <flow id="f" type="car" begin="0" end="400" from="In01_X11" to="X14_Out01" probability="0.2"/>\n</routes>\n'
    )
    proc = run_cli("evaluate", "--net", str(grid_net), "--routes", str(routes), "--seconds", "400", "--warmup-s", "100", "--out", str(tmp_path / "own"), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "own" / "summary.json").read_text())
    assert summary["arrived"] > 0
    truncated = tmp_path / "cut.rou.xml"
    truncated.write_text(routes.read_text()[:90])
    proc = run_cli("evaluate", "--net", str(grid_net), "--routes", str(truncated), "--seconds", "400", "--out", str(tmp_path / "cut"))
    assert proc.returncode == 2 and "SUMO could not start" in proc.stderr


def test_sumocfg_scenario(tmp_path, own_sumocfg):
    own_sumocfg(end=400.0)
    proc = run_cli("evaluate", "--sumocfg", str(tmp_path / "run.sumocfg"), "--seconds", "400", "--warmup-s", "100", "--out", str(tmp_path / "cfg"), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "cfg" / "summary.json").read_text())
    assert summary["arrived"] > 0 and summary["intersections"]["X11"]["queue_veh"] >= 0


def test_time_counts_from_the_scenarios_begin(tmp_path, own_sumocfg):
    """A scenario that starts at 7:00: the .sumocfg's begin..end is the episode, warm-up included."""
    own_sumocfg(begin=25200.0, end=26100.0, time='<begin value="7:00:00"/><end value="25800"/>')
    proc = run_cli("evaluate", "--sumocfg", str(tmp_path / "run.sumocfg"), "--warmup-s", "100", "--out", str(tmp_path / "cfg"), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "cfg" / "summary.json").read_text())
    # 600 s from 25200: recorded after the 100 s warm-up, to the configuration's end
    assert (summary["recorded_from_s"], summary["recorded_to_s"]) == (25305.0, 25800.0)
    assert summary["arrived"] > 0
    assert summary["throughput_veh_h"] == pytest.approx(summary["arrived"] / (600 / 3600))
    proc = run_cli("evaluate", "--sumocfg", str(tmp_path / "run.sumocfg"), "--seconds", "300", "--warmup-s", "100", "--out", str(tmp_path / "short"), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "short" / "summary.json").read_text())["recorded_to_s"] == 25500.0


def test_vehicles_read_ahead_are_not_counted_as_dropped(tmp_path, grid_net):
    """SUMO reads route files ahead of time (200 s by default); those vehicles are not dropped."""
    trips = "".join(f'  <trip id="t{k}" type="car" depart="{10 * k}" from="In11_X11" to="X41_Out11"/>\n' for k in range(60))
    routes = tmp_path / "trips.rou.xml"
    routes.write_text(f'<routes>\n  <vType id="car" length="5" minGap="2"/>\n{trips}</routes>\n')
    out = tmp_path / "light"
    proc = run_cli("evaluate", "--net", str(grid_net), "--routes", str(routes), "--seconds", "400", "--warmup-s", "100", "--out", str(out), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    with (out / "metrics.csv").open() as f:
        rows = list(csv.DictReader(f))
    # one vehicle every 10 s on an empty network: nobody waits 120 s to enter
    assert {float(r["dropped"]) for r in rows} == {0.0}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["dropped"] == 0 and summary["trips_dropped"] == 0
    assert summary["loaded"] > summary["departed"] + summary["backlog_end"]  # read ahead of their departure


def test_train_and_evaluate_on_a_sumocfg(tmp_path, own_sumocfg):
    """Learners trained on a user's .sumocfg are evaluated on it by default; a network whose
    lights differ is refused in one line, and options that do not apply are errors."""
    from sb3_tsc.scenario import GridSpec, build_grid

    cfg = own_sumocfg()
    run = tmp_path / "train"
    proc = run_cli("train", "--scheme", "idql", "--episodes", "1", "--sumocfg", str(cfg), "--seconds", "400", "--warmup-s", "100", "--out", str(run), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    saved = json.loads((run / "config.json").read_text())["train"]
    assert saved["scenario"]["sumocfg"] == str(cfg) and saved["env"]["warmup_s"] == 100.0
    proc = run_cli("evaluate", "--checkpoint", str(run), "--seconds", "400", "--out", str(tmp_path / "eval"), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    evaluated = json.loads((tmp_path / "eval" / "config.json").read_text())
    assert evaluated["eval"]["scenario"]["sumocfg"] == str(cfg)
    assert json.loads((tmp_path / "eval" / "summary.json").read_text())["arrived"] > 0
    small = build_grid(GridSpec(rows=2, cols=2), tmp_path / "small")
    proc = run_cli("evaluate", "--checkpoint", str(run), "--net", str(small), "--seconds", "400", "--out", str(tmp_path / "other"))
    assert proc.returncode == 2 and "other traffic lights" in proc.stderr and "Traceback" not in proc.stderr
    proc = run_cli("evaluate", "--checkpoint", str(run), "--controller", "fixed-time", "--out", str(tmp_path / "x"))
    assert proc.returncode == 2 and "--controller" in proc.stderr and not (tmp_path / "x").exists()
    proc = run_cli("train", "--resume", str(run), "--warmup-s", "50")
    assert proc.returncode == 2 and "--warmup-s" in proc.stderr


def test_the_bad_input_table_lists_every_tested_case():
    table = (ROOT / "docs" / "bad-input.md").read_text()
    for args, message in BAD_INPUTS:
        assert f"| `run.py {' '.join(args)}` | `{message}` |" in table, args


def test_gui_without_a_display_is_one_line(tmp_path):
    import os

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run(
        [sys.executable, str(ROOT / "experiments" / "run.py"), "evaluate", "--gui", "--seconds", "400", "--out", str(tmp_path / "o")],
        capture_output=True, text=True, env=env, timeout=120,
    )  # fmt: skip
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "needs a display" in lines[0], proc.stderr


@pytest.mark.parametrize("backend", ["libsumo", "traci"])
def test_sumo_refusing_to_start_gives_its_own_reason(tmp_path, grid_net, backend):
    routes = tmp_path / "ghost.rou.xml"
    routes.write_text('<routes><vehicle id="v" type="ghost" depart="0"><route edges="In11_X11 X11_X21"/></vehicle></routes>')
    proc = run_cli("evaluate", "--net", str(grid_net), "--routes", str(routes), "--backend", backend, "--seconds", "400", "--out", str(tmp_path / "o"), "--no-progress")
    last = proc.stderr.strip().splitlines()[-1]
    assert proc.returncode == 2 and last.startswith("run.py: error: SUMO could not start") and "'ghost'" in last and "is not known" in last, proc.stderr


def test_every_option_has_help():
    import importlib.util

    spec = importlib.util.spec_from_file_location("run_for_help", ROOT / "experiments" / "run.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    parser = module.make_parser()
    missing = [
        (name, action.option_strings)
        for group in parser._subparsers._group_actions
        for name, sub in group.choices.items()
        for action in sub._actions
        if action.option_strings and not action.help
    ]
    assert missing == []


def test_resume_refuses_the_training_options_it_would_ignore(tmp_path):
    for option in (["--scheme", "idql"], ["--sim-workers", "2"], ["--seed", "3"], ["--self-weight", "4"], ["--seconds", "600"], ["--yellow-s", "2"]):
        proc = run_cli("train", "--resume", str(tmp_path / "run"), *option)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and f"drop {option[0]}" in lines[0], proc.stderr


def test_help_gives_the_defaults_a_command_uses():
    text = " ".join(run_cli("train", "--help").stdout.split())
    assert "(default from --config; thesis.toml: train)" in text and "(default from --config; thesis.toml: 20000)" in text
    # the default configuration's own values, not the dataclass defaults it overrides
    assert "thesis.toml: 5; 0 never" in text and "your own network (--net/--sumocfg)" in " ".join(run_cli("--help").stdout.split())
    assert "--overwrite" not in text  # trainings are continued, never replaced


def test_a_log_gets_no_progress_bar_redraws(tmp_path):
    proc = run_cli("evaluate", "--seconds", "500", "--out", str(tmp_path / "o"))  # stderr is a pipe, not a terminal
    assert proc.returncode == 0 and "\r" not in proc.stderr and "sim s" not in proc.stderr, proc.stderr
