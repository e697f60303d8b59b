"""What every control step's reading gives the logs: the network's metrics (always the true
values on the lanes), each intersection's delay and queue, and the edge queues Max Pressure reads.

Sums over lanes are one matrix product per reading (0/1 weights on whole counts: exact).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


class NetworkMetrics:
    """Index arrays from the sensed lanes to agents and edges, and the step's metrics.

    Parameters
    ----------
    agent_lanes:
        Agent -> indices of its incoming lanes in the probe's readings.
    edge_lanes:
        Edge (entering or leaving a light) -> indices of its lanes in the probe's readings.
    n_lanes:
        Lanes the probe senses.
    fuel_density_g_per_l:
        Turns SUMO's fuel rate (mg/s) into ml/s.
    """

    def __init__(self, agent_lanes: dict[str, np.ndarray], edge_lanes: dict[str, np.ndarray], n_lanes: int, fuel_density_g_per_l: float) -> None:
        agents = list(agent_lanes)
        self.agent_sum = np.zeros((len(agents), n_lanes))
        for row, a in enumerate(agents):
            self.agent_sum[row, agent_lanes[a]] = 1.0
        self.edge_names = list(edge_lanes)
        self.edge_sum = np.zeros((len(self.edge_names), n_lanes))
        for row, e in enumerate(self.edge_names):
            self.edge_sum[row, edge_lanes[e]] = 1.0
        self.keys = [(f"{a}_delay_s", f"{a}_queue_veh") for a in agents]
        self.fuel_density_g_per_l = fuel_density_g_per_l

    def edge_queues(self, snap: Any) -> dict[str, float]:
        """Halting vehicles per edge in what the sensors report (what Max Pressure reads)."""
        return dict(zip(self.edge_names, (self.edge_sum @ snap.lane_halting).tolist()))

    def step_metrics(self, truth: Any, delays: dict[str, float]) -> dict[str, float]:
        """The network's metrics and each intersection's delay and queue, from the true reading
        ``truth`` and the agents' zone delays."""
        agent_queues = (self.agent_sum @ truth.lane_halting).tolist()
        acc = truth.accumulated_wait_s
        n_net = len(acc)
        network = {
            "time_s": truth.time_s,
            "avg_delay_s": float(sum(acc.values()) / n_net) if n_net else 0.0,
            "avg_delay_incl_entering_s": delay_incl_entering_s(acc, truth.entering_wait_s, truth.waiting_to_enter),
            "queue_veh": float(sum(agent_queues)),
            # SUMO reports mg/s; g/l equals mg/ml
            "fuel_ml_s": truth.fuel_mg_s / self.fuel_density_g_per_l,
            "in_network": float(n_net),
            "loaded": float(truth.loaded),
            "departed": float(truth.inserted),
            "arrived": float(truth.inserted - truth.running),
            "backlog": float(truth.waiting_to_enter),
            # live estimate, exact for flows; vehicles SUMO read ahead of their departure would count
            # too, so evaluations replace it with SUMO's own count (trips.sumo_discarded)
            "dropped": float(truth.loaded - truth.inserted - truth.waiting_to_enter),
            "teleports": float(truth.teleports),
        }
        for (delay_key, queue_key), delay, queue in zip(self.keys, delays.values(), agent_queues):
            network[delay_key] = delay
            network[queue_key] = queue
        return network


def delay_incl_entering_s(accumulated_wait_s: dict[str, float], entering_wait_s: float, waiting_to_enter: int) -> float:
    """Mean delay over the vehicles in the network (their accumulated waiting) and those waiting
    to enter (their wait so far); NaN when the entering vehicles' waits were not read.

    Parameters
    ----------
    accumulated_wait_s:
        Vehicle in the network -> its accumulated waiting time.
    entering_wait_s:
        Sum of the waits so far of the vehicles waiting to enter.
    waiting_to_enter:
        How many vehicles wait to enter.
    """
    if math.isnan(entering_wait_s):
        return math.nan
    n = len(accumulated_wait_s) + waiting_to_enter
    return float((sum(accumulated_wait_s.values()) + entering_wait_s) / n) if n else 0.0
