"""Inverse kinematics: reached targets are met, failures say why, other joints stay put."""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.model.ik import Target, solve_ik


def _tool_target(robot, q, link="tool0", point=(0.0, 0.0, 0.0)):
    pose = robot.fk(q[None, :])[0, robot.link_index[link]]
    return Target(link, tuple(pose[:3, :3] @ point + pose[:3, 3]), point), pose


def test_reaches_a_reachable_position_and_orientation(kr16):
    rng = np.random.default_rng(3)
    q = rng.uniform(kr16.lower, kr16.upper) * 0.5
    target, pose = _tool_target(kr16, q)
    target.axes = [((1.0, 0.0, 0.0), tuple(pose[:3, 0]), 1.0), ((0.0, 0.0, 1.0), tuple(pose[:3, 2]), 1.0)]
    result = solve_ik(kr16, target, kr16.home(), seed=1)
    assert result.ok and result.reason == "solved"
    reached = kr16.fk(result.configuration[None, :])[0, kr16.link_index["tool0"]]
    assert np.linalg.norm(reached[:3, 3] - pose[:3, 3]) < 2e-3
    assert np.abs(reached[:3, :3] - pose[:3, :3]).max() < 2e-3


def test_free_direction_components_are_not_constrained(kr16):
    target = Target("tool0", (1.2, 0.3, 1.0), axes=[((1.0, 0.0, 0.0), (math.nan, math.nan, 0.0), 1.0)])
    result = solve_ik(kr16, target, kr16.home(), seed=0)
    assert result.ok
    pose = kr16.fk(result.configuration[None, :])[0, kr16.link_index["tool0"]]
    assert abs(pose[2, 0]) < 2e-3          # tool x parallel to the floor, in any horizontal direction


def test_only_the_given_joints_move(kr16):
    base = kr16.configuration({"A1": 0.3, "A6": 1.0})
    q = base.copy()
    q[1:3] = [-1.0, 0.8]
    target, _ = _tool_target(kr16, q, "link_3")
    result = solve_ik(kr16, target, base, joints=["A2", "A3"], seed=0)
    assert result.ok
    moved = np.flatnonzero(np.abs(result.configuration - base) > 0)
    assert set(moved) <= {1, 2}


def test_failures_say_why(kr16):
    far = solve_ik(kr16, Target("tool0", (9.0, 0.0, 1.0)), kr16.home(), attempts=3)
    assert not far and far.reason == "unreachable" and far.residual > 5.0 and far.starts == 3
    rejected = solve_ik(kr16, Target("tool0", (1.2, 0.0, 1.0)), kr16.home(), attempts=3, is_valid=lambda q: False)
    assert not rejected and rejected.reason == "rejected" and rejected.residual < 2e-3


def test_deterministic_for_a_seed(kr16):
    target = Target("tool0", (0.9, -0.4, 1.3))
    a = solve_ik(kr16, target, kr16.home(), seed=5, attempts=5, is_valid=lambda q: q[0] > 0)
    b = solve_ik(kr16, target, kr16.home(), seed=5, attempts=5, is_valid=lambda q: q[0] > 0)
    np.testing.assert_array_equal(a.configuration, b.configuration)


def test_unknown_link_is_named(kr16):
    with pytest.raises(ValueError, match="no_such_link"):
        solve_ik(kr16, Target("no_such_link", (1.0, 0.0, 1.0)), kr16.home())
