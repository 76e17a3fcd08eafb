"""The collision world refuses non-finite or absurd geometry itself, a second line of defence
behind the file checks: a robot changed after loading, or an obstacle made in code, cannot
switch checking off with a NaN or overflow the kernels with a 1e38 m triangle."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tests.model.test_robot_file_numbers import one_joint_arm
from workbench.collision.checker import CollisionChecker
from workbench.collision.obstacles import MAX_WORLD_EXTENT, Obstacle
from workbench.model.robot import Robot
from workbench.model.shapes import LinkShape, Shape


@pytest.fixture
def arm(tmp_path) -> Robot:
    return Robot.from_urdf(one_joint_arm(tmp_path))


def test_the_finite_arm_builds_a_world(arm):
    CollisionChecker(arm, [Obstacle.box("wall", (0.1, 1, 1), (2, 0, 0.5))])


@pytest.mark.parametrize("shape", [Shape("box", size=(math.nan, 0.1, 0.1)), Shape("sphere", radius=0.0),
                                   Shape("cylinder", radius=0.1, length=2 * MAX_WORLD_EXTENT),
                                   Shape("mesh", vertices=np.array([[0, 0, 0], [3e38, 0, 0], [0, 3e38, 0]]),
                                         faces=np.array([[0, 1, 2]], dtype=np.int32))])
def test_a_robot_shape_that_is_not_finite_or_absurd_is_refused(arm, shape):
    arm.shapes = [LinkShape("arm", shape, np.eye(4))]
    with pytest.raises(ValueError, match="link 'arm'"):
        CollisionChecker(arm)


def test_a_joint_offset_that_is_not_finite_is_refused(arm):
    origin = np.eye(4)
    origin[0, 3] = math.nan
    arm.joints["a1"] = dataclasses.replace(arm.joints["a1"], origin=origin)
    with pytest.raises(ValueError, match="joint 'a1'.*non-finite"):
        CollisionChecker(arm)


def test_a_shape_origin_far_away_is_refused(arm):
    origin = np.eye(4)
    origin[2, 3] = 1e7
    arm.shapes = [LinkShape("arm", arm.shapes[0].shape, origin)]
    with pytest.raises(ValueError, match="beyond MAX_WORLD_EXTENT"):
        CollisionChecker(arm)


@pytest.mark.parametrize("make", [
    lambda: Obstacle.box("far", (1, 1, 1), (1e300, 0, 0)),
    lambda: Obstacle.box("huge", (1e7, 1, 1), (0, 0, 0)),
    lambda: Obstacle("sliver", Shape("mesh", vertices=np.array([[0, 0, 0], [3e38, 0, 0], [0, 3e38, 0]]),
                                     faces=np.array([[0, 1, 2]], dtype=np.int32)), np.eye(4)),
])
def test_obstacles_beyond_the_world_extent_are_refused(make):
    with pytest.raises(ValueError, match="MAX_WORLD_EXTENT"):
        make()
