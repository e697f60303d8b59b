"""The waiting inside each agent's detection zone: the reward's state (thesis 4.1.2).

``W_t`` of agent i is the waiting time (seconds below 0.1 m/s) the vehicles inside i's zone at
step t have accumulated since they entered it. A vehicle that leaves the zone takes its waiting
with it; one that moves into another agent's zone starts from zero there.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


class ZoneWaiting:
    """``W_t`` of every agent and the per-intersection delay, one reading at a time.

    Parameters
    ----------
    agent_lanes:
        Agent -> indices of its incoming lanes in the probe's readings.
    """

    def __init__(self, agent_lanes: dict[str, np.ndarray]) -> None:
        self.agent_lanes = agent_lanes
        self._lanes = [(agent, [int(k) for k in idx]) for agent, idx in agent_lanes.items()]
        self.reset()

    def reset(self) -> None:
        """Empty zones."""
        self.entry: dict[str, tuple[str, float]] = {}  # vehicle -> (agent, its waiting on entering the zone)
        self.wait_s: dict[str, float] = {a: 0.0 for a in self.agent_lanes}

    def update(self, lane_ids: list[Any], accumulated_wait_s: dict[str, float]) -> dict[str, float]:
        """Read the zones; return each agent's mean accumulated waiting of the vehicles inside its
        zone (``<agent>_delay_s``, NaN for an empty zone)."""
        entry: dict[str, tuple[str, float]] = {}
        old_entry = self.entry.get
        waiting = accumulated_wait_s.get
        delays: dict[str, float] = {}
        for agent, idx in self._lanes:
            zone_wait = 0.0
            total = 0.0
            n = 0
            for k in idx:
                for v in lane_ids[k]:
                    w = waiting(v, 0.0)
                    seen = old_entry(v)
                    base = seen[1] if seen is not None and seen[0] == agent else w
                    entry[v] = (agent, base)
                    zone_wait += w - base
                    total += w
                    n += 1
            self.wait_s[agent] = zone_wait
            delays[agent] = total / n if n else math.nan
        self.entry = entry
        return delays


def zone_mean_waits(agent_lanes: dict[str, np.ndarray], lane_ids: list[list[str]], accumulated_wait_s: dict[str, float]) -> dict[str, float]:
    """Each agent's mean accumulated waiting of the vehicles in its zone (NaN when empty), as
    :meth:`ZoneWaiting.update` reports it, without touching the reward's state (the true delays
    beside a reward read through imperfect detectors).

    Parameters
    ----------
    agent_lanes:
        Agent -> indices of its incoming lanes in the probe's readings.
    lane_ids:
        Vehicles on each sensed lane.
    accumulated_wait_s:
        Every vehicle's accumulated waiting.
    """
    out: dict[str, float] = {}
    for agent, idx in agent_lanes.items():
        waits = [accumulated_wait_s.get(v, 0.0) for k in idx for v in lane_ids[int(k)]]
        out[agent] = sum(waits) / len(waits) if waits else float("nan")
    return out
