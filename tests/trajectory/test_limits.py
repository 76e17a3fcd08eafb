"""The limits a trajectory keeps: velocity from the URDF, acceleration and jerk from the groups
file, a request's per-joint values instead, mimic joints bounding their sources, MoveIt's
scaling factors; a moving joint without a limit, or an unknown joint, is an error naming the field."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from workbench.model.robot import Robot
from workbench.trajectory.limits import TrajectoryError, resolve_limits
from workbench.trajectory.settings import TrajectorySettings


@pytest.fixture(scope="module")
def kr16():
    return Robot.load("kr16")


def test_velocity_from_the_urdf_acceleration_and_jerk_from_the_groups_file(kr16):
    limits = resolve_limits(kr16, TrajectorySettings(jerk_limited=True))
    np.testing.assert_allclose(limits.velocity, [2.72, 2.72, 2.72, 5.96, 5.96, 10.54])
    np.testing.assert_allclose(limits.acceleration, [6, 6, 6, 24, 24, 40])
    np.testing.assert_allclose(limits.jerk, [60, 60, 60, 240, 240, 400])
    assert resolve_limits(kr16, TrajectorySettings()).jerk is None


def test_scaling_multiplies_velocity_and_acceleration_not_jerk(kr16):
    limits = resolve_limits(kr16, TrajectorySettings(max_velocity_scaling_factor=0.5,
                                                     max_acceleration_scaling_factor=0.25, jerk_limited=True))
    assert limits.velocity[0] == pytest.approx(1.36) and limits.acceleration[0] == pytest.approx(1.5)
    assert limits.jerk[0] == 60.0


def test_a_request_replaces_single_joints(kr16):
    limits = resolve_limits(kr16, TrajectorySettings(velocity_limits={"A1": 1.0}, acceleration_limits={"A6": 3.0},
                                                     jerk_limits={"A2": 7.0}))
    assert limits.velocity[0] == 1.0 and limits.acceleration[5] == 3.0 and limits.acceleration[0] == 6.0
    assert limits.jerk[1] == 7.0 and limits.jerk[0] == 60.0      # jerk limits given: jerk-limited


def test_a_mimic_joint_bounds_its_source():
    justin = Robot.load("justin")
    limits = resolve_limits(justin, TrajectorySettings())
    bend = justin.joint_index["torso_bend"]
    # torso_bend_2 = -2 torso_bend, its own limits 1 rad/s and 2 rad/s²: torso_bend at most 0.5 and 1
    assert limits.velocity[bend] == 0.5 and limits.acceleration[bend] == 1.0
    assert limits.velocity[justin.joint_index["torso_yaw"]] == 1.0


def test_a_moving_joint_without_a_limit_is_named(kr16):
    limits = resolve_limits(kr16, TrajectorySettings())
    limits = type(limits)(limits.joint_names, limits.velocity, np.where(np.arange(6) == 3, math.nan,
                                                                        limits.acceleration), None)
    limits.require(np.array([True, False, False, False, False, False]))     # A4 does not move: fine
    with pytest.raises(TrajectoryError, match=r"^acceleration_limits: joint\(s\) \['A4'\] move"):
        limits.require(np.ones(6, dtype=bool))


def test_unknown_joints_are_named(kr16):
    with pytest.raises(TrajectoryError, match=r"^velocity_limits: unknown joint\(s\) \['nope'\]"):
        resolve_limits(kr16, TrajectorySettings(velocity_limits={"nope": 1.0}))


@pytest.mark.parametrize("values, field", [
    ({"max_velocity_scaling_factor": 0.0}, "max_velocity_scaling_factor"),
    ({"max_velocity_scaling_factor": 1.5}, "max_velocity_scaling_factor"),
    ({"max_acceleration_scaling_factor": float("nan")}, "max_acceleration_scaling_factor"),
    ({"acceleration_limits": {"A1": 0.0}}, "acceleration_limits.A1"),
    ({"velocity_limits": {"A1": -1.0}}, "velocity_limits.A1"),
    ({"jerk_limits": {"A1": float("nan")}}, "jerk_limits.A1"),
    ({"acceleration_limits": {"A1": float("inf")}}, "acceleration_limits.A1"),
    ({"sample_rate": 0}, "sample_rate"),
    ({"max_deviation": -0.1}, "max_deviation"),
    ({"speed": 1.0}, "speed"),
])
def test_settings_out_of_range_are_refused_naming_the_field(values, field):
    with pytest.raises(ValidationError) as refused:
        TrajectorySettings(**values)
    assert {".".join(map(str, error["loc"])) for error in refused.value.errors()} == {field}
