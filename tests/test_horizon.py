"""The episode length a user's files give: the .sumocfg's end, else the routes' last departure."""

from __future__ import annotations

import gzip
import subprocess
import sys
from pathlib import Path

import pytest

from sb3_tsc.errors import ScenarioError
from sb3_tsc.runner.config import ScenarioConfig
from sb3_tsc.scenario.departures import last_departure_s

ROOT = Path(__file__).resolve().parents[1]

ROUTES = """<routes>
  <vType id="car"/>
  <vehicle id="a" depart="120.5" type="car"><route edges="e"/></vehicle>
  <trip id="b" depart="0:10:00" from="e" to="f"/>
  <flow id="c" begin="0" end="900" from="e" to="f" probability="0.1"/>
  <flow id="d" begin="0" from="e" to="f" probability="0.1"/>
  <vehicle id="e" depart="triggered"><route edges="e"/></vehicle>
</routes>
"""


def test_the_last_departure_of_vehicles_trips_and_flows(tmp_path):
    plain = tmp_path / "a.rou.xml"
    plain.write_text(ROUTES)
    # the trip leaves at 600 s, the vehicle at 120.5 s, the flow c ends at 900 s; the flow without an end
    # (SUMO runs it for a day) and the triggered vehicle give no time
    assert last_departure_s([plain]) == 900.0
    packed = tmp_path / "b.rou.xml.gz"
    packed.write_bytes(gzip.compress(b'<routes><person id="p" depart="1:00:00"><walk edges="e"/></person></routes>'))
    assert last_departure_s([plain, packed]) == 3600.0
    empty = tmp_path / "c.rou.xml"
    empty.write_text('<routes><vType id="car"/></routes>')
    assert last_departure_s([empty]) is None
    broken = tmp_path / "d.rou.xml"
    broken.write_text("<routes><vehicle")
    with pytest.raises(ScenarioError, match=r"route file '.*d.rou.xml' cannot be read"):
        last_departure_s([broken])


def test_a_scenario_of_own_files_takes_its_length_from_them(tmp_path, grid_net, own_sumocfg):
    routes = tmp_path / "r.rou.xml"
    routes.write_text(ROUTES)
    assert ScenarioConfig(net=str(grid_net), routes=[str(routes)]).horizon() == (900.0, "until the routes' last departure")
    assert ScenarioConfig().horizon() is None  # the built-in grid: the configuration's episode_s
    cfg = own_sumocfg(begin=100.0, end=1500.0, time='<begin value="100"/>')
    assert ScenarioConfig(sumocfg=str(cfg)).horizon() == (1400.0, "until the routes' last departure")  # 1500 - 100
    cfg = own_sumocfg(time='<end value="3000"/>')
    assert ScenarioConfig(sumocfg=str(cfg)).horizon() == (3000.0, "the .sumocfg's begin to end")


def test_evaluate_on_own_routes_runs_to_their_last_departure_and_says_so(tmp_path, grid_net):
    routes = tmp_path / "r.rou.xml"
    routes.write_text('<routes><vType id="car" length="5" minGap="2"/>'
                      '<flow id="f" type="car" begin="0" end="700" from="In11_X11" to="X41_Out11" probability="0.2"/></routes>')  # fmt: skip
    out = tmp_path / "ev"
    proc = subprocess.run([sys.executable, str(ROOT / "experiments" / "run.py"), "evaluate", "--net", str(grid_net), "--routes", str(routes),
                           "--out", str(out), "--no-progress"], capture_output=True, text=True, cwd=ROOT, timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "episode: 700 s, until the routes' last departure (give --seconds for another length)" in proc.stdout
    rows = (out / "metrics.csv").read_text().splitlines()
    assert len(rows) - 1 == (700 - 300) // 5  # control steps after the warm-up
