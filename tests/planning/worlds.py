"""Test worlds: a planar two-link arm (shoulder and elbow about z, links of 1.0 and 0.8 m)
and a world whose paths are re-checked independently with plain python-fcl."""

import numpy as np
import pytest

from workbench.collision.checker import CollisionChecker
from workbench.collision.reference import ReferenceChecker
from workbench.planning.local_planner import LocalPlanner
from workbench.planning.space import ConfigurationSpace

PLANAR_URDF = """<?xml version="1.0"?>
<robot name="planar2">
  <link name="base"><collision><origin xyz="0 0 -0.3"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="upper">
    <collision><origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="1.0"/></geometry></collision>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="1.0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <link name="fore">
    <collision><origin xyz="0.4 0 0"/><geometry><box size="0.8 0.08 0.08"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute">
    <origin xyz="0 0 0"/><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="0" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <origin xyz="1.0 0 0"/><parent link="upper"/><child link="fore"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="0" velocity="1"/>
  </joint>
</robot>
"""


class CheckedWorld:
    """Robot, space, checker, local planner and the python-fcl reference checker."""

    def __init__(self, robot, obstacles):
        self.robot = robot
        self.space = ConfigurationSpace(robot)
        self.checker = CollisionChecker(robot, obstacles, padding=self.space.padding)
        self.local_planner = LocalPlanner(self.space, self.checker)
        self.reference = ReferenceChecker(self.checker)

    def assert_free(self, path: np.ndarray, start: np.ndarray, end: np.ndarray) -> None:
        """The path runs from start to end and every configuration of it, densified at the
        resolution, is within the limits and free under plain python-fcl."""
        assert path.shape[1] == self.robot.dof and len(path) >= 2
        np.testing.assert_allclose(path[0], start, atol=1e-9)
        np.testing.assert_allclose(path[-1], end, atol=1e-9)
        dense = self.local_planner.densify(path)
        assert np.all(self.reference.is_valid_batch(dense)), "path collides (python-fcl reference check)"
        assert np.all(self.space.contains(dense))

    def assert_path_free(self, result, problem) -> None:
        """A result's path reaches one of the problem's goals, is free, and has the length it reports."""
        path = result.path
        assert len(path) >= 2
        goal = problem.goals[np.argmin(np.abs(problem.goals - path[-1]).sum(axis=1))]
        self.assert_free(path, problem.start, goal)
        assert result.path_length == pytest.approx(float(np.sum(self.space.distance(path[:-1], path[1:]))))
