"""Preparing the collision kernels (:mod:`workbench.compiled`): each step calls its entry
kernels through the checker's own code paths, on a three-link arm among two obstacles, so
that they are compiled (cold cache) or loaded (warm) for the argument types every robot and
world passes. The kernels' types do not depend on the robot: one preparation serves all.
"""

from __future__ import annotations

import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from workbench.collision.acm import count_self_contacts
from workbench.collision.checker import CollisionChecker, Obstacle
from workbench.compiled import preparation_step
from workbench.model.robot import Robot

_ARM_URDF = """<?xml version="1.0"?>
<robot name="preparation_arm">
  <link name="base"><collision><geometry><box size="0.3 0.3 0.2"/></geometry></collision></link>
  <link name="upper"><collision><origin xyz="0 0 0.3"/><geometry><cylinder radius="0.05" length="0.5"/></geometry></collision></link>
  <link name="tool"><collision><geometry><sphere radius="0.06"/></geometry></collision></link>
  <joint name="turn" type="revolute"><parent link="base"/><child link="upper"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="bend" type="revolute"><parent link="upper"/><child link="tool"/><origin xyz="0 0 0.6"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>
"""


@lru_cache(maxsize=1)
def _arm() -> Robot:
    with tempfile.TemporaryDirectory(prefix="workbench-preparation-") as folder:
        path = Path(folder) / "preparation_arm.urdf"
        path.write_text(_ARM_URDF)
        return Robot.from_urdf(path)


@lru_cache(maxsize=1)
def _checker() -> CollisionChecker:
    obstacles = [Obstacle.box("box", np.array([0.2, 0.2, 0.2]), np.array([0.6, 0.0, 0.5]), np.eye(3)),
                 Obstacle.cylinder("post", 0.05, 1.0, np.array([-0.6, 0.0, 0.5]), np.eye(3))]
    return CollisionChecker(_arm(), obstacles, self_collision=False)


def _configurations(count: int) -> np.ndarray:
    robot = _arm()
    return np.ascontiguousarray(np.linspace(robot.lower, robot.upper, count))


@preparation_step("allowed collisions", order=20, serves="sampling which link pairs never touch")
def _prepare_allowed_collisions() -> None:
    count_self_contacts(_arm(), np.array([[0, 2]], dtype=np.int64), _configurations(4))


@preparation_step("batch checks", order=30, serves="checking configurations")
def _prepare_batch_checks() -> None:
    checker = _checker()
    checker.is_valid_batch(_configurations(8))
    checker.undecided_pairs(_configurations(1)[0])
    checker.counter.reset()


@preparation_step("line checks", order=40, serves="checking straight lines")
def _prepare_line_checks() -> None:
    checker = _checker()
    Q = _configurations(4)
    checker.check_lines(Q[:2], Q[2:], np.array([8, 8], dtype=np.int64), sweep=True)
    checker.counter.reset()
    checker.reset_line_ledgers()


@preparation_step("voxel checks", order=70, serves="checking configurations in a voxel map")
def _prepare_voxel_checks() -> None:
    checker = CollisionChecker(_arm(), self_collision=False)
    states = np.ones((8, 8, 8), dtype=np.uint8)
    states[0] = 2
    checker.set_voxels(np.array([-1.0, -1.0, 0.0]), 0.25, states)
    checker.is_valid_batch(_configurations(8))
    checker.undecided_pairs(_configurations(1)[0])
