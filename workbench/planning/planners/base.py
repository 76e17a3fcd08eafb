"""The planner contract: the :class:`Planner` protocol and the growth observer.

Every planner is built from the space, the collision checker, the local planner and the
sampler it is given (see :func:`workbench.planning.planners.make_planner`) and follows OMPL's
life cycle: ``solve(problem, termination) -> PlanResult``, ``clear()`` forgets everything,
``clear_query()`` forgets only the last query's start and goals (a roadmap survives), and
``graph()`` exports the trees or the roadmap for drawing (OMPL's ``PlannerData``).

A planner reports its growth as it happens to an optional **observer**: a callable that
receives :class:`GrowthBatch` increments (new vertices with their tree and parent, new edges,
counters). Additions are buffered in numpy arrays and handed over every
``options.observer_batch`` additions and once before ``solve`` (or ``construct``) returns, so
watching a planner costs little; without an observer nothing is buffered.
"""

from __future__ import annotations

import abc
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from workbench.planning.local_planner import LocalPlanner
from workbench.planning.problem import PlannerGraph, PlanResult, Problem, Termination
from workbench.planning.space import ConfigurationSpace


@dataclass
class GrowthBatch:
    """What a planner added since the previous batch.

    ``first_vertex`` is the global id of ``vertices[0]``; global ids count insertions over the
    whole forest or roadmap (query vertices included), so the k vertices of a batch have the
    ids ``first_vertex .. first_vertex + k - 1``. ``trees`` is the RDT forest's tree index
    (0 the start tree, 1.. goal trees) or, for roadmaps, the component label at insertion;
    ``parents`` the global id of each vertex's parent (-1 for roots and roadmap vertices);
    ``edges`` (m, 2) global ids of the edges added (tree edges included); ``samples_at`` the
    samples drawn when each vertex was added; ``counters`` totals so far: ``vertices``,
    ``edges``, ``samples``, ``collision_checks``, ``iterations``, ``elapsed_s``.
    """

    first_vertex: int
    vertices: np.ndarray
    trees: np.ndarray
    parents: np.ndarray
    edges: np.ndarray
    counters: dict
    samples_at: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=np.int64))


GrowthObserver = Callable[[GrowthBatch], None]


class Planner(Protocol):
    """What every planner offers (OMPL's ``Planner``); see the module docstring."""

    name: str
    observer: GrowthObserver | None

    def solve(self, problem: Problem, termination: Termination) -> PlanResult: ...

    def clear(self) -> None: ...

    def clear_query(self) -> None: ...

    def graph(self) -> PlannerGraph: ...


class GivenParts(abc.ABC):
    """What a planner is given instead of building it: the space, the collision checker, the
    local planner (one over both unless given), its options (the defaults of the class's
    ``Options`` unless given), the sampler and the observer; and the recorder that batches its
    growth for the observer, reading the counters of the subclass's ``_counters()``."""

    Options: type

    def __init__(self, space: ConfigurationSpace, checker, options=None, *, local_planner: LocalPlanner | None = None,
                 sampler="uniform", observer: GrowthObserver | None = None):
        self.space = space
        self.checker = checker
        self.local_planner = local_planner if local_planner is not None else LocalPlanner(space, checker)
        self.options = options if options is not None else self.Options()
        self.sampler = sampler
        self.observer = observer
        self.recorder = GrowthRecorder(space.dof, self.options.observer_batch, self._counters)

    @abc.abstractmethod
    def _counters(self) -> dict:
        """The growth totals the recorder reports (vertices, edges, samples, ...)."""


class GrowthRecorder:
    """Global vertex ids and the observer's buffer, shared by the planners.

    Planners call :meth:`vertex` and :meth:`edge` for every addition and :meth:`flush` before
    they return; ``counters`` is a callable giving the planner's totals (samples, iterations,
    collision checks) when a batch is handed over.
    """

    def __init__(self, dof: int, batch: int, counters: Callable[[], dict]):
        self.dof = dof
        self.batch = max(1, int(batch))
        self.counters = counters
        self.observer: GrowthObserver | None = None
        self.started = time.perf_counter()
        self.vertices_total = 0
        self.edges_total = 0
        self._reset()

    def restart(self, observer: GrowthObserver | None) -> None:
        """Start a new run (ids keep counting; the clock restarts)."""
        self.observer = observer
        self.started = time.perf_counter()
        self._reset()

    def _reset(self) -> None:
        self._first = self.vertices_total
        self._vertices: list[np.ndarray] = []
        self._trees: list[int] = []
        self._parents: list[int] = []
        self._samples: list[int] = []
        self._edges: list[int] = []  # flat: a0, b0, a1, b1, ...

    def vertex(self, q: np.ndarray, tree: int, parent: int, samples: Callable[[], int]) -> int:
        """Record a new vertex (``q`` must not change afterwards; ``samples()``: the samples
        drawn so far, asked only while observed); returns its global id."""
        vertex_id = self.vertices_total
        self.vertices_total += 1
        if parent >= 0:
            self.edges_total += 1
        if self.observer is None:
            return vertex_id
        self._vertices.append(q)
        self._trees.append(tree)
        self._parents.append(parent)
        self._samples.append(samples())
        if parent >= 0:
            self._edges += (parent, vertex_id)
        if len(self._vertices) + len(self._edges) // 2 >= self.batch:
            self.flush()
        return vertex_id

    def edge(self, a: int, b: int) -> None:
        """Record an edge between the global ids ``a`` and ``b`` (not a tree edge)."""
        self.edges_total += 1
        if self.observer is None:
            return
        self._edges += (a, b)
        if len(self._vertices) + len(self._edges) // 2 >= self.batch:
            self.flush()

    def flush(self) -> None:
        """Hand the buffered additions to the observer (nothing without one or without news)."""
        if self.observer is None or not (self._vertices or self._edges):
            return
        counters = self.counters()
        counters.update(vertices=self.vertices_total, edges=self.edges_total,
                        elapsed_s=time.perf_counter() - self.started)
        batch = GrowthBatch(self._first, np.array(self._vertices, dtype=float).reshape(-1, self.dof),
                            np.array(self._trees, dtype=np.int64), np.array(self._parents, dtype=np.int64),
                            np.array(self._edges, dtype=np.int64).reshape(-1, 2), counters,
                            np.array(self._samples, dtype=np.int64))
        self._reset()
        self.observer(batch)
