"""The scene schema: versioned scene documents as pydantic models, validated from parsed
YAML/JSON. ``workbench schema scene`` prints the JSON Schema.

A scene names a robot, obstacles, start/goal (or a goal set), active joints and planner
settings. Configurations are given as a mapping ``{joint: value}`` (unlisted joints take the
robot's home values), the name of one of the robot's named configurations, or a full list of
values in the robot's joint order. Angles are radians, lengths metres. Paths (robot URDF,
meshes) are relative to the scene file; a robot may also be named (``kr16``, ``justin``, ``lwr``).

This module depends on pydantic, yaml and numpy only, so that storing and validating scenes
never loads the geometry stack; building the collision world is :mod:`workbench.scenes.world`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from workbench.paths import SCENES_DIR

SCENE_VERSION = 1
ConfigurationSpec = dict[str, float] | str | list[float]


class SceneError(ValueError):
    """A scene that cannot be used; the message names the file and the field."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class ObstacleSpec(_Strict):
    name: str
    shape: Literal["box", "sphere", "cylinder", "capsule", "mesh"]
    size: list[float] | None = Field(None, description="box: full extents x, y, z (m)")
    radius: float | None = Field(None, gt=0, description="sphere, cylinder, capsule radius (m)")
    length: float | None = Field(None, gt=0, description="cylinder/capsule length along local z (m)")
    mesh: str | None = Field(None, description="mesh file, relative to the scene file")
    scale: float = Field(1.0, gt=0)
    position: list[float] = Field(default_factory=lambda: [0.0, 0.0, 0.0], min_length=3, max_length=3)
    rpy: list[float] = Field(default_factory=lambda: [0.0, 0.0, 0.0], min_length=3, max_length=3)
    static: bool = Field(True, description="part of the invariant scene (stored roadmaps)")

    @model_validator(mode="after")
    def _fields_of_shape(self) -> "ObstacleSpec":
        needed = {"box": ["size"], "sphere": ["radius"], "cylinder": ["radius", "length"],
                  "capsule": ["radius", "length"], "mesh": ["mesh"]}[self.shape]
        missing = [name for name in needed if getattr(self, name) is None]
        if missing:
            raise ValueError(f"obstacle {self.name!r} ({self.shape}) needs {', '.join(missing)}")
        if self.shape == "box" and (len(self.size) != 3 or min(self.size) <= 0):
            raise ValueError(f"obstacle {self.name!r}: box size must be three positive lengths")
        return self

    def pose(self) -> np.ndarray:
        return pose_matrix(self.position, self.rpy)


class RobotSpec(_Strict):
    urdf: str = Field(..., description="built-in robot name or URDF path relative to the scene file")
    base_position: list[float] = Field(default_factory=lambda: [0.0, 0.0, 0.0], min_length=3, max_length=3)
    base_rpy: list[float] = Field(default_factory=lambda: [0.0, 0.0, 0.0], min_length=3, max_length=3)

    def base_pose(self) -> np.ndarray:
        return pose_matrix(self.base_position, self.base_rpy)


class PlannerSettings(_Strict):
    planner: str = "rdt-connect"
    bidirectional: bool = True
    sampler: str = "uniform"
    time_limit: float = Field(5.0, gt=0)
    seed: int = 0
    resolution: float | None = Field(None, gt=0, description="metric units; default: the robot's")
    padding: float | None = Field(None, ge=0, description="metres; default: half the resolution")
    options: dict[str, Any] = Field(default_factory=dict)


class TaskSpec(_Strict):
    """A named start/goal pair of the scene (e.g. the workshop's five tasks)."""

    name: str
    start: ConfigurationSpec
    goal: ConfigurationSpec
    active_joints: list[str] | str | None = None
    via: list[ConfigurationSpec] = Field(default_factory=list, description="intermediate configurations")
    description: str = ""


class Scene(_Strict):
    version: Literal[1] = SCENE_VERSION
    name: str
    description: str = ""
    robot: RobotSpec
    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    start: ConfigurationSpec | None = None
    goal: ConfigurationSpec | None = None
    goal_set: list[ConfigurationSpec] | None = None
    active_joints: list[str] | str | None = Field(None, description="joint names or a group name")
    planner: PlannerSettings = Field(default_factory=PlannerSettings)
    tasks: list[TaskSpec] = Field(default_factory=list)
    hidden_obstacles: list[ObstacleSpec] = Field(
        default_factory=list, description="ground truth for simulated sensing, unknown to the planner")
    extensions: dict[str, Any] = Field(default_factory=dict, description="feature-specific data (scan trajectories, regions, ...)")

    @model_validator(mode="after")
    def _unique_names(self) -> "Scene":
        names = [o.name for o in self.obstacles + self.hidden_obstacles]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ValueError(f"obstacle names must be unique; repeated: {repeated}")
        return self

    # set by load_scene: where relative paths start
    _folder: Path = Path(".")

    @property
    def folder(self) -> Path:
        return self._folder


def scene_json_schema() -> dict:
    return Scene.model_json_schema()


def _format_validation_error(error: ValidationError, source: str) -> str:
    lines = []
    for item in error.errors():
        where = ".".join(str(part) for part in item["loc"]) or "(scene)"
        lines.append(f"{where}: {item['msg']}")
    return f"invalid scene {source}: " + "; ".join(lines)


def parse_scene(data: Any, source: str = "<data>", folder: Path | None = None) -> Scene:
    """Validate a scene from already-parsed data (dict)."""
    if not isinstance(data, dict):
        raise SceneError(f"invalid scene {source}: expected a mapping at the top level")
    if "version" in data and data["version"] != SCENE_VERSION:
        raise SceneError(f"invalid scene {source}: unsupported version {data['version']!r} (this workbench reads {SCENE_VERSION})")
    try:
        scene = Scene.model_validate(data)
    except ValidationError as error:
        raise SceneError(_format_validation_error(error, source)) from None
    scene._folder = folder or SCENES_DIR
    return scene


def pose_matrix(position, rpy) -> np.ndarray:
    """Homogeneous 4x4 pose from a position and roll-pitch-yaw angles (fixed axes x, y, z, as
    in URDF): ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``."""
    roll, pitch, yaw = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    pose = np.eye(4)
    pose[:3, :3] = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                    [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                    [-sp, cp * sr, cp * cr]]
    pose[:3, 3] = position
    return pose
