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

import math
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from workbench.paths import SCENES_DIR
from workbench.planning import catalog

SCENE_VERSION = 1

# Physical bounds of every number a scene holds. A non-finite number would turn a comparison
# in the collision kernels into "no contact", so NaN and infinity are refused where they enter.
MAX_COORDINATE = 1000.0       # m: positions, the robot's base
MAX_LENGTH = 1000.0           # m: sizes, radii, lengths
MAX_ANGLE = 2 * math.pi       # rad: roll, pitch, yaw
MAX_SCALE = 1000.0            # mesh scale factor
MAX_JOINT_VALUE = 1000.0      # rad or m; the robot's joint limits are checked when it is known
MAX_TIME_LIMIT = 86400.0      # s per plan (a day); a server caps it lower
MIN_RESOLUTION = 0.01         # metric units (1 cm each for the built-in robots): 0.1 mm
MAX_RESOLUTION = 1000.0       # metric units
MAX_PADDING = 1.0             # m
MAX_SEED = 2**63 - 1
MAX_OBSTACLES = 100_000       # per list (obstacles, hidden obstacles)
MAX_CONFIGURATIONS = 10_000   # per list (goal set, via points)
MAX_TASKS = 1_000
MAX_NAME_LENGTH = 200

# Strict: a number must be written as a number (a bool or a string is refused, not converted).
FiniteFloat = Annotated[float, Field(strict=True, allow_inf_nan=False)]
Coordinate = Annotated[FiniteFloat, Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
Length = Annotated[FiniteFloat, Field(gt=0, le=MAX_LENGTH)]
Angle = Annotated[FiniteFloat, Field(ge=-MAX_ANGLE, le=MAX_ANGLE)]
JointValue = Annotated[FiniteFloat, Field(ge=-MAX_JOINT_VALUE, le=MAX_JOINT_VALUE)]
Name = Annotated[str, Field(min_length=1, max_length=MAX_NAME_LENGTH)]
Position = Annotated[list[Coordinate], Field(min_length=3, max_length=3)]
Orientation = Annotated[list[Angle], Field(min_length=3, max_length=3,
                                           description="roll, pitch, yaw (rad, fixed axes x, y, z)")]
ConfigurationSpec = dict[str, JointValue] | str | Annotated[list[JointValue], Field(max_length=MAX_CONFIGURATIONS)]

# The plan settings' numbers and names, here once for the scene's planner section and for a
# request's settings (workbench/scenes/settings.py). Names are checked against the catalogue
# when they are read, so a planner added to it is accepted at once.
TimeLimit = Annotated[FiniteFloat, Field(gt=0, le=MAX_TIME_LIMIT, description="seconds")]
Seed = Annotated[int, Field(ge=0, le=MAX_SEED)]
Resolution = Annotated[FiniteFloat, Field(ge=MIN_RESOLUTION, le=MAX_RESOLUTION,
                                          description="metric units; default: the robot's")]
Padding = Annotated[FiniteFloat, Field(ge=0, le=MAX_PADDING, description="metres; default: half the resolution")]
def catalogue_enum(names) -> Callable[[dict], None]:
    """A JSON Schema hook that lists ``names()`` as the field's enumeration when the schema is
    made (the scene schema, the OpenAPI document): always the catalogue as it is."""
    return lambda schema: schema.update(enum=list(names()))


PlannerName = Annotated[str, AfterValidator(catalog.check_planner_name),
                        Field(description="a planner of the catalogue (workbench/planning/catalog.py)",
                              json_schema_extra=catalogue_enum(catalog.planner_names))]
SamplerName = Annotated[str, AfterValidator(catalog.check_sampler_name),
                        Field(description="a sampler of the catalogue (workbench/planning/catalog.py)",
                              json_schema_extra=catalogue_enum(catalog.sampler_names))]


class SceneError(ValueError):
    """A scene that cannot be used; the message names the file and the field."""


def non_finite_numbers(value: Any, where: str = "") -> list[str]:
    """Where in nested data (dicts, lists) a float is NaN or infinite."""
    if isinstance(value, float):
        return [] if math.isfinite(value) else [where or "(value)"]
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, (list, tuple)) else ()
    return [place for key, item in items for place in non_finite_numbers(item, f"{where}.{key}" if where else str(key))]


