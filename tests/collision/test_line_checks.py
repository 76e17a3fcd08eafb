"""Clearance-certified line checks (workbench.collision.line_kernels): the bounds they rest on
hold, and their answers equal plain fcl's on every point of the line."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests.conftest import random_boxes
from workbench.collision.checker import CollisionChecker, Obstacle
from workbench.collision.reference import ReferenceChecker
from workbench.collision.robot_layout import cover_spheres, shape_poses
from workbench.model.kinematics import link_reach, pair_reach
from workbench.model.robot import Robot
from workbench.model.shapes import Shape
from workbench.planning.space import ConfigurationSpace


def _inside_union(points: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    distance = np.linalg.norm(points[:, None, :] - centres[None, :, :], axis=2)
    return np.any(distance <= radii[None, :], axis=1)


@pytest.mark.parametrize("robot_name", ["panda", "kr16", "justin"])
def test_cover_spheres_contain_every_shape(robot_name):
    rng = np.random.default_rng(3)
    shapes = [s.shape for s in Robot.load(robot_name).shapes]
    shapes += [Shape("box", size=(0.6, 0.1, 0.05)), Shape("capsule", radius=0.04, length=0.5),
               Shape("cylinder", radius=0.1, length=0.03), Shape("sphere", radius=0.2)]
    for shape in shapes:
        centres, radii = cover_spheres(shape)
        if shape.kind == "mesh":         # the vertices and points of their convex hull
            v = shape.vertices
            weights = rng.dirichlet(np.ones(4), 2000)
            points = np.concatenate([v, np.einsum("nk,nkd->nd", weights, v[rng.integers(len(v), size=(2000, 4))])])
        elif shape.kind == "box":
            points = rng.uniform(-0.5, 0.5, (4000, 3)) * shape.size
            points = np.concatenate([points, np.array(np.meshgrid(*[[-0.5, 0.5]] * 3)).reshape(3, -1).T * shape.size])
        else:                           # on the surface: the far side of the round shapes
            direction = rng.normal(size=(4000, 3))
            direction /= np.linalg.norm(direction, axis=1, keepdims=True)
            if shape.kind == "sphere":
                points = shape.radius * direction
            else:
                h = shape.length / 2
                radial = shape.radius * direction[:, :2] / np.linalg.norm(direction[:, :2], axis=1, keepdims=True)
                z = rng.uniform(-h, h, 4000)
                points = np.column_stack([radial, z])
                if shape.kind == "capsule":
                    points = np.concatenate([points, shape.radius * direction + [0, 0, h]])
        assert _inside_union(points, centres, radii).all(), shape.kind


@pytest.mark.parametrize("robot_name", ["panda", "justin"])
def test_link_reach_bounds_how_far_points_move(robot_name):
    robot = Robot.load(robot_name)
    reach = link_reach(robot)
    rng = np.random.default_rng(5)
    link_of = [robot.link_index[s.link] for s in robot.shapes]
    corners = _corners(robot)
    for _ in range(30):
        q = rng.uniform(robot.lower, robot.upper)
        q2 = np.clip(q + rng.normal(0, 0.05, robot.dof), robot.lower, robot.upper)
        bound = np.abs(q2 - q) @ reach
        for k, (pose, pose2) in enumerate(zip(shape_poses(robot, q, np.eye(4)), shape_poses(robot, q2, np.eye(4)), strict=True)):
            p = corners[k] @ pose[:3, :3].T + pose[:3, 3]
            p2 = corners[k] @ pose2[:3, :3].T + pose2[:3, 3]
            assert np.linalg.norm(p2 - p, axis=1).max() <= bound[link_of[k]] + 1e-9


def _corners(robot: Robot) -> list[np.ndarray]:
    return [s.shape.vertices if s.shape.kind == "mesh" else
            np.array(np.meshgrid(*[[-1, 1]] * 3)).reshape(3, -1).T * s.shape.bounding_radius() / np.sqrt(3)
            for s in robot.shapes]


def _branch_link(robot: Robot, a: str, b: str) -> str:
    """The last link the chains from the root to a and to b share."""
    parent = {joint.child: joint.parent for joint in robot.joints.values()}

    def chain(link):
        links = [link]
        while links[-1] in parent:
            links.append(parent[links[-1]])
        return links[::-1]

    shared = [x for x, y in zip(chain(a), chain(b)) if x == y]
    return shared[-1]


@pytest.mark.parametrize("robot_name", ["panda", "justin"])
def test_pair_reach_bounds_how_far_points_move_relative_to_each_other(robot_name):
    """Measured in the frame of the link where the two chains part (distances between the
    two links' points are those of this frame), no point pair moves by more than the bound;
    on Justin, whose torso bend drives two mimic joints, that includes the motions that
    bend the torso."""
    robot = Robot.load(robot_name)
    checker = CollisionChecker(robot)
    pairs = checker.self_pairs[::3]
    link_of = np.array([robot.link_index[s.link] for s in robot.shapes])
    bound_of = pair_reach(robot, link_of[pairs[:, 0]], link_of[pairs[:, 1]])
    corners = _corners(robot)
    rng = np.random.default_rng(11)
    for _ in range(20):
        q = rng.uniform(robot.lower, robot.upper)
        q2 = np.clip(q + rng.normal(0, 0.05, robot.dof), robot.lower, robot.upper)
        bound = np.abs(q2 - q) @ bound_of
        frames = [robot.fk(x[None], np.eye(4))[0] for x in (q, q2)]
        shapes = [shape_poses(robot, x, np.eye(4)) for x in (q, q2)]
        for k, (i, j) in enumerate(pairs):
            c = robot.link_index[_branch_link(robot, robot.shapes[i].link, robot.shapes[j].link)]
            relative = []
            for frame, poses in zip(frames, shapes, strict=True):
                to_c = np.linalg.inv(frame[c])
                pa = corners[i] @ (to_c @ poses[i])[:3, :3].T + (to_c @ poses[i])[:3, 3]
                pb = corners[j] @ (to_c @ poses[j])[:3, :3].T + (to_c @ poses[j])[:3, 3]
                relative.append(pa[:, None, :] - pb[None, :, :])
            assert np.linalg.norm(relative[1] - relative[0], axis=2).max() <= bound[k] + 1e-9


def test_pair_reach_leaves_out_joints_that_move_both_links():
    """Justin: bending the torso (which drives two mimic joints of the torso) moves neither
    the right palm against its thumb nor one hand against the other; the right shoulder
    moves the right hand against the left."""
    robot = Robot.load("justin")
    links = robot.link_index
    a = np.array([links["right_hand"], links["right_hand"]])
    b = np.array([links["right_thumb_proximal"], links["left_hand"]])
    reach = pair_reach(robot, a, b)
    bend, shoulder = robot.joint_index["torso_bend"], robot.joint_index["right_arm_1"]
    assert reach[bend].tolist() == [0.0, 0.0]
    assert reach[shoulder, 0] == 0.0 and reach[shoulder, 1] > 0.3
    assert link_reach(robot)[bend, links["right_hand"]] > 0.5


def _world(robot_name: str, boxes: int, seed: int):
    robot = Robot.load(robot_name)
    space = ConfigurationSpace(robot)
    obstacles = random_boxes(boxes, seed)
    obstacles.append(Obstacle.cylinder("post", 0.08, 1.2, np.array([0.5, -0.4, 0.6]),
                                       Rotation.from_euler("xy", [0.3, 0.2]).as_matrix()))
    checker = CollisionChecker(robot, obstacles, padding=space.padding)
    return robot, space, checker


def _lines(robot, space, checker, count: int, seed: int, spread: float):
    rng = np.random.default_rng(seed)
    starts = rng.uniform(robot.lower, robot.upper, (20 * count, robot.dof))
    starts = starts[checker.is_valid_batch(starts)][:count]
    ends = np.clip(starts + rng.normal(0, spread, starts.shape), robot.lower, robot.upper)
    return starts, ends, np.array([space.steps(a, b) for a, b in zip(starts, ends, strict=True)])


@pytest.mark.parametrize(("robot_name", "lines", "spread"), [("kr16", 40, 0.4), ("panda", 30, 0.3), ("justin", 12, 0.1)])
def test_line_checks_equal_plain_fcl_on_every_point(robot_name, lines, spread):
    robot, space, checker = _world(robot_name, 20, seed=11)
    reference = ReferenceChecker(checker)
    A, B, steps = _lines(robot, space, checker, lines, seed=2, spread=spread)
    before = checker.counter.configurations
    sweep = checker.check_lines(A, B, steps, sweep=True)
    bisect = checker.check_lines(A, B, steps)
    counted = checker.counter.configurations - before
    first = []
    for a, b in zip(A, B, strict=True):
        valid = reference.is_valid_batch(space.line(a, b))
        first.append(int(np.argmin(valid)) + 1 if not valid.all() else -1)
    first = np.array(first)
    assert 0 < (first < 0).sum() < len(first)            # free and blocked lines both
    np.testing.assert_array_equal(sweep, first)          # the first invalid point itself
    np.testing.assert_array_equal(bisect >= 0, first >= 0)
    for k in np.flatnonzero(bisect >= 0):                 # the point it names is invalid
        assert not reference.is_valid(space.line(A[k], B[k])[bisect[k] - 1])
    assert counted < 2 * steps.sum()                      # points proven free by clearance are not checked


def test_line_checks_need_a_world_without_voxels():
    robot, _, checker = _world("kr16", 3, seed=1)
    assert checker.checks_lines
    checker.set_voxels(np.zeros(3), 0.1, np.zeros((4, 4, 4), dtype=np.uint8))
    assert not checker.checks_lines
    q = robot.home()[None, :]
    with pytest.raises(ValueError, match="voxel"):
        checker.check_lines(q, q, np.array([1]))
    checker.clear_voxels()
    with pytest.raises(ValueError, match="step count"):
        checker.check_lines(q, q, np.array([0]))


def test_line_checks_keep_what_the_joints_a_line_leaves_alone_proved():
    """Justin's lines that move only the torso and the right arm (as on the grasp scenes) leave
    the right hand's own pairs as they were: the kernel keeps what the point checked before
    proved for them, and only for them. In one call, lines whose hands collide with themselves
    alternate with lines whose hands are free (the fingers differ from line to line); every
    answer equals plain fcl's on every point."""
    robot = Robot.load("justin")
    space = ConfigurationSpace(robot)
    checker = CollisionChecker(robot, [], padding=space.padding)
    reference = ReferenceChecker(checker)
    names = list(robot.joint_names)
    fingers = [names.index(n) for n in names if n.startswith("right_") and not n.startswith("right_arm")]
    moving = [names.index(n) for n in ("torso_yaw", "torso_bend", *[f"right_arm_{i}" for i in range(1, 8)])]
    rng = np.random.default_rng(8)
    hands = np.tile(np.clip(robot.home(), robot.lower, robot.upper), (600, 1))
    hands[:, fingers] = rng.uniform(robot.lower[fingers], robot.upper[fingers], (600, len(fingers)))
    valid = reference.is_valid_batch(hands)
    free, colliding = hands[valid][:8], hands[~valid][:8]
    assert len(free) == len(colliding) == 8
    starts = np.empty((16, robot.dof))
    starts[0::2], starts[1::2] = free, colliding
    ends = starts.copy()
    ends[:, moving] = np.clip(starts[:, moving] + rng.normal(0, 0.15, (16, len(moving))), robot.lower[moving],
                              robot.upper[moving])
    steps = np.array([space.steps(a, b) for a, b in zip(starts, ends, strict=True)])
    first = []
    for a, b in zip(starts, ends, strict=True):
        point_valid = reference.is_valid_batch(space.line(a, b))
        first.append(int(np.argmin(point_valid)) + 1 if not point_valid.all() else -1)
    first = np.array(first)
    assert (first[1::2] == 1).all() and (first[0::2] < 0).any()   # the colliding hands block at once
    np.testing.assert_array_equal(checker.check_lines(starts, ends, steps, sweep=True), first)
    np.testing.assert_array_equal(checker.check_lines(starts, ends, steps) >= 0, first >= 0)
