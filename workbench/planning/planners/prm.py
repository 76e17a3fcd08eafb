"""Probabilistic roadmaps: multi-query planners whose roadmap survives between queries.

* :class:`PRMClassic` (Kavraki, Švestka, Latombe, Overmars 1996): every free sample joins the
  roadmap and is connected, nearest first, to the roadmap vertices within ``radius`` that are
  not yet in its connected component (union-find), so the roadmap is a forest; a sample that
  connects to nothing starts a new component.
* :class:`PRMStar` (k-nearest PRM*, Karaman & Frazzoli 2011, "Sampling-based algorithms for
  optimal motion planning"): every sample is connected to its k(n) = ⌈e (1 + 1/d) log n⌉
  nearest vertices, cycles included, and after the first solution the roadmap keeps growing
  for ``improve_samples`` samples (or until the termination), so the A* path approaches the
  shortest one as the roadmap grows: asymptotically optimal.
* :class:`PRMVisibility` (Nissoux, Siméon, Laumond 1999): a sample is kept only if it sees no
  guard (it becomes a new guard) or sees guards of two or more components (it becomes a
  connector and merges them); samples that see exactly one component are discarded.
  Visibility is unbounded in distance.

Building stops at ``max_samples`` samples drawn, when the component count stayed unchanged for
``stable_samples`` free samples, or at the termination (time, cancel). A query connects start
and goals to the roadmap (query vertices, removed again by :meth:`PRM.clear_query`) and runs
A*; if they end in different components and building is complete, the result is
``NO_PATH_IN_ROADMAP``. :meth:`PRM.clear` forgets the roadmap.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable

import numpy as np

from workbench.planning.local_planner import LocalPlanner
from workbench.planning.nearest import NearestNeighbors
from workbench.planning.options import PRMOptions, PRMStarOptions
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
from workbench.planning.union_find import UnionFind


class Roadmap:
    """Vertices, weighted undirected edges and connected components (union-find).

    ``ids[v]`` is vertex v's global id for the growth observer (insertion order; query
    vertices removed by :meth:`remove_query_vertices` keep their ids used up)."""

    def __init__(self, weights: np.ndarray, dof: int, recorder: GrowthRecorder | None = None,
                 samples: Callable[[], int] = lambda: 0):
        self.weights = weights
        self.vertices = np.empty((256, dof))
        self.neighbors: list[dict[int, float]] = []
        self.guard: list[bool] = []
        self.query: list[bool] = []
        self.ids: list[int] = []
        self.index = NearestNeighbors(weights)
        self.sets = UnionFind()
        self._recorder = recorder if recorder is not None else GrowthRecorder(dof, 1, dict)
        self._samples = samples

    def __len__(self) -> int:
        return len(self.neighbors)

    @property
    def components(self) -> int:
        return self.sets.components

    def add_vertex(self, q: np.ndarray, guard: bool = False, query: bool = False) -> int:
        n = len(self.neighbors)
        if n == len(self.vertices):
            self.vertices = np.concatenate([self.vertices, np.empty_like(self.vertices)])
        self.vertices[n] = q
        self.neighbors.append({})
        self.guard.append(guard)
        self.query.append(query)
        self.index.add(q)
        self.sets.add()
        self.ids.append(self._recorder.vertex(self.vertices[n], n, -1, self._samples))
        return n

    def add_edge(self, a: int, b: int, length: float) -> None:
        self.neighbors[a][b] = length
        self.neighbors[b][a] = length
        self.sets.union(a, b)
        self._recorder.edge(self.ids[a], self.ids[b])

    def component(self, v: int) -> int:
        return self.sets.find(v)

    def remove_query_vertices(self) -> None:
        """Drop the query vertices and their edges; components are recomputed without them."""
        if not any(self.query):
            return
        keep = np.flatnonzero(~np.asarray(self.query, dtype=bool))
        renumber = {int(old): new for new, old in enumerate(keep)}
        old_neighbors, old_guard, old_ids = self.neighbors, self.guard, self.ids
        vertices = self.vertices[keep]
        self.vertices = np.empty((max(256, 2 * len(keep)), vertices.shape[1]))
        self.vertices[:len(keep)] = vertices
        self.neighbors = [{renumber[u]: d for u, d in old_neighbors[old].items() if u in renumber} for old in keep]
        self.guard = [old_guard[old] for old in keep]
        self.ids = [old_ids[old] for old in keep]
        self.index = NearestNeighbors(self.weights)
        self._rebuild(vertices)

    def _rebuild(self, vertices: np.ndarray) -> None:
        """Query flags, the nearest-neighbour index and the components of the present
        vertices and neighbours (after vertices were removed, or when restored)."""
        self.query = [False] * len(vertices)
        self.index.add_batch(vertices)
        self.sets = UnionFind(len(vertices))
        for a, edges in enumerate(self.neighbors):
            for b in edges:
                if a < b:
                    self.sets.union(a, b)

    def shortest_path(self, start: int, goals: list[int]) -> tuple[list[int], int]:
        """A* from ``start`` to the nearest of ``goals`` (heuristic: distance to the nearest
        goal, admissible since the metric is a norm). Returns (vertices, goal) or ([], -1)."""
        goal_set = set(goals)
        goal_points = self.vertices[goals] * self.weights
        scaled = self.vertices[:len(self)] * self.weights
        heuristic = np.min(np.abs(scaled[:, None, :] - goal_points[None, :, :]).sum(axis=2), axis=1)
        cost = {start: 0.0}
        came_from = {start: -1}
        frontier = [(float(heuristic[start]), start)]
        closed = set()
        while frontier:
            _, v = heapq.heappop(frontier)
            if v in closed:
                continue
            if v in goal_set:
                chain = []
                while v >= 0:
                    chain.append(v)
                    v = came_from[v]
                return chain[::-1], chain[0]
            closed.add(v)
            for u, length in self.neighbors[v].items():
                candidate = cost[v] + length
                if candidate < cost.get(u, np.inf):
                    cost[u] = candidate
                    came_from[u] = v
                    heapq.heappush(frontier, (candidate + float(heuristic[u]), u))
        return [], -1

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The roadmap without its query vertices as plain arrays (neighbours in compressed
        rows, in their insertion order, so a restored roadmap searches exactly alike)."""
        if any(self.query):
            raise ValueError("remove the query vertices first (clear_query)")
        n = len(self)
        counts = np.array([len(edges) for edges in self.neighbors], dtype=np.int64)
        targets = np.array([u for edges in self.neighbors for u in edges], dtype=np.int64)
        lengths = np.array([d for edges in self.neighbors for d in edges.values()], dtype=float)
        return {"vertices": self.vertices[:n].copy(), "guard": np.asarray(self.guard, dtype=bool),
                "offsets": np.concatenate([[0], np.cumsum(counts)]), "targets": targets, "lengths": lengths}

    @classmethod
    def from_arrays(cls, weights: np.ndarray, arrays: dict[str, np.ndarray]) -> Roadmap:
        """The roadmap :meth:`to_arrays` described."""
        vertices = np.asarray(arrays["vertices"], dtype=float)
        roadmap = cls(weights, vertices.shape[1])
        roadmap.vertices = np.empty((max(256, 2 * len(vertices)), vertices.shape[1]))
        roadmap.vertices[:len(vertices)] = vertices
        offsets, targets, lengths = arrays["offsets"], arrays["targets"], arrays["lengths"]
        roadmap.neighbors = [dict(zip(targets[offsets[v]:offsets[v + 1]].tolist(),
                                      lengths[offsets[v]:offsets[v + 1]].tolist())) for v in range(len(vertices))]
        roadmap.guard = [bool(g) for g in arrays["guard"]]
        roadmap.ids = list(range(len(vertices)))
        roadmap._rebuild(vertices)
        return roadmap

    def edges(self) -> np.ndarray:
        pairs = [(a, b) for a, edges in enumerate(self.neighbors) for b in edges if a < b]
        return np.array(pairs, dtype=np.int64).reshape(-1, 2)


