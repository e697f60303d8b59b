"""Timings against SUMO's simulation step: whole steps run as given, others are refused."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from sb3_tsc.env import EnvConfig, SignalTiming, TrafficSignalEnv
from sb3_tsc.env.signals import check_whole_steps
from sb3_tsc.errors import ConfigError
from sb3_tsc.scenario import FileScenario

ROOT = Path(__file__).resolve().parents[1]


def test_whole_steps_pass_and_others_name_the_value():
    timing = SignalTiming(control_step_s=2.5, yellow_s=1.0)
    check_whole_steps(timing, 0.5, {"A": (1.0, 0.5)})  # 5, 2 and 1 steps of 0.5 s
    check_whole_steps(SignalTiming(), 1.0, {"A": (3.0, 0.0)})  # the thesis: 5 s, 3 s, 0 s
    with pytest.raises(ConfigError, match=r"control_step_s=2.5 \(--control-step-s\) is not a whole number of SUMO's 1 s steps"):
        check_whole_steps(timing, 1.0, {"A": (1.0, 0.0)})
    with pytest.raises(ConfigError, match=r"control_step_s=5 .* SUMO's 0.3 s steps"):  # 16.67 steps
        check_whole_steps(SignalTiming(), 0.3, {"A": (3.0, 0.0)})
    with pytest.raises(ConfigError, match=r"traffic light 'B' has 1.5 s yellow, not a whole number .* give --yellow-s"):
        check_whole_steps(SignalTiming(), 1.0, {"A": (3.0, 0.0), "B": (1.5, 0.0)})
    with pytest.raises(ConfigError, match=r"has 0.5 s all-red.* give --all-red-s"):
        check_whole_steps(SignalTiming(), 1.0, {"A": (3.0, 0.5)})


def test_a_half_second_sumo_step_runs_a_2_5_s_control_step(grid_net, empty_routes):
    timing = SignalTiming(control_step_s=2.5, yellow_s=1.0, min_green_s=5.0)
    config = EnvConfig(episode_s=20.0, warmup_s=0.0, timing=timing, clearance_from_program=False, sumo_args=("--step-length", "0.5"))
    env = TrafficSignalEnv(FileScenario(net_file=grid_net, route_files=[empty_routes]), config)
    env.reset(seed=0)
    times = []
    for _ in range(4):
        env.step({a: t.stage for a, t in env.timers.items()})
        times.append(env.elapsed_s)
    env.close()
    assert times == [2.5, 5.0, 7.5, 10.0]
    assert env.timers["X11"].elapsed_s == 10.0


@pytest.mark.parametrize(
    "args,message",
    [
        (["--control-step-s", "2.5", "--yellow-s", "1"], "control_step_s=2.5 (--control-step-s) is not a whole number of SUMO's 1 s steps"),
        (["--control-step-s", "4", "--yellow-s", "1.5"], "has 1.5 s yellow, not a whole number of SUMO's 1 s steps"),
    ],
)
def test_the_command_line_refuses_timings_sumo_would_round(tmp_path, args, message):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, str(ROOT / "experiments" / "run.py"), "evaluate", "--seconds", "400", *args, "--out", str(out), "--no-progress"],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (out / "metrics.csv").exists()


def test_a_sumocfg_step_length_that_does_not_divide_the_control_step_is_refused(own_sumocfg):
    cfg = own_sumocfg(time='<step-length value="0.3"/>')
    env = TrafficSignalEnv(FileScenario(sumocfg=cfg), EnvConfig(episode_s=100.0, warmup_s=0.0))
    with pytest.raises(ConfigError, match=r"control_step_s=5 .* SUMO's 0.3 s steps"):
        env.reset(seed=0)
    env.close()
