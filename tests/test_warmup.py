"""The warm-up controller is a choice: the thesis's Max Pressure by default, or the network's own
program, after which the agents take the lights back at the stage closest to what they show."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from sb3_tsc.env import EnvConfig, SignalTiming
from sb3_tsc.env.stage_program import PROGRAM_ID, take_back
from sb3_tsc.errors import ConfigError
from sb3_tsc.runner import make_env
from sb3_tsc.runner.eval_config import EvalConfig
from sb3_tsc.scenario import FileScenario

ROOT = Path(__file__).resolve().parents[1]


class RecordingLights:
    """What take_back calls on SUMO's traffic lights, recorded; each light shows a given state."""

    def __init__(self, shown: dict[str, str]) -> None:
        self.shown, self.calls = shown, []

    def getRedYellowGreenState(self, light):
        return self.shown[light]

    def setProgram(self, light, program):
        self.calls.append(("program", light, program))

    def setPhase(self, light, phase):
        self.calls.append(("phase", light, phase))


def test_take_back_picks_the_stage_with_most_links_green_in_both():
    lights = {"A": SimpleNamespace(stages=["GGrr", "rrGG", "GrGr"], n_stages=3), "B": SimpleNamespace(stages=["Gr", "rG"], n_stages=2)}
    api = SimpleNamespace(trafficlight=RecordingLights({"A": "rrGg", "B": "yr"}))  # B in its program's yellow: no green in common
    timers = take_back(api, lights, SignalTiming())
    assert (timers["A"].stage, timers["A"].elapsed_s) == (1, 0.0)  # rrGg shares 2 greens with rrGG, 1 with GrGr
    assert timers["B"].stage == 0  # a tie (none in common) takes the first stage
    assert api.trafficlight.calls == [("program", "A", PROGRAM_ID), ("phase", "A", 1), ("program", "B", PROGRAM_ID), ("phase", "B", 0)]


def test_a_warm_up_under_the_networks_program_hands_the_lights_to_the_agents(grid_net, tmp_path):
    routes = tmp_path / "flow.rou.xml"
    routes.write_text('<routes><vType id="car" length="5" minGap="2"/><flow id="f" type="car" begin="0" end="400" from="In11_X11" to="X41_Out11" probability="0.3"/></routes>')
    config = EnvConfig(episode_s=400.0, warmup_s=100.0, warmup_controller="sumo-static")
    env = make_env(FileScenario(net_file=grid_net, route_files=[routes]), config, tmp_path / "w")
    env.reset(seed=1)
    api = env.sim.api
    assert env.elapsed_s == pytest.approx(100.0)
    assert all(api.trafficlight.getProgram(a) == PROGRAM_ID for a in env.agents)
    for a in env.agents:  # each holds the stage its timer says, afresh
        assert api.trafficlight.getRedYellowGreenState(a) == env.lights[a].stages[env.timers[a].stage] and env.timers[a].elapsed_s == 0.0
    other = {a: 1 - t.stage for a, t in env.timers.items()}
    for _ in range(3):  # the agents decide again: past the minimum green a request switches
        env.step(other)
    assert all(env.timers[a].stage == other[a] for a in env.agents)
    env.close()


def test_an_unknown_warm_up_controller_is_one_line():
    with pytest.raises(ConfigError, match="unknown warm-up controller 'random'; choose one of max-pressure, .*sumo-static"):
        EvalConfig(env=EnvConfig(warmup_controller="random"))
    assert "warmup_controller" not in EnvConfig().to_dict()  # the default is saved as configurations always were
    assert EnvConfig(warmup_controller="sumo-static").to_dict()["warmup_controller"] == "sumo-static"


def test_the_command_line_warms_your_own_network_up_under_its_program(own_sumocfg, tmp_path):
    cfg = own_sumocfg()
    run = [sys.executable, str(ROOT / "experiments" / "run.py"), "evaluate", "--sumocfg", str(cfg), "--seconds", "400", "--no-progress"]
    for extra, expected in (([], "sumo-static"), (["--warmup-controller", "max-wave"], "max-wave")):
        out = tmp_path / expected
        proc = subprocess.run([*run, "--out", str(out), *extra], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        assert EvalConfig.from_dict(json.loads((out / "config.json").read_text())["eval"]).env.warmup_controller == expected