def _finite_everywhere(value: dict[str, Any]) -> dict[str, Any]:
    bad = non_finite_numbers(value)
    if bad:
        raise ValueError(f"numbers must be finite; not at {', '.join(bad[:5])}")
    return value


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class ObstacleSpec(_Strict):
    name: Name
    shape: Literal["box", "sphere", "cylinder", "capsule", "mesh"]
    size: Annotated[list[Length], Field(min_length=3, max_length=3)] | None = Field(
        None, description="box: full extents x, y, z (m)")
    radius: Length | None = Field(None, description="sphere, cylinder, capsule radius (m)")
    length: Length | None = Field(None, description="cylinder/capsule length along local z (m)")
    mesh: str | None = Field(None, description="mesh file, relative to the scene file")
    scale: FiniteFloat = Field(1.0, gt=0, le=MAX_SCALE)
    position: Position = Field(default_factory=lambda: [0.0, 0.0, 0.0], description="m")
    rpy: Orientation = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    static: StrictBool = Field(True, description="part of the invariant scene (stored roadmaps)")

    @model_validator(mode="after")
    def _fields_of_shape(self) -> ObstacleSpec:
        needed = {"box": ["size"], "sphere": ["radius"], "cylinder": ["radius", "length"],
                  "capsule": ["radius", "length"], "mesh": ["mesh"]}[self.shape]
        missing = [name for name in needed if getattr(self, name) is None]
        if missing:
            raise ValueError(f"obstacle {self.name!r} ({self.shape}) needs {', '.join(missing)}")
        return self

    def pose(self) -> np.ndarray:
        return pose_matrix(self.position, self.rpy)


class RobotSpec(_Strict):
    urdf: str = Field(..., min_length=1, description="built-in robot name or URDF path relative to the scene file")
    base_position: Position = Field(default_factory=lambda: [0.0, 0.0, 0.0], description="m")
    base_rpy: Orientation = Field(default_factory=lambda: [0.0, 0.0, 0.0])

    def base_pose(self) -> np.ndarray:
        return pose_matrix(self.base_position, self.base_rpy)


class PlannerSettings(_Strict):
    """A scene's plan settings: the defaults of every plan of the scene."""

    planner: PlannerName = "rdt-connect"
    bidirectional: StrictBool = True
    sampler: SamplerName = "uniform"
    sampler_options: dict[str, Any] = Field(default_factory=dict, description="the sampler's parameters")
    time_limit: TimeLimit = 5.0
    seed: Seed = 0
    resolution: Resolution | None = None
    padding: Padding | None = None
    options: dict[str, Any] = Field(default_factory=dict, description="planner options; numbers finite")

    _options_fit = field_validator("options", "sampler_options")(lambda value, info: fitting_options(value, info))
    _options_finite = field_validator("options", "sampler_options")(_finite_everywhere)


def fitting_options(value: dict | None, info: ValidationInfo) -> dict | None:
    """``options`` that the settings' planner has, ``sampler_options`` that its sampler has (a
    ValueError naming the option otherwise; not checked when the name is missing or bad)."""
    if value is None:
        return value
    if info.field_name == "options" and info.data.get("planner"):
        catalog.options_from_dict(info.data["planner"], value)
    elif info.field_name == "sampler_options" and info.data.get("sampler"):
        catalog.sampler_choice(info.data["sampler"], value)
    return value


