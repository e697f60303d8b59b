"""The thesis grid (section 5.2), its permitted OD pairs (Table 1) and its demand files."""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections import defaultdict, deque

import pytest
import sumolib

from sb3_tsc.errors import ConfigError
from sb3_tsc.scenario import (
    TEST_LITERAL,
    TEST_SCHEDULE,
    TRAIN_LITERAL,
    TRAIN_SCHEDULE,
    DemandSchedule,
    GridSpec,
    build_grid,
    permitted_od_pairs,
    schedule_by_name,
    write_demand,
)
from sb3_tsc.sumo_tools import run_tool

# -- Table 1 of the thesis, transcribed literally ----------------------------------------------
# rows: Out 01..04, Out 11..14; columns: In 01..04, In 11..14; 1 where the table has "p".
TABLE1_OUT = ["Out01", "Out02", "Out03", "Out04", "Out11", "Out12", "Out13", "Out14"]
TABLE1_IN = ["In01", "In02", "In03", "In04", "In11", "In12", "In13", "In14"]
TABLE1 = [
    # In01 In02 In03 In04 In11 In12 In13 In14
    [1, 0, 0, 0, 1, 1, 1, 1],  # Out 01
    [1, 1, 0, 0, 1, 1, 1, 1],  # Out 02
    [1, 1, 1, 0, 1, 1, 1, 1],  # Out 03
    [1, 1, 1, 1, 1, 1, 1, 1],  # Out 04
    [1, 1, 1, 1, 1, 0, 0, 0],  # Out 11
    [1, 1, 1, 1, 1, 1, 0, 0],  # Out 12
    [1, 1, 1, 1, 1, 1, 1, 0],  # Out 13
    [1, 1, 1, 1, 1, 1, 1, 1],  # Out 14
]

SPEED_MS = 40 / 3.6


@pytest.fixture(scope="module")
def grid_dir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("grid")
    build_grid(GridSpec(), folder)
    return folder


@pytest.fixture(scope="module")
def grid_net_file(grid_dir):
    return grid_dir / "grid.net.xml"


@pytest.fixture(scope="module")
def grid_net(grid_net_file):
    return sumolib.net.readNet(str(grid_net_file))


# -- permitted OD pairs --------------------------------------------------------------------------


def test_permitted_pairs_match_table1_cell_by_cell():
    pairs = permitted_od_pairs(GridSpec())
    assert len(pairs) == len(set(pairs)), "duplicate OD pairs"
    got = [[0] * 8 for _ in range(8)]
    for origin, dest in pairs:
        assert origin in TABLE1_IN, f"unexpected origin {origin}"
        assert dest in TABLE1_OUT, f"unexpected destination {dest}"
        got[TABLE1_OUT.index(dest)][TABLE1_IN.index(origin)] = 1
    for i, out in enumerate(TABLE1_OUT):
        for j, inn in enumerate(TABLE1_IN):
            assert got[i][j] == TABLE1[i][j], f"cell ({out}, {inn}): got {got[i][j]}, Table 1 has {TABLE1[i][j]}"


def test_permitted_pairs_count_is_52():
    assert len(permitted_od_pairs(GridSpec())) == 52
    assert sum(map(sum, TABLE1)) == 52  # the transcription itself


def test_permitted_pairs_2x3_grid_hand_enumerated():
    expected = {
        # row origins: row exits k >= r, every column exit
        ("In01", "Out01"), ("In01", "Out02"), ("In01", "Out11"), ("In01", "Out12"), ("In01", "Out13"),
        ("In02", "Out02"), ("In02", "Out11"), ("In02", "Out12"), ("In02", "Out13"),
        # column origins: every row exit, column exits k >= c
        ("In11", "Out01"), ("In11", "Out02"), ("In11", "Out11"), ("In11", "Out12"), ("In11", "Out13"),
        ("In12", "Out01"), ("In12", "Out02"), ("In12", "Out12"), ("In12", "Out13"),
        ("In13", "Out01"), ("In13", "Out02"), ("In13", "Out13"),
    }
    pairs = permitted_od_pairs(GridSpec(rows=2, cols=3))
    assert len(pairs) == 21
    assert len(set(pairs)) == 21
    assert set(pairs) == expected
    # origins in table order: row origins first, then column origins
    origins = list(dict.fromkeys(o for o, _ in pairs))
    assert origins == ["In01", "In02", "In11", "In12", "In13"]


