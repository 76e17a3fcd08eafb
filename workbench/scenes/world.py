"""Versioned scene files: a robot, obstacles, start/goal (or a goal set), active joints and
planner settings. YAML or JSON; ``workbench schema scene`` prints the JSON Schema.

Configurations are given as a mapping ``{joint: value}`` (unlisted joints take the robot's
home values), the name of one of the robot's named configurations, or a full list of values
in the robot's joint order. Angles are radians, lengths metres. Paths (robot URDF, meshes)
are relative to the scene file; a robot may also be named (``kr16``, ``justin``, ``lwr``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

import numpy as np
import trimesh
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from scipy.spatial.transform import Rotation

from workbench.collision.checker import CollisionChecker, Obstacle
from workbench.planning.local_planner import LocalPlanner
from workbench.paths import SCENES_DIR, atomic_write_text
from workbench.model.robot import Robot, RobotModelError, Shape
from workbench.planning.space import ConfigurationSpace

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
        pose = np.eye(4)
        pose[:3, :3] = Rotation.from_euler("xyz", self.rpy).as_matrix()
        pose[:3, 3] = self.position
        return pose


class RobotSpec(_Strict):
    urdf: str = Field(..., description="built-in robot name or URDF path relative to the scene file")
    base_position: list[float] = Field(default_factory=lambda: [0.0, 0.0, 0.0], min_length=3, max_length=3)
    base_rpy: list[float] = Field(default_factory=lambda: [0.0, 0.0, 0.0], min_length=3, max_length=3)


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


def load_scene(path: str | Path) -> Scene:
    """Load a scene file by path, or a built-in scene by name (``scenes/<name>.yaml``)."""
    path = Path(path)
    if not path.exists():
        for candidate in (SCENES_DIR / f"{path}.yaml", SCENES_DIR / f"{path}.json", SCENES_DIR / path):
            if candidate.is_file():
                path = candidate
                break
        else:
            known = sorted(p.stem for p in SCENES_DIR.glob("*.yaml"))
            raise SceneError(f"scene {str(path)!r} not found; built-in scenes: {known}")
    try:
        text = path.read_text()
        data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
    except (OSError, ValueError, yaml.YAMLError) as error:
        raise SceneError(f"cannot read scene {path}: {error}") from error
    return parse_scene(data, source=path.name, folder=path.resolve().parent)


class _SceneDumper(yaml.SafeDumper):
    """Short lists of numbers (positions, sizes, configurations) on one line."""


_SceneDumper.add_representer(
    list,
    lambda dumper, data: dumper.represent_sequence(
        "tag:yaml.org,2002:seq", data, flow_style=all(isinstance(v, (int, float)) for v in data)),
)


def scene_to_yaml(scene: Scene) -> str:
    data = scene.model_dump(mode="json", exclude_none=True, exclude_defaults=True)
    data = {"version": SCENE_VERSION, **data}
    return yaml.dump(data, Dumper=_SceneDumper, sort_keys=False, width=110)


def save_scene(scene: Scene, path: str | Path) -> None:
    """Write a scene atomically (YAML unless the name ends in .json)."""
    path = Path(path)
    if path.suffix == ".json":
        text = json.dumps(scene.model_dump(mode="json", exclude_none=True), indent=2)
    else:
        text = scene_to_yaml(scene)
    atomic_write_text(path, text)


# ---------------------------------------------------------------------- building the world
@dataclass
class World:
    """Everything a planner needs from a scene: robot, metric, checker and local planner."""

    scene: Scene
    robot: Robot
    space: ConfigurationSpace
    checker: CollisionChecker
    local: LocalPlanner
    base_pose: np.ndarray

    def configuration(self, spec: ConfigurationSpec, field_name: str = "configuration") -> np.ndarray:
        return resolve_configuration(self.robot, spec, field_name)

    def active_indices(self, active: list[str] | str | None = None) -> np.ndarray:
        spec = active if active is not None else self.scene.active_joints
        if spec is None:
            spec = self.robot.default_group
        try:
            return self.robot.indices(spec)
        except RobotModelError as error:
            raise SceneError(f"active_joints: {error}") from None


def resolve_configuration(robot: Robot, spec: ConfigurationSpec, field_name: str = "configuration") -> np.ndarray:
    """A configuration vector from a scene's configuration spec, checked against the limits."""
    if isinstance(spec, str):
        if spec not in robot.named_configurations:
            raise SceneError(f"{field_name}: unknown named configuration {spec!r} of robot {robot.name}; "
                             f"known: {sorted(robot.named_configurations)}")
        q = robot.named_configurations[spec].copy()
    elif isinstance(spec, list):
        if len(spec) != robot.dof:
            raise SceneError(f"{field_name}: {len(spec)} values given, robot {robot.name} has {robot.dof} joints")
        q = np.array(spec, dtype=float)
    else:
        unknown = [j for j in spec if j not in robot.joint_index]
        if unknown:
            raise SceneError(f"{field_name}: unknown joint(s) {unknown} of robot {robot.name}")
        q = robot.configuration(spec)
    outside = [robot.joint_names[i] for i in np.flatnonzero((q < robot.lower - 1e-9) | (q > robot.upper + 1e-9))]
    if outside:
        raise SceneError(f"{field_name}: joint(s) {outside} outside their limits")
    return q


