"""The networks of the modes section, their inputs made at benchmark time with SUMO's own tools."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sb3_tsc.benchmark.peer import peer_package

TURN_LANE_GRID = ["--grid", "--grid.number", "4", "--grid.length", "200", "--default.lanenumber", "2", "--turn-lanes", "1", "--turn-lanes.length", "60", "--tls.guess", "true"]
PEER_MAPS = [("grid4x4", "grid4x4_1.rou.xml", 0.0), ("arterial4x4", "arterial4x4_1.rou.xml", 0.0), ("cologne8", "cologne8.rou.xml", 25200.0)]
"""(map, route file, begin s) of the peer's RESCO maps run side by side: about 1500, 2500 and 2000 vehicles an hour."""
RANDOM_NET = ["--rand", "--rand.iterations", "80", "--rand.min-distance", "150", "--default.lanenumber", "2", "--tls.guess", "true", "--seed", "3"]


def benchmark_networks(folder: Path, seconds: float, seed: int, peer: bool) -> dict[str, dict[str, Any]]:
    """The benchmark's networks, their inputs written into ``folder`` now (SUMO's own tools):
    name -> ``{"net", "routes", "sumo_args"}`` (and ``"begin_s"`` where the demand starts later than 0 s)."""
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
    if peer:  # the peer's own benchmark maps: a light grid, a heavy arterial, a city network from 7:00
        resco = peer_package() / "nets" / "RESCO"
        for name, routes, begin_s in PEER_MAPS:
            folder = resco / name
            networks[f"RESCO {name} (sumo-rl's)"] = {
                "net": str(folder / f"{name}.net.xml"), "routes": str(folder / routes), "sumo_args": ["--begin", f"{begin_s:g}"] if begin_s else [], "begin_s": begin_s,
            }  # fmt: skip
    return networks
