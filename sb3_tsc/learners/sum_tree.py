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
    def depth(self) -> int:
        """Levels of inner nodes above the leaves (trees pickled before keep only ``leaves``)."""
        return self.leaves.bit_length() - 1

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
        # last write wins for duplicate indices, as for a plain array assignment; a parent listed
        # twice is written twice with the same sum of its children, so no deduplication is needed
        tree = self.tree
        nodes = self.leaves + indices
        tree[nodes] = values
        for _ in range(self.depth):
            nodes >>= 1
            left = nodes << 1
            tree[nodes] = tree[left] + tree[left + 1]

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
        masses = np.array(masses, dtype=np.float64)
        nodes = np.ones(masses.shape, dtype=np.int64)
        for _ in range(self.depth):
            nodes <<= 1  # the left child
            left_sum = self.tree[nodes]
            go_right = masses >= left_sum
            np.subtract(masses, left_sum, out=masses, where=go_right)
            nodes += go_right
        return np.minimum(nodes - self.leaves, self.capacity - 1)
