"""The Justin-like humanoid: joint numbering, presets and coupled joints (docs/scenes.md#robots)."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.collision.checker import CollisionChecker


def test_numbering_follows_the_study(justin):
    names = justin.joint_names
    assert justin.dof == 43
    assert names[0:2] == ["base_x", "base_y"] and names[42] == "base_yaw"
    assert names[2:4] == ["torso_yaw", "torso_bend"]
    assert names[4:11] == [f"right_arm_{i}" for i in range(1, 8)]
    assert names[11:18] == [f"left_arm_{i}" for i in range(1, 8)]
    assert all(n.startswith("right_") for n in names[18:30]) and all(n.startswith("left_") for n in names[30:42])
    assert set(justin.locked_joints) == {"head_pan", "head_tilt"}


def test_presets_have_the_study_sizes(justin):
    sizes = [len(justin.groups[p]) for p in justin.presets]
    assert sizes == [43, 19, 14, 12, 7]


def test_fingertips_follow_at_half_the_angle(justin):
    q = justin.configuration({"right_index_flex2": 0.8})
    poses = justin.fk_reference(q)
    middle, distal = justin.joints["right_index_flex2"].child, justin.joints["right_index_flex3"].child
    zero = justin.fk_reference(justin.home())
    relative = np.linalg.inv(poses[middle]) @ poses[distal]
    relative_zero = np.linalg.inv(zero[middle]) @ zero[distal]
    turn = relative_zero[:3, :3].T @ relative[:3, :3]
    assert np.degrees(np.arccos((np.trace(turn) - 1) / 2)) == pytest.approx(np.degrees(0.4), abs=1e-9)


def test_torso_bend_keeps_the_chest_upright(justin):
    q = justin.configuration({"torso_bend": 0.9})
    chest = justin.fk_reference(q)["chest"]
    np.testing.assert_allclose(chest[:3, :3], np.eye(3), atol=1e-12)


def test_named_poses_are_collision_free(justin):
    checker = CollisionChecker(justin, [])
    for name in ("zero", "right_arm_forward"):
        assert checker.is_valid(justin.named_configurations[name]), name
