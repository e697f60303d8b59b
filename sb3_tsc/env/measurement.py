"""Reads what the sensors of every intersection see, once per control step, with one subscription.

One context subscription returns every vehicle's lane, position, speed, accumulated waiting
time and fuel rate; one pass over the vehicles sorts them into the sensed lanes' zones. SUMO
refreshes subscription results only when a ``simulationStep`` call returns, so their cost is paid
once per control step, not once per simulated second, and no per-lane call is made. Where the
fuel rate is only logged (training episodes), it leaves the subscription and is read once per
``fuel_interval_s``, one call per vehicle.

A lane is sensed within ``detection_range_m`` of its stop line. Where a lane's zone continues
upstream across unsignalised junctions (``upstream``), the vehicles on those stretches count as
the lane's. A vehicle is *halting* below 0.1 m/s (SUMO's threshold and the thesis's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from operator import itemgetter

import numpy as np
from traci import constants as tc

HALTING_SPEED_MPS = 0.1

_VEHICLE_VARS = [tc.VAR_LANE_ID, tc.VAR_LANEPOSITION, tc.VAR_SPEED, tc.VAR_ACCUMULATED_WAITING_TIME, tc.VAR_FUELCONSUMPTION]
_LANE, _POSITION, _SPEED, _WAIT, _FUEL = _VEHICLE_VARS
_lane_of, _wait_of, _fuel_of = itemgetter(_LANE), itemgetter(_WAIT), itemgetter(_FUEL)


@dataclass
class Snapshot:
    """What the probe read at one instant.

    ``lane_count``/``lane_halting`` are per sensed lane (in ``NetworkProbe.lanes`` order) and
    count only vehicles inside the detection zone; ``lane_ids`` lists those vehicles.
    """

    time_s: float
    lane_count: np.ndarray
    lane_halting: np.ndarray
    lane_ids: list[list[str]]
    accumulated_wait_s: dict[str, float]
    fuel_mg_s: float
    """The network's fuel rate (NaN: not read at this instant, see ``NetworkProbe.fuel_interval_s``)."""
    loaded: int
    inserted: int
    running: int
    waiting_to_enter: int
    teleports: int
    entering_wait_s: float = math.nan
    """Sum of the waits so far of the vehicles waiting to enter (NaN: not read, see
    ``NetworkProbe.measure_entering``)."""


