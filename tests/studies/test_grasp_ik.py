"""The nearest-solution search of the IK on the study's grasp targets (docs/task_planning.md,
grasp sets): it meets the target, stays collision-free and is no farther from the start, under
the planning metric, than the first solution the plain search accepts."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.model.ik import solve_ik
from workbench.studies import scenes as S


@pytest.fixture(scope="module")
def grasp_world():
    x, y, z, radius, height = S.GRASP_CYLINDER
    return S.world_of({"name": "grasp_ik", "robot": {"urdf": "justin"}, "start": S.justin_base(),
                       "obstacles": S.GRASP_TABLE + [S.cylinder("cylinder", radius, height, (x, y, z + height / 2))],
                       "active_joints": S.GRASP_ACTIVE})


@pytest.mark.parametrize("number", [6, 11])   # two of the grasps the second screwdriver leaves usable
def test_nearest_grasp_solution_is_no_farther_than_the_first(grasp_world, number):
    world = grasp_world
    robot, start = world.robot, world.configuration(world.scene.start)
    target = S.grasp_targets()[number]
    common = {"base_pose": world.base_pose, "is_valid": world.checker.is_valid, "seed": number, "attempts": 6}
    first = solve_ik(robot, target, start, S.GRASP_ACTIVE, **common)
    nearest = solve_ik(robot, target, start, S.GRASP_ACTIVE, nearest=True, weights=world.space.unit_weights, **common)
    assert first.ok and nearest.ok and nearest.starts == 6
    assert nearest.residual <= 2e-3 and world.checker.is_valid(nearest.configuration)
    moved = np.flatnonzero(nearest.configuration != start)
    assert set(moved.tolist()) <= set(robot.indices(S.GRASP_ACTIVE).tolist())
    pose = robot.fk(nearest.configuration[None], world.base_pose)[0, robot.link_index[target.link]]
    np.testing.assert_allclose(pose[:3, :3] @ target.point + pose[:3, 3], target.position, atol=2e-3)
    assert world.space.distance(start, nearest.configuration) <= world.space.distance(start, first.configuration) + 1e-9
    again = solve_ik(robot, target, start, S.GRASP_ACTIVE, nearest=True, weights=world.space.unit_weights, **common)
    np.testing.assert_array_equal(again.configuration, nearest.configuration)


def test_weights_must_not_all_vanish_over_the_moved_joints(grasp_world):
    world = grasp_world
    start = world.configuration(world.scene.start)
    with pytest.raises(ValueError, match="weights"):
        solve_ik(world.robot, S.grasp_targets()[0], start, S.GRASP_ACTIVE, base_pose=world.base_pose, nearest=True,
                 weights=np.zeros(world.robot.dof))
