"""The limits a trajectory keeps, per planned joint: the robot's (velocity from the URDF,
acceleration and jerk from the groups file, :mod:`workbench.model.joint_limits`), replaced by a
request's per-joint values, folded through mimic joints and scaled as MoveIt scales them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from workbench.model.robot import Robot
from workbench.trajectory.settings import TrajectorySettings


class TrajectoryError(ValueError):
    """A trajectory that cannot be made as asked; the message starts with the field it is about."""


@dataclass(frozen=True)
class JointLimits:
    """Limits of the planned joints, in the robot's joint order, after scaling: ``velocity``
    and ``acceleration`` (dof,), ``jerk`` (dof,) or None. A joint that has no limit of a kind
    holds NaN there; only joints that move may not (see :meth:`require`)."""

    joint_names: list[str]
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray | None

    def require(self, moving: np.ndarray) -> None:
        """Raise naming the field when a joint that moves lacks a limit."""
        kinds = [("velocity", self.velocity), ("acceleration", self.acceleration)]
        if self.jerk is not None:
            kinds.append(("jerk", self.jerk))
        for kind, values in kinds:
            missing = [self.joint_names[i] for i in np.flatnonzero(moving) if not math.isfinite(values[i])]
            if missing:
                where = "the URDF's <limit velocity>" if kind == "velocity" else "joint_limits in the robot's groups file"
                raise TrajectoryError(f"{kind}_limits: joint(s) {missing} move but have no {kind} limit; give "
                                      f"{kind}_limits in the request or {where}")

    def to_dict(self) -> dict:
        def listed(values):
            return None if values is None else [None if not math.isfinite(v) else float(v) for v in values]

        return {"velocity": listed(self.velocity), "acceleration": listed(self.acceleration), "jerk": listed(self.jerk)}


def resolve_limits(robot: Robot, settings: TrajectorySettings) -> JointLimits:
    """The limits of ``robot``'s planned joints under ``settings`` (see the module docstring).

    A mimic joint ``m = c * q + o`` moves ``|c|`` times as fast as its source, so its limits
    bound the source's by ``limit_m / |c|``."""
    moving = {name for name, joint in robot.joints.items() if joint.type != "fixed"}
    for field in ("velocity_limits", "acceleration_limits", "jerk_limits"):
        unknown = sorted(set(getattr(settings, field) or {}) - moving)
        if unknown:
            raise TrajectoryError(f"{field}: unknown joint(s) {unknown} of robot {robot.name}")

    def own(joint: str, kind: str) -> float:
        requested = getattr(settings, f"{kind}_limits") or {}
        if joint in requested:
            return float(requested[joint])
        from_file = robot.motion_limits.get(joint, {}).get(kind)
        if from_file is not None:
            return float(from_file)
        if kind == "velocity" and robot.joints[joint].velocity is not None:
            return float(robot.joints[joint].velocity)
        return math.nan

    def folded(kind: str) -> np.ndarray:
        values = np.array([own(joint, kind) for joint in robot.joint_names])
        for name, joint in robot.joints.items():
            if joint.mimic is None or joint.mimic[0] not in robot.joint_index or joint.mimic[1] == 0:
                continue
            bound = own(name, kind) / abs(joint.mimic[1])
            index = robot.joint_index[joint.mimic[0]]
            if math.isfinite(bound):     # a source without a limit of its own stays without: require() names it
                values[index] = min(values[index], bound)
        return values

    return JointLimits(
        joint_names=list(robot.joint_names),
        velocity=folded("velocity") * settings.max_velocity_scaling_factor,
        acceleration=folded("acceleration") * settings.max_acceleration_scaling_factor,
        jerk=folded("jerk") if settings.limits_jerk else None,
    )