def test_permitted_pairs_equal_reachability_in_built_network(grid_net):
    """Independent route: follow the lane connections of the netconvert network."""
    spec = GridSpec()
    edge_next: dict[str, set[str]] = defaultdict(set)
    for edge in grid_net.getEdges():
        for to_edge in edge.getOutgoing():
            edge_next[edge.getID()].add(to_edge.getID())
    exits = {e.getID(): e.getToNode().getID() for e in grid_net.getEdges() if e.getToNode().getID().startswith("Out")}
    reachable = set()
    for edge in grid_net.getEdges():
        origin = edge.getFromNode().getID()
        if not origin.startswith("In"):
            continue
        seen, todo = {edge.getID()}, deque([edge.getID()])
        while todo:
            cur = todo.popleft()
            for nxt in edge_next[cur]:
                if nxt not in seen:
                    seen.add(nxt)
                    todo.append(nxt)
        reachable |= {(origin, exits[e]) for e in seen if e in exits}
    assert len(reachable) == 52
    assert set(permitted_od_pairs(spec)) == reachable


# -- demand schedules ----------------------------------------------------------------------------


def test_periods_of_20000_s_episode():
    assert TEST_SCHEDULE.periods(20000) == [
        (0.0, 5000.0, 0.15),
        (5000.0, 10000.0, 0.03),
        (10000.0, 15000.0, 0.25),
        (15000.0, 20000.0, 0.18),
    ]


def test_periods_of_2000_s_episode_keep_shape():
    assert TEST_SCHEDULE.periods(2000) == [
        (0.0, 500.0, 0.15),
        (500.0, 1000.0, 0.03),
        (1000.0, 1500.0, 0.25),
        (1500.0, 2000.0, 0.18),
    ]
    assert TRAIN_SCHEDULE.periods(2000) == [
        (0.0, 500.0, 0.10),
        (500.0, 1000.0, 0.20),
        (1000.0, 1500.0, 0.05),
        (1500.0, 2000.0, 0.22),
    ]


def test_test_schedule_values():
    assert TEST_SCHEDULE.probabilities == (0.15, 0.03, 0.25, 0.18)
    assert TEST_SCHEDULE.name == "test"


def test_train_schedule_differs_from_test_in_every_value():
    assert len(TRAIN_SCHEDULE.probabilities) == 4
    for k, (a, b) in enumerate(zip(TRAIN_SCHEDULE.probabilities, TEST_SCHEDULE.probabilities)):
        assert a != b, f"period {k}: train and test both use {a}"
    assert not set(TRAIN_SCHEDULE.probabilities) & set(TEST_SCHEDULE.probabilities)


def test_schedule_by_name():
    assert schedule_by_name("train") is TRAIN_SCHEDULE
    assert schedule_by_name("test") is TEST_SCHEDULE
    with pytest.raises(ConfigError) as exc:
        schedule_by_name("nope")
    assert "nope" in str(exc.value)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("bad", [1.5, -0.1])
def test_probability_outside_unit_interval_raises(bad):
    with pytest.raises(ConfigError) as exc:
        DemandSchedule("bad", (0.1, bad))
    assert "\n" not in str(exc.value)


def test_probability_bounds_are_inclusive():
    assert DemandSchedule("edges", (0.0, 1.0)).probabilities == (0.0, 1.0)


def test_empty_schedule_raises():
    with pytest.raises(ConfigError):
        DemandSchedule("empty", ())


@pytest.mark.parametrize("episode_s", [0, -100.0])
def test_non_positive_episode_raises(episode_s):
    with pytest.raises(ConfigError) as exc:
        TEST_SCHEDULE.periods(episode_s)
    assert "\n" not in str(exc.value)


