"""The zones section: would reading only the detection zones make the env's reading cheaper?

The env reads every vehicle through one context subscription. Observations and rewards need
only the vehicles inside the detection zones. The tightest subscriptions SUMO offers for them
are circles: one context subscription per junction that ends a sensed lane, its radius the
farthest point of any zone ending there (lane shapes, so lanes whose length differs from their
geometry count too), plus half the lane's width and a metre for a vehicle's lateral offset.
Every zone vehicle lies inside such a circle, so the zones' readings are the same.

On the thesis grid (its test demand) and each benchmark map (its protocol), with random actions, both run side by side in one simulation: the section
checks that every zone reading is equal, and prints the vehicles in the network, inside the
zones and inside the circles, and the milliseconds per reading of each (subscription results
and the probe's pass over them).
"""

from __future__ import annotations

import math
import time
from typing import Any

from sb3_tsc.benchmark.timing import in_child


def zone_circles(api: Any, probe: Any) -> dict[str, float]:
    """Junction -> radius (m) of the circle around it that holds every zone of the sensed lanes
    ending there, upstream stretches included."""
    radii: dict[str, float] = {}
    for lane, zones in probe.zones_of_lane.items():
        shape, length = api.lane.getShape(lane), api.lane.getLength(lane)
        geometry = sum(math.dist(a, b) for a, b in zip(shape, shape[1:]))
        factor = geometry / length if length > 0 else 1.0
        for k, start in zones:
            junction = api.edge.getToJunction(api.lane.getEdgeID(probe.lanes[k]))
            points = zone_points(shape, max(start, 0.0) * factor)
            centre = api.junction.getPosition(junction)
            radius = max(math.dist(centre, p) for p in points) + api.lane.getWidth(lane) / 2 + 1.0
            radii[junction] = max(radii.get(junction, 0.0), radius)
    return radii


def zone_points(shape: list[tuple[float, float]], from_m: float) -> list[tuple[float, float]]:
    """The corners of a lane's shape from ``from_m`` (along the geometry) to its end, the first
    interpolated: the farthest point of that stretch from any centre is one of them."""
    points, along = [], 0.0
    for a, b in zip(shape, shape[1:]):
        d = math.dist(a, b)
        if along + d >= from_m:
            if along <= from_m:
                t = (from_m - along) / d if d > 0 else 0.0
                points.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
            points.append(b)
        along += d
    return points or [shape[-1]]


THESIS = "thesis grid"


def zone_env(name: str, seconds: float) -> Any:
    """The env of the thesis grid (its test demand, no warm-up) or of a benchmark map under its protocol."""
    from sb3_tsc.env import EnvConfig
    from sb3_tsc.runner import ScenarioConfig, make_env
    from sb3_tsc.scenario.benchmark_maps import benchmark_map

    if name == THESIS:
        return make_env(ScenarioConfig(demand="test"), EnvConfig(episode_s=seconds, warmup_s=0.0), tripinfo=False)
    settings = {**benchmark_map(name).env_settings(), "episode_s": seconds}
    return make_env(ScenarioConfig(benchmark_map=name), EnvConfig.from_dict(settings), tripinfo=False)


def measure_zones(name: str, seconds: float, seed: int) -> dict[str, float]:
    """Child process: one episode with random actions, the env's reading and the circles' side by side."""
    import numpy as np
    from traci import constants as tc

    env = zone_env(name, seconds)
    try:
        env.reset(seed=seed)
        api, probe = env.sim.api, env.probe
        variables = list(probe.variables)
        circles = zone_circles(api, probe)
        for junction, radius in circles.items():
            api.junction.subscribeContext(junction, tc.CMD_GET_VEHICLE_VARIABLE, radius, variables)
        rng = np.random.default_rng(seed)
        totals = dict(steps=0, vehicles=0, in_zones=0, in_circles=0, mismatches=0, one_s=0.0, circles_s=0.0)
        while env.agents:
            env.step({a: int(rng.integers(env.action_space(a).n)) for a in env.agents})
            t0 = time.perf_counter()
            every = probe.read_from(probe.vehicles())
            t1 = time.perf_counter()
            near: dict[str, Any] = {}
            for junction in circles:
                near.update(api.junction.getContextSubscriptionResults(junction) or {})
            # SUMO returns a subscription's vehicles in the order of their ids: so does the union
            zoned = probe.read_from(dict(sorted(near.items())))
            t2 = time.perf_counter()
            same = zoned.lane_ids == every.lane_ids and np.array_equal(zoned.lane_halting, every.lane_halting)
            same = same and all(zoned.accumulated_wait_s[v] == every.accumulated_wait_s[v] for ids in every.lane_ids for v in ids)
            totals["mismatches"] += not same
            totals["steps"] += 1
            totals["vehicles"] += len(every.accumulated_wait_s)
            totals["in_zones"] += len({v for ids in every.lane_ids for v in ids})
            totals["in_circles"] += len(near)
            totals["one_s"] += t1 - t0
            totals["circles_s"] += t2 - t1
    finally:
        env.close()
    return {**totals, "junctions": len(circles)}


def section_zones(maps: list[str], seconds: float, seed: int) -> None:
    """Print the zones section on the thesis grid and the benchmark ``maps``."""
    print("\n== zones: the env's one subscription of every vehicle against one circle per junction around the zones")
    print("   (random actions; vehicles per reading; ms per reading: subscription results and the probe's pass)")
    print(f"{'network':<44}{'circles':>8}{'vehicles':>9}{'in zones':>9}{'in circles':>11}{'one ms':>8}{'circles ms':>11}{'ratio':>7}  zones equal")
    for name in [THESIS, *maps]:
        r = in_child(measure_zones, name, seconds, seed)
        n = r["steps"]
        one, circ = 1e3 * r["one_s"] / n, 1e3 * r["circles_s"] / n
        equal = "yes" if r["mismatches"] == 0 else f"NO ({r['mismatches']} of {n} readings)"
        print(
            f"{name[:43]:<44}{r['junctions']:>8}{r['vehicles'] / n:>9.0f}{r['in_zones'] / n:>9.0f}{r['in_circles'] / n:>11.0f}"
            f"{one:>8.2f}{circ:>11.2f}{circ / one:>7.2f}  {equal}",
            flush=True,
        )
