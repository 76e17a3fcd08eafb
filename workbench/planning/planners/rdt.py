"""Rapidly-exploring dense trees (RDT: RRT with any dense sampler), three extension rules.

* :class:`RDTClassic` — step a fixed length toward the sample, add the step if it is free
  (LaValle 1998, "Rapidly-exploring random trees"); goal bias in the unidirectional form.
* :class:`RDTVisibility` — add the sample itself if the whole line to it is free, else
  discard it.
* :class:`RDTConnect` — go as far along the line as it is free and add a vertex at the end
  of the free stretch (the study's definition; Kuffner & LaValle 2000, "RRT-Connect").

Each runs unidirectionally (one tree from the start; after every extension it tries to join
the new vertex to the nearest goal) or bidirectionally (one tree from the start, one rooted at
every goal, alternating; after every extension the other tree tries to join the new vertex
with the same rule: classic repeats fixed steps, visibility checks the whole line, connect
goes to the farthest free point). Samples vary only the problem's active joints, so the trees
grow by moving only those.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from workbench.planning.catalog import SamplerChoice
from workbench.planning.local_planner import LocalPlanner
from workbench.planning.nearest import NearestNeighbors
from workbench.planning.options import RDTOptions
from workbench.planning.planners.base import GivenParts, GrowthObserver, GrowthRecorder
from workbench.planning.problem import (
    PlannerGraph,
    PlanResult,
    Problem,
    Status,
    Termination,
    check_endpoints,
    path_length,
)
from workbench.planning.sampling import SampleStream, make_sampler
from workbench.planning.space import ConfigurationSpace


class Tree:
    """Vertices with parent links, one tree of a planner's forest.

    ``root_of[i]`` is the index of the root vertex i grew from; ``ids[i]`` its global id in
    the forest (insertion order over all trees, as the growth observer reports it)."""

    def __init__(self, tree_id: int, weights: np.ndarray, recorder: GrowthRecorder, samples: Callable[[], int],
                 capacity: int = 256):
        self.tree_id = tree_id
        self.vertices = np.empty((capacity, len(weights)))
        self.parent: list[int] = []
        self.root_of: list[int] = []
        self.ids: list[int] = []
        self.index = NearestNeighbors(weights, capacity)
        self._recorder = recorder
        self._samples = samples

    def __len__(self) -> int:
        return len(self.parent)

    def add(self, q: np.ndarray, parent: int) -> int:
        n = len(self.parent)
        if n == len(self.vertices):
            self.vertices = np.concatenate([self.vertices, np.empty_like(self.vertices)])
        self.vertices[n] = q
        self.parent.append(parent)
        self.root_of.append(n if parent < 0 else self.root_of[parent])
        self.index.add(q)
        self.ids.append(self._recorder.vertex(self.vertices[n], self.tree_id, self.ids[parent] if parent >= 0 else -1,
                                              self._samples))
        return n

    def nearest(self, q: np.ndarray) -> int:
        return self.index.nearest(q)[0]

    def path_from_root(self, vertex: int) -> np.ndarray:
        chain = []
        while vertex >= 0:
            chain.append(vertex)
            vertex = self.parent[vertex]
        return self.vertices[chain[::-1]]


class RDT(GivenParts):
    """The loop shared by the RDT planners, over a forest of trees: ``trees[0]`` grows from
    the start, ``trees[1:]`` from the goals (here one tree rooted at every goal; RDTPRM keeps
    one per goal). Each planner class defines its rule as ``_extend(tree, target,
    termination)`` (grow ``tree`` toward ``target``; the new vertex or -1) and ``_join(tree, q,
    termination)`` (grow ``tree`` toward another tree's vertex ``q``; the vertex equal to ``q``
    if reached, else -1).

    Parameters
    ----------
    space, checker : the configuration space and the collision checker.
    options : the planner's options (:class:`RDTOptions`).
    local_planner : checks straight lines (default: one over ``space`` and ``checker``).
    sampler : a sampler's name in the catalogue or a :class:`SamplerChoice` (built per tree for
        each problem), or a sampler object shared by all trees.
    observer : receives :class:`~workbench.planning.planners.base.GrowthBatch` increments.
    """

    name = "rdt"
    Options = RDTOptions

    def __init__(self, space: ConfigurationSpace, checker, options: RDTOptions | None = None, *,
                 local_planner: LocalPlanner | None = None, sampler="uniform", observer: GrowthObserver | None = None):
        super().__init__(space, checker, options, local_planner=local_planner, sampler=sampler, observer=observer)
        step_size = getattr(self.options, "step_size", None)
        self.step_size = step_size if step_size is not None else 10 * space.resolution
        self.trees: list[Tree] = []
        self.iterations = 0
        self._streams: list[SampleStream] = []
        self._distinct_streams: list[SampleStream] = []
        self._checks_before = 0

    def clear(self) -> None:
        self.trees = []

    def clear_query(self) -> None:
        """A tree planner's trees belong to one query: the same as :meth:`clear`."""
        self.clear()

    def graph(self) -> PlannerGraph:
        """The forest for drawing; ``component`` is the tree id (0 the start tree, 1.. goal trees)."""
        if not self.trees:
            return PlannerGraph.empty(self.space.dof)
        vertices, edges, component, offset = [], [], [], 0
        for tree in self.trees:
            n = len(tree)
            parent = np.asarray(tree.parent, dtype=np.int64)
            child = np.flatnonzero(parent >= 0)
            vertices.append(tree.vertices[:n])
            edges.append(np.stack([child, parent[child]], axis=1) + offset)
            component.append(np.full(n, tree.tree_id, dtype=np.int64))
            offset += n
        return PlannerGraph(np.concatenate(vertices), np.concatenate(edges).reshape(-1, 2), np.concatenate(component))

    # ------------------------------------------------------------------ forest
    def _start_run(self, problem: Problem) -> None:
        self.trees = []
        self.iterations = 0
        self._streams = self._distinct_streams = []
        self._checks_before = self.checker.counter.configurations
        self.recorder.restart(self.observer)

    def _new_tree(self) -> Tree:
        tree = Tree(len(self.trees), self.space.unit_weights, self.recorder, self._samples_drawn)
        self.trees.append(tree)
        return tree

    def _samples_drawn(self) -> int:
        return sum(stream.drawn for stream in self._distinct_streams)

    def _counters(self) -> dict:
        return {"samples": self._samples_drawn(), "iterations": self.iterations,
                "collision_checks": self.checker.counter.configurations - self._checks_before}

    def _sample_streams(self, problem: Problem, count: int) -> list[SampleStream]:
        """One sample stream per tree. A sampler given by name is built once per tree (seeds
        ``seed``, ``seed + 1``, ...), so each tree sees a whole dense sequence: alternating one
        Halton sequence between two trees would give each tree only every other element, which
        covers half of the first joint's range. A sampler object is shared by all trees."""
        batch = self.options.sample_batch
        if not isinstance(self.sampler, (str, SamplerChoice)):
            streams = [SampleStream(self.sampler, batch)] * count
        else:
            streams = [SampleStream(make_sampler(self.sampler, self.space, problem.active_joints, problem.start,
                                                 problem.seed + tree, self.checker), batch) for tree in range(count)]
        self._distinct_streams = list({id(stream): stream for stream in streams}.values())
        return streams

    # ------------------------------------------------------------------ the loop
    def solve(self, problem: Problem, termination: Termination) -> PlanResult:
        """Grow the tree(s) until they join or ``termination`` fires."""
        started = time.perf_counter()
        self._start_run(problem)
        endpoints = check_endpoints(problem, self.space, self.checker)
        if endpoints.status is not None:
            return self._result(problem, endpoints.status, started, message=endpoints.message)
        rng = np.random.default_rng(problem.seed)
        self._streams = self._sample_streams(problem, 2)
        start_tree, goal_tree = self._new_tree(), self._new_tree()
        start_tree.add(problem.start, -1)
        for goal in endpoints.goals:
            goal_tree.add(goal, -1)
        bidirectional = self.options.bidirectional
        goals = endpoints.goals

        joined = self._join_directly(start_tree, 0, goal_tree)
        grow, other = start_tree, goal_tree
        while joined is None and not termination:
            termination.step()
            self.iterations += 1
            if not bidirectional and rng.random() < self.options.goal_bias:
                target = goals[rng.integers(len(goals))]
            else:
                target = self._streams[grow.tree_id].next()
                if target is None:
                    continue
            new = self._extend(grow, target, termination)
            if new >= 0:
                if bidirectional:
                    reached = self._join(other, grow.vertices[new], termination)
                    if reached >= 0:
                        joined = (new, reached) if grow is start_tree else (reached, new)
                else:
                    joined = self._join_directly(start_tree, new, goal_tree)
            if bidirectional:
                grow, other = other, grow
        if joined is None:
            status = termination.status if termination.fired else Status.NO_PATH
            return self._result(problem, status, started, message=termination.reason or endpoints.message)
        start_vertex, goal_vertex = joined
        self.recorder.edge(start_tree.ids[start_vertex], goal_tree.ids[goal_vertex])
        path = np.concatenate([start_tree.path_from_root(start_vertex), goal_tree.path_from_root(goal_vertex)[::-1]])
        path = drop_repeats(path)
        goal_index = int(endpoints.goal_indices[goal_tree.root_of[goal_vertex]])
        return self._result(problem, Status.SUCCESS, started, path, goal_index, endpoints.message)

    def _join_directly(self, tree: Tree, vertex: int, goal_tree: Tree) -> tuple[int, int] | None:
        """Unidirectional join (and the initial try): the straight line to the nearest goal."""
        q = tree.vertices[vertex]
        goal = goal_tree.nearest(q)
        target = goal_tree.vertices[goal]
        if self._join_allowed(q, target) and self.local_planner.check_motion(q, target):
            return vertex, goal
        return None

    def _join_allowed(self, q: np.ndarray, goal: np.ndarray) -> bool:
        return True

    def _result(self, problem: Problem, status: Status, started: float, path: np.ndarray | None = None,
                goal_index: int = -1, message: str = "", details: dict | None = None) -> PlanResult:
        self.recorder.flush()
        path = np.empty((0, self.space.dof)) if path is None else path
        return PlanResult(
            status=status, planner=self.name, seed=problem.seed, joint_names=list(self.space.robot.joint_names),
            path=path, path_length=path_length(self.space, path), planning_time_s=time.perf_counter() - started,
            collision_checks=self.checker.counter.configurations - self._checks_before,
            samples=self._samples_drawn(), iterations=self.iterations, graph=self.graph(), goal_index=goal_index,
            message=message,
            details={"bidirectional": getattr(self.options, "bidirectional", True),
                     "tree_sizes": [len(tree) for tree in self.trees], **(details or {})},
        )


