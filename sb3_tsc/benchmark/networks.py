"""The networks of the modes section, their inputs made at benchmark time with SUMO's own tools."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sb3_tsc.benchmark.peer import peer_package

TURN_LANE_GRID = ["--grid", "--grid.number", "4", "--grid.length", "200", "--default.lanenumber", "2", "--turn-lanes", "1", "--turn-lanes.length", "60", "--tls.guess", "true"]
RANDOM_NET = ["--rand", "--rand.iterations", "80", "--rand.min-distance", "150", "--default.lanenumber", "2", "--tls.guess", "true", "--seed", "3"]


def benchmark_networks(folder: Path, seconds: float, seed: int, peer: bool) -> dict[str, dict[str, Any]]:
    """The benchmark's networks, their inputs written into ``folder`` now (SUMO's own tools):
    name -> ``{"net", "routes", "sumo_args"}``."""
    from sb3_tsc.runner import ScenarioConfig
    from sb3_tsc.scenario.generated import generate_network, random_trips
    from sb3_tsc.scenario.spider import SpiderSpec, build_spider

    grid = ScenarioConfig(demand="test").build().materialise(folder / "grid", seconds)
    networks = {"thesis grid 4x4, test demand": {"net": str(grid.net_file), "routes": str(grid.route_files[0]), "sumo_args": list(grid.extra_args)}}
    for name, options, period_s in (("two-way grid, turn lanes", TURN_LANE_GRID, 2.5), ("random network", RANDOM_NET, 2.0)):
        net = generate_network(folder / name.split()[0] / "net.net.xml", options)
        trips = random_trips(net, net.parent / "trips.rou.xml", seconds, period_s, seed=seed)
        networks[f"{name}, {3600 / period_s:.0f} trips/h"] = {"net": str(net), "routes": str(trips), "sumo_args": []}
    spec = SpiderSpec()
    net, routes = build_spider(folder / "spider", spec, end_s=seconds)
    networks[f"spider {spec.arms}x{spec.circles}, trips"] = {"net": str(net), "routes": str(routes), "sumo_args": []}
    if peer:
        resco = peer_package() / "nets" / "RESCO" / "grid4x4"
        networks["RESCO grid4x4 (sumo-rl's)"] = {"net": str(resco / "grid4x4.net.xml"), "routes": str(resco / "grid4x4_1.rou.xml"), "sumo_args": []}
    return networks
