"""Where a newly opened scene is looked at from (workbench/gui/camera.py): the preferred view
where nothing is in the way, round the robot where an obstacle hides it from there."""

from __future__ import annotations

import numpy as np

import workbench
from workbench.gui.camera import PREFERRED, blocked, obstacle_boxes, robot_points, view
from workbench.scenes.world import build_world


def links_and_boxes(scene_id: str) -> tuple[np.ndarray, np.ndarray]:
    scene = workbench.load_scene(scene_id)
    world = build_world(scene)
    points = robot_points(world.robot, world.configuration(scene.start, "start"), world.base_pose)
    return points, obstacle_boxes(scene, scene.folder)


def test_an_open_cell_is_seen_from_the_preferred_side():
    points, boxes = links_and_boxes("kr16_cell_pillar")
    position, look_at = view(points, boxes)
    direction = (position - look_at) / np.linalg.norm(position - look_at)
    np.testing.assert_allclose(direction, PREFERRED / np.linalg.norm(PREFERRED), atol=1e-9)
    assert blocked(position, points, boxes) == 0


def test_a_wall_behind_the_robot_sends_the_camera_round_it():
    """justin_wall_0.5: the wall stands between the preferred view and every link of Justin."""
    points, boxes = links_and_boxes("justin_wall_0.5")
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    preferred = centre + PREFERRED * np.linalg.norm(view(points, boxes)[0] - centre) / np.linalg.norm(PREFERRED)
    assert blocked(preferred, points, boxes) == len(points)
    position, look_at = view(points, boxes)
    np.testing.assert_allclose(look_at, centre)
    assert blocked(position, points, boxes) == 0


def test_no_obstacles_no_blocking():
    points = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 1.5]])
    position, look_at = view(points, np.zeros((0, 2, 3)))
    assert blocked(position, points, np.zeros((0, 2, 3))) == 0
    np.testing.assert_allclose(look_at, [0.0, 0.0, 1.0])