class RDTClassic(RDT):
    """RDT with fixed steps (LaValle 1998); best in narrow, convoluted spaces.

    The bidirectional join repeats steps toward the other tree's new vertex until it is
    reached or a step collides (the CONNECT heuristic of Kuffner & LaValle 2000)."""

    name = "rdt-classic"

    def _step(self, tree: Tree, near: int, target: np.ndarray) -> tuple[int, bool]:
        """One step from vertex ``near`` toward ``target``: (new vertex or -1, target reached)."""
        q_near = tree.vertices[near]
        distance = self.space.distance(q_near, target)
        if distance <= self.step_size:
            return (tree.add(target, near), True) if self.local_planner.check_motion(q_near, target) else (-1, False)
        q_step = q_near + (self.step_size / distance) * (target - q_near)
        return (tree.add(q_step, near), False) if self.local_planner.check_motion(q_near, q_step) else (-1, False)

    def _extend(self, tree: Tree, target: np.ndarray, termination: Termination) -> int:
        return self._step(tree, tree.nearest(target), target)[0]

    def _join(self, tree: Tree, q: np.ndarray, termination: Termination) -> int:
        vertex = tree.nearest(q)
        while not termination:
            vertex, reached = self._step(tree, vertex, q)
            if vertex < 0:
                return -1
            if reached:
                return vertex
        return -1

    def _join_allowed(self, q: np.ndarray, goal: np.ndarray) -> bool:
        return self.space.distance(q, goal) <= self.step_size


