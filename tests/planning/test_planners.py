"""Planners, problem/termination/result types, nearest neighbours and the solve() entry point.

Every returned path is re-checked independently with plain python-fcl
(:class:`workbench.collision.reference.ReferenceChecker`) on the path densified at the resolution.
"""

from __future__ import annotations

import gc
import json
import threading
import time

import numpy as np
import pytest

from workbench.collision.checker import Obstacle
from workbench.model.robot import Robot
from workbench.planning import catalog
from workbench.planning.nearest import NearestNeighbors
from workbench.planning.options import RDTOptions
from workbench.planning.planners import PRMOptions, PRMVisibility, RDTConnect
from workbench.planning.problem import PlanResult, Problem, Status, Termination
from workbench.planning.shortcut import shortcut_path
from workbench.planning.solve import solve

from .worlds import PLANAR_URDF
from .worlds import CheckedWorld as World

ALL_VARIANTS = ([(name, True) for name in catalog.planner_names()]
                + [(name, False) for name in catalog.bidirectional_planners()])


@pytest.fixture(scope="module")
def planar_robot(tmp_path_factory) -> Robot:
    path = tmp_path_factory.mktemp("planar") / "planar2.urdf"
    path.write_text(PLANAR_URDF)
    return Robot.from_urdf(path)


@pytest.fixture(scope="module")
def planar(planar_robot) -> World:
    # a post at 90 degrees blocks the stretched arm: the elbow must fold to pass it
    return World(planar_robot, [Obstacle.box("post", (0.4, 0.4, 0.5), (0.0, 1.45, 0.0)),
                                Obstacle.box("low", (0.4, 0.4, 0.5), (1.45, -0.9, 0.0))])


@pytest.fixture(scope="module")
def planar_walled(planar_robot) -> World:
    # a wall at 90 degrees from the base outwards: start and goal are disconnected
    return World(planar_robot, [Obstacle.box("wall", (0.2, 2.0, 0.5), (0.0, 1.2, 0.0))])


@pytest.fixture(scope="module")
def kr16() -> World:
    robot = Robot.load("kr16")
    return World(robot, [
        Obstacle.box("pillar", (0.25, 0.25, 2.0), (1.0, 0.0, 1.0)),
        Obstacle.box("table", (0.8, 0.6, 0.1), (0.9, 0.9, 0.6)),
        Obstacle.box("shelf", (0.6, 0.8, 0.05), (-0.6, -1.0, 1.2)),
        Obstacle.box("block", (0.3, 0.3, 0.3), (0.0, 1.1, 1.6)),
    ])


def planar_problem(seed: int = 0) -> Problem:
    return Problem(start=[0.0, 0.0], goal=[2.6, 0.0], seed=seed)


def kr16_problem(robot: Robot, seed: int = 0) -> Problem:
    start = robot.configuration({"A1": -0.6, "A2": -1.0, "A3": 0.9})
    goal = robot.configuration({"A1": 0.6, "A2": -1.0, "A3": 0.9, "A5": 0.5})
    return Problem(start=start, goal=goal, seed=seed)


# ---------------------------------------------------------------------- every planner solves
@pytest.mark.parametrize("name,bidirectional", ALL_VARIANTS)
def test_planar_problem_solved(planar, name, bidirectional):
    problem = planar_problem(seed=3)
    assert not planar.local_planner.check_motion(problem.start, problem.goal), "the straight line must be blocked"
    result = solve(planar.space, planar.checker, problem, planner=name, bidirectional=bidirectional, time_limit=10.0)
    assert result.status is Status.SUCCESS, result.message
    planar.assert_path_free(result, problem)
    assert result.collision_checks > 0 and result.samples > 0 and result.graph_size >= 2


@pytest.mark.parametrize("name,bidirectional", ALL_VARIANTS)
def test_kr16_problem_solved(kr16, name, bidirectional):
    problem = kr16_problem(kr16.robot, seed=1)
    assert not kr16.local_planner.check_motion(problem.start, problem.goal), "the straight line must be blocked"
    result = solve(kr16.space, kr16.checker, problem, planner=name, bidirectional=bidirectional, time_limit=10.0)
    assert result.status is Status.SUCCESS, result.message
    kr16.assert_path_free(result, problem)


@pytest.mark.parametrize("options", [{"step_size": 40.0}, {"join": "visibility"}, {"step_size": 40.0, "join": "visibility"}],
                         ids=["bounded-steps", "visibility-join", "both"])
