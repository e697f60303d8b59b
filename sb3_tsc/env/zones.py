"""The waiting inside each agent's detection zone: the reward's state (thesis 4.1.2).

``W_t`` of agent i is the waiting time (seconds below 0.1 m/s) the vehicles inside i's zone at
step t have accumulated since they entered it. A vehicle that leaves the zone takes its waiting
with it; one that moves into another agent's zone starts from zero there.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class ZoneWaiting:
    """``W_t`` of every agent, and the per-intersection delay and queue, one reading at a time.

    Parameters
    ----------
    agent_lanes:
        Agent -> indices of its incoming lanes in the probe's readings.
    """

    def __init__(self, agent_lanes: dict[str, np.ndarray]) -> None:
        self.agent_lanes = agent_lanes
        self.reset()

    def reset(self) -> None:
        """Empty zones."""
        self.entry: dict[str, tuple[str, float]] = {}  # vehicle -> (agent, its waiting on entering the zone)
        self.wait_s: dict[str, float] = {a: 0.0 for a in self.agent_lanes}

    def update(self, lane_ids: list[Any], lane_halting: np.ndarray, accumulated_wait_s: dict[str, float]) -> tuple[dict[str, float], float]:
        """Read the zones; return ``<agent>_delay_s`` / ``<agent>_queue_veh`` and the total queue."""
        entry: dict[str, tuple[str, float]] = {}
        old_entry = self.entry
        metrics: dict[str, float] = {}
        total_queue = 0.0
        for agent, idx in self.agent_lanes.items():
            zone_wait = 0.0
            delays = []
            for k in idx:
                for v in lane_ids[k]:
                    w = accumulated_wait_s.get(v, 0.0)
                    seen = old_entry.get(v)
                    base = seen[1] if seen is not None and seen[0] == agent else w
                    entry[v] = (agent, base)
                    zone_wait += w - base
                    delays.append(w)
            self.wait_s[agent] = zone_wait
            queue = float(lane_halting[idx].sum())
            total_queue += queue
            metrics[f"{agent}_delay_s"] = float(np.mean(delays)) if delays else float("nan")
            metrics[f"{agent}_queue_veh"] = queue
        self.entry = entry
        return metrics, total_queue
