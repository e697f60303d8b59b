"""Reads what the sensors of every intersection see, once per control step, with few SUMO calls.

One lane subscription covers every lane entering or leaving a traffic light (vehicle count,
halting count, vehicle ids) and one context subscription returns every vehicle's accumulated
waiting time and fuel rate. Results are refreshed by SUMO only when a ``simulationStep`` call
returns, so their cost is paid once per control step, not once per simulated second.

A lane is sensed within ``detection_range_m`` of its stop line. Lanes no longer than the range
are read whole from the lane counters; only vehicles on longer lanes are located one by one.
Where a lane's zone continues upstream across unsignalised junctions (``upstream``), the
vehicles on those stretches count as the lane's. A vehicle is *halting* below 0.1 m/s (SUMO's
threshold and the thesis's).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from traci import constants as tc

HALTING_SPEED_MPS = 0.1

_LANE_VARS = [tc.LAST_STEP_VEHICLE_NUMBER, tc.LAST_STEP_VEHICLE_HALTING_NUMBER, tc.LAST_STEP_VEHICLE_ID_LIST]
_VEHICLE_VARS = [tc.VAR_ACCUMULATED_WAITING_TIME, tc.VAR_FUELCONSUMPTION]


@dataclass
class Snapshot:
    """What the probe read at one instant.

    ``lane_count``/``lane_halting`` are per sensed lane (in ``NetworkProbe.lanes`` order) and
    count only vehicles inside the detection zone; ``lane_ids`` lists those vehicles.
    """

    time_s: float
    lane_count: np.ndarray
    lane_halting: np.ndarray
    lane_ids: list[tuple[str, ...]]
    accumulated_wait_s: dict[str, float]
    fuel_mg_s: float
    loaded: int
    inserted: int
    running: int
    waiting_to_enter: int
    teleports: int


class NetworkProbe:
    """Subscribes to the sensed lanes and to every vehicle; returns a :class:`Snapshot`.

    Parameters
    ----------
    lanes:
        Lanes to sense (entering and leaving traffic lights).
    lane_lengths_m:
        Length of each lane.
    detection_range_m:
        Sensing distance upstream of the stop line.
    upstream:
        Sensed lane -> lanes upstream of it inside its zone, each with the position (m from its
        start) from which its vehicles count.
    """

    def __init__(self, lanes: list[str], lane_lengths_m: dict[str, float], detection_range_m: float, upstream: dict[str, list[tuple[str, float]]] | None = None) -> None:
        self.lanes = list(lanes)
        self.upstream = [(self.lanes.index(lane), up, start) for lane, segs in (upstream or {}).items() for up, start in segs]
        self.index = {lane: k for k, lane in enumerate(self.lanes)}
        self.range_m = detection_range_m
        # lanes longer than the range need per-vehicle positions; remember where their zone starts
        self.zone_start_m = {
            lane: lane_lengths_m[lane] - detection_range_m
            for lane in self.lanes
            if lane_lengths_m[lane] > detection_range_m
        }
        self.api = None
        self._anchor: str | None = None

    def attach(self, api) -> None:
        """Subscribe on a freshly started simulation."""
        self.api = api
        for lane in dict.fromkeys([*self.lanes, *(up for _k, up, _s in self.upstream)]):
            api.lane.subscribe(lane, _LANE_VARS)
        self._anchor = api.junction.getIDList()[0]
        # a context subscription with a radius larger than any network returns every vehicle
        api.junction.subscribeContext(self._anchor, tc.CMD_GET_VEHICLE_VARIABLE, 1.0e7, _VEHICLE_VARS)

    def read(self) -> Snapshot:
        api = self.api
        lane_results = api.lane.getAllSubscriptionResults()
        n = len(self.lanes)
        count = np.zeros(n, dtype=np.float64)
        halting = np.zeros(n, dtype=np.float64)
        ids: list[tuple[str, ...]] = [()] * n
        for k, lane in enumerate(self.lanes):
            r = lane_results.get(lane)
            if r is None:
                continue
            vehicles = r[tc.LAST_STEP_VEHICLE_ID_LIST]
            start = self.zone_start_m.get(lane)
            if start is None:
                count[k] = r[tc.LAST_STEP_VEHICLE_NUMBER]
                halting[k] = r[tc.LAST_STEP_VEHICLE_HALTING_NUMBER]
                ids[k] = tuple(vehicles)
            else:
                inside = [v for v in vehicles if api.vehicle.getLanePosition(v) >= start]
                count[k] = len(inside)
                halting[k] = sum(1 for v in inside if api.vehicle.getSpeed(v) < HALTING_SPEED_MPS)
                ids[k] = tuple(inside)
        for k, up, start in self.upstream:
            r = lane_results.get(up)
            if r is None:
                continue
            inside = [v for v in r[tc.LAST_STEP_VEHICLE_ID_LIST] if api.vehicle.getLanePosition(v) >= start]
            count[k] += len(inside)
            halting[k] += sum(1 for v in inside if api.vehicle.getSpeed(v) < HALTING_SPEED_MPS)
            ids[k] = ids[k] + tuple(inside)
        vehicles = api.junction.getContextSubscriptionResults(self._anchor) or {}
        acc = {v: d[tc.VAR_ACCUMULATED_WAITING_TIME] for v, d in vehicles.items()}
        fuel = float(sum(d[tc.VAR_FUELCONSUMPTION] for d in vehicles.values()))
        stat = api.simulation.getParameter
        return Snapshot(
            time_s=api.simulation.getTime(),
            lane_count=count,
            lane_halting=halting,
            lane_ids=ids,
            accumulated_wait_s=acc,
            fuel_mg_s=fuel,
            loaded=int(stat("", "stats.vehicles.loaded")),
            inserted=int(stat("", "stats.vehicles.inserted")),
            running=int(stat("", "stats.vehicles.running")),
            waiting_to_enter=int(stat("", "stats.vehicles.waiting")),
            teleports=int(stat("", "stats.teleports.total")),
        )
