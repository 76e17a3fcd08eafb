"""Path shortening: greedy waypoint pruning, then random shortcutting (Geraerts & Overmars
2007, "Creating high-quality paths for motion planning"; as in pyroboplan's
``path_shortcutting``).

The path is densified at the resolution; two random points of the dense path are joined by a
straight line, and if the local planner finds it free the line replaces the stretch in
between. The shortcut's end points are interpolation points of their segments, so the
remaining pieces of those segments are checked at exactly the points that were checked
before: the shortened path stays valid when re-checked at the resolution. Under the weighted
L1 metric a straight line is a shortest path; only strict improvements are accepted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.planning.local_planner import LocalPlanner
from workbench.planning.problem import Termination


@dataclass
class ShortcutOptions:
    """``max_attempts``: shortcut tries at most (each costs one line check);
    ``min_gain``: shortest improvement accepted, metric units."""

    max_attempts: int = 30
    min_gain: float = 1e-6


def shortcut_path(path: np.ndarray, local_planner: LocalPlanner, termination: Termination,
                  rng: np.random.Generator, options: ShortcutOptions | None = None) -> np.ndarray:
    """A shorter collision-free waypoint path with the same end points; stops at
    ``termination`` or after ``options.max_attempts`` tries."""
    options = options if options is not None else ShortcutOptions()
    space = local_planner.space
    path = prune_waypoints(np.array(path, dtype=float), local_planner, termination)
    dense, segment = _densify(space, path)
    for _ in range(options.max_attempts):
        if len(path) < 3 or termination:
            break
        u, v = np.sort(rng.choice(len(dense), size=2, replace=False))
        i, j = int(segment[u]), int(segment[v])
        if i == j:
            continue  # both points on one straight segment
        qa, qb = dense[u], dense[v]
        along = np.sum(space.distance(dense[u:v], dense[u + 1:v + 1]))
        if along - space.distance(qa, qb) <= options.min_gain:
            continue
        if local_planner.check_motion(qa, qb):
            path = _drop_repeats(np.concatenate([path[:i + 1], qa[None, :], qb[None, :], path[j + 1:]]))
            dense, segment = _densify(space, path)
    return path


def prune_waypoints(path: np.ndarray, local_planner: LocalPlanner, termination: Termination) -> np.ndarray:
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
                j = candidate
                break
        kept.append(j)
        i = j
    return path[kept]


def _densify(space, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The points of ``space.line`` along every segment (the same arithmetic, so the same
    points), after the start; and the segment of each point (a segment's end belongs to it,
    the start to segment 0)."""
    a, b = path[:-1], path[1:]
    steps = np.maximum(1, np.ceil(np.asarray(space.distance(a, b)).reshape(-1) / space.resolution - 1e-9)).astype(np.int64)
    segment = np.repeat(np.arange(len(steps)), steps)
    first = np.concatenate([[0], np.cumsum(steps)[:-1]])
    fractions = (np.arange(len(segment)) - first[segment] + 1) / steps[segment]
    points = a[segment] + fractions[:, None] * (b - a)[segment]
    return np.concatenate([path[:1], points]), np.concatenate([[0], segment])


def _drop_repeats(path: np.ndarray) -> np.ndarray:
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(np.abs(path[1:] - path[:-1]) > 1e-12, axis=1)
    return path[keep]
