"""Traffic-light topology read from a network, and the input-file checks."""

from __future__ import annotations

from pathlib import Path

import pytest

from sb3_tsc.env.topology import read_traffic_lights
from sb3_tsc.errors import ScenarioError
from sb3_tsc.scenario import GridSpec, build_grid
from sb3_tsc.sumo_tools import check_sumo_xml, run_tool

CORNERS = {"X11", "X14", "X41", "X44"}
BORDER = {"X12", "X13", "X21", "X31", "X24", "X34", "X42", "X43"}
INNER = {"X22", "X23", "X32", "X33"}


@pytest.fixture(scope="module")
def grid_net_file(tmp_path_factory):
    return build_grid(GridSpec(), tmp_path_factory.mktemp("grid"))


@pytest.fixture(scope="module")
def lights(grid_net_file):
    return read_traffic_lights(grid_net_file)


# -- grid topology -------------------------------------------------------------------------------


def test_all_sixteen_lights_are_read(lights):
    assert sorted(lights) == sorted(CORNERS | BORDER | INNER)
    assert len(lights) == 16


def test_neighbours_clockwise_from_north(lights):
    assert lights["X11"].neighbours == ["X12", "X21"]  # east, south
    assert lights["X22"].neighbours == ["X12", "X23", "X32", "X21"]  # north, east, south, west
    assert lights["X14"].neighbours == ["X24", "X13"]  # south, west
    assert lights["X44"].neighbours == ["X34", "X43"]  # north, west
    assert lights["X41"].neighbours == ["X31", "X42"]  # north, east
    assert lights["X12"].neighbours == ["X13", "X22", "X11"]  # east, south, west
    assert lights["X21"].neighbours == ["X11", "X22", "X31"]  # north, east, south
    assert lights["X34"].neighbours == ["X24", "X44", "X33"]  # north, south, west


def test_neighbour_counts(lights):
    for tl in CORNERS:
        assert len(lights[tl].neighbours) == 2, tl
    for tl in BORDER:
        assert len(lights[tl].neighbours) == 3, tl
    for tl in INNER:
        assert len(lights[tl].neighbours) == 4, tl


def test_neighbours_are_the_adjacent_grid_cells(lights):
    # independent route: index arithmetic on the ids
    for tl, spec in lights.items():
        r, c = int(tl[1]), int(tl[2])
        adjacent = {f"X{r + dr}{c + dc}" for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1))
                    if 1 <= r + dr <= 4 and 1 <= c + dc <= 4}
        assert set(spec.neighbours) == adjacent, tl
        assert len(spec.neighbours) == len(adjacent), tl


def test_neighbour_relation_is_symmetric(lights):
    for tl, spec in lights.items():
        assert tl not in spec.neighbours
        for other in spec.neighbours:
            assert tl in lights[other].neighbours, (tl, other)


def test_stages_and_incoming_lanes(lights):
    for tl, spec in lights.items():
        assert spec.n_stages == 2, tl
        assert len(spec.stages) == 2, tl
        assert len(spec.incoming_lanes) == 4, tl
        assert len(set(spec.incoming_lanes)) == 4, tl
    assert set(lights["X22"].incoming_lanes) == {"X12_X22_0", "X12_X22_1", "X21_X22_0", "X21_X22_1"}
    assert set(lights["X11"].incoming_lanes) == {"In01_X11_0", "In01_X11_1", "In11_X11_0", "In11_X11_1"}


def test_x22_movements_and_edges(lights):
    x22 = lights["X22"]
    assert set(x22.movements) == {
        ("X21_X22", "X22_X23"),
        ("X21_X22", "X22_X32"),
        ("X12_X22", "X22_X32"),
        ("X12_X22", "X22_X23"),
    }
    assert set(x22.incoming_edges) == {"X21_X22", "X12_X22"}
    assert set(x22.outgoing_edges) == {"X22_X23", "X22_X32"}
    assert x22.position == pytest.approx((300.0, -300.0))
    # 2 straight links per approach + 1 turning link each: 6 controlled links
    links = sorted(k for ks in x22.movement_links.values() for k in ks)
    assert links == [0, 1, 2, 3, 4, 5]
    assert len(x22.movement_links[("X21_X22", "X22_X32")]) == 1  # right turn: one lane
    assert len(x22.movement_links[("X12_X22", "X22_X23")]) == 1  # left turn: one lane
    assert all(len(s) == 6 for s in x22.stages)


