"""Disjoint sets with union by size and path halving (Tarjan 1975, "Efficiency of a good but
not linear set union algorithm"): the connected components of roadmaps, the merged trees of
RDTPRM and the component lifetimes of the connectivity analysis."""

from __future__ import annotations


class UnionFind:
    """Elements 0, 1, ... added one at a time; ``components`` counts the disjoint sets."""

    def __init__(self, count: int = 0):
        self._parent = list(range(count))
        self._size = [1] * count
        self.components = count

    def __len__(self) -> int:
        return len(self._parent)

    def add(self) -> int:
        """A new singleton set; returns its element."""
        element = len(self._parent)
        self._parent.append(element)
        self._size.append(1)
        self.components += 1
        return element

    def find(self, element: int) -> int:
        """The representative of ``element``'s set."""
        parent = self._parent
        while parent[element] != element:
            parent[element] = parent[parent[element]]
            element = parent[element]
        return element

    def union(self, a: int, b: int) -> int:
        """Merge the sets of ``a`` and ``b``; returns the representative of the merged set."""
        a, b = self.find(a), self.find(b)
        if a == b:
            return a
        if self._size[a] < self._size[b]:
            a, b = b, a
        self._parent[b] = a
        self._size[a] += self._size[b]
        self.components -= 1
        return a

    def connected(self, a: int, b: int) -> bool:
        return self.find(a) == self.find(b)

    def size(self, element: int) -> int:
        return self._size[self.find(element)]
