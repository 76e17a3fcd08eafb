"""The layered collision world: one obstacle added, moved or removed gives exactly the
answers of a world built from scratch; non-finite numbers never switch checking off."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.conftest import random_boxes
from workbench.collision.checker import CollisionChecker, Obstacle
from workbench.collision.reference import ReferenceChecker
from workbench.model.shapes import Shape


def _pose(position, yaw=0.0):
    pose = np.eye(4)
    pose[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    pose[:3, 3] = position
    return pose


@pytest.mark.parametrize("padding", [0.0, 0.02])
def test_edits_equal_a_fresh_world(kr16, padding):
    static = random_boxes(20, seed=4)
    checker = CollisionChecker(kr16, static, padding=padding)
    movable = [Obstacle.cylinder("post", 0.08, 0.9, (0.7, 0.2, 0.8)), *random_boxes(6, seed=8)]
    movable = [movable[0], *(Obstacle(f"m{i}", o.shape, o.pose) for i, o in enumerate(movable[1:]))]
    for obstacle in movable:
        checker.add_obstacle(obstacle)
    rng = np.random.default_rng(0)
    for step in range(4):                      # move some, remove one, add it back elsewhere
        name = movable[step].name
        checker.move_obstacle(name, _pose(rng.uniform((-1, -1, 0.2), (1, 1, 1.8)), rng.uniform(0, 6)))
    removed = checker.remove_obstacle("m2")
    checker.add_obstacle(removed.moved(_pose((0.6, -0.5, 1.1))), layer="static")
    checker.move_obstacle("box3", _pose((0.8, 0.0, 1.0), 0.4))

    fresh = CollisionChecker(kr16, checker.obstacles(), padding=padding)
    reference = ReferenceChecker(checker)
    Q = rng.uniform(kr16.lower, kr16.upper, (600, kr16.dof))
    expected = reference.is_valid_batch(Q)
    np.testing.assert_array_equal(checker.is_valid_batch(Q), expected)
    np.testing.assert_array_equal(fresh.is_valid_batch(Q), expected)
    assert 0.1 < expected.mean() < 0.9
    assert [o.name for o in checker.obstacles("movable")] == ["post", "m0", "m1", "m3", "m4", "m5"]
    assert "m2" in [o.name for o in checker.obstacles("static")]


def test_moving_through_the_arm_changes_the_answer(kr16):
    checker = CollisionChecker(kr16, [Obstacle.box("wall", (0.1, 2.0, 2.0), (-1.5, 0.0, 1.0))])
    q = kr16.configuration({"A2": -1.2, "A3": 0.9})
    assert checker.is_valid(q)
    tool = kr16.fk(q[None, :])[0, kr16.link_index["link_5"], :3, 3]
    checker.add_obstacle(Obstacle.sphere("ball", 0.05, (5.0, 5.0, 5.0)))
    version = checker.version("movable")
    assert checker.is_valid(q)
    checker.move_obstacle("ball", _pose(tool))
    assert not checker.is_valid(q) and checker.version("movable") > version
    checker.remove_obstacle("ball")
    assert checker.is_valid(q)


def test_layer_errors_name_the_problem(kr16):
    checker = CollisionChecker(kr16, [Obstacle.box("wall", (0.1, 1, 1), (1.5, 0, 1))])
    with pytest.raises(ValueError, match="wall"):
        checker.add_obstacle(Obstacle.box("wall", (0.1, 0.1, 0.1), (1, 1, 1)))
    with pytest.raises(KeyError, match="nothing"):
        checker.move_obstacle("nothing", np.eye(4))
    with pytest.raises(ValueError, match="layer"):
        checker.add_obstacle(Obstacle.box("b", (0.1, 0.1, 0.1), (1, 1, 1)), layer="voxels")
    with pytest.raises(ValueError, match="wall"):
        checker.set_obstacles([Obstacle.box("wall", (0.1, 0.1, 0.1), (1, 1, 1))], layer="movable")


BAD_NUMBERS = [math.nan, math.inf, -math.inf]


@pytest.mark.parametrize("bad", BAD_NUMBERS)
def test_non_finite_obstacles_are_refused(bad):
    with pytest.raises(ValueError, match="'crate'.*size"):
        Obstacle.box("crate", (bad, 10.0, 10.0), (0.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="'crate'.*non-finite"):
        Obstacle.box("crate", (10.0, 10.0, 10.0), (0.0, bad, 1.0))
    with pytest.raises(ValueError, match="'post'.*radius"):
        Obstacle.cylinder("post", bad, 1.0, (0.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="'ball'"):
        Obstacle.sphere("ball", bad, (0.0, 0.0, 1.0))
    rotation = np.eye(3)
    rotation[0, 0] = bad
    with pytest.raises(ValueError, match="'crate'"):
        Obstacle.box("crate", (1.0, 1.0, 1.0), (0.0, 0.0, 1.0), rotation)
    mesh = Shape("mesh", vertices=np.array([[0, 0, 0], [1, 0, 0], [0, bad, 0]], dtype=float), faces=np.array([[0, 1, 2]]))
    with pytest.raises(ValueError, match="'tri'.*vertex"):
        Obstacle("tri", mesh, np.eye(4))


@pytest.mark.parametrize("bad", BAD_NUMBERS)
def test_a_nan_never_makes_a_colliding_configuration_valid(kr16, bad):
    """The failure of the report: a box around the robot with one NaN side let plans through."""
    enclosing = Obstacle.box("crate", (10.0, 10.0, 10.0), (0.0, 0.0, 1.0))
    checker = CollisionChecker(kr16, [enclosing])
    q = kr16.home()
    assert not checker.is_valid(q)
    with pytest.raises(ValueError, match="crate"):
        checker.move_obstacle("crate", _pose((0.0, bad, 1.0)))
    assert not checker.is_valid(q)                       # the refused move left the box in place
    with pytest.raises(ValueError, match="base pose"):
        CollisionChecker(kr16, [enclosing], base_pose=_pose((bad, 0.0, 0.0)))
    with pytest.raises(ValueError, match="padding"):
        CollisionChecker(kr16, [enclosing], padding=bad)
    free = CollisionChecker(kr16, [])
    broken = q.copy()
    broken[2] = bad
    assert free.is_valid(q)
    assert not free.is_valid(broken) and not free.is_valid_batch(broken[None, :])[0]
    assert free.first_invalid(np.array([q, broken, q])) == 1
    assert not ReferenceChecker(free).is_valid(broken)


def test_move_is_cheaper_than_a_rebuild(kr16):
    """Not a timing claim (see ``workbench bench world``): a move touches one obstacle's
    column only, so the other obstacles' kernel frames stay the same arrays."""
    checker = CollisionChecker(kr16, random_boxes(30, seed=2))
    frames = checker._layers.obstacle_T
    checker.move_obstacle("box7", _pose((0.5, 0.5, 1.0)))
    assert checker._layers.obstacle_T is frames
    np.testing.assert_array_equal(frames[checker._layers.slot("box7")][0], _pose((0.5, 0.5, 1.0)))
