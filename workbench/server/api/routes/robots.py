"""``/api/robots``: the built-in robots, their joints, limits, groups and named configurations."""

from __future__ import annotations

from fastapi import APIRouter
from pydantic import BaseModel

from workbench.server.api.deps import EngineDep
from workbench.server.api.errors import errors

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


@router.get("", response_model=list[RobotSummary], responses=errors())
def list_robots(engine: EngineDep) -> list[dict]:
    return engine.robots()


@router.get("/{name}", response_model=RobotPublic, responses=errors(404))
def read_robot(name: str, engine: EngineDep) -> dict:
    """Joints (limits in radians or metres, metric weights), groups, presets and named
    configurations (``{joint: value}``)."""
    return engine.describe_robot(name)
