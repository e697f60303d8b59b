"""The reality stand-in: each driver-behaviour and demand perturbation changes the SUMO inputs as
named and nothing else, is seeded, fails in one line when it cannot apply, and SUMO runs it."""

from __future__ import annotations

import hashlib
import math
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

import pytest

from sb3_tsc.errors import ConfigError
from sb3_tsc.scenario import (
    TEST_LITERAL,
    TEST_SCHEDULE,
    TRAIN_LITERAL,
    DemandSchedule,
    FileScenario,
    GridScenario,
    GridSpec,
    RealityConfig,
    ScenarioConfig,
    write_demand,
)
from sb3_tsc.scenario.reality import renormalised
from sb3_tsc.scenario.reality_files import perturb_route_files

SMALL = GridSpec(rows=2, cols=3)


def _write(tmp_path: Path, reality: RealityConfig | None, schedule: DemandSchedule = TEST_LITERAL, name: str = "d", spec: GridSpec = SMALL) -> ET.Element:
    return ET.parse(write_demand(spec, schedule, 400, tmp_path / f"{name}.rou.xml", reality=reality)).getroot()


def _flows(root: ET.Element) -> dict[str, dict[str, str]]:
    return {f.get("id"): dict(f.attrib) for f in root.iter("flow")}


def _probabilities(root: ET.Element) -> dict[str, float]:
    return {i: float(a["probability"]) for i, a in _flows(root).items()}


def _period_totals(root: ET.Element) -> dict[str, float]:
    totals: dict[str, float] = defaultdict(float)
    for i, p in _probabilities(root).items():
        totals[i.rsplit(".", 1)[1]] += p
    return dict(totals)


# -- the identity ------------------------------------------------------------------------------


# sha256 of the route files write_demand wrote before the reality existed
TODAY = {
    ("test", 2000): "f4aad33ac17c02e0187e58c88f0a7d4ed9954715c53fa3f326bde6714360b61a",
    ("train-literal", 600): "9213d4514e60a5f6042d4ea38509fe17df46b165796afc6a72e0acfe3a533d7c",
}


@pytest.mark.parametrize("reality", [None, RealityConfig(), RealityConfig(seed=7, driver_types=3)])
def test_identity_reality_writes_the_grid_files_of_today_byte_for_byte(tmp_path, reality):
    # the test schedule at the level the files were recorded with (the default then)
    recorded_test = DemandSchedule("test", TEST_SCHEDULE.probabilities, "per_origin", 2.0)
    for schedule, episode in ((recorded_test, 2000), (TRAIN_LITERAL, 600)):
        path = write_demand(SMALL, schedule, episode, tmp_path / "x.rou.xml", reality=reality)
        assert hashlib.sha256(path.read_bytes()).hexdigest() == TODAY[(schedule.name, episode)]
    plain = GridScenario(spec=GridSpec(rows=1, cols=1)).materialise(tmp_path / "a", 300)
    same = GridScenario(spec=GridSpec(rows=1, cols=1), reality=reality).materialise(tmp_path / "b", 300)
    assert plain.route_files[0].read_bytes() == same.route_files[0].read_bytes()
    assert plain.extra_args == same.extra_args
    assert GridScenario(reality=reality).describe() == GridScenario().describe()


def test_identity_reality_leaves_a_file_scenario_as_it_is(tmp_path, own_sumocfg):
    cfg = own_sumocfg()
    plain = FileScenario(sumocfg=cfg).materialise(tmp_path / "run", 100)
    same = FileScenario(sumocfg=cfg, reality=RealityConfig(seed=4)).materialise(tmp_path / "run", 100)
    assert same == plain and same.command_args() == ["-c", str(cfg)]
    assert not (tmp_path / "run").exists()  # nothing copied
    assert ScenarioConfig().to_dict() == ScenarioConfig(reality=None).to_dict() and "reality" not in ScenarioConfig().to_dict()


def test_is_identity():
    assert RealityConfig().is_identity and RealityConfig(seed=9, driver_types=2).is_identity
    for changed in ({"sigma": 0.5}, {"demand_level": 1.1}, {"od_weight_spread": 0.1}, {"time_profile": "shifted"}):
        assert not RealityConfig(**changed).is_identity, changed


# -- driver behaviour on the grid ----------------------------------------------------------------


