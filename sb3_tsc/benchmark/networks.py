"""The networks of the modes section, their inputs made at benchmark time with SUMO's own tools."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sb3_tsc.benchmark.peer import peer_package

TURN_LANE_GRID = ["--grid", "--grid.number", "4", "--grid.length", "200", "--default.lanenumber", "2", "--turn-lanes", "1", "--turn-lanes.length", "60", "--tls.guess", "true"]
PEER_MAPS = [("grid4x4", "grid4x4_1.rou.xml", 0.0), ("arterial4x4", "arterial4x4_1.rou.xml", 0.0), ("cologne8", "cologne8.rou.xml", 25200.0)]
"""(map, route file, begin s) of the peer's RESCO maps run side by side: about 1500, 2500 and 2000 vehicles an hour."""
RANDOM_NET = ["--rand", "--rand.iterations", "80", "--rand.min-distance", "150", "--default.lanenumber", "2", "--tls.guess", "true", "--seed", "3"]
PEER_MAP_KEYS = tuple(name for name, _, _ in PEER_MAPS)
NETWORK_KEYS = ("thesis", "two-way", "random", "spider", *PEER_MAP_KEYS)
"""The modes section's networks by short name, in their order (the RESCO maps run with the peer only)."""


def benchmark_networks(folder: Path, seconds: float, seed: int, peer: bool, only: list[str] | None = None) -> dict[str, dict[str, Any]]:
    """The benchmark's networks, their inputs written into ``folder`` now (SUMO's own tools):
    name -> ``{"net", "routes", "sumo_args"}`` (and ``"begin_s"`` where the demand starts later than 0 s).
    ``only``: those of :data:`NETWORK_KEYS` to build (None: all; the RESCO maps need ``peer``)."""
    from sb3_tsc.runner import ScenarioConfig
    from sb3_tsc.scenario.generated import generate_network, random_trips
    from sb3_tsc.scenario.spider import SpiderSpec, build_spider

    wanted = [k for k in NETWORK_KEYS if (only is None or k in only) and (peer or k not in PEER_MAP_KEYS)]
    networks: dict[str, dict[str, Any]] = {}
    if "thesis" in wanted:
        grid = ScenarioConfig(demand="test").build().materialise(folder / "grid", seconds)
        networks["thesis grid 4x4, test demand"] = {"net": str(grid.net_file), "routes": str(grid.route_files[0]), "sumo_args": list(grid.extra_args)}
    for key, name, options, period_s in (("two-way", "two-way grid, turn lanes", TURN_LANE_GRID, 2.5), ("random", "random network", RANDOM_NET, 2.0)):
        if key in wanted:
            net = generate_network(folder / name.split()[0] / "net.net.xml", options)
            trips = random_trips(net, net.parent / "trips.rou.xml", seconds, period_s, seed=seed)
            networks[f"{name}, {3600 / period_s:.0f} trips/h"] = {"net": str(net), "routes": str(trips), "sumo_args": []}
    if "spider" in wanted:
        spec = SpiderSpec()
        net, routes = build_spider(folder / "spider", spec, end_s=seconds)
        networks[f"spider {spec.arms}x{spec.circles}, trips"] = {"net": str(net), "routes": str(routes), "sumo_args": []}
    for name, routes, begin_s in PEER_MAPS:  # the peer's own benchmark maps: a light grid, a heavy arterial, a city network from 7:00
        if name in wanted:
            resco = peer_package() / "nets" / "RESCO" / name
            networks[f"RESCO {name} (sumo-rl's)"] = {
                "net": str(resco / f"{name}.net.xml"), "routes": str(resco / routes), "sumo_args": ["--begin", f"{begin_s:g}"] if begin_s else [], "begin_s": begin_s,
            }  # fmt: skip
    return networks
