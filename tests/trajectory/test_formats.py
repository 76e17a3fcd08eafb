"""Export formats, written and parsed back: JSON and CSV exactly, MoveIt's
moveit_msgs/RobotTrajectory and ROS 2's trajectory_msgs/JointTrajectory YAML with the messages'
own fields (times to the nanosecond); an unknown format is named."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from workbench.trajectory.formats import FORMATS, format_of_file, parse, render
from workbench.trajectory.samples import SampledTrajectory

# trajectory_msgs/JointTrajectoryPoint's fields (ROS 2), builtin_interfaces/Duration's
POINT_FIELDS = ["positions", "velocities", "accelerations", "effort", "time_from_start"]


@pytest.fixture
def samples():
    rng = np.random.default_rng(3)
    times = np.append(np.arange(0, 2.0, 0.01), 2.0034567891)
    shape = (len(times), 3)
    return SampledTrajectory(["A1", "joint_2", "x"], times, rng.normal(size=shape), rng.normal(size=shape),
                             rng.normal(size=shape), {"method": "toppra", "duration_s": 2.0034567891})


@pytest.mark.parametrize("name", FORMATS)
def test_written_and_read_back_it_is_the_same_trajectory(samples, name):
    back = parse(render(samples, name), name)
    assert back.joint_names == samples.joint_names
    exact = name in ("json", "csv")
    np.testing.assert_allclose(back.time_from_start, samples.time_from_start, rtol=0, atol=0 if exact else 5e-10)
    for quantity in ("positions", "velocities", "accelerations"):
        np.testing.assert_array_equal(getattr(back, quantity), getattr(samples, quantity))
    if name == "json":
        assert back.info == samples.info


def test_json_has_the_documented_fields(samples):
    data = json.loads(render(samples, "json"))
    assert {"joint_names", "time_from_start", "positions", "velocities", "accelerations"} <= set(data)
    assert len(data["positions"]) == len(samples) and len(data["positions"][0]) == 3


def test_csv_has_one_row_per_sample_after_its_header(samples):
    lines = render(samples, "csv").splitlines()
    assert len(lines) == len(samples) + 1
    assert lines[0].split(",")[:5] == ["time_from_start", "position_A1", "position_joint_2", "position_x", "velocity_A1"]


def test_moveit_robot_trajectory_holds_a_joint_and_an_empty_multi_dof_trajectory(samples):
    message = yaml.safe_load(render(samples, "moveit"))
    assert set(message) == {"joint_trajectory", "multi_dof_joint_trajectory"}
    joint = message["joint_trajectory"]
    assert set(joint) == {"header", "joint_names", "points"} and joint["header"]["frame_id"] == "world"
    assert list(joint["points"][0]) == POINT_FIELDS and joint["points"][0]["effort"] == []
    assert joint["points"][-1]["time_from_start"] == {"sec": 2, "nanosec": 3456789}
    assert message["multi_dof_joint_trajectory"]["points"] == []


def test_ros2_joint_trajectory_is_the_bare_message(samples):
    message = yaml.safe_load(render(samples, "ros2", frame_id="base_link"))
    assert set(message) == {"header", "joint_names", "points"}
    assert message["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "base_link"}
    assert message["points"][1]["time_from_start"] == {"sec": 0, "nanosec": 10_000_000}


def test_the_format_comes_from_the_name_or_the_suffix():
    assert format_of_file("out.json") == "json" and format_of_file("OUT.CSV") == "csv"
    assert format_of_file("out.yaml") == "moveit" and format_of_file("out.yaml", "ros2") == "ros2"
    with pytest.raises(ValueError, match=r"^--trajectory: 'out.txt' has no known suffix"):
        format_of_file("out.txt")
    with pytest.raises(ValueError, match=r"^--trajectory-format: unknown trajectory format 'xml'"):
        format_of_file("out.json", "xml")
    with pytest.raises(ValueError, match=r"^format: unknown trajectory format 'pdf'"):
        render(SampledTrajectory(["a"], [0.0], [[0.0]], [[0.0]], [[0.0]]), "pdf")


def test_samples_that_are_not_numbers_or_not_in_time_order_are_refused():
    with pytest.raises(ValueError, match="^positions: not every value"):
        SampledTrajectory(["a"], [0.0, 1.0], [[0.0], [np.nan]], [[0.0], [0.0]], [[0.0], [0.0]])
    with pytest.raises(ValueError, match="^time_from_start"):
        SampledTrajectory(["a"], [0.0, 0.0], [[0.0], [1.0]], [[0.0], [0.0]], [[0.0], [0.0]])