# -- route file ------------------------------------------------------------------------------------


def test_write_demand_flows(tmp_path, grid_net):
    # the literal reading of Table 1: every permitted OD pair releases a trip with probability p
    spec = GridSpec()
    path = write_demand(spec, TEST_LITERAL, 20000, tmp_path / "sub" / "test.rou.xml")
    assert path == tmp_path / "sub" / "test.rou.xml"
    root = ET.parse(path).getroot()
    assert root.tag == "routes"

    vtypes = root.findall("vType")
    assert len(vtypes) == 1
    assert float(vtypes[0].get("length")) == 5.0
    assert float(vtypes[0].get("minGap")) == 2.0
    vtype_id = vtypes[0].get("id")

    flows = root.findall("flow")
    assert len(flows) == 4 * 52
    assert len({f.get("id") for f in flows}) == len(flows), "flow ids must be unique"
    by_period = defaultdict(list)
    for f in flows:
        by_period[(float(f.get("begin")), float(f.get("end")))].append(f)
    expected = {
        (0.0, 5000.0): 0.15,
        (5000.0, 10000.0): 0.03,
        (10000.0, 15000.0): 0.25,
        (15000.0, 20000.0): 0.18,
    }
    assert set(by_period) == set(expected)
    edge_ids = {e.getID() for e in grid_net.getEdges()}
    for window, p in expected.items():
        group = by_period[window]
        assert len(group) == 52
        for f in group:
            assert float(f.get("probability")) == p
            assert f.get("type") == vtype_id
            assert f.get("from") in edge_ids and f.get("to") in edge_ids
        # each period covers every OD pair once
        assert len({(f.get("from"), f.get("to")) for f in group}) == 52


def test_write_demand_edges_of_known_pairs(tmp_path):
    path = write_demand(GridSpec(), TEST_SCHEDULE, 2000, tmp_path / "d.rou.xml")
    pairs = {(f.get("from"), f.get("to")) for f in ET.parse(path).getroot().findall("flow")}
    # In01 -> Out11: enter row 1 at the west, leave column 1 at the south
    assert ("In01_X11", "X41_Out11") in pairs
    # In14 -> Out01: enter column 4 at the north, leave row 1 at the east
    assert ("In14_X14", "X14_Out01") in pairs
    # In02 -> Out01 is not permitted (row 1 lies north of row 2)
    assert ("In02_X21", "X14_Out01") not in pairs


def test_zero_probability_period_writes_no_flows(tmp_path):
    schedule = DemandSchedule("gap", (0.1, 0.0))
    root = ET.parse(write_demand(GridSpec(), schedule, 100, tmp_path / "g.rou.xml")).getroot()
    flows = root.findall("flow")
    assert len(flows) == 52
    assert {(float(f.get("begin")), float(f.get("end"))) for f in flows} == {(0.0, 50.0)}


def test_route_file_is_accepted_by_sumo(tmp_path, grid_net_file):
    routes = write_demand(GridSpec(), TEST_SCHEDULE, 20000, tmp_path / "t.rou.xml")
    # raises ConfigError if SUMO rejects the network or the flows
    run_tool(
        "sumo",
        ["-n", str(grid_net_file), "-r", str(routes), "--end", "10",
         "--no-step-log", "true", "--duration-log.disable", "true"],
        cwd=tmp_path,
    )


# -- the built network ---------------------------------------------------------------------------


def test_grid_has_16_traffic_lights(grid_net):
    ids = sorted(t.getID() for t in grid_net.getTrafficLights())
    assert ids == [f"X{r}{c}" for r in "1234" for c in "1234"]
    assert ids[0] == "X11" and ids[-1] == "X44" and len(ids) == 16


