"""Numbers of a robot's groups file (and the URDF's joint limits) are finite and within their
bounds, checked when the robot loads: a NaN would pass every later comparison."""

from __future__ import annotations

import shutil

import pytest
import yaml

from workbench.model.robot import Robot, RobotModelError
from workbench.paths import ROBOTS_DIR


def lwr_with(tmp_path, **changes) -> Robot:
    """The LWR with its groups file changed (a value of None removes the key)."""
    shutil.copy(ROBOTS_DIR / "lwr" / "lwr.urdf", tmp_path / "lwr.urdf")
    meta = yaml.safe_load((ROBOTS_DIR / "lwr" / "lwr.yaml").read_text())
    meta.update(changes)
    (tmp_path / "lwr.yaml").write_text(yaml.safe_dump(meta))
    return Robot.from_urdf(tmp_path / "lwr.urdf")


def test_the_unchanged_groups_file_loads(tmp_path):
    robot = lwr_with(tmp_path)
    assert robot.metric_unit == 0.01 and robot.resolution == 1.0


@pytest.mark.parametrize("changes, named", [
    ({"metric_unit": float("nan")}, "metric_unit"),
    ({"metric_unit": 0.0}, "metric_unit"),
    ({"metric_unit": "1 cm"}, "metric_unit"),
    ({"resolution": float("inf")}, "resolution"),
    ({"resolution": -1.0}, "resolution"),
    ({"weights": {"a1": float("nan")}}, "weight of joint 'a1'"),
    ({"weights": {"a1": -0.5}}, "weight of joint 'a1'"),
    ({"named_configurations": {"home": {"a2": float("nan")}}}, "named configuration 'home'"),
    ({"named_configurations": {"home": {"a2": True}}}, "named configuration 'home'"),
    ({"named_configurations": {"home": [0.0] * 7}}, "named configuration 'home'"),
    ({"locked_joints": {"a7": float("-inf")}}, "locked joint 'a7'"),
])
def test_a_bad_number_is_named(tmp_path, changes, named):
    with pytest.raises(RobotModelError, match=named):
        lwr_with(tmp_path, **changes)


def test_a_non_finite_joint_limit_in_the_urdf_is_named(tmp_path):
    text = (ROBOTS_DIR / "lwr" / "lwr.urdf").read_text()
    start = text.index('lower="', text.index('<joint name="a1"'))
    end = text.index('"', start + len('lower="'))
    (tmp_path / "lwr.urdf").write_text(text[:start] + 'lower="nan' + text[end:])
    shutil.copy(ROBOTS_DIR / "lwr" / "lwr.yaml", tmp_path / "lwr.yaml")
    with pytest.raises(RobotModelError, match="'a1'.*not a finite number"):
        Robot.from_urdf(tmp_path / "lwr.urdf")
