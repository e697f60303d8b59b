"""Measured turning proportions: which share of the vehicles leaving an edge goes to each next edge.

A vehicle counts for the movement (l, m) when it is seen on a sensed lane of edge m after having
been seen last on edge l. A vehicle on a junction's internal lanes (not sensed) keeps its last
sensed edge. Every movement starts with a count of 1 (a uniform prior until vehicles are seen).
Max Pressure reads the shares (thesis equation 5.1).
"""

from __future__ import annotations

from typing import Any

import numpy as np


class TurnCounter:
    """Counts movements between sensed edges, one probe reading at a time.

    Parameters
    ----------
    lanes:
        The probe's lanes, in its order.
    lane_edge:
        Edge of every sensed lane.
    movements:
        The (incoming edge, outgoing edge) pairs controlled by some light.
    """

    def __init__(self, lanes: list[str], lane_edge: dict[str, str], movements: set[tuple[str, str]]) -> None:
        self.lanes = list(lanes)
        self.lane_edge = dict(lane_edge)
        self._lane_edges = [self.lane_edge[lane] for lane in self.lanes]
        self.movements = set(movements)
        self.order = sorted(self.movements)  # the counts' order: by incoming edge, then outgoing
        self.movements_from: dict[str, list[str]] = {}
        for l, m in self.order:
            self.movements_from.setdefault(l, []).append(m)
        from_at = {l: k for k, l in enumerate(self.movements_from)}
        self._from_idx = np.array([from_at[l] for l, _m in self.order], dtype=np.intp)
        self._shares: dict[str, dict[str, float]] | None = None
        self.reset()

    def reset(self) -> None:
        """Forget every vehicle; every movement back to the prior count of 1."""
        self.counts = {m: 1.0 for m in self.order}
        self.last_edge: dict[str, str] = {}
        self._shares = None

    def update(self, lane_ids: list[Any], in_network: Any) -> None:
        """Count the moves since the last reading.

        ``lane_ids[k]`` holds the vehicles on lane k; ``in_network`` answers ``v in`` for every
        vehicle still in the simulation.
        """
        last = self.last_edge
        current: dict[str, str] = {}
        counts = self.counts
        movements = self.movements
        for edge, vehicles in zip(self._lane_edges, lane_ids):
            for v in vehicles:
                current[v] = edge
                prev = last.get(v)
                if prev is not None and prev != edge and (prev, edge) in movements:
                    counts[(prev, edge)] += 1.0
        for v, edge in last.items():  # on a junction's internal lanes: keep the last sensed edge
            if v not in current and v in in_network:
                current[v] = edge
        self.last_edge = current
        self._shares = None

    @property
    def shares(self) -> dict[str, dict[str, float]]:
        """Edge -> share of its counted vehicles towards each downstream edge (computed when read)."""
        if self._shares is None:
            counts = np.fromiter(self.counts.values(), np.float64, len(self.order))
            # whole counts: their sums, and so the shares, do not depend on the order of addition
            totals = np.bincount(self._from_idx, weights=counts, minlength=len(self.movements_from))
            share = iter((counts / totals[self._from_idx]).tolist())
            self._shares = {edge: {m: next(share) for m in outs} for edge, outs in self.movements_from.items()}
        return self._shares
