"""A scene's world: the robot it names, its metric, the padded collision world and the local
planner (:func:`build_world`), and the checks only the robot model can do
(:func:`resolve_configuration`, :func:`check_scene`). The schema itself is
:mod:`workbench.scenes.schema`, files :mod:`workbench.scenes.files`.
"""

from __future__ import annotations

import collections
import dataclasses
import json
import threading
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import trimesh

from workbench.collision.checker import CollisionChecker, Obstacle
from workbench.model.robot import Robot, RobotModelError, Shape
from workbench.planning.local_planner import LocalPlanner
from workbench.planning.space import ConfigurationSpace
from workbench.scenes.schema import MAX_LENGTH, ConfigurationSpec, ObstacleSpec, Scene, SceneError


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
    """A configuration vector from a scene's configuration spec, checked to be finite and
    within the joint limits."""
    if isinstance(spec, str):
        if spec not in robot.named_configurations:
            raise SceneError(f"{field_name}: unknown named configuration {spec!r} of robot {robot.name}; "
                             f"known: {sorted(robot.named_configurations)}")
        q = robot.named_configurations[spec].copy()
    elif isinstance(spec, dict):
        unknown = [j for j in spec if j not in robot.joint_index]
        if unknown:
            raise SceneError(f"{field_name}: unknown joint(s) {unknown} of robot {robot.name}")
        q = robot.configuration({joint: _joint_value(value, field_name) for joint, value in spec.items()})
    elif isinstance(spec, (list, tuple, np.ndarray)):
        if len(spec) != robot.dof:
            raise SceneError(f"{field_name}: {len(spec)} values given, robot {robot.name} has {robot.dof} joints")
        q = np.array([_joint_value(value, field_name) for value in spec], dtype=float)
    else:
        raise SceneError(f"{field_name}: expected a mapping of joint values, a list of {robot.dof} values "
                         f"or a named configuration, got {type(spec).__name__}")
    if not np.all(np.isfinite(q)):
        raise SceneError(f"{field_name}: joint values must be finite numbers")
    outside = [robot.joint_names[i] for i in np.flatnonzero((q < robot.lower - 1e-9) | (q > robot.upper + 1e-9))]
    if outside:
        raise SceneError(f"{field_name}: joint(s) {outside} outside their limits")
    return q


def _joint_value(value, field_name: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SceneError(f"{field_name}: joint values must be numbers, got {value!r}")
    return float(value)


def load_robot(scene: Scene) -> Robot:
    """The scene's robot model, freshly loaded (a built-in name or a URDF path relative to
    the scene's folder)."""
    return _load_robot(scene.robot.urdf, str(scene.folder))


def robot_stamp(urdf: str, folder: str) -> tuple:
    """What a loaded robot depends on besides its name: for a URDF file, the names and time
    stamps of the files beside it (the URDF, its SRDF or groups file); a built-in robot ships
    with the package and has none."""
    if not urdf.endswith(".urdf"):
        return ()
    directory = (Path(folder) / urdf).parent
    try:
        return tuple(sorted((p.name, p.stat().st_mtime_ns) for p in directory.iterdir() if p.is_file()))
    except OSError:
        return ()


@lru_cache(maxsize=16)
def _cached_robot(urdf: str, folder: str, stamp: tuple) -> Robot:
    return _load_robot(urdf, folder)


def robot_of(scene: Scene) -> Robot:
    """The scene's robot model, loaded once per URDF and its files' time stamps
    (:func:`robot_stamp`) and shared: worlds and validation only read a robot (its groups,
    presets and tool link are set while it loads), so scenes of one robot share one model."""
    urdf = scene.robot.urdf
    folder = str(scene.folder) if urdf.endswith(".urdf") else ""   # a built-in name is found anywhere
    return _cached_robot(urdf, folder, robot_stamp(urdf, folder))


def _load_robot(urdf: str, folder: str) -> Robot:
    try:
        return Robot.from_urdf(Path(folder) / urdf) if urdf.endswith(".urdf") else Robot.load(urdf)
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
            raise SceneError(f"obstacle {spec.name!r}: mesh file {spec.mesh!r} not found")
        try:
            mesh = trimesh.load(str(path), force="mesh")
            vertices, faces = np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces)
        except Exception as error:  # noqa: BLE001 - trimesh raises many kinds for a file it cannot read
            raise SceneError(f"obstacle {spec.name!r}: cannot read mesh file {spec.mesh!r} "
                             f"({type(error).__name__})") from None
        if len(faces) == 0:
            raise SceneError(f"obstacle {spec.name!r}: mesh file {spec.mesh!r} holds no triangles")
        vertices = vertices * spec.scale
        bad = ~np.isfinite(vertices) | (np.abs(vertices) > MAX_LENGTH)
        if bad.any():
            raise SceneError(f"obstacle {spec.name!r}: mesh file {spec.mesh!r} has a vertex coordinate "
                             f"{float(vertices[bad][0])!r} (after scaling), not a finite number within "
                             f"+-{MAX_LENGTH:g} m")
        shape = Shape("mesh", vertices=vertices, faces=faces, source=str(path))
    else:
        shape = Shape(spec.shape, radius=spec.radius, length=spec.length or 0.0)
    return Obstacle(spec.name, shape, spec.pose())