class PRM(GivenParts):
    """The roadmap life cycle shared by the PRM planners. Each planner class defines
    ``_add_sample(q, termination) -> bool`` (process one free sample; whether it was kept) and
    ``_connect_query(q, termination) -> int`` (add a query vertex, connected by its rule).

    Parameters
    ----------
    space, checker : the configuration space and the collision checker.
    options : the planner's options (:class:`PRMOptions`).
    local_planner : checks straight lines (default: one over ``space`` and ``checker``).
    sampler : a sampler's name in the catalogue or a :class:`~workbench.planning.catalog.SamplerChoice`
        (built for the active joints, base configuration and seed of the roadmap), or a sampler
        object.
    observer : receives :class:`~workbench.planning.planners.base.GrowthBatch` increments;
        ``trees`` is a vertex's roadmap index at insertion (its own component then).
    """

    name = "prm"
    Options = PRMOptions
    improves = False  # keep growing after the first solution (asymptotically optimal planners)

    def __init__(self, space: ConfigurationSpace, checker, options: PRMOptions | None = None, *,
                 local_planner: LocalPlanner | None = None, sampler="uniform", observer: GrowthObserver | None = None):
        super().__init__(space, checker, options, local_planner=local_planner, sampler=sampler, observer=observer)
        self._checks_before = checker.counter.configurations
        self.clear()

    def _counters(self) -> dict:
        return {"samples": self.samples_drawn, "iterations": self.samples_drawn,
                "collision_checks": self.checker.counter.configurations - self._checks_before}

    def _start_run(self) -> None:
        self._checks_before = self.checker.counter.configurations
        self.recorder.restart(self.observer)

    # ------------------------------------------------------------------ life cycle
    def clear(self) -> None:
        """Forget the roadmap (and the query)."""
        self.roadmap = Roadmap(self.space.unit_weights, self.space.dof, self.recorder, lambda: self.samples_drawn)
        self.samples_drawn = 0
        self.unchanged_samples = 0
        self.discarded_samples = 0
        self._active_joints: np.ndarray | None = None
        self._base: np.ndarray | None = None
        self._stream: SampleStream | None = None
        self._start_vertex = -1
        self._goal_vertices: list[int] = []

    def clear_query(self) -> None:
        """Remove the start and goal vertices of the last query; the roadmap stays."""
        self.roadmap.remove_query_vertices()
        self._start_vertex = -1
        self._goal_vertices = []

    @property
    def building_complete(self) -> bool:
        o = self.options
        return ((o.max_samples is not None and self.samples_drawn >= o.max_samples)
                or (o.stable_samples is not None and self.unchanged_samples >= o.stable_samples))

    def graph(self) -> PlannerGraph:
        """The roadmap for drawing; ``component`` numbers the connected components 0, 1, ..."""
        n = len(self.roadmap)
        roots = np.array([self.roadmap.component(v) for v in range(n)], dtype=np.int64)
        component = np.unique(roots, return_inverse=True)[1].astype(np.int64) if n else roots
        return PlannerGraph(self.roadmap.vertices[:n].copy(), self.roadmap.edges(), component)

    def construct(self, termination: Termination, active_joints: np.ndarray | None = None,
                  base: np.ndarray | None = None, seed: int = 0) -> None:
        """Grow the roadmap without a query until building is complete or ``termination``."""
        active = np.arange(self.space.dof) if active_joints is None else np.asarray(active_joints, dtype=np.int64)
        self._start_run()
        self._prepare(active, self.space.robot.home() if base is None else np.asarray(base, dtype=float), seed)
        while not self.building_complete and not termination:
            self._grow(termination, lambda: False)
        self.recorder.flush()

    def add_configurations(self, configurations: np.ndarray, termination: Termination) -> list[int]:
        """Add chosen configurations (e.g. a task's intermediate configurations) as permanent
        roadmap vertices, connected by the planner's query rule; call after :meth:`construct`
        or :meth:`adopt`. Configurations in collision are skipped. Returns the new vertices."""
        self._start_run()
        added = []
        for q in np.atleast_2d(np.asarray(configurations, dtype=float)):
            if termination or not self.checker.is_valid(q):
                continue
            vertex = self._connect_query(q, termination)
            self.roadmap.query[vertex] = False
            added.append(vertex)
        self.recorder.flush()
        return added

    def adopt(self, roadmap: Roadmap, active_joints: np.ndarray, base: np.ndarray, samples_drawn: int,
              seed: int = 0) -> None:
        """Take over a roadmap built earlier (a stored one) for ``active_joints`` with the
        inactive joints at ``base``'s values; later queries use it as if this planner had built it."""
        self.clear()
        roadmap._recorder, roadmap._samples = self.recorder, lambda: self.samples_drawn
        self.roadmap = roadmap
        self.recorder.vertices_total = max(self.recorder.vertices_total, max(roadmap.ids, default=-1) + 1)
        self._prepare(np.asarray(active_joints, dtype=np.int64), np.asarray(base, dtype=float), seed)
        self.samples_drawn = int(samples_drawn)

    # ------------------------------------------------------------------ query
    def solve(self, problem: Problem, termination: Termination) -> PlanResult:
        """Connect start and goals to the roadmap, grow it while needed and allowed, run A*."""
        started = time.perf_counter()
        self._start_run()
        checks_before = self.checker.counter.configurations
        samples_before = self.samples_drawn
        endpoints = check_endpoints(problem, self.space, self.checker)
        if endpoints.status is not None:
            return self._result(problem, endpoints.status, started, checks_before, samples_before,
                                message=endpoints.message)
        message = self._prepare(problem.active_joints, problem.start, problem.seed)
        self.clear_query()
        self._start_vertex = self._join_query(problem.start, termination)
        self._goal_vertices = [self._join_query(goal, termination) for goal in endpoints.goals]

        def solved() -> bool:
            start = self.roadmap.component(self._start_vertex)
            return any(self.roadmap.component(g) == start for g in self._goal_vertices)

        while not solved():
            if termination:
                return self._result(problem, termination.status, started, checks_before, samples_before,
                                    message=termination.reason)
            if self.building_complete:
                return self._result(problem, Status.NO_PATH_IN_ROADMAP, started, checks_before, samples_before,
                                    message="start and goal are in different components of the roadmap")
            self._grow(termination, solved)
        if self.improves:
            self._improve(termination)
        chain, goal = self.roadmap.shortest_path(self._start_vertex, self._goal_vertices)
        path = self.roadmap.vertices[chain].copy()
        goal_index = int(endpoints.goal_indices[self._goal_vertices.index(goal)])
        notes = "; ".join(m for m in (message, endpoints.message) if m)
        return self._result(problem, Status.SUCCESS, started, checks_before, samples_before, path, goal_index, notes)

    # ------------------------------------------------------------------ internals
    def _join_query(self, q: np.ndarray, termination: Termination) -> int:
        """A query vertex: tied to a roadmap vertex at the same configuration (a stored
        roadmap's intermediate configuration, say) by a zero-length edge, else connected by
        the planner's rule."""
        same, distance = self.roadmap.index.nearest(q)
        if same >= 0 and distance <= 1e-12 and not self.roadmap.query[same]:
            vertex = self.roadmap.add_vertex(q, guard=True, query=True)
            self.roadmap.add_edge(same, vertex, 0.0)
            return vertex
        return self._connect_query(q, termination)

    def _prepare(self, active_joints: np.ndarray, base: np.ndarray, seed: int) -> str:
        """Make the roadmap fit the joint subset (and inactive joint values); else start over."""
        inactive = np.setdiff1d(np.arange(self.space.dof), active_joints)
        if self._active_joints is not None:
            same = (np.array_equal(self._active_joints, active_joints)
                    and np.allclose(self._base[inactive], base[inactive], atol=1e-9))
            if same:
                return ""
            self.clear()
            message = "roadmap cleared: the active joints or inactive joint values changed"
        else:
            message = ""
        self._active_joints = np.array(active_joints, dtype=np.int64)
        self._base = np.array(base, dtype=float)
        sampler = make_sampler(self.sampler, self.space, self._active_joints, self._base, seed, self.checker)
        self._stream = SampleStream(sampler, self.options.sample_batch)
        return message

    def _grow(self, termination: Termination, solved) -> None:
        """Draw one batch, check it in one call, process the free samples one by one."""
        batch = np.array([q for q in (self._stream.next() for _ in range(self.options.sample_batch)) if q is not None])
        if len(batch) == 0:
            return
        free = self.checker.is_valid_batch(batch)
        for q, is_free in zip(batch, free):
            if termination or self.building_complete or solved():
                return
            termination.step()
            self.samples_drawn += 1
            if not is_free:
                continue
            components = self.roadmap.components
            kept = self._add_sample(q, termination)
            self.discarded_samples += not kept
            self.unchanged_samples = self.unchanged_samples + 1 if self.roadmap.components == components else 0

    def _improve(self, termination: Termination) -> None:
        """Grow on after the first solution: ``improve_samples`` more samples, the termination
        or complete building, whichever comes first."""
        budget = getattr(self.options, "improve_samples", None)
        stop_at = math.inf if budget is None else self.samples_drawn + budget
        while not termination and not self.building_complete and self.samples_drawn < stop_at:
            self._grow(termination, lambda: self.samples_drawn >= stop_at)

    def _result(self, problem: Problem, status: Status, started: float, checks_before: int, samples_before: int,
                path: np.ndarray | None = None, goal_index: int = -1, message: str = "") -> PlanResult:
        self.recorder.flush()
        path = np.empty((0, self.space.dof)) if path is None else path
        samples = self.samples_drawn - samples_before
        return PlanResult(
            status=status, planner=self.name, seed=problem.seed, joint_names=list(self.space.robot.joint_names),
            path=path, path_length=path_length(self.space, path), planning_time_s=time.perf_counter() - started,
            collision_checks=self.checker.counter.configurations - checks_before, samples=samples,
            iterations=samples, graph=self.graph(), goal_index=goal_index, message=message,
            details={"roadmap_vertices": len(self.roadmap), "components": self.roadmap.components,
                     "guards": int(sum(self.roadmap.guard)), "discarded_samples": self.discarded_samples,
                     "samples_total": self.samples_drawn, "building_complete": self.building_complete},
        )