@pytest.mark.parametrize(
    "setting, attribute, value",
    [("sigma", "sigma", 0.8), ("tau_s", "tau", 1.6), ("accel_mps2", "accel", 2.0), ("decel_mps2", "decel", 3.5),
     ("min_gap_m", "minGap", 3.0), ("speed_factor_dev", "speedDev", 0.2)],
)
def test_one_driver_parameter_changes_that_attribute_only(tmp_path, setting, attribute, value):
    before = _write(tmp_path, None, name="a")
    after = _write(tmp_path, RealityConfig(**{setting: value}), name="b")
    (old,), (new,) = before.findall("vType"), after.findall("vType")
    changed = {k for k in old.attrib.keys() | new.attrib.keys() if old.get(k) != new.get(k)}
    assert changed == {attribute}
    assert float(new.get(attribute)) == value
    assert _flows(before) == _flows(after)


def test_driver_spread_draws_a_seeded_distribution_around_the_given_values(tmp_path):
    reality = RealityConfig(seed=3, tau_s=1.5, sigma=0.95, driver_spread=0.3, driver_types=10)
    root = _write(tmp_path, reality, name="a")
    assert root.find("vType") is None
    (dist,) = root.findall("vTypeDistribution")
    assert dist.get("id") == "car"  # the flows' type is now the distribution
    types = dist.findall("vType")
    assert [t.get("id") for t in types] == [f"car.{k}" for k in range(10)]
    taus = [float(t.get("tau")) for t in types]
    sigmas = [float(t.get("sigma")) for t in types]
    assert all(1.05 <= t <= 1.95 for t in taus) and len(set(taus)) == 10
    assert all(0.665 <= s <= 1.0 for s in sigmas) and 1.0 in sigmas  # 0.95 x 1.3 is clipped to 1
    for t in types:
        assert (t.get("length"), t.get("minGap"), t.get("emissionClass"), t.get("probability")) == ("5.0", "2.0", "HBEFA3/PC_G_EU4", "1")
        assert set(t.attrib) == {"id", "length", "minGap", "emissionClass", "sigma", "tau", "probability"}
    assert _flows(root) == _flows(_write(tmp_path, None, name="plain"))
    again = _write(tmp_path, reality, name="b")
    assert ET.tostring(again) == ET.tostring(root)
    other = _write(tmp_path, RealityConfig(seed=4, tau_s=1.5, sigma=0.95, driver_spread=0.3), name="c")
    assert [t.get("tau") for t in other.iter("vType")] != [t.get("tau") for t in types]
    # a second parameter does not change the draws of the first
    tau_only = RealityConfig(seed=3, tau_s=1.5, driver_spread=0.3).driver_draws()
    assert [d["tau"] for d in tau_only] == taus
    assert reality.describe()["driver_types_drawn"] == reality.driver_draws()


# -- demand on the grid --------------------------------------------------------------------------


def test_demand_level_multiplies_every_probability_and_nothing_else(tmp_path):
    before = _write(tmp_path, None, name="a")
    after = _write(tmp_path, RealityConfig(demand_level=1.5), name="b")
    p0, p1 = _probabilities(before), _probabilities(after)
    assert p0.keys() == p1.keys() and len(p0) == 4 * 21
    assert all(p1[i] == pytest.approx(1.5 * p0[i]) for i in p0)
    strip = lambda flows: {i: {k: v for k, v in a.items() if k != "probability"} for i, a in flows.items()}  # noqa: E731
    assert strip(_flows(before)) == strip(_flows(after))
    assert ET.tostring(before.find("vType")) == ET.tostring(after.find("vType"))


def test_od_weight_spread_keeps_each_period_total_and_weights_each_pair_alike_in_every_period(tmp_path):
    before = _probabilities(_write(tmp_path, None, name="a"))
    reality = RealityConfig(seed=1, od_weight_spread=0.5)
    after_root = _write(tmp_path, reality, name="b")
    after = _probabilities(after_root)
    assert _period_totals(after_root) == pytest.approx(_period_totals(_write(tmp_path, None, name="c")))
    ratios = defaultdict(set)
    for i in before:
        ratios[i.rsplit(".", 1)[0]].add(round(after[i] / before[i], 9))
    assert all(len(r) == 1 for r in ratios.values())  # one factor per OD pair
    assert len({r.pop() for r in ratios.values()}) == 21
    assert _probabilities(_write(tmp_path, reality, name="d")) == after
    assert _probabilities(_write(tmp_path, RealityConfig(seed=2, od_weight_spread=0.5), name="e")) != after


