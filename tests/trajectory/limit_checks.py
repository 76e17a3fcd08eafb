"""Checks of a trajectory's samples that share nothing with the implementation: the limits are
read from the robot's files here (the URDF with ElementTree, the groups file with pyyaml),
every moving URDF joint is checked, mimic joints through their own values, and velocities and
accelerations are checked against the positions they claim to be derivatives of."""

from __future__ import annotations

from dataclasses import dataclass
from xml.etree import ElementTree

import numpy as np
import yaml

from workbench.collision.reference import ReferenceChecker

RELATIVE = 1e-9      # rounding of the evaluation, nothing more


@dataclass
class FileLimits:
    """Per URDF joint that moves: position range, velocity, acceleration and jerk (None: none
    given), and for a mimic joint (source, multiplier, offset)."""

    lower: dict
    upper: dict
    velocity: dict
    acceleration: dict
    jerk: dict
    mimic: dict


def file_limits(robot) -> FileLimits:
    root = ElementTree.parse(robot.urdf_path).getroot()
    lower, upper, velocity, mimic = {}, {}, {}, {}
    for joint in root.iter("joint"):
        if joint.get("type") == "fixed":
            continue
        name, limit = joint.get("name"), joint.find("limit")
        if limit is not None:
            lower[name], upper[name] = float(limit.get("lower", "-inf")), float(limit.get("upper", "inf"))
            velocity[name] = float(limit.get("velocity")) if float(limit.get("velocity", "0")) > 0 else None
        if joint.find("mimic") is not None:
            element = joint.find("mimic")
            mimic[name] = (element.get("joint"), float(element.get("multiplier", "1")), float(element.get("offset", "0")))
    groups_file = robot.urdf_path.with_suffix(".yaml")
    if groups_file.exists():
        meta = yaml.safe_load(groups_file.read_text())
        section, groups = meta.get("joint_limits") or {}, meta.get("groups") or {}
    else:
        section = yaml.safe_load(robot.urdf_path.with_name("joint_limits.yaml").read_text())["joint_limits"]
        groups = {}
    acceleration, jerk = {}, {}
    for key in sorted(section, key=lambda k: k not in groups):       # groups first, joints win
        for name in groups.get(key, [key]):
            if "max_acceleration" in section[key]:
                acceleration[name] = section[key]["max_acceleration"]
            if "max_jerk" in section[key]:
                jerk[name] = section[key]["max_jerk"]
            if "max_velocity" in section[key]:
                velocity[name] = section[key]["max_velocity"]
    return FileLimits(lower, upper, velocity, acceleration, jerk, mimic)


def urdf_joint_values(robot, limits: FileLimits, values: np.ndarray, derivative: bool) -> dict:
    """Each moving URDF joint's column: planned joints from ``values``, mimic joints through
    their multiplier (and offset, for positions), locked joints constant."""
    columns = {name: values[:, i] for i, name in enumerate(robot.joint_names)}
    for name, value in robot.locked_joints.items():
        columns[name] = np.zeros(len(values)) if derivative else np.full(len(values), value)
    for name, (source, multiplier, offset) in limits.mimic.items():
        columns[name] = multiplier * columns[source] + (0.0 if derivative else offset)
    return columns


def assert_within_limits(robot, times, positions, velocities, accelerations, *, velocity_scaling=1.0,
                         acceleration_scaling=1.0, jerk_limited=False):
    """Every limit of every moving joint holds at every sample, and the samples are consistent:
    with |acceleration| <= a, velocity changes by at most a dt between samples and position by
    the trapezoid of the velocities within a dt² / 4 (any motion with bounded acceleration)."""
    limits = file_limits(robot)
    dt = np.diff(times)
    q = urdf_joint_values(robot, limits, positions, False)
    v = urdf_joint_values(robot, limits, velocities, True)
    a = urdf_joint_values(robot, limits, accelerations, True)
    moved = [name for name in q if np.ptp(q[name]) > 0]
    assert moved, "nothing moves"
    for name in moved:      # every limit the files give (a mimic joint may have none of its own)
        assert np.all(q[name] >= limits.lower[name] - 1e-9) and np.all(q[name] <= limits.upper[name] + 1e-9), name
        if limits.velocity.get(name) is not None:
            v_max = limits.velocity[name] * velocity_scaling
            assert np.max(np.abs(v[name])) <= v_max * (1 + RELATIVE), (name, np.max(np.abs(v[name])), v_max)
            assert np.all(np.abs(np.diff(q[name])) <= v_max * dt * (1 + 1e-6) + 1e-12), name
        if name in limits.acceleration:
            a_max = limits.acceleration[name] * acceleration_scaling
            assert np.max(np.abs(a[name])) <= a_max * (1 + RELATIVE), (name, np.max(np.abs(a[name])), a_max)
            assert np.all(np.abs(np.diff(v[name])) <= a_max * dt * (1 + 1e-6) + 1e-12), name
            trapezoid = np.diff(q[name]) - dt * 0.5 * (v[name][1:] + v[name][:-1])
            assert np.all(np.abs(trapezoid) <= a_max * dt ** 2 / 4 * (1 + 1e-6) + 1e-12), name
        if jerk_limited and name in limits.jerk:
            assert np.all(np.abs(np.diff(a[name])) <= limits.jerk[name] * dt * (1 + 1e-6) + 1e-12), name
    planned_moving = [name for name in robot.joint_names if name in moved]
    assert all(name in limits.acceleration for name in planned_moving), "a planned joint moved without a limit"
    for side in (0, -1):
        assert np.all(velocities[side] == 0.0) or np.max(np.abs(velocities[side])) < 1e-9, "does not start/end at rest"


def assert_collision_free(world, positions) -> None:
    """Every sample is free under plain python-fcl with the obstacles unpadded: padding makes
    what lies between two configurations checked at the resolution safe, so a sample between
    them may be inside the padding, never inside an obstacle."""
    free = ReferenceChecker(world.checker, padding=0.0).is_valid_batch(positions)
    assert np.all(free), f"{np.count_nonzero(~free)} of {len(free)} samples collide (plain python-fcl)"