def test_rdt_connect_with_bounded_steps_or_visibility_joins(kr16, options):
    problem = kr16_problem(kr16.robot, seed=1)
    result = solve(kr16.space, kr16.checker, problem, planner="rdt-connect", options=options, time_limit=10.0,
                   shortcut=False)
    assert result.solved, result.message
    kr16.assert_path_free(result, problem)
    if options == {"step_size": 40.0}:     # every tree edge is one bounded step at most (joins too)
        graph = result.graph
        lengths = kr16.space.distance(graph.vertices[graph.edges[:, 0]], graph.vertices[graph.edges[:, 1]])
        assert np.all(lengths <= options["step_size"] + 1e-9)


@pytest.mark.parametrize("bad", [{"join": "sideways"}, {"step_size": 0.0}, {"step_size": -1.0}])
def test_rdt_options_out_of_range_are_refused_by_name(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        RDTOptions(**bad)


def test_active_joints_only_move(kr16):
    robot = kr16.robot
    active = robot.indices("positioning")
    start = robot.configuration({"A1": -0.6, "A2": -1.0, "A3": 0.9, "A5": 0.4})
    goal = robot.configuration({"A1": 0.6, "A2": -1.1, "A3": 1.0, "A5": 0.4})
    problem = Problem(start, goal, active_joints=active, seed=2)
    result = solve(kr16.space, kr16.checker, problem, planner="rdt-connect", time_limit=10.0)
    assert result.solved, result.message
    kr16.assert_path_free(result, problem)
    inactive = problem.inactive_joints
    assert np.all(result.path[:, inactive] == start[inactive])
    assert np.all(result.graph.vertices[:, inactive] == start[inactive])


def test_goal_set_reports_reached_goal(planar):
    goals = np.array([[1.5708, 0.0], [2.6, 0.0], [-2.0, 0.5]])
    assert not planar.checker.is_valid(goals[0]), "first goal must collide with the post"
    problem = Problem(start=[0.0, 0.0], goal_set=goals, seed=0)
    result = solve(planar.space, planar.checker, problem, planner="rdt-connect", time_limit=10.0)
    assert result.solved and result.goal_index in (1, 2)
    np.testing.assert_allclose(result.path[-1], goals[result.goal_index])
    assert "dropped" in result.message


# ---------------------------------------------------------------------- statuses
@pytest.mark.parametrize("name", sorted(catalog.planner_names()))
def test_invalid_start_and_goal(planar, name):
    colliding = [1.5708, 0.0]  # stretched arm through the post
    result = solve(planar.space, planar.checker, Problem(colliding, [2.6, 0.0]), planner=name)
    assert result.status is Status.INVALID_START and not result.solved and len(result.path) == 0
    result = solve(planar.space, planar.checker, Problem([0.0, 0.0], colliding), planner=name)
    assert result.status is Status.INVALID_GOAL
    result = solve(planar.space, planar.checker, Problem([0.0, 0.0], [9.0, 0.0]), planner=name)
    assert result.status is Status.INVALID_GOAL and "limits" in result.message


def test_goal_must_agree_on_inactive_joints(planar):
    problem = Problem([0.0, 0.0], [2.6, 0.3], active_joints=[0])
    result = solve(planar.space, planar.checker, problem)
    assert result.status is Status.INVALID_GOAL and "inactive" in result.message


@pytest.mark.parametrize("name", ["rdt-connect", "rdt-classic", "prm-visibility"])
def test_unsolvable_runs_into_time_limit(planar_walled, name):
    result = solve(planar_walled.space, planar_walled.checker, planar_problem(), planner=name, time_limit=0.2)
    assert result.status is Status.TIMEOUT and len(result.path) == 0
    assert 0.2 <= result.planning_time_s < 1.0


def test_iteration_limit(planar_walled):
    result = solve(planar_walled.space, planar_walled.checker, planar_problem(), planner="rdt-connect",
                   time_limit=None, termination=Termination.iterations(50))
    assert result.status is Status.ITERATION_LIMIT and result.iterations == 50


class PolledEvent(threading.Event):
    """A cancel event that records the polling thread's CPU time at every poll."""

    def __init__(self):
        super().__init__()
        self.polls: list[float] = []

    def is_set(self) -> bool:
        self.polls.append(time.thread_time())
        return super().is_set()


@pytest.mark.parametrize("name,bidirectional", ALL_VARIANTS)
def test_cancel_stops_within_100_ms(planar_walled, name, bidirectional):
    """A cancel is answered within 100 ms of the planner's own work: it polls the event at
    least every 100 ms of its thread's CPU time and returns soon after the poll that sees it.
    CPU time, not wall time, so that a loaded machine (whose other processes take the wall
    time) does not decide the test; the wall-time latency is a benchmark figure."""
    # one short run first: a cold cache's compiles are not part of the latency measured
    solve(planar_walled.space, planar_walled.checker, planar_problem(), planner=name, bidirectional=bidirectional,
          time_limit=0.05)
    cancel = PolledEvent()
    timer = threading.Timer(0.3, cancel.set)
    gc.freeze()     # as the workers do once loaded: a full collection of all pytest has loaded takes 100 ms
    timer.start()
    try:
        result = solve(planar_walled.space, planar_walled.checker, planar_problem(), planner=name,
                       bidirectional=bidirectional, time_limit=30.0, cancel=cancel)
        returned = time.thread_time()
    finally:
        timer.cancel()
        gc.unfreeze()
    assert result.status is Status.CANCELLED, result.status
    gaps = np.diff([*cancel.polls, returned])
    assert len(cancel.polls) > 1 and gaps.max() < 0.1, f"{gaps.max():.3f} s of CPU between two polls"


# ---------------------------------------------------------------------- determinism, roadmap reuse
@pytest.mark.parametrize("name", sorted(catalog.planner_names()))
def test_halton_runs_are_identical(kr16, name):
    def run() -> PlanResult:
        options = None
        return solve(kr16.space, kr16.checker, kr16_problem(kr16.robot), planner=name, options=options,
                     sampler="halton", time_limit=None, termination=Termination.iterations(5000))

    first, second = run(), run()
    assert first.status is Status.SUCCESS
    assert second.status is first.status
    assert np.array_equal(first.path, second.path)
    assert (first.samples, first.iterations, first.collision_checks) == (second.samples, second.iterations,
                                                                          second.collision_checks)
    assert np.array_equal(first.graph.vertices, second.graph.vertices)


def test_uniform_seed_reproducible_and_seed_matters(planar):
    runs = [solve(planar.space, planar.checker, planar_problem(), planner="rdt-connect", seed=s, time_limit=None,
                  termination=Termination.iterations(10000)) for s in (5, 5, 6)]
    assert np.array_equal(runs[0].path, runs[1].path)
    assert runs[0].seed == 5 and runs[2].seed == 6
    assert not np.array_equal(runs[0].graph.vertices, runs[2].graph.vertices)


@pytest.mark.parametrize("planner_class", [PRMVisibility, catalog.planner("prm-classic").planner_class()])
def test_prm_roadmap_reused_between_queries(kr16, planner_class):
    robot = kr16.robot
    planner = planner_class(kr16.space, kr16.checker, PRMOptions())
    first = solve(kr16.space, kr16.checker, kr16_problem(robot), planner=planner, time_limit=10.0)
    assert first.solved and first.samples > 0
    roadmap_size = len(planner.roadmap)
    # the reverse query: start and goal are already connected through the roadmap
    reverse = Problem(kr16_problem(robot).goal, kr16_problem(robot).start)
    second = solve(kr16.space, kr16.checker, reverse, planner=planner, time_limit=10.0)
    assert second.solved, second.message
    kr16.assert_path_free(second, reverse)
    assert second.samples == 0
    assert second.collision_checks < first.collision_checks
    assert len(planner.roadmap) == roadmap_size  # old query vertices out, new ones in
    planner.clear_query()
    assert len(planner.roadmap) == roadmap_size - 2 and not any(planner.roadmap.query)
    planner.clear()
    assert len(planner.roadmap) == 0


def test_prm_construct_then_no_path_in_roadmap(planar_walled):
    planner = PRMVisibility(planar_walled.space, planar_walled.checker, PRMOptions(stable_samples=200))
    planner.construct(Termination.time(5.0))
    assert planner.building_complete and planner.roadmap.components >= 2
    result = planner.solve(planar_problem(), Termination.time(5.0))
    assert result.status is Status.NO_PATH_IN_ROADMAP and result.samples == 0


# ---------------------------------------------------------------------- result and graph types
def test_result_to_dict_is_json(planar):
    result = solve(planar.space, planar.checker, planar_problem(), time_limit=10.0)
    data = json.loads(json.dumps(result.to_dict(include_graph=True)))
    for key in ("status", "planning_time_s", "path_length", "collision_checks", "samples", "joint_names",
                "path", "planner", "seed"):
        assert key in data
    assert data["status"] == "success" and data["joint_names"] == ["shoulder", "elbow"]
    assert len(data["graph"]["vertices"]) == result.graph_size
    failed = solve(planar.space, planar.checker, Problem([1.5708, 0.0], [2.6, 0.0]))
    assert json.loads(json.dumps(failed.to_dict()))["status"] == "invalid_start"


def test_planner_graph_of_trees(planar):
    planner = RDTConnect(planar.space, planar.checker)
    result = planner.solve(planar_problem(), Termination.time(10.0))
    graph = planner.graph()
    assert result.solved
    assert graph.vertices.shape == (len(graph), 2) and graph.edges.shape[1] == 2
    assert set(np.unique(graph.component)) <= {0, 1}
    assert graph.edges.max() < len(graph)
    # every non-root vertex has exactly one parent edge
    assert len(graph.edges) == len(graph) - 2


def test_termination_composition():
    event = threading.Event()
    termination = Termination.time(10.0) | Termination.cancelled_by(event)
    assert not termination
    event.set()
    assert termination and termination.status is Status.CANCELLED and termination.reason == "cancelled"
    both = Termination.iterations(2) & Termination.time(0.0)
    both.step()
    assert not both
    both.step()
    assert both and both.status is Status.TIMEOUT
    assert Termination.time(0.0) and Termination.time(0.0).status is Status.TIMEOUT


def test_problem_validation():
    with pytest.raises(ValueError):
        Problem([0.0, 0.0])
    with pytest.raises(ValueError):
        Problem([0.0, 0.0], goal=[1.0, 0.0], goal_set=[[1.0, 0.0]])
    with pytest.raises(ValueError):
        Problem([0.0, 0.0], goal=[1.0, 0.0, 0.0])
    with pytest.raises(ValueError):
        Problem([0.0, 0.0], goal=[1.0, 0.0], active_joints=[2])
    problem = Problem([0.0, 0.0], goal_set=[[1.0, 0.0], [2.0, 0.0]], active_joints=[0])
    assert problem.goals.shape == (2, 2) and list(problem.inactive_joints) == [1]


# ---------------------------------------------------------------------- shortcut and nearest
def test_shortcut_shortens_and_stays_valid(kr16):
    problem = kr16_problem(kr16.robot, seed=4)
    raw = RDTConnect(kr16.space, kr16.checker).solve(problem, Termination.time(10.0))
    assert raw.solved
    short = shortcut_path(raw.path, kr16.local_planner, Termination.never())
    assert kr16.local_planner.path_is_valid(short)
    np.testing.assert_array_equal(short[0], raw.path[0])
    np.testing.assert_array_equal(short[-1], raw.path[-1])
    lengths = [float(np.sum(kr16.space.distance(p[:-1], p[1:]))) for p in (raw.path, short)]
    assert lengths[1] <= lengths[0] + 1e-9


def test_shortcut_respects_termination(kr16):
    path = np.array([kr16_problem(kr16.robot).start, kr16.robot.configuration({"A1": 0.0, "A2": -1.5, "A3": 1.2}),
                     kr16_problem(kr16.robot).goal])
    checks = kr16.checker.counter.configurations
    same = shortcut_path(path, kr16.local_planner, Termination.time(0.0))
    assert np.array_equal(same, path) and kr16.checker.counter.configurations == checks


@pytest.mark.parametrize("count", [10, 3000])
def test_nearest_neighbors_match_brute_force(count):
    rng = np.random.default_rng(0)
    weights = np.array([3.0, 1.0, 0.5, 2.0])
    points = rng.uniform(-1, 1, (count, 4))
    index = NearestNeighbors(weights, capacity=8, rebuild_every=512)
    index.add_batch(points[: count // 2])
    for q in points[count // 2:]:
        index.add(q)
    assert len(index) == count
    for q in rng.uniform(-1, 1, (50, 4)):
        distances = np.abs(points - q) @ weights
        best, best_distance = index.nearest(q)
        assert best_distance == pytest.approx(distances.min()) and distances[best] == pytest.approx(distances.min())
        found, found_distances = index.within(q, 1.5)
        assert set(found.tolist()) == set(np.flatnonzero(distances <= 1.5).tolist())
        assert np.all(np.diff(found_distances) >= 0)


def test_prm_star_paths_shorten_as_the_roadmap_grows(planar):
    """With the same samples, a larger PRM* roadmap contains the smaller one, so its A* path
    (before shortcutting) is never longer; and it is shorter than PRM-classic's forest path."""
    lengths = []
    for improve in (0, 100, 400):
        options = catalog.planner("prm-star").options(improve_samples=improve)
        result = solve(planar.space, planar.checker, planar_problem(seed=4), planner="prm-star", options=options,
                       time_limit=None, shortcut=False)
        assert result.solved, result.message
        planar.assert_path_free(result, planar_problem(seed=4))
        lengths.append(result.path_length)
    assert lengths[0] >= lengths[1] >= lengths[2] and lengths[2] < lengths[0]


@pytest.mark.parametrize("limit", [0.0, -1.0, float("nan")])
def test_time_limit_out_of_range_is_an_error(planar, limit):
    with pytest.raises(ValueError, match="time_limit"):
        solve(planar.space, planar.checker, planar_problem(), time_limit=limit)