class PRMClassic(PRM):
    """PRM with radius connections and union-find components (Kavraki et al. 1996)."""

    name = "prm-classic"

    @property
    def radius(self) -> float:
        if self.options.radius is not None:
            return self.options.radius
        return 0.25 * self.space.diagonal(self._active_joints)

    def _add_sample(self, q: np.ndarray, termination: Termination) -> bool:
        self._connect(self.roadmap.add_vertex(q), termination)
        return True

    def _connect_query(self, q: np.ndarray, termination: Termination) -> int:
        vertex = self.roadmap.add_vertex(q, query=True)
        self._connect(vertex, termination)
        return vertex

    def _connect(self, vertex: int, termination: Termination) -> None:
        roadmap = self.roadmap
        q = roadmap.vertices[vertex]
        neighbors, distances = roadmap.index.within(q, self.radius)
        tried = 0
        for u, distance in zip(neighbors, distances):
            if u == vertex or roadmap.component(u) == roadmap.component(vertex):
                continue
            if tried >= self.options.max_neighbors or termination:
                break
            tried += 1
            if self.local_planner.check_motion(roadmap.vertices[u], q):
                roadmap.add_edge(int(u), vertex, float(distance))


class PRMStar(PRMClassic):
    """k-nearest PRM* (Karaman & Frazzoli 2011): PRM-classic's life cycle with connections to
    the k(n) nearest vertices, cycles allowed, and growth beyond the first solution; see the
    module docstring."""

    name = "prm-star"
    Options = PRMStarOptions
    improves = True

    def _neighbour_count(self) -> int:
        n = max(len(self.roadmap), 2)
        d = max(len(self._active_joints), 1)
        return math.ceil(math.e * (1.0 + 1.0 / d) * math.log(n))

    def _connect(self, vertex: int, termination: Termination) -> None:
        roadmap = self.roadmap
        if len(roadmap) < 2:
            return
        q = roadmap.vertices[vertex]
        distances = roadmap.index.distances(q)
        distances[vertex] = np.inf
        k = min(self._neighbour_count(), len(roadmap) - 1)
        for u in np.argsort(distances, kind="stable")[:k]:
            if termination:
                break
            if self.local_planner.check_motion(roadmap.vertices[u], q):
                roadmap.add_edge(int(u), vertex, float(distances[u]))