def test_node_coordinates(grid_net):
    # rows go down (south) from y=-150, columns right (east) from x=150, 150 m apart
    assert grid_net.getNode("X11").getCoord()[:2] == pytest.approx((150.0, -150.0))
    assert grid_net.getNode("X14").getCoord()[:2] == pytest.approx((600.0, -150.0))
    assert grid_net.getNode("X41").getCoord()[:2] == pytest.approx((150.0, -600.0))
    assert grid_net.getNode("X44").getCoord()[:2] == pytest.approx((600.0, -600.0))
    assert grid_net.getNode("In01").getCoord()[:2] == pytest.approx((0.0, -150.0))
    assert grid_net.getNode("In11").getCoord()[:2] == pytest.approx((150.0, 0.0))


def test_roads_between_intersections(grid_net):
    inner = [
        e for e in grid_net.getEdges()
        if e.getFromNode().getID().startswith("X") and e.getToNode().getID().startswith("X")
    ]
    # 4 rows x 3 links + 4 columns x 3 links
    assert len(inner) == 24
    for e in inner:
        (x0, y0), (x1, y1) = e.getFromNode().getCoord()[:2], e.getToNode().getCoord()[:2]
        assert math.hypot(x1 - x0, y1 - y0) == pytest.approx(150.0), e.getID()
        # one-way east (rows) or south (columns)
        assert (x1 - x0, y1 - y0) in {(150.0, 0.0), (0.0, -150.0)}, e.getID()
        assert e.getLaneNumber() == 2, e.getID()
        for lane in e.getLanes():
            # netconvert writes speeds with two decimals
            assert lane.getSpeed() == pytest.approx(SPEED_MS, abs=0.006), lane.getID()


def test_all_roads_have_two_lanes_and_speed_limit(grid_net):
    edges = grid_net.getEdges()
    # 4 rows x 5 links + 4 columns x 5 links, no extra (e.g. reverse) edges
    assert len(edges) == 40
    for e in edges:
        assert e.getLaneNumber() == 2, e.getID()
        assert e.getSpeed() == pytest.approx(SPEED_MS, abs=0.006), e.getID()


def test_origins_lie_one_block_upstream(grid_net):
    for origin, first in [("In01", "X11"), ("In04", "X41"), ("In11", "X11"), ("In14", "X14")]:
        (x0, y0), (x1, y1) = grid_net.getNode(origin).getCoord()[:2], grid_net.getNode(first).getCoord()[:2]
        assert math.hypot(x1 - x0, y1 - y0) == pytest.approx(150.0)


def _connections(net, node_id):
    """(from edge, from lane index, to edge, direction) of every connection at a node."""
    out = set()
    for edge in net.getNode(node_id).getIncoming():
        for lane in edge.getLanes():
            for conn in lane.getOutgoing():
                out.add((edge.getID(), lane.getIndex(), conn.getToLane().getEdge().getID(), conn.getDirection()))
    return out


def test_movements_at_x22(grid_net):
    conns = _connections(grid_net, "X22")
    movements = {(a, b) for a, _lane, b, _d in conns}
    assert movements == {
        ("X21_X22", "X22_X23"),  # row, straight
        ("X21_X22", "X22_X32"),  # row, right turn
        ("X12_X22", "X22_X32"),  # column, straight
        ("X12_X22", "X22_X23"),  # column, left turn
    }
    # SUMO's own classification of the directions
    directions = {(a, b): d for a, _lane, b, d in conns}
    assert directions == {
        ("X21_X22", "X22_X23"): "s",
        ("X21_X22", "X22_X32"): "r",
        ("X12_X22", "X22_X32"): "s",
        ("X12_X22", "X22_X23"): "l",
    }
    # right turn only from the right lane (0) of the row road; left turn only from the left lane (1)
    assert {lane for a, lane, b, _d in conns if (a, b) == ("X21_X22", "X22_X32")} == {0}
    assert {lane for a, lane, b, _d in conns if (a, b) == ("X12_X22", "X22_X23")} == {1}
    # straight on from both lanes
    assert {lane for a, lane, b, _d in conns if (a, b) == ("X21_X22", "X22_X23")} == {0, 1}
    assert {lane for a, lane, b, _d in conns if (a, b) == ("X12_X22", "X22_X32")} == {0, 1}


