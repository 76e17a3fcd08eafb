"""Planning problems, termination conditions and results.

The separation follows OMPL: a :class:`Problem` says what to solve (start, one goal or a goal
set, the active joints), a :class:`Termination` says when to give up (``while not
termination: ...``, composable with ``|`` and ``&``), and a :class:`PlanResult` reports what
happened with a :class:`Status` — never a bare ``None``.

A problem knows no robot: configurations are plain vectors of the robot's planned joints and
active joints are indices into them (``robot.indices(group)``). Planning stays in the full
configuration space; only the active joints move, the others keep the start's values (the
study's variable degrees of freedom), so every goal must agree with the start on them.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum

import numpy as np


class Status(str, Enum):
    """Outcome of a planning request (OMPL's ``PlannerStatus``, plus roadmap queries)."""

    SUCCESS = "success"
    TIMEOUT = "timeout"
    CANCELLED = "cancelled"
    ITERATION_LIMIT = "iteration_limit"
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"
    NO_PATH = "no_path"
    NO_PATH_IN_ROADMAP = "no_path_in_roadmap"
    INVALID_PATH = "invalid_path"  # the final re-validation failed: a bug, never reported as success

    def __str__(self) -> str:
        return self.value


# ---------------------------------------------------------------------- problem
@dataclass
class Problem:
    """Start, goal (or goal set) and the joints that may move.

    Parameters
    ----------
    start : (dof,) configuration.
    goal : (dof,) configuration, or ``None`` when ``goal_set`` is given.
    goal_set : (G, dof) configurations; reaching any one of them solves the problem.
    active_joints : indices of the joints that may move; ``None`` means all.
    seed : seed of every random choice the planner makes.
    """

    start: np.ndarray
    goal: np.ndarray | None = None
    goal_set: np.ndarray | None = None
    active_joints: np.ndarray | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        self.start = np.array(self.start, dtype=float).reshape(-1)
        if (self.goal is None) == (self.goal_set is None):
            raise ValueError("give exactly one of goal and goal_set")
        if self.goal is not None:
            self.goal = np.array(self.goal, dtype=float).reshape(-1)
            if self.goal.shape != self.start.shape:
                raise ValueError(f"goal has {self.goal.size} values, start has {self.start.size}")
        else:
            self.goal_set = np.array(self.goal_set, dtype=float).reshape(-1, self.start.size)
            if len(self.goal_set) == 0:
                raise ValueError("goal_set is empty")
        if self.active_joints is None:
            self.active_joints = np.arange(self.dof)
        else:
            self.active_joints = np.unique(np.asarray(self.active_joints, dtype=np.int64).reshape(-1))
            if len(self.active_joints) == 0 or self.active_joints[0] < 0 or self.active_joints[-1] >= self.dof:
                raise ValueError(f"active joints must be indices in 0..{self.dof - 1}, got {self.active_joints}")
        self.seed = int(self.seed)

    @property
    def dof(self) -> int:
        return self.start.size

    @property
    def goals(self) -> np.ndarray:
        """All goal configurations as a (G, dof) array."""
        return self.goal[None, :] if self.goal is not None else self.goal_set

    @property
    def inactive_joints(self) -> np.ndarray:
        return np.setdiff1d(np.arange(self.dof), self.active_joints)


@dataclass
class EndpointCheck:
    """Which goals of a problem are usable, or why the problem cannot be planned at all."""

    status: Status | None  # INVALID_START / INVALID_GOAL, or None when planning may proceed
    goals: np.ndarray      # the usable goals (G', dof)
    goal_indices: np.ndarray  # their indices in problem.goals
    message: str = ""
    dropped: dict[int, str] = field(default_factory=dict)  # problem goal index -> why it is unusable


def check_endpoints(problem: Problem, space, checker) -> EndpointCheck:
    """Validate start and goals: inside the joint limits, collision-free, and (goals) equal to
    the start on the inactive joints. Invalid goals of a goal set are dropped at once; the
    problem is INVALID_GOAL only when none is left."""
    if problem.dof != space.dof:
        raise ValueError(f"problem has {problem.dof} joints, the configuration space {space.dof}")
    empty = np.empty((0, problem.dof))
    none = np.empty(0, dtype=np.int64)
    if not space.contains(problem.start):
        return EndpointCheck(Status.INVALID_START, empty, none, "start is outside the joint limits")
    if not checker.is_valid(problem.start):
        return EndpointCheck(Status.INVALID_START, empty, none, "start is in collision")
    goals = problem.goals
    inactive = problem.inactive_joints
    agrees = np.all(np.abs(goals[:, inactive] - problem.start[inactive]) <= 1e-9, axis=1)
    inside = np.asarray(space.contains(goals), dtype=bool).reshape(-1)
    keep = agrees & inside
    if np.any(keep):
        keep[keep] = checker.is_valid_batch(goals[keep])
    kept = np.flatnonzero(keep)
    dropped = {int(i): ("differs from the start on inactive joints" if not agrees[i] else
                        "outside the joint limits" if not inside[i] else "in collision")
               for i in np.flatnonzero(~keep)}
    if len(kept) == 0:
        if not np.any(agrees):
            reason = "the goal differs from the start on inactive joints"
        elif not np.any(inside):
            reason = "the goal is outside the joint limits"
        else:
            reason = "the goal is in collision"
        if len(goals) > 1:
            reason = f"no usable goal in the goal set ({reason.replace('the goal', 'each goal')})"
        return EndpointCheck(Status.INVALID_GOAL, empty, none, reason, dropped)
    message = f"{len(dropped)} of {len(goals)} goals dropped (invalid)" if dropped else ""
    return EndpointCheck(None, goals[kept], kept, message, dropped)


# ---------------------------------------------------------------------- termination
class Termination:
    """When a planner must stop: ``bool(termination)`` is true once any condition holds.

    Conditions compose: ``Termination.time(1.0) | Termination.cancelled_by(event)`` stops at the
    first of the two, ``a & b`` when both hold (OMPL's ``PlannerTerminationCondition``). Planners
    evaluate the termination once per iteration (``while not termination: ...``, calling
    :meth:`step` each time) and inside long inner loops, so a cancel event set from another
    thread stops them within milliseconds.
    After it fired, :attr:`reason` names the condition and :attr:`status` maps it to a
    :class:`Status`.

    A time limit starts counting when the termination is created.
    """

    def __init__(self, condition: Callable[[], bool], reason: str, status: Status = Status.TIMEOUT):
        self._condition = condition
        self._reason = reason
        self._status = status
        self._children: tuple[Termination, ...] = ()
        self._fired: Termination | None = None
        self._on_step: Callable[[], None] | None = None

    # -- helpers
    @classmethod
    def never(cls) -> Termination:
        return cls(lambda: False, "never", Status.NO_PATH)

    @classmethod
    def time(cls, seconds: float) -> Termination:
        """Stop ``seconds`` after now."""
        deadline = time.perf_counter() + float(seconds)
        return cls(lambda: time.perf_counter() >= deadline, f"time limit {seconds:g} s", Status.TIMEOUT)

    @classmethod
    def iterations(cls, count: int) -> Termination:
        """Stop after ``count`` planner iterations. Planners call :meth:`step` once per
        iteration (one sample drawn), so this is an iteration and sample limit."""
        done = [0]
        termination = cls(lambda: done[0] >= count, f"iteration limit {count}", Status.ITERATION_LIMIT)
        termination._on_step = lambda: done.__setitem__(0, done[0] + 1)
        return termination

    @classmethod
    def cancelled_by(cls, event: threading.Event) -> Termination:
        """Stop once ``event`` is set (from any thread)."""
        return cls(event.is_set, "cancelled", Status.CANCELLED)

    @classmethod
    def when(cls, predicate: Callable[[], bool], reason: str = "condition met",
             status: Status = Status.NO_PATH) -> Termination:
        return cls(predicate, reason, status)

    # -- composition
    def __or__(self, other: Termination) -> Termination:
        return _composite(self, other, any_of=True)

    def __and__(self, other: Termination) -> Termination:
        return _composite(self, other, any_of=False)

    # -- evaluation
    def step(self) -> None:
        """Count one planner iteration (for :meth:`iterations` limits anywhere in the tree)."""
        if self._on_step is not None:
            self._on_step()
        for child in self._children:
            child.step()

    def __bool__(self) -> bool:
        if self._fired is not None:
            return True
        if self._condition():
            if self._fired is None:  # a composite has recorded which child fired
                self._fired = self
            return True
        return False

    @property
    def fired(self) -> bool:
        return self._fired is not None

    @property
    def reason(self) -> str:
        """The condition that stopped the planner ('' while none has)."""
        return self._leaf()._reason if self._fired is not None else ""

    @property
    def status(self) -> Status:
        """The status a planner reports when this termination stopped it."""
        return self._leaf()._status if self._fired is not None else self._status

    def _leaf(self) -> Termination:
        node = self
        while node._fired is not None and node._fired is not node:
            node = node._fired
        return node


def _composite(a: Termination, b: Termination, any_of: bool) -> Termination:
    combined = Termination(lambda: False, "", a._status)
    combined._children = (a, b)

    # a cancel is checked first, so it wins over a time-out at the same moment
    first, second = (b, a) if b._status is Status.CANCELLED else (a, b)

    def condition() -> bool:
        if any_of:
            for child in (first, second):
                if child:
                    combined._fired = child
                    return True
            return False
        if first and second:
            combined._fired = second
            return True
        return False

    combined._condition = condition
    combined._reason = f"({a._reason} {'or' if any_of else 'and'} {b._reason})"
    return combined


# ---------------------------------------------------------------------- results
@dataclass
class PlannerGraph:
    """A planner's tree(s) or roadmap for drawing (OMPL's ``PlannerData``).

    ``vertices`` (N, dof), ``edges`` (E, 2) vertex indices, ``component`` (N,): the tree id
    (0 start tree, 1 goal tree, ...) or the roadmap's connected component of each vertex.
    """

    vertices: np.ndarray
    edges: np.ndarray
    component: np.ndarray

    @classmethod
    def empty(cls, dof: int) -> PlannerGraph:
        return cls(np.empty((0, dof)), np.empty((0, 2), dtype=np.int64), np.empty(0, dtype=np.int64))

    def __len__(self) -> int:
        return len(self.vertices)

    def to_dict(self) -> dict:
        return {
            "vertices": self.vertices.tolist(),
            "edges": self.edges.tolist(),
            "component": self.component.tolist(),
        }


def path_length(space, path: np.ndarray) -> float:
    """Length of a waypoint path in metric units (0.0 for fewer than two waypoints)."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return 0.0
    return float(np.sum(space.distance(path[:-1], path[1:])))


@dataclass
class PlanResult:
    """Everything a planning request produced. ``path`` is (K, dof), empty without a solution;
    ``path_length`` is in metric units (0.0 without a path: see ``status``)."""

    status: Status
    planner: str
    seed: int
    joint_names: list[str]
    path: np.ndarray
    path_length: float = 0.0
    planning_time_s: float = 0.0
    collision_checks: int = 0
    samples: int = 0
    iterations: int = 0
    graph: PlannerGraph | None = None
    goal_index: int = -1  # which goal of the problem's goal set the path reaches
    message: str = ""
    details: dict = field(default_factory=dict)

    @property
    def solved(self) -> bool:
        return self.status is Status.SUCCESS

    @property
    def graph_size(self) -> int:
        return 0 if self.graph is None else len(self.graph)

    def to_dict(self, include_graph: bool = False) -> dict:
        """A JSON-able summary (numbers, strings and lists only)."""
        data = {
            "status": self.status.value,
            "planner": self.planner,
            "seed": self.seed,
            "planning_time_s": float(self.planning_time_s),
            "path_length": float(self.path_length) if math.isfinite(self.path_length) else 0.0,
            "collision_checks": int(self.collision_checks),
            "samples": int(self.samples),
            "iterations": int(self.iterations),
            "graph_vertices": self.graph_size,
            "graph_edges": 0 if self.graph is None else len(self.graph.edges),
            "goal_index": int(self.goal_index),
            "message": self.message,
            "joint_names": list(self.joint_names),
            "path": np.asarray(self.path, dtype=float).tolist(),
            "details": _jsonable(self.details),
        }
        if include_graph and self.graph is not None:
            data["graph"] = self.graph.to_dict()
        return data


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Enum):
        return value.value
    return value