def test_stage_movements_serve_one_approach_each(lights):
    x22 = lights["X22"]
    by_approach = {
        "X12_X22": {("X12_X22", "X22_X32"), ("X12_X22", "X22_X23")},
        "X21_X22": {("X21_X22", "X22_X23"), ("X21_X22", "X22_X32")},
    }
    m0 = x22.stage_movements(0)
    m1 = x22.stage_movements(1)
    assert len(m0) == 2 and len(m1) == 2
    approach0 = {a for a, _b in m0}
    approach1 = {a for a, _b in m1}
    assert len(approach0) == 1 and len(approach1) == 1
    (a0,), (a1,) = approach0, approach1
    assert a0 != a1
    assert set(m0) == by_approach[a0]
    assert set(m1) == by_approach[a1]


def test_program_choice(grid_net_file, lights):
    # netconvert names the single static program of each light "0"
    chosen = read_traffic_lights(grid_net_file, program_id="0")
    assert chosen["X22"].stages == lights["X22"].stages
    with pytest.raises(ScenarioError) as exc:
        read_traffic_lights(grid_net_file, program_id="no-such-program")
    msg = str(exc.value)
    assert "no-such-program" in msg and "\n" not in msg


# -- input-file errors -----------------------------------------------------------------------------


def _one_line(exc_info) -> str:
    msg = str(exc_info.value)
    assert msg.strip()
    assert "\n" not in msg, f"not one line: {msg!r}"
    return msg


def test_missing_file_raises(tmp_path):
    missing = tmp_path / "nothing.net.xml"
    with pytest.raises(ScenarioError) as exc:
        read_traffic_lights(missing)
    assert "nothing.net.xml" in _one_line(exc)
    with pytest.raises(ScenarioError) as exc:
        check_sumo_xml(missing, ("net",), "network file")
    _one_line(exc)


@pytest.mark.parametrize("content", ["this is not xml at all\nsecond line\n", "", "\x00\x01binary"])
def test_non_xml_file_raises(tmp_path, content):
    path = tmp_path / "bad.net.xml"
    path.write_text(content)
    with pytest.raises(ScenarioError) as exc:
        read_traffic_lights(path)
    _one_line(exc)
    with pytest.raises(ScenarioError) as exc:
        check_sumo_xml(path, ("net",), "network file")
    _one_line(exc)


def test_wrong_root_element_raises(tmp_path):
    path = tmp_path / "routes.xml"
    path.write_text('<?xml version="1.0"?>\n<routes/>\n')
    with pytest.raises(ScenarioError) as exc:
        read_traffic_lights(path)
    msg = _one_line(exc)
    assert "<routes>" in msg and "<net>" in msg
    with pytest.raises(ScenarioError) as exc:
        check_sumo_xml(path, ("configuration", "sumoConfiguration"), "SUMO configuration")
    _one_line(exc)


def test_right_root_element_passes_check(tmp_path):
    path = tmp_path / "r.rou.xml"
    path.write_text("<routes>\n  <vType id='car'/>\n</routes>\n")
    assert check_sumo_xml(path, ("routes",), "route file") is None