def test_movements_at_corner_x11(grid_net):
    movements = {(a, b) for a, _lane, b, _d in _connections(grid_net, "X11")}
    assert movements == {
        ("In01_X11", "X11_X12"),
        ("In01_X11", "X11_X21"),
        ("In11_X11", "X11_X21"),
        ("In11_X11", "X11_X12"),
    }


def test_build_grid_reuses_existing_network(grid_dir):
    net = grid_dir / "grid.net.xml"
    before = os.stat(net)
    again = build_grid(GridSpec(), grid_dir)
    after = os.stat(again)
    assert again == net
    assert after.st_mtime_ns == before.st_mtime_ns
    assert after.st_ino == before.st_ino


def test_build_grid_rebuilds_for_another_spec(tmp_path):
    small = GridSpec(rows=1, cols=1)
    net = build_grid(small, tmp_path)
    assert [t.getID() for t in sumolib.net.readNet(str(net)).getTrafficLights()] == ["X11"]
    bigger = GridSpec(rows=1, cols=2)
    net2 = build_grid(bigger, tmp_path)
    assert net2 == net
    assert sorted(t.getID() for t in sumolib.net.readNet(str(net2)).getTrafficLights()) == ["X11", "X12"]


# -- GridSpec names --------------------------------------------------------------------------------


def test_origin_and_exit_edges_on_4x4():
    spec = GridSpec()
    assert spec.origin_edge("In01") == "In01_X11"
    assert spec.origin_edge("In04") == "In04_X41"
    assert spec.origin_edge("In13") == "In13_X13"
    assert spec.exit_edge("Out11") == "X41_Out11"
    assert spec.exit_edge("Out01") == "X14_Out01"
    assert spec.exit_edge("Out14") == "X44_Out14"


@pytest.mark.parametrize("name", ["In05", "Out15", "In00", "Foo1", "In1", "In", "X11", "in01", ""])
def test_bad_origin_or_exit_names_raise(name):
    spec = GridSpec()
    with pytest.raises(ConfigError) as exc:
        spec.origin_edge(name)
    assert "\n" not in str(exc.value)
    with pytest.raises(ConfigError):
        spec.exit_edge(name)


def test_names_of_a_10x10_grid_are_unique():
    spec = GridSpec(rows=10, cols=10)
    assert spec.intersection_id(1, 10) == "X1_10"
    assert spec.intersection_id(10, 1) == "X10_1"
    assert spec.intersection_id(1, 1) == "X1_1"
    ids = spec.intersection_ids()
    assert len(ids) == 100
    assert len(set(ids)) == 100
    assert spec.origin_edge("In010") == "In010_X10_1"
    assert spec.origin_edge("In110") == "In110_X1_10"
    assert spec.exit_edge("Out010") == "X10_10_Out010"
    assert spec.exit_edge("Out11") == "X10_1_Out11"
    nodes = [n.get("id") for n in ET.fromstring(spec.nodes_xml()).findall("node")]
    assert len(nodes) == 100 + 4 * 10
    assert len(set(nodes)) == len(nodes)
    edges = [e.get("id") for e in ET.fromstring(spec.edges_xml()).findall("edge")]
    assert len(edges) == 2 * 10 * 11
    assert len(set(edges)) == len(edges)


def test_small_grid_keeps_compact_names():
    spec = GridSpec(rows=9, cols=9)
    assert spec.intersection_id(9, 9) == "X99"


@pytest.mark.parametrize(
    "kwargs",
    [{"rows": 0}, {"cols": -1}, {"block_m": 0.0}, {"speed_limit_kmh": -10.0}, {"lanes": 0}],
)
def test_bad_grid_spec_raises(kwargs):
    with pytest.raises(ConfigError):
        GridSpec(**kwargs)


def _origin_rates(path) -> dict[str, float]:
    """Vehicles per second each origin asks for in a one-period route file (sum of its flows)."""
    rates: dict[str, float] = defaultdict(float)
    for flow in ET.parse(path).getroot().iter("flow"):
        rates[flow.get("id").split("-")[0]] += float(flow.get("probability"))
    return dict(rates)