class PRMVisibility(PRM):
    """Visibility PRM with guards and connectors (Nissoux, Siméon, Laumond 1999): small
    roadmaps that capture the connectivity of C_free."""

    name = "prm-visibility"

    def _add_sample(self, q: np.ndarray, termination: Termination) -> bool:
        roadmap = self.roadmap
        guards = np.flatnonzero(np.asarray(roadmap.guard, dtype=bool))
        seen = self._visible_per_component(q, guards, termination)
        if termination:
            return False
        if not seen:
            roadmap.add_vertex(q, guard=True)
            return True
        if len(seen) == 1:
            return False
        connector = roadmap.add_vertex(q)
        for guard, distance in seen:
            roadmap.add_edge(guard, connector, distance)
        return True

    def _connect_query(self, q: np.ndarray, termination: Termination) -> int:
        """A query vertex joins every component it sees (through any of its vertices) and
        counts as a guard while the query lasts."""
        roadmap = self.roadmap
        candidates = np.arange(len(roadmap))
        seen = self._visible_per_component(q, candidates, termination)
        vertex = roadmap.add_vertex(q, guard=True, query=True)
        for other, distance in seen:
            roadmap.add_edge(other, vertex, distance)
        return vertex

    def _visible_per_component(self, q: np.ndarray, candidates: np.ndarray,
                               termination: Termination) -> list[tuple[int, float]]:
        """For each component, the nearest candidate vertex that sees ``q`` (nearest first)."""
        roadmap = self.roadmap
        if len(candidates) == 0:
            return []
        distances = roadmap.index.distances(q, candidates)
        order = np.argsort(distances, kind="stable")
        found: dict[int, tuple[int, float]] = {}
        for k in order:
            if termination:
                break
            vertex = int(candidates[k])
            component = roadmap.component(vertex)
            if component in found:
                continue
            if self.local_planner.check_motion(roadmap.vertices[vertex], q):
                found[component] = (vertex, float(distances[k]))
        return list(found.values())
