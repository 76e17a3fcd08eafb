"""Nearest neighbours under the weighted L1 metric, for trees and roadmaps that grow.

Points are stored scaled by the metric's weights (metric units per joint unit), so the
weighted L1 distance is the plain L1 distance of the stored rows. The newest points (the
*tail*, up to ``rebuild_every`` of them) are searched by brute force over a preallocated
array that doubles when full; the older ones live in a scipy ``cKDTree`` (``p=1``), rebuilt
from all points whenever the tail is full.

Measured (6 DoF, one query, numpy 2.4 / scipy 1.17, one core of the development machine):

============  ================  ===============  ===================
points        brute force       cKDTree query    cKDTree build
============  ================  ===============  ===================
100           4.6 us            12.7 us          0.3 ms
1,000         13 us             13.5 us          0.2 ms
10,000        275 us            16 us            1.3 ms
100,000       2,900 us          16 us            16 ms
============  ================  ===============  ===================

So trees below 1,024 points (nearly every KR16 query) use brute force alone, and larger ones
cost one tree query plus at most 1,024 brute-force rows, with rebuilds amortised to about
10 us per inserted point at 10^5 points. Growing a tree point by point with one nearest
query before each insertion costs, per point, 11 us up to 10^3 points, 26 us up to 10^4 and
43 us up to 10^5 (brute force alone: 2.9 ms per query at 10^5). A column-wise brute force
(one numpy pass per joint) would reach 0.8 ms at 10^5 points, still 50 times slower.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


class NearestNeighbors:
    """Weighted L1 nearest-neighbour index over a growing set of configurations.

    Parameters
    ----------
    weights : (dof,) metric weights; the distance is ``sum(weights * |a - b|)``.
    capacity : initial number of preallocated rows.
    rebuild_every : tail size at which the k-d tree is rebuilt over all points.
    """

    def __init__(self, weights: np.ndarray, capacity: int = 1024, rebuild_every: int = 1024):
        self.weights = np.asarray(weights, dtype=float).reshape(-1)
        self.dof = len(self.weights)
        self._ones = np.ones(self.dof)
        self._scaled = np.empty((max(1, capacity), self.dof))
        self._size = 0
        self._tree: cKDTree | None = None
        self._tree_size = 0
        self.rebuild_every = int(rebuild_every)

    def __len__(self) -> int:
        return self._size

    def clear(self) -> None:
        self._size = 0
        self._tree = None
        self._tree_size = 0

    def add(self, q: np.ndarray) -> int:
        """Insert one configuration; returns its index (insertion order)."""
        if self._size == len(self._scaled):
            self._grow(self._size + 1)
        self._scaled[self._size] = q * self.weights
        self._size += 1
        self._maybe_rebuild()
        return self._size - 1

    def add_batch(self, Q: np.ndarray) -> np.ndarray:
        Q = np.atleast_2d(Q)
        first = self._size
        if first + len(Q) > len(self._scaled):
            self._grow(first + len(Q))
        self._scaled[first:first + len(Q)] = Q * self.weights
        self._size += len(Q)
        self._maybe_rebuild()
        return np.arange(first, self._size)

    def nearest(self, q: np.ndarray) -> tuple[int, float]:
        """Index of the nearest stored point and its distance (index -1 when empty)."""
        if self._size == 0:
            return -1, np.inf
        x = q * self.weights
        tail = self._scaled[self._tree_size:self._size]
        best, best_distance = -1, np.inf
        if len(tail):
            distances = np.abs(tail - x) @ self._ones
            k = int(np.argmin(distances))
            best, best_distance = self._tree_size + k, float(distances[k])
        if self._tree is not None:
            distance, index = self._tree.query(x, p=1, distance_upper_bound=best_distance)
            if index < self._tree_size and distance < best_distance:
                best, best_distance = int(index), float(distance)
        return best, best_distance

    def within(self, q: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Indices and distances of all points within ``radius``, nearest first."""
        if self._size == 0:
            return np.empty(0, dtype=np.int64), np.empty(0)
        x = q * self.weights
        tail = self._scaled[self._tree_size:self._size]
        distances = np.abs(tail - x) @ self._ones
        indices = np.flatnonzero(distances <= radius) + self._tree_size
        if self._tree is not None:
            from_tree = np.asarray(self._tree.query_ball_point(x, radius, p=1), dtype=np.int64)
            indices = np.concatenate([from_tree, indices])
        distances = self.distances(q, indices)
        order = np.argsort(distances, kind="stable")
        return indices[order], distances[order]

    def distances(self, q: np.ndarray, indices: np.ndarray | None = None) -> np.ndarray:
        """Distances from q to the given stored points (all by default)."""
        rows = self._scaled[:self._size] if indices is None else self._scaled[indices]
        return np.abs(rows - q * self.weights) @ self._ones

    def _grow(self, needed: int) -> None:
        bigger = np.empty((max(needed, 2 * len(self._scaled)), self.dof))
        bigger[:self._size] = self._scaled[:self._size]
        self._scaled = bigger

    def _maybe_rebuild(self) -> None:
        if self._size - self._tree_size >= self.rebuild_every and self._size >= self.rebuild_every:
            self._tree = cKDTree(self._scaled[:self._size].copy(), balanced_tree=False, compact_nodes=False)
            self._tree_size = self._size