def test_renormalised_two_pairs_by_hand():
    # factors 2 and 1 on 0.1 and 0.3: 0.2 + 0.3 = 0.5 against 0.4, so both times 0.8
    assert renormalised({"a": 0.1, "b": 0.3}, {"a": 2.0, "b": 1.0}) == pytest.approx({"a": 0.16, "b": 0.24})


def test_od_factor_and_level_on_a_one_by_one_grid_by_hand(tmp_path, monkeypatch):
    one = GridSpec(rows=1, cols=1)  # four pairs: In01/In11 -> Out01/Out11, 0.2 each read literally
    monkeypatch.setattr(RealityConfig, "od_factors", lambda self, keys: {k: 3.0 if k == ("In01", "Out01") else 1.0 for k in keys})
    root = _write(tmp_path, RealityConfig(od_weight_spread=0.1, demand_level=1.5), DemandSchedule("t", (0.2,)), spec=one)
    # 0.2 x (3 + 1 + 1 + 1) = 1.2 against 0.8: factors times 2/3, then times 1.5
    assert _probabilities(root) == pytest.approx({"In01-Out01.0": 0.6, "In01-Out11.0": 0.2, "In11-Out01.0": 0.2, "In11-Out11.0": 0.2})


def test_od_factors_are_lognormal_draws_of_the_seed():
    keys = list(range(4000))
    factors = list(RealityConfig(seed=5, od_weight_spread=0.4).od_factors(keys).values())
    logs = [math.log(f) for f in factors]
    mean = sum(logs) / len(logs)
    sd = math.sqrt(sum((x - mean) ** 2 for x in logs) / len(logs))
    assert abs(mean) < 0.03 and sd == pytest.approx(0.4, rel=0.05)
    assert RealityConfig().od_factors(keys[:3]) == {0: 1.0, 1: 1.0, 2: 1.0}


def test_time_profiles_by_hand(tmp_path):
    shifted = _write(tmp_path, RealityConfig(time_profile="shifted"), name="a")
    # test schedule 0.15, 0.03, 0.25, 0.18 rotated one period later
    assert _period_totals(shifted) == pytest.approx({"0": 21 * 0.18, "1": 21 * 0.15, "2": 21 * 0.03, "3": 21 * 0.25})
    peaked = _write(tmp_path, RealityConfig(time_profile="peaked"), name="b")
    # mid-times 1/8, 3/8, 5/8, 7/8 -> weights 1.75, 2.75, 1.25, 1 (sum 6.75); total 0.61 shared
    expected = [0.61 * w / 6.75 for w in (1.75, 2.75, 1.25, 1.0)]
    assert _period_totals(peaked) == pytest.approx({str(k): 21 * p for k, p in enumerate(expected)})
    assert sum(expected) == pytest.approx(sum(TEST_LITERAL.probabilities))
    with pytest.raises(ConfigError, match="time_profile 'peaked'.*has one"):
        ScenarioConfig(probabilities=(0.1,), reality={"time_profile": "peaked"})


def test_probability_pushed_above_one_fails_when_the_scenario_is_configured():
    with pytest.raises(ConfigError, match=r"demand_level=5.0 .*probability 1.25 .*lower demand_level") as exc:
        ScenarioConfig(demand="test-literal", reality={"demand_level": 5.0})
    assert "\n" not in str(exc.value)


# -- settings ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "settings, field",
    [({"seed": -1}, "seed"), ({"sigma": 1.5}, "sigma"), ({"tau_s": 0.0}, "tau_s"), ({"accel_mps2": -1.0}, "accel_mps2"),
     ({"decel_mps2": 0}, "decel_mps2"), ({"min_gap_m": -0.5}, "min_gap_m"), ({"speed_factor_dev": -0.1}, "speed_factor_dev"),
     ({"driver_spread": 1.0, "tau_s": 1.0}, "driver_spread"), ({"driver_spread": 0.2}, "driver_spread"),
     ({"driver_types": 0}, "driver_types"), ({"demand_level": 0.0}, "demand_level"), ({"od_weight_spread": -1.0}, "od_weight_spread"),
     ({"time_profile": "evening"}, "time_profile"), ({"sigma": "0.5"}, "sigma"), ({"tau_s": float("nan")}, "tau_s"),
     ({"seed": 1.5}, "seed"), ({"sigmas": 0.5}, "sigmas")],
)
def test_bad_settings_are_one_line_errors_naming_the_field(settings, field):
    with pytest.raises(ConfigError) as exc:
        RealityConfig.from_dict(settings)
    message = str(exc.value)
    assert field in message and "\n" not in message and ";" in message  # the problem; the fix