@lru_cache(maxsize=16)
def _robot(urdf: str, folder: str) -> Robot:
    return Robot.from_urdf(Path(folder) / urdf) if urdf.endswith(".urdf") else Robot.load(urdf)


def robot_of(scene: Scene) -> Robot:
    """The scene's robot model, loaded once per URDF (for validation; read-only use)."""
    try:
        return _robot(scene.robot.urdf, str(scene.folder))
    except RobotModelError as error:
        raise SceneError(f"robot.urdf: {error}") from None


def check_scene(scene: Scene) -> None:
    """What the schema cannot check: the robot exists, configurations name its joints and lie
    within its limits, the active joints exist. Raises :class:`SceneError` naming the field."""
    robot = robot_of(scene)
    configurations = [("start", scene.start), ("goal", scene.goal)]
    configurations += [(f"goal_set.{i}", spec) for i, spec in enumerate(scene.goal_set or [])]
    for task in scene.tasks:
        configurations += [(f"tasks.{task.name}.start", task.start), (f"tasks.{task.name}.goal", task.goal)]
        configurations += [(f"tasks.{task.name}.via.{i}", spec) for i, spec in enumerate(task.via)]
    for name, spec in configurations:
        if spec is not None:
            resolve_configuration(robot, spec, name)
    for name, active in [("active_joints", scene.active_joints)] + [
            (f"tasks.{t.name}.active_joints", t.active_joints) for t in scene.tasks]:
        if active is not None:
            try:
                robot.indices(active)
            except RobotModelError as error:
                raise SceneError(f"{name}: {error}") from None


def obstacle_from_spec(spec: ObstacleSpec, folder: Path) -> Obstacle:
    if spec.shape == "box":
        shape = Shape("box", size=tuple(spec.size))
    elif spec.shape == "mesh":
        path = (folder / spec.mesh) if not Path(spec.mesh).is_absolute() else Path(spec.mesh)
        if not path.is_file():
            raise SceneError(f"obstacle {spec.name!r}: mesh file {path} not found")
        mesh = trimesh.load(str(path), force="mesh")
        shape = Shape("mesh", vertices=np.asarray(mesh.vertices) * spec.scale, faces=np.asarray(mesh.faces), source=str(path))
    else:
        shape = Shape(spec.shape, radius=spec.radius, length=spec.length or 0.0)
    return Obstacle(spec.name, shape, spec.pose())


def load_robot(scene: Scene) -> Robot:
    name = scene.robot.urdf
    candidate = scene.folder / name
    try:
        return Robot.from_urdf(candidate) if name.endswith(".urdf") else Robot.load(name)
    except RobotModelError as error:
        raise SceneError(f"robot: {error}") from None


def build_world(scene: Scene, obstacles: list[Obstacle] | None = None) -> World:
    """Robot, metric, padded collision world and local planner of a scene."""
    robot = load_robot(scene)
    base = np.eye(4)
    base[:3, :3] = Rotation.from_euler("xyz", scene.robot.base_rpy).as_matrix()
    base[:3, 3] = scene.robot.base_position
    space = ConfigurationSpace(robot, resolution=scene.planner.resolution)
    padding = space.padding if scene.planner.padding is None else scene.planner.padding
    if obstacles is None:
        obstacles = [obstacle_from_spec(o, scene.folder) for o in scene.obstacles]
    checker = CollisionChecker(robot, obstacles, padding=padding, base_pose=base)
    return World(scene, robot, space, checker, LocalPlanner(space, checker), base)
