"""Small worlds for task planning: a planar two-link arm and the KR16 among boxes."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.collision.checker import CollisionChecker
from workbench.collision.obstacles import Obstacle
from workbench.collision.reference import ReferenceChecker
from workbench.model.robot import Robot
from workbench.planning.local_planner import LocalPlanner
from workbench.planning.space import ConfigurationSpace
from planning.planar import PLANAR_URDF



class Bench:
    """Robot, space, checker and an independent python-fcl re-check of paths."""

    def __init__(self, robot: Robot, obstacles: list[Obstacle]):
        self.robot = robot
        self.space = ConfigurationSpace(robot)
        self.checker = CollisionChecker(robot, obstacles, padding=self.space.padding)
        self.local = LocalPlanner(self.space, self.checker)
        self.reference = ReferenceChecker(self.checker)

    def assert_free(self, path: np.ndarray, start: np.ndarray, end: np.ndarray) -> None:
        """The path runs from start to end and every configuration of it, densified at the
        resolution, is free under plain python-fcl."""
        assert len(path) >= 2
        np.testing.assert_allclose(path[0], start, atol=1e-9)
        np.testing.assert_allclose(path[-1], end, atol=1e-9)
        dense = self.local.densify(path)
        assert np.all(self.reference.is_valid_batch(dense)), "path collides (python-fcl reference check)"
        assert np.all(self.space.contains(dense))


@pytest.fixture(scope="session")
def planar(tmp_path_factory) -> Bench:
    path = tmp_path_factory.mktemp("planar") / "planar2.urdf"
    path.write_text(PLANAR_URDF)
    # a post at 90 degrees and a block at -45 degrees
    return Bench(Robot.from_urdf(path), [Obstacle.box("post", (0.4, 0.4, 0.5), (0.0, 1.45, 0.0)),
                                        Obstacle.box("low", (0.4, 0.4, 0.5), (1.45, -0.9, 0.0))])


@pytest.fixture(scope="session")
def kr16() -> Bench:
    return Bench(Robot.load("kr16"), [Obstacle.box("pillar", (0.25, 0.25, 2.0), (1.0, 0.0, 1.0)),
                                      Obstacle.box("table", (0.8, 0.6, 0.1), (0.9, 0.9, 0.6)),
                                      Obstacle.box("block", (0.3, 0.3, 0.3), (0.0, 1.1, 1.6))])
