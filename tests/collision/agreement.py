"""Shared by the collision tests: random and near-contact samples, and the check that a
checker gives another's (plain fcl's) answers on them."""

from __future__ import annotations

import numpy as np

from tests.conftest import boundary_configurations


def random_and_near(reference, robot, count: int, near: int, seed: int, near_seed: int) -> list[np.ndarray]:
    """``count`` uniform configurations and ``near`` ones on both sides of ``reference``'s
    free/colliding boundary."""
    random = np.random.default_rng(seed).uniform(robot.lower, robot.upper, (count, robot.dof))
    return [random, boundary_configurations(reference.is_valid, robot.lower, robot.upper, near, seed=near_seed)]


def assert_same_answers(checker, reference, Q: np.ndarray, single: int = 0) -> np.ndarray:
    """``checker`` answers as ``reference`` on the batch (and on its first ``single``
    configurations one by one); returns the expected answers."""
    expected = reference.is_valid_batch(Q)
    np.testing.assert_array_equal(checker.is_valid_batch(Q), expected)
    np.testing.assert_array_equal([checker.is_valid(q) for q in Q[:single]], expected[:single])
    return expected
