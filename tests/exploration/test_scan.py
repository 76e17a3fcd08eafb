"""Scan trajectories: poses, IK per pose with skipped poses and their reasons, planned joins."""

import numpy as np
import pytest

from workbench.collision.checker import Obstacle
from workbench.collision.reference import ReferenceChecker
from workbench.exploration.scan import point_inside_own_body, run_scan, scan_poses, scan_trajectory, sensor_target
from workbench.model.ik import solve_ik
from workbench.scenes.files import load_scene
from workbench.scenes.world import build_world


def test_meander_matches_the_scene_files():
    trajectory = load_scene("kr16_cell_pillar_scan").extensions["scan_trajectory"]
    assert scan_trajectory() == trajectory
    poses = scan_poses(trajectory)
    assert poses.shape == (153, 3)
    assert poses[0].tolist() == [1.2, 1.0, 1.8] and poses[16].tolist() == [1.2, -1.0, 1.8]
    assert poses[17].tolist() == [1.2, -1.0, 1.6]   # the meander turns


def test_polyline_poses_keep_corners_and_spacing():
    poses = scan_poses({"polyline": [[1, 0, 1], [1, 0.5, 1], [1, 0.5, 0.7]], "spacing": 0.1})
    assert len(poses) == 1 + 5 + 3
    assert np.allclose(poses[5], [1, 0.5, 1]) and np.allclose(poses[-1], [1, 0.5, 0.7])
    assert np.all(np.linalg.norm(np.diff(poses, axis=0), axis=1) <= 0.1 + 1e-12)
    with pytest.raises(ValueError, match="polyline"):
        scan_poses({"polyline": [[1, 0, 1]]})


@pytest.fixture(scope="module")
def blocked_line():
    """A line of 9 poses in the empty cell; a box swallows poses 3..5 (the sensor cannot be
    there), and a tenth pose 3 m away is out of reach."""
    scene = load_scene("kr16_cell_empty")
    base = build_world(scene)
    box = Obstacle.box("blocker", (0.3, 0.14, 0.3), (1.2, 0.0, 1.4))
    world = build_world(scene, obstacles=base.checker.obstacles() + [box])
    line = [[1.2, y, 1.4] for y in np.linspace(0.5, -0.5, 9)] + [[3.5, 0.0, 1.4]]
    trajectory = {"lines": [{"from": a, "to": a} for a in line], "poses_per_line": 1}
    return world, trajectory, run_scan(world, trajectory, seed=0)


def test_skipped_poses_are_those_in_collision_or_out_of_reach(blocked_line):
    world, _, result = blocked_line
    reasons = [p.reason for p in result.poses]
    assert reasons == ["reachable"] * 3 + ["in collision"] * 3 + ["reachable"] * 3 + ["out of reach"]
    robot = world.robot
    tool = robot.link_index["tool0"]
    for pose in result.poses:
        if pose.reason == "reachable":   # the sensor is there, level, facing the wall, and the robot free
            frame = robot.fk(pose.configuration[None, :], world.base_pose)[0, tool]
            assert np.linalg.norm(frame[:3, 3] - pose.position) < 3e-3
            assert abs(frame[2, 0]) < 3e-3 and frame[0, 0] > 0.5
            assert world.checker.is_valid(pose.configuration)
        elif pose.reason == "in collision":  # reachable without the collision test
            found = solve_ik(robot, sensor_target(pose.position), world.configuration("home"), "arm",
                             base_pose=world.base_pose, attempts=20)
            assert found.ok and not world.checker.is_valid(found.configuration)


def test_scan_path_is_collision_free_and_passes_every_reached_pose(blocked_line):
    world, _, result = blocked_line
    assert all(s.status == "success" for s in result.segments)
    path = result.path
    assert np.allclose(path[0], world.configuration(world.scene.start))
    assert np.allclose(path[-1], world.configuration(world.scene.goal))
    reached = [p.configuration for p in result.poses if p.reason == "reachable"]
    assert len(result.stops) == len(reached)
    for row, q in zip(result.stops, reached):
        assert np.allclose(path[row], q)
    dense = world.local.densify(path)
    assert ReferenceChecker(world.checker).is_valid_batch(dense).all()
    assert result.path_length == pytest.approx(sum(s.length for s in result.segments))


def test_sensor_point_inside_the_head_lets_obstacles_skip_ik():
    robot = build_world(load_scene("kr16_cell_empty")).robot
    assert point_inside_own_body(robot, "tool0", (0.0, 0.0, 0.0))      # the head's centre
    assert not point_inside_own_body(robot, "tool0", (0.2, 0.0, 0.0))  # in front of the head