def test_truncated_network_raises_scenario_error(tmp_path, grid_net_file):
    """A network cut off half way (e.g. an interrupted write) is not usable SUMO XML.

    Its root element is <net>, so the root check passes; the error must still be a one-line
    ScenarioError, not a raw parser exception.
    """
    text = Path(grid_net_file).read_text()
    path = tmp_path / "truncated.net.xml"
    path.write_text(text[: len(text) // 2])
    with pytest.raises(ScenarioError) as exc:
        read_traffic_lights(path)
    _one_line(exc)


def test_network_without_traffic_lights_raises(tmp_path):
    (tmp_path / "plain.nod.xml").write_text(
        '<nodes>\n'
        '    <node id="A" x="0.0" y="0.0" type="priority"/>\n'
        '    <node id="B" x="100.0" y="0.0" type="priority"/>\n'
        '</nodes>\n'
    )
    (tmp_path / "plain.edg.xml").write_text(
        '<edges>\n    <edge id="A_B" from="A" to="B" numLanes="1" speed="13.89"/>\n</edges>\n'
    )
    run_tool(
        "netconvert",
        ["--node-files", "plain.nod.xml", "--edge-files", "plain.edg.xml", "--output-file", "plain.net.xml"],
        cwd=tmp_path,
    )
    net = tmp_path / "plain.net.xml"
    assert net.is_file()
    with pytest.raises(ScenarioError) as exc:
        read_traffic_lights(net)
    assert "no traffic lights" in _one_line(exc)


@pytest.fixture(scope="module")
def short_approach(tmp_path_factory):
    """One light; its west approach is 40 m long behind an unsignalised junction."""
    folder = tmp_path_factory.mktemp("short")
    (folder / "n.nod.xml").write_text(
        '<nodes><node id="w0" x="-300" y="0" type="priority"/><node id="w1" x="-40" y="0" type="priority"/>'
        '<node id="c" x="0" y="0" type="traffic_light"/><node id="e" x="300" y="0" type="priority"/>'
        '<node id="n" x="0" y="300" type="priority"/><node id="s" x="0" y="-300" type="priority"/>'
        '<node id="w1n" x="-40" y="200" type="priority"/></nodes>'
    )
    edges = [("w0", "w1"), ("w1", "c"), ("c", "w1"), ("w1", "w0"), ("c", "e"), ("e", "c"), ("n", "c"), ("c", "n"), ("s", "c"), ("c", "s"), ("w1n", "w1"), ("w1", "w1n")]
    (folder / "n.edg.xml").write_text("<edges>" + "".join(f'<edge id="{a}_{b}" from="{a}" to="{b}" numLanes="1" speed="13.9"/>' for a, b in edges) + "</edges>")
    net = folder / "short.net.xml"
    run_tool("netconvert", ["-n", str(folder / "n.nod.xml"), "-e", str(folder / "n.edg.xml"), "--no-turnarounds", "true", "-o", str(net)])
    return net


def test_a_short_approach_is_sensed_upstream_across_an_unsignalised_junction(short_approach):
    import sumolib

    net = sumolib.net.readNet(str(short_approach))
    light = read_traffic_lights(short_approach, detection_range_m=150.0)["c"]
    approach = net.getLane("w1_c_0").getLength()
    remaining = 150.0 - approach
    # both lanes feeding the short approach, each from (its length - what the range has left)
    expected = sorted((lane, net.getLane(lane).getLength() - remaining) for lane in ("w0_w1_0", "w1n_w1_0"))
    got = sorted(light.upstream["w1_c_0"])
    assert [lane for lane, _ in got] == [lane for lane, _ in expected]
    assert [start for _, start in got] == pytest.approx([start for _, start in expected])
    assert "e_c_0" not in light.upstream  # 300 m long: the lane itself covers the range
    assert read_traffic_lights(short_approach)["c"].upstream == {}  # without a range, nothing upstream


def test_the_probe_counts_a_queue_that_spills_back_past_the_junction(short_approach, tmp_path):
    from sb3_tsc.env import EnvConfig, TrafficSignalEnv
    from sb3_tsc.scenario import FileScenario

    routes = tmp_path / "west.rou.xml"
    routes.write_text('<routes><flow id="f" begin="0" end="120" period="3" from="w0_w1" to="c_e"/></routes>')
    env = TrafficSignalEnv(FileScenario(net_file=short_approach, route_files=[routes]), EnvConfig(episode_s=200.0, warmup_s=0.0))
    try:
        env.reset()
        spec = env.lights["c"]
        west_red = next(k for k, state in enumerate(spec.stages) if all(state[i] == "r" for i, lane, _out in spec.links if lane == "w1_c_0"))
        for _ in range(11):  # 55 s of red for the west approach: the queue grows past the 40 m link
            env.step({"c": west_red})
        api, snap = env.sim.api, env.snapshot
        k = env.probe.index["w1_c_0"]
        start = dict(spec.upstream["w1_c_0"])["w0_w1_0"]
        upstream = [v for v in api.lane.getLastStepVehicleIDs("w0_w1_0") if api.vehicle.getLanePosition(v) >= start]
        on_lane = list(api.lane.getLastStepVehicleIDs("w1_c_0"))
        assert upstream, "the queue should reach past the junction"
        assert snap.lane_count[k] == len(on_lane) + len(upstream)
        assert snap.lane_halting[k] == sum(1 for v in on_lane + upstream if api.vehicle.getSpeed(v) < 0.1)
        assert set(snap.lane_ids[k]) == set(on_lane + upstream)
    finally:
        env.close()