def check_planner_numbers(where: str = "", **values) -> None:
    """Check numbers that override a scene's planner settings (``time_limit``, ``seed``,
    ``resolution``, ``padding``; ``None`` values are skipped) against the bounds of
    :class:`PlannerSettings`. Raises :class:`SceneError` naming the setting."""
    given = {name: value for name, value in values.items() if value is not None}
    try:
        PlannerSettings.model_validate(given)
    except ValidationError as error:
        lines = [f"{where}{'.'.join(str(p) for p in item['loc'])}: {item['msg']}" for item in error.errors()]
        raise SceneError("; ".join(lines)) from None


class TaskSpec(_Strict):
    """A named start/goal pair of the scene (e.g. the workshop's five tasks)."""

    name: Name
    start: ConfigurationSpec
    goal: ConfigurationSpec
    active_joints: list[str] | str | None = None
    via: list[ConfigurationSpec] = Field(default_factory=list, max_length=MAX_CONFIGURATIONS,
                                         description="intermediate configurations")
    description: str = ""


class Scene(_Strict):
    version: Literal[1] = SCENE_VERSION
    name: Name
    description: str = ""
    robot: RobotSpec
    obstacles: list[ObstacleSpec] = Field(default_factory=list, max_length=MAX_OBSTACLES)
    start: ConfigurationSpec | None = None
    goal: ConfigurationSpec | None = None
    goal_set: list[ConfigurationSpec] | None = Field(None, max_length=MAX_CONFIGURATIONS)
    active_joints: list[str] | str | None = Field(None, description="joint names or a group name")
    planner: PlannerSettings = Field(default_factory=PlannerSettings)
    tasks: list[TaskSpec] = Field(default_factory=list, max_length=MAX_TASKS)
    hidden_obstacles: list[ObstacleSpec] = Field(
        default_factory=list, max_length=MAX_OBSTACLES,
        description="ground truth for simulated sensing, unknown to the planner")
    extensions: dict[str, Any] = Field(
        default_factory=dict, description="feature-specific data (scan trajectories, regions, ...); numbers finite")

    _extensions_finite = field_validator("extensions")(_finite_everywhere)

    @model_validator(mode="after")
    def _unique_names(self) -> Scene:
        counts = Counter(o.name for o in self.obstacles + self.hidden_obstacles)
        repeated = sorted(name for name, count in counts.items() if count > 1)
        if repeated:
            raise ValueError(f"obstacle names must be unique; repeated: {repeated[:10]}")
        return self

    # set by load_scene: where relative paths start
    _folder: Path = Path(".")

    @property
    def folder(self) -> Path:
        return self._folder


def scene_json_schema() -> dict:
    return Scene.model_json_schema()


def field_errors(error: ValidationError, prefix: str = "", whole: str = "") -> str:
    """A validation error as one line naming each field (``prefix`` before every name; ``whole``
    names an error of the whole model). A message that names a field inside its own
    (``sampler_options.per_axis: ...`` under ``planner.sampler_options``) is placed there."""
    parts = []
    for item in error.errors():
        where = ".".join(str(part) for part in item["loc"])
        message = item["msg"].removeprefix("Value error, ")
        field = where.rsplit(".", 1)[-1]
        if field and (message.startswith((f"{field}.", f"{field}:"))):
            parts.append(prefix + where[:len(where) - len(field)] + message)
        elif not where and whole:
            parts.append(f"{whole}: {message}")
        else:
            parts.append(f"{prefix}{where}: {message}" if where else f"{prefix}{message}")
    return "; ".join(parts)


def _format_validation_error(error: ValidationError, source: str) -> str:
    return f"invalid scene {source}: " + field_errors(error, whole="(scene)")


def parse_scene(data: Any, source: str = "<data>", folder: Path | None = None) -> Scene:
    """Validate a scene from already-parsed data (dict)."""
    if not isinstance(data, dict):
        raise SceneError(f"invalid scene {source}: expected a mapping at the top level")
    if "version" in data and data["version"] != SCENE_VERSION:
        raise SceneError(f"invalid scene {source}: unsupported version {data['version']!r} "
                         f"(this workbench reads {SCENE_VERSION})")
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
