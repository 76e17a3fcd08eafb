"""RDTPRM: planning to a goal set (e.g. the grasps of an object) with one tree per goal.

The study's planner for goals of unknown reachability: one RDT-connect tree grows from the
start and one from every goal of the set (Kuffner & LaValle 2000 for the connect rule). Trees
behave like the components of a roadmap (Kavraki et al. 1996): when a tree reaches another
they merge (union-find over trees), so a goal tree that meets a neighbouring goal tree helps
it on. Goals in collision (or outside the limits) are dropped before planning starts and
reported. Modes:

* ``connect-break`` — stop as soon as the start's component holds a goal; the goal returned
  is the best-scoring among those it holds (the one whose tree made the connection when
  scores tie).
* ``connect-all`` — plan until every usable goal is in the start's component or the
  termination fires; the goal returned is the best-scoring reached goal (the one with the
  shortest path when scores tie).

How the work is shared, and why (measured on the study's grasp scenes, docs/task_planning.md):

* **Goal trees take equal turns.** The goal tree grown next is the one, among those not yet
  connected to the start, that has taken the fewest turns: every goal's pocket gets as many
  draws toward its opening (below). Sharing by collision checks instead starved the tree
  that was getting out: once blocked lines are given up after their probes, the checks a
  turn spends are those of a line that runs free (a tree leaving its pocket), so that tree
  got fewer turns than those stuck in theirs (with two screwdrivers, 40 seeds alternating in
  one process: 29.1 against 24.0 ms mean, 2,897 against 2,656 checks). The start tree takes
  a turn when it has spent fewer checks than every waiting goal tree (counted as configurations
  decided, :class:`CheckCounter`, so that a line the certified check passes whole counts as
  much as one the batch classifier checked point by point) and the failed connections to it
  since its last turn were blocked at least as often in the half of their line next to it
  as in the goal tree's half; when the goals' pockets are what blocks the way, a start in
  open space (whose extensions run a long way and cost a thousand checks each) does not
  grow for nothing.
* **Goal trees grow near their goal.** A grasp's pocket is left through a narrow opening that
  uniform samples almost never point to, while about half of the configurations drawn around
  the goal see the start; so a goal tree grows toward a configuration drawn near its goal
  (normal per active joint, ``goal_radius`` of the range) with probability ``goal_sampling``.
  The draw and the points of the line toward it are probed first, as a connection is
  (below), in one checker call, and the line is given up if one collides: a draw in
  collision costs one check, and a tree leaves its pocket by a line that runs far, where
  sweeping a blocked one cost about 20 checks to add a vertex a few units out (probing first
  saves 8-17 % of a request's checks on the grasp scenes, in both modes). A goal tree whose
  last extension reached its target is out in the open and grows toward the sampler's next
  sample instead.
* **Connections are probed first.** After every extension the new vertex and the nearest
  vertex of the start's component try to meet with the connect rule. Points every
  :attr:`RDTPRM.probe_spacing` metric units along the line are checked first, in bisection
  order: most failed connections are blocked over long stretches (a grasp's pocket, the
  object) and fail there in two or three checks, where a sweep from the open end would check
  most of the line first. Only a line that passes is swept, from the start's side, so that a
  line found free runs the way the path to the goal does (the re-validation of goal paths
  skips it). A new vertex of the start's component is offered to every goal component; in
  connect-all a goal tree's new vertex is also offered to the nearest other goal component,
  and before the first extension every goal tries the straight line to its nearest goal, so
  neighbouring grasps merge and share one long connection to the start.

The result's ``details["goals"]`` lists every goal of the problem with its fate
(:class:`GoalFate`), with a path to every reached goal (connect-all) or to the chosen one
(connect-break); ``details["turns"]`` the turns each tree took (0 the start tree).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from workbench.planning.local_planner import bisection_order
from workbench.planning.options import RDTPRMOptions
from workbench.planning.planners.rdt import RDT, Tree, drop_repeats
from workbench.planning.problem import PlanResult, Problem, Status, Termination, check_endpoints, path_length
from workbench.planning.union_find import UnionFind


class Fate(str, Enum):
    """What became of one goal of a goal set."""

    REACHED = "reached"
    DROPPED = "dropped"          # unusable before planning (in collision, outside the limits, ...)
    NOT_REACHED = "not_reached"  # usable, but not connected to the start when planning stopped

    def __str__(self) -> str:
        return self.value


@dataclass
class GoalFate:
    """One goal of the problem's goal set after RDTPRM planned."""

    index: int                   # in problem.goals
    fate: Fate
    quality: float
    reason: str = ""             # why a goal was dropped
    reached_after_s: float | None = None
    path: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))

    def to_dict(self, space=None) -> dict:
        """JSON-ready once passed through ``PlanResult.to_dict`` (the path stays an array here)."""
        length = path_length(space, self.path) if space is not None and len(self.path) else None
        return {"index": self.index, "fate": self.fate.value, "quality": self.quality, "reason": self.reason,
                "reached_after_s": self.reached_after_s, "path": np.asarray(self.path, dtype=float),
                "path_length": length}