def test_settings_round_trip_and_the_scenario_carries_them():
    reality = RealityConfig(seed=2, tau_s=1.2, driver_spread=0.1, demand_level=0.8, od_weight_spread=0.2, time_profile="shifted")
    assert RealityConfig.from_dict(reality.to_dict()) == reality
    scenario = ScenarioConfig.from_dict({"demand": "test", "reality": reality.to_dict()})
    assert scenario.reality == reality
    assert ScenarioConfig.from_dict(scenario.to_dict()) == scenario
    assert scenario.build().reality == reality
    assert scenario.build().describe()["reality"]["tau_s"] == 1.2
    with pytest.raises(ConfigError, match="reality=3 is not a table"):
        ScenarioConfig(reality=3)


def test_time_profile_cannot_apply_to_own_files(own_sumocfg):
    with pytest.raises(ConfigError, match="time_profile 'shifted' .*cannot apply to your own route files; drop time_profile") as exc:
        ScenarioConfig(sumocfg=str(own_sumocfg()), reality={"time_profile": "shifted"})
    assert "\n" not in str(exc.value)


# -- a user's own files --------------------------------------------------------------------------

OWN_ROUTES = """<routes>
    <vType id="car" length="5" minGap="2" tau="1.0" vClass="passenger"><param key="k" value="v"/></vType>
    <vType id="old"><carFollowing-Krauss sigma="0.2" tau="0.9"/></vType>
    <vTypeDistribution id="mix"><vType id="m1" accel="2.0" probability="2"/><vType id="m2" probability="1"/></vTypeDistribution>
    <route id="r" edges="In01_X11 X11_Out01"/>
    <flow id="a" type="car" begin="0" end="100" route="r" probability="0.1"/>
    <flow id="b" begin="0" end="100" from="In11_X11" to="X11_Out11" vehsPerHour="1080"/>
    <flow id="c" type="old" begin="0" end="100" from="In11_X11" to="X11_Out01" period="exp(0.05)"/>
</routes>
"""


def _own_routes(tmp_path: Path, text: str = OWN_ROUTES) -> Path:
    path = tmp_path / "own.rou.xml"
    path.write_text(text)
    return path


def test_every_vtype_of_own_files_gets_the_driver_attributes(tmp_path):
    (copy,) = perturb_route_files(RealityConfig(tau_s=1.7, accel_mps2=2.2), [_own_routes(tmp_path)], tmp_path / "run")
    root = ET.parse(copy).getroot()
    types = {t.get("id"): t for t in root.iter("vType")}
    assert set(types) == {"DEFAULT_VEHTYPE", "car", "old", "m1", "m2"}  # flow b has no type: SUMO's default redefined
    for t in types.values():
        assert (t.get("tau"), t.get("accel")) == ("1.7", "2.2")
    assert dict(types["car"].attrib) == {"id": "car", "length": "5", "minGap": "2", "tau": "1.7", "vClass": "passenger", "accel": "2.2"}
    assert types["car"].find("param").get("value") == "v"
    assert dict(types["old"].find("carFollowing-Krauss").attrib) == {"sigma": "0.2", "tau": "1.7"}  # its own tau overridden
    assert types["m1"].get("probability") == "2"
    assert _flows(root) == _flows(ET.parse(tmp_path / "own.rou.xml").getroot())


def test_driver_spread_on_own_files_and_where_it_cannot_apply(tmp_path):
    text = OWN_ROUTES.replace('<vTypeDistribution id="mix"><vType id="m1" accel="2.0" probability="2"/><vType id="m2" probability="1"/></vTypeDistribution>', "")
    reality = RealityConfig(seed=1, tau_s=1.5, driver_spread=0.2, driver_types=3)
    (copy,) = perturb_route_files(reality, [_own_routes(tmp_path, text)], tmp_path / "run")
    dists = {d.get("id"): [t.get("id") for t in d.findall("vType")] for d in ET.parse(copy).getroot().iter("vTypeDistribution")}
    assert dists == {k: [f"{k}.{i}" for i in range(3)] for k in ("DEFAULT_VEHTYPE", "car", "old")}
    with pytest.raises(ConfigError, match="cannot spread the types of vTypeDistribution 'mix'.*set driver_spread = 0") as exc:
        perturb_route_files(reality, [_own_routes(tmp_path)], tmp_path / "run")
    assert "\n" not in str(exc.value)