def build_world(scene: Scene, obstacles: list[Obstacle] | None = None) -> World:
    """Robot (shared by the scenes of one robot, :func:`robot_of`), metric, padded collision
    world and local planner of a scene."""
    robot = robot_of(scene)
    base = scene.robot.base_pose()
    space = ConfigurationSpace(robot, resolution=scene.planner.resolution)
    padding = space.padding if scene.planner.padding is None else scene.planner.padding
    if obstacles is None:
        obstacles = [obstacle_from_spec(o, scene.folder) for o in scene.obstacles]
    checker = CollisionChecker(robot, obstacles, padding=padding, base_pose=base)
    return World(scene, robot, space, checker, LocalPlanner(space, checker), base)


# ---------------------------------------------------------------------- worlds kept warm
WARM_WORLDS = 4   # per thread: the worlds of the last scenes planned in
_warm = threading.local()


def world_fingerprint(scene: Scene) -> str:
    """What a scene's world depends on: its robot (name or file, with the file's time stamp),
    the robot's base, the metric's resolution, the padding and the obstacles (with the
    scene's folder, from which mesh paths start). Two scenes that differ elsewhere (start,
    goal, planner settings, tasks) share one world."""
    urdf = scene.robot.urdf
    stamp = robot_stamp(urdf, str(scene.folder))
    return json.dumps({"robot": [urdf, str(scene.folder), stamp], "base": [scene.robot.base_position,
                       scene.robot.base_rpy], "resolution": scene.planner.resolution,
                       "padding": scene.planner.padding,
                       "obstacles": [o.model_dump(mode="json", exclude_none=True) for o in scene.obstacles]},
                      sort_keys=True)


def warm_world(scene: Scene) -> World:
    """The world of ``scene``, built once per fingerprint (:func:`world_fingerprint`) and kept
    for the next requests of this thread: a second request on a scene pays nothing for its
    robot, meshes and collision models. The world is shared: never change its checker (the GUI
    builds its own worlds, which it edits). Per thread, because a checker serves one caller at
    a time."""
    cache = getattr(_warm, "worlds", None)
    if cache is None:
        cache = _warm.worlds = collections.OrderedDict()
    key = world_fingerprint(scene)
    world = cache.get(key)
    if world is None:
        world = cache[key] = build_world(scene)
        while len(cache) > WARM_WORLDS:
            cache.popitem(last=False)
    cache.move_to_end(key)
    return world if world.scene is scene else dataclasses.replace(world, scene=scene)