class RDTVisibility(RDT):
    """RDT that adds a sample only if the whole line to it is free; best in open spaces."""

    name = "rdt-visibility"

    def _extend(self, tree: Tree, target: np.ndarray, termination: Termination) -> int:
        near = tree.nearest(target)
        return tree.add(target, near) if self.local_planner.check_motion(tree.vertices[near], target) else -1

    def _join(self, tree: Tree, q: np.ndarray, termination: Termination) -> int:
        return self._extend(tree, q, termination)


class RDTConnect(RDT):
    """RDT that extends to the farthest free point along the line (Kuffner & LaValle 2000, as
    the study defines RDT-connect); between classic and visibility."""

    name = "rdt-connect"

    def _reach(self, tree: Tree, target: np.ndarray, near: int | None = None) -> tuple[int, bool, bool]:
        """Extend from vertex ``near`` (default: the nearest) toward ``target``, at most
        ``options.step_size`` when given: the new vertex (or -1), whether it is ``target`` and
        whether a collision stopped it."""
        near = tree.nearest(target) if near is None else near
        q_near, goal = tree.vertices[near], target
        step = getattr(self.options, "step_size", None)     # RDTPRM's options have none
        if step is not None and self.space.distance(q_near, target) > step:
            goal = q_near + (step / self.space.distance(q_near, target)) * (target - q_near)
        q_free, fraction = self.local_planner.farthest_free(q_near, goal)
        if fraction <= 0.0:
            return -1, False, True
        return tree.add(q_free, near), fraction >= 1.0 and goal is target, fraction < 1.0

    def _extend(self, tree: Tree, target: np.ndarray, termination: Termination) -> int:
        return self._reach(tree, target)[0]

    def _join(self, tree: Tree, q: np.ndarray, termination: Termination) -> int:
        if getattr(self.options, "join", "connect") == "visibility":
            near = tree.nearest(q)
            return tree.add(q, near) if self.local_planner.check_motion(tree.vertices[near], q) else -1
        vertex, reached, blocked = self._reach(tree, q)
        while not (reached or blocked or termination):    # bounded steps: repeat them (CONNECT)
            vertex, reached, blocked = self._reach(tree, q, vertex)
        return vertex if reached else -1


def drop_repeats(path: np.ndarray) -> np.ndarray:
    """Remove consecutive duplicate waypoints (where the two trees meet)."""
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(path[1:] != path[:-1], axis=1)
    return path[keep]
