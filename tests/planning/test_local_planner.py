"""The local planner: farthest_free in two chunks gives the point and fraction of one sweep over
space.line, bit for bit; free lines are recorded only while free_lines is set."""

import numpy as np
import pytest

from workbench.bench.planners import random_boxes
from workbench.model.robot import Robot
from workbench.planning.local_planner import FIRST_CHUNK, CheckedSegments

from .worlds import CheckedWorld


@pytest.fixture(scope="module")
def boxes() -> CheckedWorld:
    return CheckedWorld(Robot.load("kr16"), random_boxes(12, np.random.default_rng(8)))


def _sweep(world: CheckedWorld, q0: np.ndarray, q1: np.ndarray) -> tuple[np.ndarray, float]:
    points = world.space.line(q0, q1)
    valid = world.reference.is_valid_batch(points)
    first = int(np.argmin(valid)) if not valid.all() else -1
    if first < 0:
        return q1, 1.0
    if first == 0:
        return q0, 0.0
    return points[first - 1], first / len(points)


def test_farthest_free_is_one_sweep_over_the_line(boxes):
    rng = np.random.default_rng(2)
    space = boxes.space
    starts = [q for q in rng.uniform(space.lower, space.upper, (400, space.dof)) if boxes.checker.is_valid(q)]
    kinds = set()
    for q0, q1 in zip(starts[::2], starts[1::2], strict=False):
        q_free, fraction = boxes.local_planner.farthest_free(q0, q1)
        expected, expected_fraction = _sweep(boxes, q0, q1)
        np.testing.assert_array_equal(q_free, expected)
        assert fraction == expected_fraction
        blocked_at = round(fraction * space.steps(q0, q1))
        kinds.add("free" if fraction == 1.0 else "first chunk" if blocked_at < FIRST_CHUNK else "rest")
    assert kinds == {"free", "first chunk", "rest"}


def test_free_lines_are_recorded_only_while_asked(boxes):
    rng = np.random.default_rng(4)
    space = boxes.space
    while True:     # a short free line
        q0 = rng.uniform(space.lower, space.upper)
        q1 = np.clip(q0 + rng.normal(0.0, 0.05, space.dof), space.lower, space.upper)
        if boxes.checker.is_valid(q0) and boxes.checker.is_valid(q1) and boxes.local_planner.check_motion(q0, q1):
            break
    boxes.local_planner.free_lines = recorded = CheckedSegments()
    try:
        assert boxes.local_planner.check_motion(q0, q1)
        assert boxes.local_planner.farthest_free(q1, q0)[1] == 1.0
    finally:
        boxes.local_planner.free_lines = None
    assert (q0, q1) in recorded and (q1, q0) in recorded and len(recorded) == 2
    boxes.local_planner.check_motion(q0, q1)
    assert len(recorded) == 2
