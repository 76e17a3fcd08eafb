"""Local planner: the straight line in C between two configurations, checked at the resolution.

All interpolation points of a line go to the collision checker as one batch. ``check_motion``
orders them by bisection (the end point, then the midpoint, then the quarter points, ...), which
finds collisions in the middle of a line sooner than a sweep; ``farthest_free`` sweeps from the
start because it needs the first collision along the line. Both stop at the first collision.

While ``free_lines`` holds a :class:`CheckedSegments`, every line found free as a whole is
added to it (``solve`` does this while a planner runs, so that a path edge the planner checked
is not checked again).
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import lru_cache
from itertools import pairwise

import numpy as np

from workbench.collision.checker import CollisionChecker
from workbench.planning.space import ConfigurationSpace

FIRST_CHUNK = 32


@lru_cache(maxsize=4096)
def bisection_order(n: int) -> np.ndarray:
    """Indices 0..n-1 of the points i/n (i = 1..n): the end point first, then breadth-first bisection."""
    order = [n]
    intervals = [(0, n)]
    while intervals:
        following = []
        for low, high in intervals:
            middle = (low + high) // 2
            if middle in (low, high):
                continue
            order.append(middle)
            following += [(low, middle), (middle, high)]
        intervals = following
    result = np.array(order, dtype=np.int64) - 1
    result.flags.writeable = False
    return result


def segment_key(a: np.ndarray, b: np.ndarray) -> bytes:
    """The bits of a segment's end points: the same key means the same points of ``space.line``."""
    return np.ascontiguousarray(a, dtype=np.float64).tobytes() + np.ascontiguousarray(b, dtype=np.float64).tobytes()


class CheckedSegments:
    """Straight segments found free at the resolution, keyed by the bits of their end points;
    with a ``limit``, the oldest are forgotten first."""

    def __init__(self, segments: Iterable[tuple[np.ndarray, np.ndarray]] = (), limit: int | None = None):
        self.limit = limit
        self._keys: dict[bytes, None] = {}
        for a, b in segments:
            self.add(a, b)

    @property
    def keys(self):
        return self._keys.keys()

    def __len__(self) -> int:
        return len(self._keys)

    def add(self, a: np.ndarray, b: np.ndarray) -> None:
        self.add_key(segment_key(a, b))

    def add_key(self, key: bytes) -> None:
        self._keys[key] = None
        if self.limit is not None and len(self._keys) > self.limit:
            del self._keys[next(iter(self._keys))]

    def __contains__(self, segment: tuple[np.ndarray, np.ndarray]) -> bool:
        return segment_key(*segment) in self._keys


def certified_lines(checker, ledger: str = "lines") -> bool:
    """Whether lines go to the checker's clearance-certified line check (see
    :meth:`CollisionChecker.check_lines`): while it pays on the lines of ``ledger``."""
    return getattr(checker, "checks_lines", False) and checker.certified_lines_pay(ledger)


class LocalPlanner:
    """Straight-line motions checked at ``space.resolution``; counts checks on ``checker``."""

    def __init__(self, space: ConfigurationSpace, checker: CollisionChecker):
        self.space = space
        self.checker = checker
        self.free_lines: CheckedSegments | None = None

    def check_motion(self, q0: np.ndarray, q1: np.ndarray, ledger: str = "lines") -> bool:
        """Whether the line q0 -> q1 is free (q0 itself is assumed valid). ``ledger``: whose
        lines these are, for the choice of the certified check (:func:`certified_lines`)."""
        if certified_lines(self.checker, ledger):
            steps = np.array([self.space.steps(q0, q1)], dtype=np.int64)
            free = self.checker.check_lines(np.atleast_2d(q0), np.atleast_2d(q1), steps, ledger=ledger)[0] < 0
        else:
            points = self.space.line(q0, q1)
            free = self.checker.first_invalid(points[bisection_order(len(points))]) < 0
        if free and self.free_lines is not None:
            self.free_lines.add(q0, q1)
        return free

    def farthest_free(self, q0: np.ndarray, q1: np.ndarray, ledger: str = "lines") -> tuple[np.ndarray, float]:
        """The farthest configuration along q0 -> q1 up to which the line is free, and the
        fraction of the line it reaches (1.0: all of it; 0.0: no step is free); ``ledger`` as
        for :meth:`check_motion`.

        The first ``FIRST_CHUNK`` points are made and checked on their own, then the rest: a
        line blocked near ``q0`` (a tree leaving a narrow pocket) costs neither the
        interpolation nor the checks of the rest, and a free line costs two checker calls at
        most (each call has a fixed cost; on the mesh Panda, doubling chunks from 16 made
        planning 8 % slower). The points are those of ``space.line``, bit for bit."""
        n = self.space.steps(q0, q1)
        if certified_lines(self.checker, ledger):
            first = int(self.checker.check_lines(np.atleast_2d(q0), np.atleast_2d(q1), np.array([n]), sweep=True,
                                                 ledger=ledger)[0])
            if first > 0:
                reached = self.space.interpolate(q0, q1, np.array([(first - 1) / n]))[0] if first > 1 else \
                    np.array(q0, dtype=float)
                return reached, (first - 1) / n
            if self.free_lines is not None:
                self.free_lines.add(q0, q1)
            return np.array(q1, dtype=float), 1.0
        done, previous = 0, np.array(q0, dtype=float)
        for stop in (min(n, FIRST_CHUNK), n):
            if stop <= done:
                continue
            points = self.space.interpolate(q0, q1, np.arange(done + 1, stop + 1) / n)
            first = self.checker.first_invalid(points)
            if first == 0:
                return previous, done / n
            if first > 0:
                return points[first - 1], (done + first) / n
            done, previous = stop, points[-1]
        if self.free_lines is not None:
            self.free_lines.add(q0, q1)
        return np.array(q1, dtype=float), 1.0

    def densify(self, path: np.ndarray) -> np.ndarray:
        """The path with every segment interpolated at the resolution (for display, execution
        and re-validation)."""
        path = np.atleast_2d(np.asarray(path, dtype=float))
        pieces = [path[:1]] + [self.space.line(a, b) for a, b in pairwise(path)]
        return np.concatenate(pieces)

    def path_is_valid(self, path: np.ndarray) -> bool:
        """Every configuration of the densified path, start included, is collision-free."""
        return self.checker.first_invalid(self.densify(path)) < 0
