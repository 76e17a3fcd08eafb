"""Corner blends leave the validated lines, so they are checked like them: at the resolution,
with the planner's checker; one in collision is halved, then dropped (the trajectory stops at
that corner). Tested on the planar two-link arm with a checker whose obstacle is a region of
C-space, so the tests say exactly which configurations collide."""

from __future__ import annotations

import numpy as np
import pytest

from tests.planning.worlds import PLANAR_URDF
from workbench.model.robot import Robot
from workbench.planning.space import ConfigurationSpace
from workbench.trajectory.blending import SHRINKS, blend_points, choose_blends, merge_collinear

CORNER_PATH = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])   # a right angle at (1, 0)


@pytest.fixture(scope="module")
def space(tmp_path_factory):
    path = tmp_path_factory.mktemp("planar") / "planar2.urdf"
    path.write_text(PLANAR_URDF)
    return ConfigurationSpace(Robot.from_urdf(path), resolution=0.5)


class RegionChecker:
    """Configurations where ``collides(points)`` collide; records every batch it is asked about."""

    def __init__(self, collides):
        self.collides, self.batches = collides, []

    def first_invalid(self, points):
        self.batches.append(np.array(points))
        inside = np.flatnonzero(self.collides(points))
        return int(inside[0]) if len(inside) else -1


class DiskChecker(RegionChecker):
    """Configurations within ``radius`` of ``centre`` (joint space) collide."""

    def __init__(self, centre, radius):
        self.centre, self.radius = np.asarray(centre, dtype=float), radius
        super().__init__(lambda points: np.linalg.norm(points - self.centre, axis=1) < self.radius)


def deviation_for(space, radius):
    """max_deviation (metres) whose blend radius at CORNER_PATH's corner is ``radius``."""
    turn = space.distance(np.array([0.0, 1.0]), np.array([1.0, 0.0]))
    return 3.0 * radius * turn / 16.0 * space.metric_unit


def test_a_free_corner_gets_the_radius_its_deviation_allows(space):
    checker = DiskChecker([5.0, 5.0], 0.1)
    blends = choose_blends(CORNER_PATH, space, checker, deviation_for(space, 0.3))
    assert blends.radii[1] == pytest.approx(0.3) and blends.radii[0] == blends.radii[2] == 0.0
    assert blends.shrunk == 0 and list(blends.stops) == [0, 2]


def test_the_radius_is_at_most_half_of_either_segment(space):
    blends = choose_blends(CORNER_PATH, space, DiskChecker([5.0, 5.0], 0.1), 1e3)
    assert blends.radii[1] == pytest.approx(0.5)


def test_a_blend_in_collision_is_halved_until_it_is_free(space):
    # on the corner's inner side: the full blend (radius 0.4, closest to the corner at
    # (0.925, 0.075)) cuts through it, the halved one (at (0.9625, 0.0375)) passes it
    checker = DiskChecker([0.93, 0.07], 0.02)
    blends = choose_blends(CORNER_PATH, space, checker, deviation_for(space, 0.4))
    assert 0 < blends.radii[1] < 0.4 and blends.shrunk >= 1
    free = blend_points(CORNER_PATH[1], np.array([1.0, 0.0]), np.array([0.0, 1.0]), blends.radii[1], space)
    assert np.all(np.linalg.norm(free - checker.centre, axis=1) >= checker.radius)


def test_a_corner_that_cannot_be_blended_free_is_a_stop(space):
    # everything strictly inside the corner collides (the lines are on its edges): every blend does
    checker = RegionChecker(lambda points: (points[:, 0] < 1.0 - 1e-12) & (points[:, 1] > 1e-12))
    blends = choose_blends(CORNER_PATH, space, checker, deviation_for(space, 0.4))
    assert blends.radii[1] == 0.0 and blends.dropped == [1] and blends.shrunk == SHRINKS
    assert list(blends.stops) == [0, 1, 2] and len(checker.batches) == SHRINKS + 1


def test_every_blend_configuration_is_checked_at_the_resolution(space):
    checker = DiskChecker([5.0, 5.0], 0.1)
    choose_blends(CORNER_PATH, space, checker, deviation_for(space, 0.5))
    (points,) = checker.batches
    assert np.max(space.distance(points[1:], points[:-1])) <= space.resolution + 1e-12
    np.testing.assert_allclose(points[0], [0.5, 0.0])
    np.testing.assert_allclose(points[-1], [1.0, 0.5])


def test_no_blend_without_deviation_or_where_the_path_turns_back(space):
    checker = DiskChecker([5.0, 5.0], 0.1)
    assert np.all(choose_blends(CORNER_PATH, space, checker, 0.0).radii == 0)
    back = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1e-4]])
    assert np.all(choose_blends(back, space, checker, 1.0).radii == 0) and not checker.batches


def test_repeated_and_collinear_middle_waypoints_are_dropped():
    path = np.array([[0, 0], [0, 0], [1, 0], [2, 0], [2, 1], [2, 1], [2, 3.0]])
    merged, fixed = merge_collinear(path)
    np.testing.assert_array_equal(merged, [[0, 0], [2, 0], [2, 3.0]])
    assert list(fixed) == [True, False, True]
    merged, _ = merge_collinear(np.array([[0, 0], [1, 0], [0.5, 0.0]]))
    np.testing.assert_array_equal(merged, [[0, 0], [1, 0], [0.5, 0]])   # turning back is a corner


def test_fixed_waypoints_are_kept_and_never_blended(space):
    path = np.array([[0, 0], [0.5, 0], [1, 0], [1, 1.0]])
    merged, fixed = merge_collinear(path, np.array([False, True, False, False]))
    np.testing.assert_array_equal(merged, path)
    checker = DiskChecker([5.0, 5.0], 0.1)
    blends = choose_blends(merged, space, checker, 1.0, fixed)
    assert blends.radii[1] == 0.0 and blends.radii[2] > 0.0 and list(blends.stops) == [0, 1, 3]