class NetworkProbe:
    """Subscribes to every vehicle; returns a :class:`Snapshot` of the sensed lanes.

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
        self.index = {lane: k for k, lane in enumerate(self.lanes)}
        self.range_m = detection_range_m
        # any SUMO lane -> the zones it lies in: (sensed lane index, position from which it counts);
        # a lane no longer than the range counts whole
        zones: dict[str, list[tuple[int, float]]] = {}
        for k, lane in enumerate(self.lanes):
            start = lane_lengths_m[lane] - detection_range_m if lane_lengths_m[lane] > detection_range_m else -math.inf
            zones.setdefault(lane, []).append((k, start))
        for lane, segments in (upstream or {}).items():
            for up, start in segments:
                zones.setdefault(up, []).append((self.index[lane], start))
        self.zones_of_lane = {lane: tuple(z) for lane, z in zones.items()}
        self.measure_entering = False
        """Also read the waits of the vehicles waiting to enter: one call per such vehicle, so only
        recorded episodes ask for it (learning never reads it)."""
        self.fuel_interval_s: float | None = None
        """None: the fuel rate comes with the subscription at every reading. Else it is read at the
        first reading of every interval of this many simulated seconds, one call per vehicle, and is
        NaN in the others: a fifth of the subscription's cost saved where the rate is only logged
        (learning never reads it). Set before :meth:`attach`."""
        self.api = None
        self._anchor: str | None = None
        self._start_s = 0.0
        self._fuel_interval_read = -1  # the last interval whose fuel rate was read

    @classmethod
    def for_lights(cls, lights: dict, detection_range_m: float) -> "NetworkProbe":
        """The probe over every lane entering or leaving one of ``lights`` (their specs)."""
        lengths: dict[str, float] = {}  # in order of first sight: the lanes' order
        for spec in lights.values():
            for edge in (*spec.incoming_edges, *spec.outgoing_edges):
                for lane in spec.edge_lanes[edge]:
                    lengths.setdefault(lane, spec.lane_lengths_m[lane])
        upstream = {lane: segs for s in lights.values() for lane, segs in s.upstream.items()}
        return cls(list(lengths), lengths, detection_range_m, upstream)

    @property
    def variables(self) -> tuple[int, ...]:
        """The vehicle variables the subscription returns (SUMO's constants)."""
        return tuple(_VEHICLE_VARS) if self.fuel_interval_s is None else tuple(v for v in _VEHICLE_VARS if v != _FUEL)

    def attach(self, api) -> None:
        """Subscribe on a freshly started simulation."""
        self.api = api
        self._anchor = api.junction.getIDList()[0]
        self._start_s = api.simulation.getTime()
        self._fuel_interval_read = -1
        # a context subscription with a radius larger than any network returns every vehicle
        api.junction.subscribeContext(self._anchor, tc.CMD_GET_VEHICLE_VARIABLE, 1.0e7, list(self.variables))

    def vehicles(self) -> dict[str, dict[int, object]]:
        """The subscription's results: every vehicle's lane, position, speed, waiting (and fuel, see ``variables``)."""
        if self.api.simulation.getTime() <= self._start_s:
            # no vehicle is inserted before the first step, and libsumo still holds the results of
            # the previous simulation in this process until then
            return {}
        return self.api.junction.getContextSubscriptionResults(self._anchor) or {}

    def read(self) -> Snapshot:
        """This instant's reading."""
        return self.read_from(self.vehicles())

    def read_from(self, vehicles: dict[str, dict[int, object]]) -> Snapshot:
        """The reading made of ``vehicles``, this instant's results of the subscription
        (:meth:`vehicles`)."""
        api = self.api
        n = len(self.lanes)
        ids: list[list[str]] = [[] for _ in range(n)]
        halted: list[int] = []  # a sensed lane's index once per halting vehicle in its zone
        zones_get = self.zones_of_lane.get
        values = vehicles.values()
        acc = dict(zip(vehicles, map(_wait_of, values)))
        time_s = api.simulation.getTime()
        fuel = self._fuel_mg_s(vehicles, time_s)
        for v, zones, d in zip(vehicles, map(zones_get, map(_lane_of, values)), values):
            if zones is None:  # most vehicles on a busy network are on no sensed lane
                continue
            position = d[_POSITION]
            halts = d[_SPEED] < HALTING_SPEED_MPS
            for k, start in zones:
                if position >= start:
                    ids[k].append(v)
                    if halts:
                        halted.append(k)
        stat = api.simulation.getParameter
        entering_wait_s = math.nan
        if self.measure_entering:  # a waiting vehicle's depart delay is its wait so far
            entering_wait_s = float(sum(map(api.vehicle.getDepartDelay, api.simulation.getPendingVehicles())))
        return Snapshot(
            time_s=time_s,
            lane_count=np.fromiter(map(len, ids), np.float64, n),
            lane_halting=np.bincount(halted, minlength=n).astype(np.float64),
            lane_ids=ids,
            accumulated_wait_s=acc,
            fuel_mg_s=fuel,
            loaded=int(stat("", "stats.vehicles.loaded")),
            inserted=int(stat("", "stats.vehicles.inserted")),
            running=int(stat("", "stats.vehicles.running")),
            waiting_to_enter=int(stat("", "stats.vehicles.waiting")),
            teleports=int(stat("", "stats.teleports.total")),
            entering_wait_s=entering_wait_s,
        )

    def _fuel_mg_s(self, vehicles: dict[str, dict[int, object]], time_s: float) -> float:
        """The network's fuel rate at ``time_s``: from the subscription, or read once per interval."""
        if self.fuel_interval_s is None:
            return float(sum(map(_fuel_of, vehicles.values())))
        interval = math.floor((time_s - self._start_s) / self.fuel_interval_s + 1e-9)
        if interval == self._fuel_interval_read:
            return math.nan
        self._fuel_interval_read = interval
        return float(sum(map(self.api.vehicle.getFuelConsumption, vehicles)))