def test_own_default_type_is_perturbed_not_redefined_twice(tmp_path):
    text = OWN_ROUTES.replace("<routes>", '<routes>\n    <vType id="DEFAULT_VEHTYPE" tau="2.0"/>')
    (copy,) = perturb_route_files(RealityConfig(tau_s=1.1), [_own_routes(tmp_path, text)], tmp_path / "run")
    defaults = [t for t in ET.parse(copy).getroot().iter("vType") if t.get("id") == "DEFAULT_VEHTYPE"]
    assert len(defaults) == 1 and defaults[0].get("tau") == "1.1"


def test_od_weight_spread_on_own_flows_by_hand(tmp_path, monkeypatch):
    monkeypatch.setattr(RealityConfig, "od_factors", lambda self, keys: {k: {("In01_X11", "X11_Out01"): 2.0}.get(k, 1.0) for k in keys})
    (copy,) = perturb_route_files(RealityConfig(od_weight_spread=0.3), [_own_routes(tmp_path)], tmp_path / "run")
    flows = _flows(ET.parse(copy).getroot())
    # expected vehicles over 100 s: a 10, b 30, c 5; a doubled: 20 + 30 + 5 = 55 against 45
    c = 45 / 55
    assert float(flows["a"]["probability"]) == pytest.approx(0.1 * 2 * c)
    assert float(flows["b"]["vehsPerHour"]) == pytest.approx(1080 * c)
    assert flows["c"]["period"].startswith("exp(") and float(flows["c"]["period"][4:-1]) == pytest.approx(0.05 * c)
    assert ET.tostring(ET.parse(copy).getroot().find("vType")) == ET.tostring(ET.parse(tmp_path / "own.rou.xml").getroot().find("vType"))


def test_od_weight_spread_keeps_the_expected_vehicles_of_own_flows(tmp_path):
    def expected(flows):
        return 100 * (float(flows["a"]["probability"]) + float(flows["b"]["vehsPerHour"]) / 3600 + float(flows["c"]["period"][4:-1]))

    (copy,) = perturb_route_files(RealityConfig(seed=8, od_weight_spread=0.7), [_own_routes(tmp_path)], tmp_path / "run")
    assert expected(_flows(ET.parse(copy).getroot())) == pytest.approx(expected(_flows(ET.parse(tmp_path / "own.rou.xml").getroot())))


@pytest.mark.parametrize(
    "element, reality, message",
    [('<trip id="t" depart="0" from="In01_X11" to="X11_Out01"/>', {"od_weight_spread": 0.2}, "<trip id='t'> with a fixed number"),
     ('<flow id="n" begin="0" end="10" number="5" from="In01_X11" to="X11_Out01"/>', {"od_weight_spread": 0.2}, "<flow id='n'> with a fixed number"),
     ('<flow id="hot" begin="0" end="10" from="In01_X11" to="X11_Out01" probability="0.9"/>', {"od_weight_spread": 3.0, "seed": 0}, r"asks flow '\w+' in .* for probability .* at most one vehicle per second"),
     ('<flow id="x" begin="0" end="10" probability="0.1"/>', {"od_weight_spread": 0.2}, "origin and destination of flow 'x'")],
)
def test_own_files_that_a_perturbation_cannot_apply_to_are_one_line_errors(tmp_path, element, reality, message):
    text = OWN_ROUTES.replace("</routes>", f"    {element}\n</routes>")
    if "hot" in element:
        # three flows of 0.9: any that takes more than a third of the total asks for more than 1
        text = f"<routes>{element}<flow id='b' begin='0' end='10' from='In11_X11' to='X11_Out11' probability='0.9'/><flow id='c' begin='0' end='10' from='In11_X11' to='X11_Out01' probability='0.9'/></routes>"
    with pytest.raises(ConfigError, match=message) as exc:
        perturb_route_files(RealityConfig(**reality), [_own_routes(tmp_path, text)], tmp_path / "run")
    assert "\n" not in str(exc.value) and "od_weight_spread" in str(exc.value)


def test_vtypes_in_additional_files_are_refused_when_drivers_change(tmp_path):
    extra = tmp_path / "types.add.xml"
    extra.write_text('<additional><vType id="bus" vClass="bus"/></additional>')
    with pytest.raises(ConfigError, match="additional file .*types.add.xml' defines one; move its vTypes into a route file"):
        perturb_route_files(RealityConfig(sigma=0.1), [_own_routes(tmp_path)], tmp_path / "run", [extra])
    perturb_route_files(RealityConfig(od_weight_spread=0.1), [_own_routes(tmp_path)], tmp_path / "run", [extra])


