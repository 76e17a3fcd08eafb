"""Motion limits of a robot's joints, for time-parameterised trajectories.

Velocity limits come from the URDF (``<limit velocity>``); acceleration and jerk limits, which
URDF has no place for, from the robot's groups file, in the per-joint keys of MoveIt's
``joint_limits.yaml``::

    joint_limits:
      arm: {max_acceleration: 6.0, max_jerk: 60.0}   # a group name: each of its joints
      A6: {max_acceleration: 20.0}                    # a joint name wins over its groups
      A4: {max_velocity: 3.0}                         # lowers the URDF's velocity limit

A robot described by MoveIt's SRDF reads the same section from ``joint_limits.yaml`` next to the
SRDF, as MoveIt does (its ``has_acceleration_limits: false`` and the like leave a limit out).
Units: rad/s, rad/s², rad/s³ (m/s, ... for prismatic joints). Every number must be finite and
positive: a zero or NaN limit would make the time parameterisation divide by it.
"""

from __future__ import annotations

import math
from pathlib import Path

import yaml

MAX_LIMIT = 1e6       # larger than any real joint's velocity, acceleration or jerk
KEYS = {"max_velocity": "velocity", "max_acceleration": "acceleration", "max_jerk": "jerk"}
SWITCHES = {"has_velocity_limits": "velocity", "has_acceleration_limits": "acceleration",
            "has_jerk_limits": "jerk"}
MOVEIT_FILE = "joint_limits.yaml"


class JointLimitsError(ValueError):
    """A joint-limits section that cannot be used; the message names the file and the entry."""


def limit_number(value, what: str) -> float:
    """A limit: a finite number in (0, MAX_LIMIT]; else a :class:`JointLimitsError` naming ``what``."""
    number = value if isinstance(value, (int, float)) and not isinstance(value, bool) else math.nan
    if not (math.isfinite(number) and 0 < number <= MAX_LIMIT):
        raise JointLimitsError(f"{what} must be a finite number in (0, {MAX_LIMIT:g}], got {value!r}")
    return float(number)


def read_joint_limits(section, joints: set[str], groups: dict[str, list[str]], source: str) -> dict[str, dict]:
    """``{joint: {"velocity"?: v, "acceleration"?: a, "jerk"?: j}}`` from a ``joint_limits``
    section whose keys are joint names (any moving joint of the URDF, mimic joints included) or
    group names; group entries are applied first, in file order, then joint entries."""
    if section is None:
        return {}
    if not isinstance(section, dict):
        raise JointLimitsError(f"joint_limits in {source} must map joint or group names to limits")
    unknown = [name for name in section if name not in joints and name not in groups]
    if unknown:
        raise JointLimitsError(f"joint_limits in {source} names unknown joint(s) or group(s) {unknown}")
    limits: dict[str, dict] = {}
    ordered = [n for n in section if n not in joints] + [n for n in section if n in joints]
    for name in ordered:
        entry = section[name]
        if not isinstance(entry, dict):
            raise JointLimitsError(f"joint_limits.{name} in {source} must be a mapping such as "
                                   "{max_acceleration: 5.0}")
        unknown_keys = sorted(set(entry) - set(KEYS) - set(SWITCHES))
        if unknown_keys:
            raise JointLimitsError(f"joint_limits.{name} in {source} has unknown key(s) {unknown_keys}; "
                                   f"known: {sorted(KEYS)} and MoveIt's {sorted(SWITCHES)}")
        switched_off = {quantity for key, quantity in SWITCHES.items() if entry.get(key) is False}
        values = {quantity: limit_number(entry[key], f"joint_limits.{name}.{key} in {source}")
                  for key, quantity in KEYS.items() if key in entry and quantity not in switched_off}
        for joint in (groups[name] if name not in joints else [name]):
            limits.setdefault(joint, {}).update(values)
    return limits


def moveit_joint_limits(srdf_path: Path) -> dict | None:
    """The ``joint_limits`` section of MoveIt's ``joint_limits.yaml`` next to an SRDF (None: no file)."""
    path = Path(srdf_path).with_name(MOVEIT_FILE)
    if not path.is_file():
        return None
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as error:
        raise JointLimitsError(f"malformed {path.name}: {error}") from error
    if not isinstance(data, dict):
        raise JointLimitsError(f"{path.name} must be a mapping with a joint_limits section")
    return data.get("joint_limits")
