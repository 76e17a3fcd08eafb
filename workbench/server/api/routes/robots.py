"""``/api/robots``: the built-in and uploaded robots, their joints, limits, groups and named
configurations; ``POST`` uploads a URDF with its mesh files (JSON, files base64-encoded)."""

from __future__ import annotations

import base64
import binascii

from fastapi import APIRouter, status
from pydantic import BaseModel, ConfigDict, Field

from workbench.server.api.deps import EngineDep
from workbench.server.api.errors import errors
from workbench.server.uploads import UploadError

router = APIRouter(prefix="/robots", tags=["robots"])


class JointPublic(BaseModel):
    name: str
    lower: float
    upper: float
    weight: float  # metres moved per joint unit (the C-space metric's weight)


class RobotSummary(BaseModel):
    name: str
    dof: int | None = Field(..., description="None when the robot no longer loads (see error)")
    default_group: str | None
    reference: str | None = Field(None, description="what a scene's robot.urdf says to use this robot")
    error: str | None = Field(None, description="why a stored robot no longer loads; the others are listed anyway")


class RobotUpload(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str = Field(..., description="the robot's name (1-64 letters, digits, '_', '-', '.')")
    urdf: str = Field(..., description="the URDF text; meshes by relative paths among `files`")
    files: dict[str, str] = Field(default_factory=dict, description="relative path -> base64 content (mesh files)")


class RobotUploaded(BaseModel):
    name: str
    reference: str
    dof: int


def decoded(text: str, field: str) -> bytes:
    """Base64 content of an upload; :class:`UploadError` (422) naming the field."""
    try:
        return base64.b64decode(text, validate=True)
    except (binascii.Error, ValueError):
        raise UploadError(f"{field}: not valid base64") from None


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


@router.post("", response_model=RobotUploaded, status_code=status.HTTP_201_CREATED, responses=errors(409, changes=True))
def upload_robot(robot: RobotUpload, engine: EngineDep) -> dict:
    """Keep a URDF with its mesh files; scenes then name it by ``reference``."""
    files = {path: decoded(text, f"files.{path}") for path, text in robot.files.items()}
    return engine.upload_robot(robot.name, robot.urdf, files)


@router.get("/{name}", response_model=RobotPublic, responses=errors(404))
def read_robot(name: str, engine: EngineDep) -> dict:
    """Joints (limits in radians or metres, metric weights), groups, presets and named
    configurations (``{joint: value}``)."""
    return engine.describe_robot(name)