def test_sumocfg_routes_are_replaced_by_the_copies_and_scale_multiplies(tmp_path, own_sumocfg):
    cfg = own_sumocfg()
    cfg.write_text(cfg.read_text().replace("</input>", '</input><processing><scale value="2"/></processing>'))
    inputs = FileScenario(sumocfg=cfg, reality=RealityConfig(sigma=0.1, demand_level=1.5)).materialise(tmp_path / "run", 100)
    copy = tmp_path / "run" / "reality.0.demand.rou.xml"
    assert inputs.route_files == [copy] and copy.is_file()
    assert inputs.command_args() == ["-c", str(cfg), "-r", str(copy), "--scale", "3.0"]
    assert ET.parse(copy).getroot().find("vType").get("sigma") == "0.1"
    level_only = FileScenario(sumocfg=cfg, reality=RealityConfig(demand_level=0.5)).materialise(tmp_path / "run2", 100)
    assert level_only.command_args() == ["-c", str(cfg), "--scale", "1.0"]


# -- SUMO runs it --------------------------------------------------------------------------------


def _run_libsumo(args: list[str], seconds: int = 60) -> tuple[int, dict[str, dict[str, float]]]:
    """Vehicles departed in ``seconds`` and, for every type they used, what SUMO reports of it."""
    import libsumo

    libsumo.start(["sumo", *args, "--no-step-log", "true", "--no-warnings", "true", "--seed", "1"])
    try:
        used: set[str] = set()
        departed = 0
        for _ in range(seconds):
            libsumo.simulationStep()
            departed += libsumo.simulation.getDepartedNumber()
            used |= {libsumo.vehicle.getTypeID(v) for v in libsumo.vehicle.getIDList()}
        vt = libsumo.vehicletype
        return departed, {t: {"tau": vt.getTau(t), "sigma": vt.getImperfection(t), "accel": vt.getAccel(t), "minGap": vt.getMinGap(t)} for t in used}
    finally:
        libsumo.close()


def test_sumo_runs_the_perturbed_grid_with_the_perturbed_types(tmp_path):
    reality = RealityConfig(seed=2, tau_s=1.4, sigma=0.3, min_gap_m=2.5, driver_spread=0.2, driver_types=4, demand_level=1.5, od_weight_spread=0.3)
    inputs = GridScenario(spec=GridSpec(rows=1, cols=1), demand=TEST_LITERAL, reality=reality).materialise(tmp_path, 60)
    written = {t.get("id"): t for t in ET.parse(inputs.route_files[0]).getroot().iter("vType")}
    departed, types = _run_libsumo(inputs.command_args())
    assert departed > 10 and types and set(types) <= set(written)
    for name, got in types.items():
        assert got["tau"] == float(written[name].get("tau")) and got["sigma"] == float(written[name].get("sigma"))
        assert got["minGap"] == float(written[name].get("minGap"))


def test_sumo_runs_a_perturbed_sumocfg_with_the_perturbed_types(tmp_path, own_sumocfg):
    cfg = own_sumocfg(end=60)
    routes = tmp_path / "demand.rou.xml"  # add a flow without a type: SUMO's default type, redefined
    routes.write_text(routes.read_text().replace("</routes>", '  <flow id="g" begin="0" end="60" from="In01_X11" to="X14_Out01" probability="0.3"/>\n</routes>'))
    reality = RealityConfig(seed=5, tau_s=1.3, accel_mps2=2.1, driver_spread=0.25, driver_types=3, od_weight_spread=0.2)
    inputs = ScenarioConfig(sumocfg=str(cfg), reality=reality).build().materialise(tmp_path / "run", 60)
    written = {t.get("id"): t for t in ET.parse(inputs.route_files[0]).getroot().iter("vType")}
    departed, types = _run_libsumo(inputs.command_args())
    assert departed > 5
    assert {t.split(".")[0] for t in types} == {"car", "DEFAULT_VEHTYPE"}
    for name, got in types.items():
        assert got["tau"] == float(written[name].get("tau")) and got["accel"] == float(written[name].get("accel"))
        assert abs(got["tau"] / 1.3 - 1) <= 0.25 + 1e-9
