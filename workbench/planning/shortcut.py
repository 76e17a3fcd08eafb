"""Path shortening: greedy waypoint pruning, then random shortcutting (Geraerts & Overmars
2007, "Creating high-quality paths for motion planning"; as in pyroboplan's
``path_shortcutting``).

The path is densified at the resolution; two random points of the dense path are joined by a
straight line, and if the local planner finds it free the line replaces the stretch in
between. The shortcut's end points are interpolation points of their segments, so the
remaining pieces of those segments lie on lines that were free before. Under the weighted
L1 metric a straight line is a shortest path; only strict improvements are accepted.

Every line found free is recorded in a :class:`CheckedSegments` (by the exact bits of its end
points), so a later re-validation at the same resolution can skip exactly those segments: the
same arithmetic on the same numbers gives the same points and the same answers. The pieces
left of cut segments are new lines and are not recorded.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench.planning.local_planner import LocalPlanner
from workbench.planning.problem import Termination


@dataclass
class ShortcutOptions:
    """``max_attempts``: shortcut tries at most (a try whose points do not shorten the path
    costs no check); ``min_gain``: shortest improvement accepted, metric units."""

    max_attempts: int = 30
    candidates: int = 4
    min_gain: float = 1e-6


@dataclass
class CheckedSegments:
    """Straight segments the local planner found free, keyed by the bits of their end points."""

    keys: set = field(default_factory=set)

    def add(self, a: np.ndarray, b: np.ndarray) -> None:
        self.keys.add(_key(a, b))

    def __contains__(self, segment: tuple[np.ndarray, np.ndarray]) -> bool:
        return _key(*segment) in self.keys


def _key(a: np.ndarray, b: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype=np.float64).tobytes() + np.ascontiguousarray(b, dtype=np.float64).tobytes()


def shortcut_path(path: np.ndarray, local_planner: LocalPlanner, termination: Termination,
                  rng: np.random.Generator, options: ShortcutOptions | None = None,
                  checked: CheckedSegments | None = None) -> np.ndarray:
    """A shorter collision-free waypoint path with the same end points; stops at
    ``termination`` or after ``options.max_attempts`` tries. Lines found free are added to
    ``checked`` when given."""
    options = options if options is not None else ShortcutOptions()
    checked = checked if checked is not None else CheckedSegments()
    space = local_planner.space
    path = prune_waypoints(np.array(path, dtype=float), local_planner, termination, checked)
    dense, segment, along = _densify(space, path)
    # all random numbers drawn at once: the tries map them onto the current dense path
    draws = rng.random((options.max_attempts, options.candidates, 2))
    for pairs in draws:
        if len(path) < 3 or termination:
            break
        ends = np.sort((pairs * len(dense)).astype(np.int64), axis=1)
        u, v = ends[:, 0], ends[:, 1]
        gains = along[v] - along[u] - space.distance(dense[u], dense[v])
        gains[segment[u] == segment[v]] = 0.0   # both points on one straight segment
        best = int(np.argmax(gains))
        if gains[best] <= options.min_gain:
            continue
        u, v = int(u[best]), int(v[best])
        i, j = int(segment[u]), int(segment[v])
        qa, qb = dense[u], dense[v]
        if local_planner.check_motion(qa, qb):
            checked.add(qa, qb)
            path = _drop_repeats(np.concatenate([path[:i + 1], qa[None, :], qb[None, :], path[j + 1:]]))
            dense, segment, along = _densify(space, path)
    # the shortcuts' end points are new waypoints; some of them see past their neighbours
    return prune_waypoints(path, local_planner, termination, checked)


def prune_waypoints(path: np.ndarray, local_planner: LocalPlanner, termination: Termination,
                    checked: CheckedSegments | None = None) -> np.ndarray:
    """Greedy pruning: from each kept waypoint jump to the farthest later waypoint it sees.

    Tree paths have few waypoints, so the quadratic worst case is small; most rejected lines
    fail early under the bisection order, and the pass removes the detours before the random
    shortcuts refine what is left.
    """
    kept, i = [0], 0
    while i < len(path) - 1:
        j = i + 1
        for candidate in range(len(path) - 1, i + 1, -1):
            if termination:
                return path[kept + list(range(i + 1, len(path)))]
            if local_planner.check_motion(path[i], path[candidate]):
                if checked is not None:
                    checked.add(path[i], path[candidate])
                j = candidate
                break
        kept.append(j)
        i = j
    return path[kept]


def _densify(space, path: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The points of ``space.line`` along every segment (the same arithmetic, so the same
    points), after the start; the segment of each point (a segment's end belongs to it, the
    start to segment 0); and the length along the path up to each point."""
    a, b = path[:-1], path[1:]
    lengths = np.asarray(space.distance(a, b)).reshape(-1)
    steps = np.maximum(1, np.ceil(lengths / space.resolution - 1e-9)).astype(np.int64)
    segment = np.repeat(np.arange(len(steps)), steps)
    first = np.concatenate([[0], np.cumsum(steps)[:-1]])
    fractions = (np.arange(len(segment)) - first[segment] + 1) / steps[segment]
    points = a[segment] + fractions[:, None] * (b - a)[segment]
    dense = np.concatenate([path[:1], points])
    along = np.concatenate([[0.0], np.cumsum(space.distance(dense[:-1], dense[1:]))])
    return dense, np.concatenate([[0], segment]), along


def _drop_repeats(path: np.ndarray) -> np.ndarray:
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(np.abs(path[1:] - path[:-1]) > 1e-12, axis=1)
    return path[keep]