def goal_fates(result: PlanResult) -> list[GoalFate]:
    """The per-goal outcome of an RDTPRM result (empty for other planners), in goal order."""
    return [GoalFate(g["index"], Fate(g["fate"]), g["quality"], g["reason"], g["reached_after_s"],
                     np.asarray(g["path"], dtype=float)) for g in result.details.get("goals", [])]


class RDTPRM(RDT):
    """One RDT-connect tree at the start and one at each goal; trees merge when they connect.
    See the module docstring; options: :class:`RDTPRMOptions`."""

    name = "rdtprm"
    Options = RDTPRMOptions
    _near_goal_samples = 0

    def solve(self, problem: Problem, termination: Termination) -> PlanResult:
        started = time.perf_counter()
        self._start_run(problem)
        self._near_goal_samples = 0
        self._turns: list[int] = []    # turns each tree took
        goals = problem.goals
        qualities = self._qualities(len(goals))
        endpoints = check_endpoints(problem, self.space, self.checker)
        fates = {i: GoalFate(i, Fate.DROPPED, qualities[i], reason) for i, reason in endpoints.dropped.items()}
        if endpoints.status is not None:
            return self._finish(problem, endpoints.status, started, fates, endpoints.message)
        usable = [int(i) for i in endpoints.goal_indices]
        count = 1 + len(usable)
        self._streams = self._sample_streams(problem, count)
        for tree_id in range(count):
            self._new_tree()
        self.trees[0].add(problem.start, -1)
        for tree_id, goal_index in enumerate(usable, start=1):
            self.trees[tree_id].add(goals[goal_index], -1)
        self._sets = UnionFind(count)
        self._connections: list[tuple[int, int, int, int]] = []  # (tree a, vertex a, tree b, vertex b)
        self._reached_at: dict[int, float] = {}
        self._first_goal = -1
        self._rng = np.random.default_rng([problem.seed, 0x6F61])
        all_goals = self.options.mode == "connect-all"

        self._in_the_open: set[int] = set()   # trees whose last extension reached its target
        self._spent = [0] * count      # configurations decided in each tree's turns (CheckCounter.decided)
        self._turns = [0] * count
        self._blocked = [0, 0]         # failed connections to the start since its last turn: (goal, start) half
        self._connect_directly(started, all_goals)
        while not self._done(all_goals) and not termination:
            termination.step()
            self.iterations += 1
            tree = self._next_tree()
            before = self.checker.counter.decided
            drawn_near_goal = False
            if tree.tree_id == 0:
                self._blocked = [0, 0]
                target = self._streams[0].next()
            elif tree.tree_id not in self._in_the_open and self._rng.random() < self.options.goal_sampling:
                target, drawn_near_goal = self._near_goal(tree, problem.active_joints), True
            else:
                target = self._streams[tree.tree_id].next()
            if target is not None:
                new = self._extend(tree, target, termination, probe_first=drawn_near_goal)
                if new >= 0 and np.array_equal(tree.vertices[new], target):
                    self._in_the_open.add(tree.tree_id)
                else:
                    self._in_the_open.discard(tree.tree_id)
                if new >= 0:
                    self._connect_components(tree, new, started, all_goals)
            self._spent[tree.tree_id] += self.checker.counter.decided - before
            self._turns[tree.tree_id] += 1

        for tree_id, goal_index in enumerate(usable, start=1):
            if tree_id in self._reached_at:
                fates[goal_index] = GoalFate(goal_index, Fate.REACHED, qualities[goal_index],
                                             reached_after_s=self._reached_at[tree_id])
            else:
                fates[goal_index] = GoalFate(goal_index, Fate.NOT_REACHED, qualities[goal_index])
        if not self._reached_at:
            status = termination.status if termination.fired else Status.NO_PATH
            return self._finish(problem, status, started, fates, termination.reason or endpoints.message)
        reached = [f for f in fates.values() if f.fate is Fate.REACHED]
        if all_goals:
            self._attach_paths(fates, usable, {f.index for f in reached})
            reached = [f for f in reached if len(f.path)]
            chosen = min(reached, key=lambda f: (-f.quality, path_length(self.space, f.path), f.index))
        else:
            first_goal = usable[self._first_goal - 1]
            chosen = min(reached, key=lambda f: (-f.quality, f.index != first_goal, f.index))
            self._attach_paths(fates, usable, {chosen.index})
        return self._finish(problem, Status.SUCCESS, started, fates, endpoints.message, chosen.path, chosen.index)

    # ------------------------------------------------------------------ internals
    def _qualities(self, count: int) -> list[float]:
        given = self.options.qualities
        if given is None:
            return [0.0] * count
        if len(given) != count:
            raise ValueError(f"rdtprm: {len(given)} goal qualities given for {count} goals")
        return [float(q) for q in given]

    def _near_goal(self, tree: Tree, active: np.ndarray) -> np.ndarray:
        """A configuration drawn around the tree's goal (normal per active joint, clipped to
        the limits), not yet checked."""
        self._near_goal_samples += 1
        q = tree.vertices[0].copy()
        lower, upper = self.space.lower[active], self.space.upper[active]
        q[active] = np.clip(q[active] + self._rng.normal(0.0, self.options.goal_radius, len(active)) * (upper - lower),
                            lower, upper)
        return q

    def _extend(self, tree: Tree, target: np.ndarray, termination: Termination, probe_first: bool = False) -> int:
        """The study's connect rule: from the nearest vertex as far along the line to
        ``target`` as it is free; the new vertex, or -1. With ``probe_first`` (a draw near
        the goal) the target and the line's probe points are checked first, in one batch,
        and the line is given up if one of them collides."""
        near = tree.nearest(target)
        if probe_first and self._probe(tree.vertices[near], target, with_target=True) is not None:
            return -1
        q_free, fraction = self.local_planner.farthest_free(tree.vertices[near], target)
        return tree.add(q_free, near) if fraction > 0.0 else -1

    def _samples_drawn(self) -> int:
        return super()._samples_drawn() + self._near_goal_samples

    def _done(self, all_goals: bool) -> bool:
        if not all_goals:
            return self._first_goal >= 0
        return len(self._reached_at) == len(self.trees) - 1

    def _next_tree(self) -> Tree:
        """Of the goal trees not yet connected to the start, the one that has taken the fewest
        turns; the start tree instead when it has spent fewer collision checks than any of
        them and the failed connections to it since its last turn were blocked in the half of
        their line next to the start's component at least as often as in the goal tree's half
        (a start in the open need not grow toward goals whose own pockets block the way)."""
        waiting = [t for t in self.trees[1:] if not self._sets.connected(t.tree_id, 0)]
        if not waiting:
            return self.trees[0]
        tree = min(waiting, key=lambda t: self._turns[t.tree_id])
        near_goal, near_start = self._blocked
        spent, least = self._spent[0], min(self._spent[t.tree_id] for t in waiting)
        if spent < least and near_start >= near_goal:
            return self.trees[0]
        return tree

    def _connect_directly(self, started: float, all_goals: bool) -> None:
        """Straight lines first, as the RDT planners try: in connect-all every goal to its
        nearest goal of another component (neighbouring grasps are a short line apart, so one
        long line to the start then serves several), then every goal not yet connected to
        the start, nearest first (connect-break stops at the first that is free)."""
        start = self.trees[0]
        if all_goals:
            for tree in self.trees[1:]:
                others = [t for t in self.trees[1:] if not self._sets.connected(t.tree_id, tree.tree_id)]
                if others:
                    other = min(others, key=lambda t: self.space.distance(tree.vertices[0], t.vertices[0]))
                    self._connect(tree, 0, other, 0, started)
        for tree in sorted(self.trees[1:], key=lambda t: self.space.distance(start.vertices[0], t.vertices[0])):
            if not self._sets.connected(tree.tree_id, 0) and self._connect(tree, 0, start, 0, started)[0] \
                    and not all_goals:
                return

    def _connect_components(self, tree: Tree, new: int, started: float, all_goals: bool) -> None:
        """Offer the new vertex to other components (see the module docstring): a start-side
        vertex to every goal component, a goal-side vertex to the start's component and, in
        connect-all, to the nearest other goal component."""
        q = tree.vertices[new]
        own, start_root = self._sets.find(tree.tree_id), self._sets.find(0)
        if own == start_root:
            for other, vertex in self._nearest_by_component(q, lambda root: root != own):
                if self._connect(other, vertex, tree, new, started)[0] and not all_goals:
                    return
            return
        for other, vertex in self._nearest_by_component(q, lambda root: root == start_root):
            connected, blocked_at = self._connect(tree, new, other, vertex, started)
            if connected and not all_goals:
                return
            if not connected and blocked_at != 0.5:   # a collision at the middle tells neither side
                self._blocked[int(blocked_at > 0.5)] += 1
        if all_goals:
            for other, vertex in self._nearest_by_component(q, lambda root: root not in (own, start_root))[:1]:
                self._connect(tree, new, other, vertex, started)

    def _nearest_by_component(self, q: np.ndarray, keep) -> list[tuple[Tree, int]]:
        """For every component whose root passes ``keep``, its tree and vertex nearest to
        ``q``; nearest first."""
        best: dict[int, tuple[float, Tree, int]] = {}
        for other in self.trees:
            root = self._sets.find(other.tree_id)
            if not keep(root):
                continue
            vertex, distance = other.index.nearest(q)
            if root not in best or distance < best[root][0]:
                best[root] = (distance, other, vertex)
        return [(other, vertex) for _, other, vertex in sorted(best.values(), key=lambda entry: entry[0])]

    probe_spacing = 16.0   # metric units between the points a connection is probed at first

    def _connect(self, near: Tree, near_vertex: int, far: Tree, far_vertex: int, started: float) -> tuple[bool, float]:
        """The connect rule between a vertex on the goal side (``near``'s) and one toward the
        start (``far``'s), merging their trees if the line is free. Whether it was, and if not
        where a collision was found (fraction of the line from the ``near`` end).

        The line is probed first (points ``probe_spacing`` apart, in bisection order); only
        a line that passes is swept, from the ``far`` end: on the grasp scenes no line that
        passed the probe was then blocked, and a line found free in the direction a path to a
        goal runs is one the re-validation need not check again. A free stretch the sweep
        finds is added to ``far``; a reached ``near`` vertex becomes ``far``'s last vertex."""
        q, target = near.vertices[near_vertex], far.vertices[far_vertex]
        blocked_at = self._probe(q, target)
        if blocked_at is not None:
            return False, blocked_at
        q_free, fraction = self.local_planner.farthest_free(target, q, ledger="connections")
        if fraction > 0.0:
            far.add(q_free, far_vertex)
        if fraction < 1.0:
            return False, 1.0 - fraction
        self._merge(far, len(far) - 1, near, near_vertex, started)
        return True, 1.0

    def _probe(self, q: np.ndarray, target: np.ndarray, with_target: bool = False) -> float | None:
        """Check the points ``probe_spacing`` apart on the line q -> target in bisection
        order, ``target`` itself first only ``with_target`` (else it is known to be free);
        where the first collision found lies (fraction of the line from ``q``), or None if
        every point checked is free."""
        probes = int(self.space.distance(q, target) // self.probe_spacing)
        if probes < 2:
            return None if not with_target or self.checker.is_valid(target) else 1.0
        order = bisection_order(probes) if with_target else bisection_order(probes)[1:]
        points = self.space.interpolate(q, target, (order + 1) / probes)
        if with_target:
            points[0] = target       # the draw exactly as the sweep would end at it
        hit = self.checker.first_invalid(points)
        return None if hit < 0 else (order[hit] + 1) / probes

    def _merge(self, a: Tree, vertex_a: int, b: Tree, vertex_b: int, started: float) -> None:
        self.recorder.edge(a.ids[vertex_a], b.ids[vertex_b])
        self._connections.append((a.tree_id, vertex_a, b.tree_id, vertex_b))
        a_had_start, b_had_start = self._sets.connected(a.tree_id, 0), self._sets.connected(b.tree_id, 0)
        self._sets.union(a.tree_id, b.tree_id)
        if a_had_start == b_had_start:
            return  # two goal components merged (or a join inside the start's component)
        elapsed = time.perf_counter() - started
        for t in range(1, len(self.trees)):
            if t not in self._reached_at and self._sets.connected(t, 0):
                self._reached_at[t] = elapsed
        if self._first_goal < 0:
            # the goal tree on the far side of the join made the connection
            self._first_goal = b.tree_id if a_had_start else a.tree_id

    def _attach_paths(self, fates: dict[int, GoalFate], usable: list[int], wanted: set[int]) -> None:
        """Shortest paths (by metric length) through the merged trees from the start to the
        ``wanted`` reached goals."""
        offsets = np.cumsum([0] + [len(t) for t in self.trees])
        points = np.concatenate([t.vertices[:len(t)] for t in self.trees])
        rows, cols = [], []
        for tree, offset in zip(self.trees, offsets):
            parent = np.asarray(tree.parent, dtype=np.int64)
            child = np.flatnonzero(parent >= 0)
            rows.append(child + offset)
            cols.append(parent[child] + offset)
        for ta, va, tb, vb in self._connections:
            rows.append(np.array([offsets[ta] + va]))
            cols.append(np.array([offsets[tb] + vb]))
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        # zero-length joins still count as edges: a tiny positive weight keeps them in the sparse graph
        weights = np.maximum(self.space.distance(points[rows], points[cols]), 1e-12)
        graph = coo_matrix((weights, (rows, cols)), shape=(len(points), len(points))).tocsr()
        _, predecessors = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
        for tree_id, goal_index in enumerate(usable, start=1):
            if goal_index not in wanted:
                continue
            chain, vertex = [], int(offsets[tree_id])
            while vertex >= 0:
                chain.append(vertex)
                vertex = int(predecessors[vertex]) if vertex != 0 else -1
            if chain[-1] == 0:
                fates[goal_index].path = drop_repeats(points[chain[::-1]])

    def _finish(self, problem: Problem, status: Status, started: float, fates: dict[int, GoalFate], message: str,
                path: np.ndarray | None = None, goal_index: int = -1) -> PlanResult:
        ordered = [fates[i] for i in sorted(fates)]
        counts = {fate.value: sum(f.fate is fate for f in ordered) for fate in Fate}
        return self._result(problem, status, started, path, goal_index, message,
                            details={"mode": self.options.mode, "goals": [f.to_dict(self.space) for f in ordered],
                                     "goal_counts": counts, "turns": list(self._turns)})
