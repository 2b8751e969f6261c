"""The nearest of a few thousand points to each of many queries, in 3-D, in numpy.

The ``lut`` model's inverse starts each B2A node from the nearest of 17³ device samples in
CIELAB (:mod:`calib.model.lut.inverse`); ``scipy.spatial.cKDTree`` did it for an import
(``scipy.spatial``, ~0.3 s) that cost a profile more than the search. This is a k-d tree
too, searched for all the queries at once, level by level: each query first takes the
nearest point of the leaf it falls in, then visits every node whose box is no farther
than that, down to the leaves. Exact, like cKDTree; of equally near points the lowest
index.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["KDTree"]

#: Points a leaf holds, about.
_LEAF_SIZE = 10


@dataclass(frozen=True)
class KDTree:
    """A k-d tree of 3-D points: nodes in heap order (children of ``i``: ``2i + 1``, ``2i + 2``).

    Node ``i`` holds ``order[start[i] : stop[i]]``, inside the box ``low[i]`` … ``high[i]``.
    """

    points: NDArray[np.float64]
    order: NDArray[np.intp]
    start: NDArray[np.intp]
    stop: NDArray[np.intp]
    low: NDArray[np.float64]
    high: NDArray[np.float64]
    depth: int
    #: Inner nodes' split: the axis, and the first coordinate of the right child's points.
    split_axis: NDArray[np.intp]
    split_value: NDArray[np.float64]

    @classmethod
    def build(cls, points: NDArray[np.float64]) -> KDTree:
        """Split at the median along the widest axis, level by level, to small leaves."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if len(points) == 0:
            raise ValueError("a k-d tree needs at least one point")
        depth = max(0, int(np.ceil(np.log2(max(len(points) / _LEAF_SIZE, 1.0)))))
        nodes = 2 ** (depth + 1) - 1
        order = np.arange(len(points))
        start, stop = np.zeros(nodes, dtype=np.intp), np.zeros(nodes, dtype=np.intp)
        stop[0] = len(points)
        split_axis = np.zeros(max(2**depth - 1, 1), dtype=np.intp)
        split_value = np.full(max(2**depth - 1, 1), np.inf)
        for node in range(2**depth - 1):  # the inner nodes, parents before children
            a, b = start[node], stop[node]
            segment = order[a:b]
            middle = (a + b) // 2
            if len(segment):
                axis = int(np.argmax(np.ptp(points[segment], axis=0)))
                order[a:b] = segment[np.lexsort((segment, points[segment, axis]))]
                if middle < b:
                    split_axis[node], split_value[node] = axis, points[order[middle], axis]
            start[2 * node + 1], stop[2 * node + 1] = a, middle
            start[2 * node + 2], stop[2 * node + 2] = middle, b
        low = np.full((nodes, 3), np.inf)
        high = np.full((nodes, 3), -np.inf)
        first_leaf = 2**depth - 1
        for leaf in range(first_leaf, nodes):
            held = points[order[start[leaf] : stop[leaf]]]
            if len(held):
                low[leaf], high[leaf] = held.min(axis=0), held.max(axis=0)
        for node in range(first_leaf - 1, -1, -1):
            low[node] = np.minimum(low[2 * node + 1], low[2 * node + 2])
            high[node] = np.maximum(high[2 * node + 1], high[2 * node + 2])
        return cls(points, order, start, stop, low, high, depth, split_axis, split_value)

    def _box_squared(self, query: NDArray[np.float64], node: NDArray[np.intp]) -> NDArray:
        """Squared distance from each query to its node's box (inf for an empty node)."""
        below = np.maximum(self.low[node] - query, 0.0)
        above = np.maximum(query - self.high[node], 0.0)
        gap = np.maximum(below, above)
        return gap[:, 0] ** 2 + gap[:, 1] ** 2 + gap[:, 2] ** 2

    def query(
        self, queries: NDArray[np.float64], bound: NDArray[np.float64] | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        """Return each query's distance to the nearest point, and that point's index.

        With ``bound`` (one a query), only points nearer than it are looked for: a query
        with none gets its bound and the index ``len(points)``; the search skips every
        node farther than the bound, so a query with a tight bound costs little.
        """
        queries = np.asarray(queries, dtype=np.float64).reshape(-1, 3)
        count = len(queries)
        everyone = np.arange(count)
        # the leaf each query falls in, by the splits: a first bound
        node = np.zeros(count, dtype=np.intp)
        for _ in range(self.depth):
            right = queries[everyone, self.split_axis[node]] >= self.split_value[node]
            node = 2 * node + 1 + right
        best = np.full(count, np.inf) if bound is None else np.square(bound, dtype=np.float64)
        best_index = np.full(count, len(self.points), dtype=np.intp)
        self._leaves(queries, everyone, node, best, best_index)
        # every node no farther than the bound, level by level, then its leaves' points
        query, node = everyone, np.zeros(count, dtype=np.intp)
        for _ in range(self.depth):
            query = np.repeat(query, 2)
            node = (2 * np.repeat(node, 2) + 1) + np.tile([0, 1], len(node))
            near = self._box_squared(queries[query], node) <= best[query]
            query, node = query[near], node[near]
        self._leaves(queries, query, node, best, best_index)
        return np.sqrt(best), best_index

    def _leaves(
        self,
        queries: NDArray[np.float64],
        query: NDArray[np.intp],
        leaf: NDArray[np.intp],
        best: NDArray[np.float64],
        best_index: NDArray[np.intp],
    ) -> None:
        """Measure each (query, leaf) pair's points; keep each query's nearest (in place).

        The pairs come grouped by query.
        """
        count = self.stop[leaf] - self.start[leaf]
        query = np.repeat(query, count)
        offset = np.arange(len(query)) - np.repeat(np.cumsum(count) - count, count)
        index = self.order[np.repeat(self.start[leaf], count) + offset]
        if len(index) == 0:
            return
        difference = queries[query] - self.points[index]
        squared = difference[:, 0] ** 2 + difference[:, 1] ** 2 + difference[:, 2] ** 2
        # the nearest per query (the pairs come grouped by query), the lowest index of
        # equally near ones
        starts = np.flatnonzero(np.r_[True, query[1:] != query[:-1]])
        nearest = np.minimum.reduceat(squared, starts)
        group = np.repeat(np.arange(len(starts)), np.diff(np.r_[starts, len(query)]))
        tied = np.where(squared == nearest[group], index, len(self.points))
        query, squared, index = query[starts], nearest, np.minimum.reduceat(tied, starts)
        better = (squared < best[query]) | ((squared == best[query]) & (index < best_index[query]))
        best[query[better]] = squared[better]
        best_index[query[better]] = index[better]
