"""``/api/robots``: the built-in robots, their joints, limits, groups and named configurations."""

from __future__ import annotations

from functools import lru_cache

from fastapi import APIRouter
from pydantic import BaseModel

from workbench.paths import ROBOTS_DIR
from workbench.server.store import NotFoundError

router = APIRouter(prefix="/robots", tags=["robots"])


class JointPublic(BaseModel):
    name: str
    lower: float
    upper: float
    weight: float  # metres moved per joint unit (the C-space metric's weight)


class RobotSummary(BaseModel):
    name: str
    dof: int
    default_group: str | None


class RobotPublic(RobotSummary):
    joints: list[JointPublic]
    groups: dict[str, list[str]]
    presets: list[str]
    locked_joints: dict[str, float]
    named_configurations: dict[str, dict[str, float]]
    metric_unit_m: float
    resolution: float
    diagonal: float


def builtin_robot_names() -> list[str]:
    if not ROBOTS_DIR.is_dir():
        return []
    return sorted(p.name for p in ROBOTS_DIR.iterdir() if (p / f"{p.name}.urdf").is_file())


@lru_cache(maxsize=16)
def _describe(name: str) -> RobotPublic:
    from workbench.model.robot import Robot
    from workbench.planning.space import ConfigurationSpace

    robot = Robot.load(name)
    space = ConfigurationSpace(robot)
    return RobotPublic(
        name=robot.name, dof=robot.dof, default_group=robot.default_group,
        joints=[JointPublic(name=n, lower=float(lo), upper=float(hi), weight=float(w))
                for n, lo, hi, w in zip(robot.joint_names, robot.lower, robot.upper, space.weights)],
        groups=robot.groups, presets=robot.presets,
        locked_joints={k: float(v) for k, v in robot.locked_joints.items()},
        named_configurations={name: dict(zip(robot.joint_names, map(float, q)))
                              for name, q in robot.named_configurations.items()},
        metric_unit_m=float(robot.metric_unit), resolution=float(space.resolution), diagonal=float(space.diagonal()),
    )


def describe_robot(name: str) -> RobotPublic:
    if name not in builtin_robot_names():
        raise NotFoundError(f"robot {name!r} not found; built-in robots: {builtin_robot_names()}")
    return _describe(name)


@router.get("", response_model=list[RobotSummary])
def list_robots() -> list[RobotSummary]:
    return [RobotSummary(**describe_robot(name).model_dump(include={"name", "dof", "default_group"}))
            for name in builtin_robot_names()]


@router.get("/{name}", response_model=RobotPublic)
def read_robot(name: str) -> RobotPublic:
    """Joints (limits in radians or metres, metric weights), groups, presets and named
    configurations (``{joint: value}``)."""
    return describe_robot(name)
