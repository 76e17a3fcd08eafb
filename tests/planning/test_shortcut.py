"""Shortcutting: free under the independent python-fcl reference, never longer than its input,
deterministic with a seed; the segments it records as checked are the ones it found free; the
solve re-validation that skips them agrees with a full re-validation."""

from itertools import pairwise

import numpy as np
import pytest

from workbench.bench.planners import random_boxes
from workbench.model.robot import Robot
from workbench.planning.planners import RDTConnect
from workbench.planning.problem import Problem, Termination, path_length
from workbench.planning.shortcut import CheckedSegments, ShortcutOptions, prune_waypoints, shortcut_path
from workbench.planning.solve import _path_is_valid, solve

from .worlds import CheckedWorld


@pytest.fixture(scope="module")
def boxes() -> CheckedWorld:
    return CheckedWorld(Robot.load("kr16"), random_boxes(10, np.random.default_rng(3)))


def _problems(world: CheckedWorld, count: int) -> list[Problem]:
    rng = np.random.default_rng(11)
    problems = []
    while len(problems) < count:
        q = rng.uniform(world.space.lower, world.space.upper, (2, world.space.dof))
        if world.checker.is_valid_batch(q).all() and not world.local_planner.check_motion(q[0], q[1]):
            problems.append(Problem(q[0], q[1], seed=len(problems)))
    return problems


@pytest.fixture(scope="module")
def raw_paths(boxes) -> list[tuple[Problem, np.ndarray]]:
    found = []
    for problem in _problems(boxes, 8):
        result = RDTConnect(boxes.space, boxes.checker).solve(problem, Termination.time(5.0))
        if result.solved:
            found.append((problem, result.path))
    assert len(found) >= 6
    return found


def test_shortcut_paths_are_free_under_the_reference_and_never_longer(boxes, raw_paths):
    for problem, raw in raw_paths:
        short = shortcut_path(raw, boxes.local_planner, Termination.never(), np.random.default_rng(problem.seed))
        boxes.assert_free(short, raw[0], raw[-1])
        assert path_length(boxes.space, short) <= path_length(boxes.space, raw) + 1e-9


def test_shortcut_is_deterministic_with_a_seed(boxes, raw_paths):
    for problem, raw in raw_paths[:3]:
        runs = [shortcut_path(raw, boxes.local_planner, Termination.never(), np.random.default_rng(7)) for _ in range(2)]
        np.testing.assert_array_equal(runs[0], runs[1])


def test_pruning_alone_is_free_and_never_longer(boxes, raw_paths):
    for _, raw in raw_paths:
        pruned = prune_waypoints(raw, boxes.local_planner, Termination.never())
        boxes.assert_free(pruned, raw[0], raw[-1])
        assert path_length(boxes.space, pruned) <= path_length(boxes.space, raw) + 1e-9


def test_checked_segments_are_free_lines_and_skipping_them_agrees(boxes, raw_paths):
    for problem, raw in raw_paths:
        checked = CheckedSegments()
        short = shortcut_path(raw, boxes.local_planner, Termination.never(), np.random.default_rng(1),
                              ShortcutOptions(max_attempts=60), checked)
        assert checked.keys
        segments = list(pairwise(short))
        for a, b in segments:
            if (a, b) in checked:
                assert boxes.reference.is_valid_batch(boxes.space.line(a, b)).all()
        assert _path_is_valid(problem, boxes.local_planner, short, checked) == \
            _path_is_valid(problem, boxes.local_planner, short)


def test_revalidation_with_checked_segments_still_finds_a_collision(boxes, raw_paths):
    """A segment not recorded as checked is re-checked: a blocked one fails the path."""
    problem, raw = raw_paths[0]
    blocked = np.array([problem.start, problem.goal])   # the straight line is blocked (see _problems)
    checked = CheckedSegments()
    checked.add(raw[0], raw[1])
    assert not _path_is_valid(problem, boxes.local_planner, blocked, checked)


def test_solve_returns_free_paths_no_longer_than_the_planners(boxes):
    for problem in _problems(boxes, 4):
        result = solve(boxes.space, boxes.checker, problem, "rdt-connect", time_limit=5.0)
        assert result.solved
        boxes.assert_path_free(result, problem)
        assert result.path_length <= result.details["raw_path_length"] + 1e-9
