"""Acceleration and jerk limits in a robot's groups file (MoveIt's joint_limits keys, by joint
or by group), or in MoveIt's joint_limits.yaml next to an SRDF; every number is finite and
positive, and every name known, or the robot does not load and the error names the entry."""

from __future__ import annotations

import shutil

import pytest
import yaml

from workbench.model.robot import Robot, RobotModelError
from workbench.paths import ROBOTS_DIR


def lwr_with_limits(tmp_path, section) -> Robot:
    shutil.copy(ROBOTS_DIR / "lwr" / "lwr.urdf", tmp_path / "lwr.urdf")
    meta = yaml.safe_load((ROBOTS_DIR / "lwr" / "lwr.yaml").read_text())
    meta["joint_limits"] = section
    (tmp_path / "lwr.yaml").write_text(yaml.safe_dump(meta, sort_keys=False))
    return Robot.from_urdf(tmp_path / "lwr.urdf")


def test_groups_first_then_joints(tmp_path):
    robot = lwr_with_limits(tmp_path, {"a2": {"max_acceleration": 9.0}, "arm": {"max_acceleration": 4.0,
                                                                                "max_jerk": 40.0}})
    assert robot.motion_limits["a2"] == {"acceleration": 9.0, "jerk": 40.0}
    assert robot.motion_limits["a1"] == {"acceleration": 4.0, "jerk": 40.0}


def test_moveit_switches_leave_a_limit_out_and_max_velocity_lowers_the_urdfs(tmp_path):
    robot = lwr_with_limits(tmp_path, {"a1": {"has_acceleration_limits": False, "max_acceleration": 3.0,
                                              "max_velocity": 0.5}})
    assert robot.motion_limits["a1"] == {"velocity": 0.5}
    assert robot.joints["a1"].velocity == pytest.approx(1.9634954)


@pytest.mark.parametrize("section, named", [
    ({"a1": {"max_acceleration": float("nan")}}, "joint_limits.a1.max_acceleration"),
    ({"a1": {"max_acceleration": 0}}, "joint_limits.a1.max_acceleration"),
    ({"a1": {"max_jerk": -5.0}}, "joint_limits.a1.max_jerk"),
    ({"a1": {"max_acceleration": True}}, "joint_limits.a1.max_acceleration"),
    ({"a1": {"max_acceleration": "fast"}}, "joint_limits.a1.max_acceleration"),
    ({"a9": {"max_acceleration": 1.0}}, "unknown joint(s) or group(s) ['a9']"),
    ({"a1": {"max_accel": 1.0}}, "unknown key(s) ['max_accel']"),
    ({"a1": 5.0}, "joint_limits.a1"),
    ([1, 2], "must map joint or group names"),
])
def test_a_bad_entry_is_refused_naming_it(tmp_path, section, named):
    with pytest.raises(RobotModelError) as refused:
        lwr_with_limits(tmp_path, section)
    assert named in str(refused.value) and "lwr.urdf" in str(refused.value)


def test_an_srdf_robot_reads_moveits_joint_limits_yaml():
    panda = Robot.load("panda")
    assert panda.motion_limits["panda_joint2"] == {"acceleration": 7.5, "jerk": 3750.0}


def test_a_urdf_velocity_that_is_not_a_positive_number_is_refused(tmp_path):
    text = (ROBOTS_DIR / "lwr" / "lwr.urdf").read_text().replace('velocity="1.9634954"', 'velocity="nan"', 1)
    (tmp_path / "lwr.urdf").write_text(text)
    shutil.copy(ROBOTS_DIR / "lwr" / "lwr.yaml", tmp_path / "lwr.yaml")
    with pytest.raises(RobotModelError, match="<limit velocity>"):
        Robot.from_urdf(tmp_path / "lwr.urdf")
