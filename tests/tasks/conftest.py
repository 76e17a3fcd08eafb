"""Small worlds for task planning: a planar two-link arm and the KR16 among boxes."""

from __future__ import annotations

import pytest
from planning.worlds import PLANAR_URDF, CheckedWorld

from workbench.collision.obstacles import Obstacle
from workbench.model.robot import Robot


@pytest.fixture(scope="session")
def planar(tmp_path_factory) -> CheckedWorld:
    path = tmp_path_factory.mktemp("planar") / "planar2.urdf"
    path.write_text(PLANAR_URDF)
    # a post at 90 degrees and a block at -45 degrees
    return CheckedWorld(Robot.from_urdf(path), [Obstacle.box("post", (0.4, 0.4, 0.5), (0.0, 1.45, 0.0)),
                                        Obstacle.box("low", (0.4, 0.4, 0.5), (1.45, -0.9, 0.0))])


@pytest.fixture(scope="session")
def kr16() -> CheckedWorld:
    return CheckedWorld(Robot.load("kr16"), [Obstacle.box("pillar", (0.25, 0.25, 2.0), (1.0, 0.0, 1.0)),
                                      Obstacle.box("table", (0.8, 0.6, 0.1), (0.9, 0.9, 0.6)),
                                      Obstacle.box("block", (0.3, 0.3, 0.3), (0.0, 1.1, 1.6))])
