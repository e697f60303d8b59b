"""The sum tree of proportional prioritized replay: sample by priority in O(log n)."""

from __future__ import annotations

import numpy as np


class SumTree:
    """Binary tree whose leaves hold priorities and whose inner nodes hold sums of their children.

    Parameters
    ----------
    capacity:
        Number of leaves.
    """

    def __init__(self, capacity: int) -> None:
        self.capacity = int(capacity)
        size = 1
        while size < self.capacity:
            size *= 2
        self.leaves = size
        self.tree = np.zeros(2 * size, dtype=np.float64)

    @property
    def total(self) -> float:
        return float(self.tree[1])

    def __getitem__(self, index):
        return self.tree[self.leaves + np.asarray(index)]

    def update(self, indices: np.ndarray, values: np.ndarray) -> None:
        """Set the leaves ``indices`` to ``values`` and refresh the sums above them."""
        indices = np.asarray(indices, dtype=np.int64).ravel()
        values = np.asarray(values, dtype=np.float64).ravel()
        if indices.size == 0:
            return
        if np.any(values < 0) or not np.all(np.isfinite(values)):
            raise ValueError("priorities must be finite and non-negative")
        # last write wins for duplicate indices, as for a plain array assignment
        nodes = self.leaves + indices
        self.tree[nodes] = values
        nodes = np.unique(nodes // 2)
        while nodes[0] >= 1:
            self.tree[nodes] = self.tree[2 * nodes] + self.tree[2 * nodes + 1]
            if nodes[0] == 1:
                break
            nodes = np.unique(nodes // 2)

    def set_one(self, index: int, value: float) -> None:
        """Set one leaf (the per-transition path: scalar arithmetic, no array overhead)."""
        if value < 0 or value != value or value == float("inf"):
            raise ValueError("priorities must be finite and non-negative")
        tree = self.tree
        node = self.leaves + int(index)
        tree[node] = float(value)
        while node > 1:  # recompute each parent exactly (no accumulated rounding)
            node //= 2
            tree[node] = tree[2 * node] + tree[2 * node + 1]

    def min_positive(self, n: int) -> float:
        """Smallest positive priority among the first ``n`` leaves (a view, no copy in the usual case)."""
        leaves = self.tree[self.leaves : self.leaves + n]
        smallest = leaves.min()
        return float(smallest if smallest > 0 else leaves[leaves > 0].min())

    def find(self, masses: np.ndarray) -> np.ndarray:
        """Leaf index holding each cumulative mass in ``[0, total)``."""
        masses = np.asarray(masses, dtype=np.float64).copy()
        nodes = np.ones(masses.shape, dtype=np.int64)
        while nodes[0] < self.leaves:
            left = 2 * nodes
            left_sum = self.tree[left]
            go_right = masses >= left_sum
            masses = np.where(go_right, masses - left_sum, masses)
            nodes = np.where(go_right, left + 1, left)
        return np.minimum(nodes - self.leaves, self.capacity - 1)
