"""solve(): lines the planner's local planner found free are not checked again, unless the
world changed meanwhile; the bounded record of checked segments forgets the oldest first."""

from itertools import pairwise

import numpy as np
import pytest

from workbench.collision.checker import Obstacle
from workbench.model.robot import Robot
from workbench.planning.local_planner import CheckedSegments
from workbench.planning.planners import RDTConnect
from workbench.planning.problem import Problem, Termination
from workbench.planning.solve import solve

from .worlds import CheckedWorld


@pytest.fixture()
def open_world() -> CheckedWorld:
    # one box far from the arm: it can be moved without changing any answer
    return CheckedWorld(Robot.load("kr16"), [Obstacle.box("far", (0.2, 0.2, 0.2), (3.0, 3.0, 0.1))])


def _direct_problem(world: CheckedWorld) -> Problem:
    start = np.zeros(world.space.dof)
    goal = start.copy()
    goal[0] = 0.8
    assert world.local_planner.check_motion(start, goal)
    return Problem(start, goal, seed=1)


def test_the_planners_direct_line_is_not_checked_again(open_world):
    problem = _direct_problem(open_world)
    planner_alone = RDTConnect(open_world.space, open_world.checker).solve(problem, Termination.never())
    result = solve(open_world.space, open_world.checker, problem, "rdt-connect", time_limit=5.0)
    assert result.solved and len(result.path) == 2
    open_world.assert_path_free(result, problem)
    # the re-validation checks the start alone: the line was found free by the planner
    assert result.collision_checks == planner_alone.collision_checks + 1


def test_a_world_changed_while_planning_is_checked_again(open_world):
    problem = _direct_problem(open_world)
    line = len(open_world.space.line(problem.start, problem.goal))
    planner_alone = RDTConnect(open_world.space, open_world.checker).solve(problem, Termination.never())

    moved = np.eye(4)
    moved[:3, 3] = (3.1, 3.0, 0.1)

    def move_the_box(batch):
        open_world.checker.move_obstacle("far", moved)

    result = solve(open_world.space, open_world.checker, problem, "rdt-connect", time_limit=5.0,
                   observer=move_the_box)
    assert result.solved
    assert result.collision_checks == planner_alone.collision_checks + 1 + line


def test_checked_segments_forget_the_oldest_beyond_their_limit():
    points = np.arange(12.0).reshape(6, 2)
    checked = CheckedSegments(limit=2)
    for a, b in pairwise(points):
        checked.add(a, b)
    assert len(checked) == 2
    assert (points[3], points[4]) in checked and (points[4], points[5]) in checked
    assert (points[0], points[1]) not in checked
