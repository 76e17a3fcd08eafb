"""View-point candidates for next-best-view planning (configuration-space exploration).

Candidates grow as a tree from the robot's current configuration: every accepted candidate
hangs on the nearest *known view point* (the root or an earlier candidate) by a straight
line that is free in the method's planning world, so each comes with the path that reaches
it. The methods (see :mod:`workbench.exploration.mapped_world` for their collision rules):

- ``M0``: a random configuration that is free in known-free space and directly connectable
  to a known view point.
- ``M1``: a random configuration ``q`` in unknown C (not known, not free); from the nearest
  known view point walk the line towards ``q`` and take the last free configuration: a
  reachable configuration on the boundary of known-free C.
- ``M2``: M1 with the sensor head allowed into unknown space; ``M3``: M2 with the wrist and
  sensor head as one sphere about the wrist centre.

For M1-M3 a ``limit`` (metric units) bounds how far the returned configuration may lie from
the sampled one; tighter limits reject more samples.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from workbench.exploration.mapped_world import METHODS, MappedWorld

BATCH = 64


@dataclass
class Candidate:
    configuration: np.ndarray
    parent: int                  # tree node it hangs on (0: the root)
    sampled: np.ndarray          # the random configuration it came from
    score: float = 0.0


@dataclass
class CandidateSet:
    method: str
    root: np.ndarray
    candidates: list[Candidate] = field(default_factory=list)
    samples: int = 0
    time_s: float = 0.0
    collision_checks: int = 0
    limit: float = math.inf

    @property
    def nodes(self) -> np.ndarray:
        return np.array([self.root] + [c.configuration for c in self.candidates])

    def path_to(self, index: int) -> np.ndarray:
        """The tree path (k, dof) from the root to candidate ``index``."""
        rows, node = [], index + 1
        while node > 0:
            rows.append(self.candidates[node - 1].configuration)
            node = self.candidates[node - 1].parent
        return np.array([self.root] + rows[::-1])

    def summary(self) -> dict:
        return {"method": self.method, "candidates": len(self.candidates), "samples": self.samples,
                "time_s": self.time_s, "collision_checks": self.collision_checks,
                "limit": None if math.isinf(self.limit) else self.limit}


def generate_candidates(mapped: MappedWorld, method: str, count: int, root: np.ndarray, rng: np.random.Generator,
                        limit: float = math.inf, max_samples: int = 200_000, time_limit: float = 30.0,
                        cancel=None) -> CandidateSet:
    """Up to ``count`` reachable view-point candidates by ``method`` from ``root``; stops
    early after ``max_samples`` random configurations, ``time_limit`` seconds or when
    ``cancel`` (an event) is set."""
    if method not in METHODS:
        raise ValueError(f"unknown view-point method {method!r}; known: {list(METHODS)}")
    if not limit > 0:
        raise ValueError(f"distance limit must be positive (metric units), got {limit}")
    world = mapped.world
    space, checker, local = world.space, mapped.checker(method), mapped.local[method]
    active = world.active_indices()
    lower, upper = space.lower[active], space.upper[active]
    result = CandidateSet(method, np.asarray(root, dtype=float).copy(), limit=limit)
    started, checks = time.perf_counter(), checker.counter.configurations
    nodes = [result.root]
    while len(result.candidates) < count and result.samples < max_samples:
        if time.perf_counter() - started > time_limit or (cancel is not None and cancel.is_set()):
            break
        Q = np.repeat(result.root[None, :], BATCH, axis=0)
        Q[:, active] = rng.uniform(lower, upper, (BATCH, len(active)))
        result.samples += BATCH
        free = checker.is_valid_batch(Q)
        if method == "M0":
            wanted = free
        else:
            wanted = ~free & ~mapped.is_known(Q)
        samples = Q[wanted]
        # nearest view point and the limit's one-check test for the whole batch, valid until
        # a candidate joins the tree
        parents, hopeful = _nearest_and_hopeful(space, checker, np.array(nodes), samples, method, limit)
        tree_size = len(nodes)
        for q, parent, hope in zip(samples, parents, hopeful):
            if len(nodes) != tree_size:
                parent, hope = _nearest_and_hopeful(space, checker, np.array(nodes), q[None, :], method, limit)
                parent, hope = parent[0], hope[0]
            if not hope:
                continue
            if method == "M0":
                if not local.check_motion(nodes[parent], q):
                    continue
                reached = q
            else:
                reached, fraction = local.farthest_free(nodes[parent], q)
                if fraction <= 0.0 or fraction >= 1.0 or space.distance(reached, q) > limit:
                    continue
            result.candidates.append(Candidate(reached, int(parent), q))
            nodes.append(reached)
            if len(result.candidates) == count:
                break
    result.time_s = time.perf_counter() - started
    result.collision_checks = checker.counter.configurations - checks
    return result


def _nearest_and_hopeful(space, checker, nodes: np.ndarray, samples: np.ndarray, method: str,
                         limit: float) -> tuple[np.ndarray, np.ndarray]:
    """For each sample its nearest node, and whether it can meet the distance limit.

    A one-check test that rejects most samples a tight limit would reject anyway: the line
    node -> q is checked at the points i/n (i = 1..n); its last free point lies within
    ``limit`` of q only if it is point m or later, m = ceil(n (1 - limit / gap)), so point m
    must be free."""
    parents = np.argmin(space.distance(nodes[:, None, :], samples[None, :, :]), axis=0)
    hopeful = np.ones(len(samples), dtype=bool)
    if method == "M0" or math.isinf(limit) or len(samples) == 0:
        return parents, hopeful
    start = nodes[parents]
    gap = space.distance(start, samples)
    steps = np.maximum(1, np.ceil(gap / space.resolution - 1e-9))
    first_possible = np.ceil(steps * (1.0 - limit / np.maximum(gap, 1e-300)) - 1e-9)
    tested = (gap > limit) & (first_possible > 0)
    points = start[tested] + (first_possible[tested] / steps[tested])[:, None] * (samples[tested] - start[tested])
    hopeful[tested] = checker.is_valid_batch(points)
    return parents, hopeful
