"""Inputs meant to break things: numbers JSON cannot hold, a controller named twice, a SUMO
configuration with impossible times or cut short, and SUMO refusing to start. Each ends in one
line naming the problem and the fix (exit code 2 on the command line), and every JSON file written
is strict JSON."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sb3_tsc.errors import ConfigError, ScenarioError
from sb3_tsc.metrics import json_text, read_summary, strict_json, write_json
from sb3_tsc.report import comparison_csv, comparison_markdown
from sb3_tsc.scenario import ScenarioConfig
from sb3_tsc.scenario.sumocfg import sumocfg_times

ROOT = Path(__file__).resolve().parents[1]


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "experiments" / "run.py"), *args], capture_output=True, text=True, timeout=600)


def strict_load(text: str):
    """``json.loads`` refusing NaN and Infinity, as strict JSON readers (browsers, jq, pandas' ujson) do."""

    def refuse(name: str):
        raise ValueError(f"{name} is not JSON")

    return json.loads(text, parse_constant=refuse)


def one_error_line(proc: subprocess.CompletedProcess) -> str:
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    return lines[0]


# -- strict JSON -----------------------------------------------------------------------------------


def test_non_finite_numbers_are_written_as_null(tmp_path):
    data = {
        "nan": float("nan"),
        "inf": float("inf"),
        "minus_inf": -math.inf,
        "np_nan": np.float32("nan"),
        "np_int": np.int64(7),
        "nested": {"list": [1.5, float("nan"), (2, np.float64("inf"))]},
        "array": np.array([0.5, np.nan]),
        "path": tmp_path / "x",
        "text": "NaN",
        "none": None,
    }
    path = tmp_path / "s.json"
    write_json(path, data)
    assert strict_load(path.read_text()) == {
        "nan": None,
        "inf": None,
        "minus_inf": None,
        "np_nan": None,
        "np_int": 7,
        "nested": {"list": [1.5, None, [2, None]]},
        "array": [0.5, None],
        "path": str(tmp_path / "x"),
        "text": "NaN",
        "none": None,
    }
    assert strict_json({"a": [float("nan")]}) == {"a": [None]}
    assert json_text([math.inf], indent=None) == "[null]\n"


def test_a_value_json_cannot_hold_is_still_refused(tmp_path):
    with pytest.raises(TypeError, match="cannot write object to JSON"):
        write_json(tmp_path / "s.json", {"x": object()})
    assert not (tmp_path / "s.json").exists()


def test_a_summary_reads_back_with_missing_metrics_as_nan(tmp_path):
    path = tmp_path / "summary.json"
    write_json(path, {"controller": "fixed-time", "trip_delay_s": float("nan"), "arrived": 0, "intersections": {"A": {"delay_s": math.nan}}})
    summary = read_summary(path)
    assert summary["controller"] == "fixed-time" and summary["arrived"] == 0
    assert math.isnan(summary["trip_delay_s"]) and math.isnan(summary["intersections"]["A"]["delay_s"])
    # one written before JSON was kept strict reads the same
    path.write_text('{"controller": "fixed-time", "trip_delay_s": NaN}')
    assert math.isnan(read_summary(path)["trip_delay_s"])


def test_tables_show_null_and_nan_as_missing():
    rows = [{"controller": "a", "trip_delay_s": None, "mean_avg_delay_s": float("nan"), "arrived": 3}]
    assert "| a | n/a | n/a | n/a | n/a | n/a | 3 | n/a | n/a |" in comparison_markdown(rows)
    header, row = comparison_csv(rows).splitlines()
    assert row == "a,,,,,,3,,"  # empty cells, as metrics.csv writes a missing value


def test_an_episode_without_trips_writes_strict_json(tmp_path, grid_net, empty_routes):
    """No vehicle at all: the trip delay has no value, and summary.json says null (not NaN)."""
    proc = run_cli("evaluate", "--net", str(grid_net), "--routes", str(empty_routes), "--seconds", "400", "--controller", "fixed-time", "--out", str(tmp_path / "e"), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    text = (tmp_path / "e" / "summary.json").read_text()
    summary = strict_load(text)
    assert summary["trip_delay_s"] is None and summary["trip_delay_arrived_s"] is None and summary["trips_arrived"] == 0
    assert "n/a" in proc.stdout  # the table printed the missing trip delay as n/a
    strict_load((tmp_path / "e" / "config.json").read_text())
    assert math.isnan(read_summary(tmp_path / "e" / "summary.json")["trip_delay_s"])


# -- compare: each controller once -----------------------------------------------------------------


@pytest.mark.parametrize(
    "controllers,message",
    [
        (["fixed-time", "fixed-time"], "fixed-time is named twice in --controllers; name each controller once"),
        (["max-pressure", "random", "max-pressure", "random", "random"], "max-pressure is named twice, random is named 3 times in --controllers"),
        (["fixed-time", "greedy", "fixed-time"], "unknown controller 'greedy'"),  # the unknown name first
    ],
)
def test_compare_refuses_a_repeated_or_unknown_controller_before_anything_runs(tmp_path, controllers, message):
    out = tmp_path / "cmp"
    proc = run_cli("compare", "--controllers", *controllers, "--seconds", "400", "--out", str(out), "--no-progress")
    assert message in one_error_line(proc)
    assert not out.exists()  # nothing ran, nothing was written


def test_compare_needs_a_controller(tmp_path):
    from sb3_tsc.runner.compare import compare_controllers
    from sb3_tsc.runner.eval_config import EvalConfig

    with pytest.raises(ConfigError, match="no controllers to compare"):
        compare_controllers(EvalConfig(), [], tmp_path / "cmp", echo=False)
    assert not (tmp_path / "cmp").exists()


# -- a user's .sumocfg -----------------------------------------------------------------------------

BAD_TIMES = [
    ('<begin value="nan"/>', '<begin value="nan"/> is not a finite time; give seconds >= 0'),
    ('<begin value="-5"/>', '<begin value="-5"/> is negative; give seconds >= 0'),
    ('<begin value="1:nan:00"/>', '<begin value="1:nan:00"/> is not a finite time'),
    ('<begin value="soon"/>', '<begin value="soon"/> is not a time'),
    ('<end value="inf"/>', '<end value="inf"/> is not a finite time; give a time after begin'),
    ('<end value="1e999"/>', '<end value="1e999"/> is not a finite time'),
    ('<end value="-5"/>', '<end value="-5"/> is not after the begin, 0 s'),
    ('<begin value="600"/><end value="600"/>', '<end value="600"/> is not after the begin, 600 s'),
    ('<begin value="0:10:00"/><end value="300"/>', '<end value="300"/> is not after the begin, 600 s'),
    ('<step-length value="nan"/>', '<step-length value="nan"/> is not a finite time; give seconds > 0'),
    ('<step-length value="0"/>', '<step-length value="0"/> is not positive; give seconds > 0'),
    ('<step-length value="-1"/>', '<step-length value="-1"/> is not positive'),
]


@pytest.mark.parametrize("time,message", BAD_TIMES)
def test_impossible_times_name_the_file_and_the_element(own_sumocfg, time, message):
    cfg = own_sumocfg(time=time)
    with pytest.raises(ScenarioError) as exc:
        sumocfg_times(cfg)
    assert str(exc.value).startswith(f"configuration '{cfg}': ") and message in str(exc.value)
    with pytest.raises(ScenarioError, match="configuration"):  # the scenario is refused when built, before SUMO starts
        ScenarioConfig(sumocfg=str(cfg)).build()


def test_usable_times_are_read(own_sumocfg):
    assert sumocfg_times(own_sumocfg(time='<begin value="1:00:00"/><end value="1:30:00"/><step-length value="0.5"/>')) == (3600.0, 5400.0)
    assert sumocfg_times(own_sumocfg(time='<end value="-1"/>')) == (0.0, None)  # SUMO's "no end"
    # no end: the episode runs to the routes' last departure (the fixture's flow ends at 2000 s)
    assert ScenarioConfig(sumocfg=str(own_sumocfg(time='<end value="-1"/>'))).horizon() == (2000.0, "until the routes' last departure")
    assert sumocfg_times(own_sumocfg()) == (0.0, None)


def test_a_nan_begin_on_the_command_line_is_one_line_before_sumo(tmp_path, own_sumocfg):
    cfg = own_sumocfg(time='<begin value="nan"/>')
    for extra in ([], ["--seconds", "400"]):  # the horizon is read from the file, or only the scenario is built
        proc = run_cli("evaluate", "--sumocfg", str(cfg), *extra, "--out", str(tmp_path / "o"), "--no-progress")
        line = one_error_line(proc)
        assert f"'{cfg}'" in line and '<begin value="nan"/> is not a finite time' in line and "SUMO could not start" not in line
        assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "text,problem",
    [
        ('<configuration><input><net-file value="net.net.xml"/></input><time><begin value="0"/', "unclosed token"),
        ('<configuration><input><net-file value="net.net.xml"/></input>', "no element found"),
        ('<configuration><input></configuration>', "mismatched tag"),
    ],
)
def test_a_malformed_sumocfg_is_one_line_exit_2(tmp_path, own_sumocfg, text, problem):
    cfg = own_sumocfg()  # its net and routes exist; the configuration itself is broken
    cfg.write_text(text)
    for extra in ([], ["--seconds", "400"]):
        proc = run_cli("evaluate", "--sumocfg", str(cfg), *extra, "--out", str(tmp_path / "o"), "--no-progress")
        line = one_error_line(proc)
        assert f"SUMO configuration '{cfg}' is not well-formed XML ({problem}" in line and "repair the file" in line, line
        assert not (tmp_path / "o").exists()


# -- SUMO refusing to start ------------------------------------------------------------------------


@pytest.mark.parametrize("backend", ["libsumo", "traci"])
def test_sumo_refusing_an_option_gives_its_own_reason(own_sumocfg, backend):
    """Past the file's own checks (the configuration is started directly), SUMO's reason, not
    "Process Error", is the message."""
    from sb3_tsc.env.simulation import Simulation

    cfg = own_sumocfg(time='<begin value="-5"/>')
    with pytest.raises(ScenarioError) as exc:
        Simulation(backend).start(["-c", str(cfg)])
    message = str(exc.value)
    assert message == "SUMO could not start: The begin time should not be negative.", message


@pytest.mark.parametrize("backend", ["libsumo", "traci"])
def test_an_option_sumo_does_not_know_is_one_line_with_its_reason(tmp_path, own_sumocfg, backend):
    cfg = own_sumocfg()
    cfg.write_text(cfg.read_text().replace("</configuration>", '<processing><frobnicate value="1"/></processing></configuration>'))
    proc = run_cli("evaluate", "--sumocfg", str(cfg), "--seconds", "400", "--backend", backend, "--out", str(tmp_path / "o"), "--no-progress")
    line = one_error_line(proc)  # SUMO's own lines are not printed above it
    assert line.startswith("run.py: error: SUMO could not start: No option with the name 'frobnicate' exists.") and "Process Error" not in line, line


def test_sumo_warnings_at_start_still_reach_stderr(grid_net, empty_routes, capfd):
    from sb3_tsc.env.simulation import Simulation

    for backend in ("libsumo", "traci"):
        sim = Simulation(backend)
        sim.start(["-n", str(grid_net), "-r", str(empty_routes), "--begin", "0.5", "--no-step-log"])
        sim.close()
        err = capfd.readouterr().err
        assert "Warning: The given time value 0.50 is not a multiple of the step length" in err, (backend, err)