def test_demand_readings_rates_by_hand(tmp_path):
    # Table 1 on 4 x 4: origin In0r reaches 9 - r exits, In1c reaches 9 - c (8, 7, 6, 5), 52 pairs.
    literal = _origin_rates(write_demand(GridSpec(), DemandSchedule("t", (0.25,)), 100, tmp_path / "a.rou.xml"))
    assert literal == pytest.approx({"In01": 2.0, "In02": 1.75, "In03": 1.5, "In04": 1.25, "In11": 2.0, "In12": 1.75, "In13": 1.5, "In14": 1.25})
    assert sum(literal.values()) == pytest.approx(13.0)  # 52 x 0.25 veh/s
    scaled = _origin_rates(write_demand(GridSpec(), DemandSchedule("t", (0.25,), scale=0.3), 100, tmp_path / "b.rou.xml"))
    assert scaled["In01"] == pytest.approx(0.6) and sum(scaled.values()) == pytest.approx(3.9)  # 52 x 0.075
    per_origin = DemandSchedule("t", (0.25,), reading="per_origin", scale=2.0)
    rates = _origin_rates(write_demand(GridSpec(), per_origin, 100, tmp_path / "c.rou.xml"))
    assert rates == pytest.approx({o: 0.5 for o in literal})  # 8 origins x 0.5 veh/s
    pairs = per_origin.pair_probabilities(GridSpec(), 0.25)
    assert pairs[("In01", "Out01")] == pytest.approx(0.5 / 8) and pairs[("In04", "Out04")] == pytest.approx(0.5 / 5)


def test_literal_reading_writes_the_flows_it_always_wrote(tmp_path):
    default = write_demand(GridSpec(), TEST_LITERAL, 2000, tmp_path / "a.rou.xml").read_text()
    explicit = write_demand(GridSpec(), DemandSchedule("test-literal", TEST_LITERAL.probabilities, "per_pair", 1.0), 2000, tmp_path / "b.rou.xml")
    assert default == explicit.read_text()
    assert 'probability="0.25"' in default


def test_bad_demand_readings_are_config_errors():
    with pytest.raises(ConfigError, match="unknown demand reading 'per_lane'"):
        DemandSchedule("t", (0.1,), reading="per_lane")
    with pytest.raises(ConfigError, match="above 1"):
        DemandSchedule("t", (0.25,), scale=5.0)
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ConfigError, match="not a positive number"):
            DemandSchedule("t", (0.1,), scale=bad)


def test_the_default_schedules_are_the_calibrated_reading_and_the_literal_ones_stay_by_name(tmp_path):
    assert (TEST_SCHEDULE.reading, TEST_SCHEDULE.scale) == (TRAIN_SCHEDULE.reading, TRAIN_SCHEDULE.scale) == ("per_origin", 1.5)
    assert TEST_LITERAL.probabilities == TEST_SCHEDULE.probabilities and TRAIN_LITERAL.probabilities == TRAIN_SCHEDULE.probabilities
    assert (TEST_LITERAL.reading, TEST_LITERAL.scale) == ("per_pair", 1.0)
    assert schedule_by_name("test-literal") is TEST_LITERAL and schedule_by_name("train-literal") is TRAIN_LITERAL
    # calibrated test schedule, period 3 (p = 0.25): every origin 2 x 0.25 = 0.5 veh/s, 4 veh/s in all
    # (read literally: 13 veh/s); period 2 (p = 0.03): 0.06 veh/s per origin
    one_period = DemandSchedule("test", (0.25,), "per_origin", 2.0)
    rates = _origin_rates(write_demand(GridSpec(), one_period, 100, tmp_path / "c.rou.xml"))
    assert sum(rates.values()) == pytest.approx(4.0) and list(rates.values()) == pytest.approx([0.5] * 8)
    low = _origin_rates(write_demand(GridSpec(), DemandSchedule("test", (0.03,), "per_origin", 2.0), 100, tmp_path / "d.rou.xml"))
    assert low["In13"] == pytest.approx(0.06)
