"""MoveIt planning scenes in: a ``moveit_msgs/PlanningScene`` (YAML or JSON, as ``ros2 topic
echo`` or ``rosbag`` dumps write it), MoveIt's ``.scene`` text format, and a
``moveit_msgs/MotionPlanRequest``'s start state and joint-goal constraints, turned into a
workbench scene document (validated by :func:`workbench.scenes.schema.parse_scene`).

MoveIt places each collision object at its ``pose`` in its header frame, and each primitive or
mesh at its own pose relative to the object; here every part becomes one obstacle at the
composed pose. Poses are read as MoveIt's messages write them (mappings ``x, y, z`` and ``x,
y, z, w``) and as MotionBenchMaker's files do (lists ``[x, y, z]`` and ``[x, y, z, w]``). The
planning frame is empty, ``world``, the robot's root link (the robot stands at the origin) or
a fixed frame the scene defines; an object in another frame is refused with a warning, since
the importer cannot know where it is, and a file whose objects all end so is an error. Joint
values are fitted to the robot (:func:`conform_to_robot`): joints it does not plan (mimic,
fixed, unknown) are left out and values beyond a limit are clamped, each with a warning.
Parts the workbench cannot represent (attached objects, octomaps, planes, path constraints,
...) are named in warnings, never dropped silently; cones are refused with an error.

The way back: :func:`planning_scene_message` and :func:`motion_plan_request_message` write a
scene of boxes, spheres and cylinders, its start and a joint goal as MoveIt's messages, the way
MotionBenchMaker writes them (lists, objects in the robot's root link), for the benchmark of
:mod:`workbench.bench.mbm`.

Like :mod:`workbench.scenes.schema`, this module never imports the geometry stack.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from workbench.paths import atomic_write
from workbench.scenes.files import scene_to_yaml
from workbench.scenes.schema import Scene, SceneError, parse_scene

WORLD_FRAMES = {"", "world", "/world"}
PRIMITIVE_TYPES = {1: "box", 2: "sphere", 3: "cylinder", 4: "cone"}
_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)   # libyaml's parser: ~10x faster on MoveIt's files
OPERATIONS = {0: "add", 1: "remove", 2: "append", 3: "move"}


@dataclass
class ImportedScene:
    """A scene document, the warnings of the import, and the mesh parts to write next to it
    (file name -> vertices (N, 3), triangles (M, 3))."""

    scene: dict
    warnings: list[str] = field(default_factory=list)
    meshes: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    def validated(self, folder: Path | None = None) -> Scene:
        return parse_scene(self.scene, source=f"imported {self.scene.get('name', 'scene')!r}", folder=folder)

    def save(self, path: str | Path) -> Scene:
        """Write the scene (YAML, or JSON for ``.json``) and its meshes (OBJ, same folder)."""
        path = Path(path)
        scene = self.validated(path.resolve().parent)
        for name, (vertices, triangles) in self.meshes.items():
            atomic_write(path.parent / name, _obj_text(vertices, triangles))
        text = json.dumps(scene.model_dump(mode="json", exclude_none=True), indent=2) if path.suffix == ".json" \
            else scene_to_yaml(scene)
        atomic_write(path, text)
        return scene


# ----------------------------------------------------------------------------- entry points
def import_moveit(scene_path: str | Path, request_path: str | Path | None = None, robot: str | None = None,
                  root_link: str | None = None, mesh_prefix: str | None = None) -> ImportedScene:
    """Read a planning scene file (``.scene`` text, or YAML/JSON message) and optionally a
    motion-plan request file. ``robot`` names the workbench robot (default: the message's
    ``robot_model_name``); ``root_link`` is a further name of the planning frame;
    ``mesh_prefix`` starts the names of written mesh files (default: the scene file's stem)."""
    scene_path = Path(scene_path)
    text = _read(scene_path)
    prefix = mesh_prefix or scene_path.stem
    frames = WORLD_FRAMES | ({root_link} if root_link else set())
    if scene_path.suffix == ".scene":
        imported = scene_from_text(text, robot, prefix)
    else:
        imported = scene_from_message(_parse_document(text, scene_path), robot, frames, prefix)
    if request_path is not None:
        request_path = Path(request_path)
        apply_request(imported, _parse_document(_read(request_path), request_path))
    conform_to_robot(imported)
    imported.validated()
    return imported


def scene_from_message(message: Any, robot: str | None = None, frames: set[str] = WORLD_FRAMES,
                       mesh_prefix: str = "scene") -> ImportedScene:
    """A ``moveit_msgs/PlanningScene`` (parsed YAML/JSON) as a workbench scene."""
    message = _mapping(message, "planning scene")
    warnings: list[str] = []
    robot = robot or message.get("robot_model_name") or None
    if not robot:
        raise SceneError("planning scene: no robot_model_name; name the workbench robot (--robot)")
    name = str(message.get("name") or "moveit_scene")
    imported = ImportedScene({"version": 1, "name": name, "robot": {"urdf": str(robot)}, "obstacles": []}, warnings)
    model = robot_model(str(robot))
    frames = frames | ({model.root_link} if model is not None else set())
    frame_poses = {frame: np.eye(4) for frame in frames} | _fixed_frames(message, warnings)
    world = _mapping(message.get("world") or {}, "world")
    objects = _sequence(world.get("collision_objects"), "world.collision_objects")
    for index, item in enumerate(objects):
        _add_object(imported, _mapping(item, f"world.collision_objects[{index}]"), frame_poses, mesh_prefix)
    added = [item for item in objects if isinstance(item, dict) and item.get("operation", 0) in (0, "add", "ADD")]
    if added and not imported.scene["obstacles"]:
        raise SceneError(f"none of the {len(added)} collision objects could be imported: "
                         + "; ".join(warning for warning in warnings if warning.startswith("object ")))
    octomap = world.get("octomap") or {}
    if isinstance(octomap, dict) and (octomap.get("octomap") or {}).get("data"):
        warnings.append("world.octomap: octomaps are not imported (give voxels to the exploration instead)")
    state = _mapping(message.get("robot_state") or {}, "robot_state")
    for index, item in enumerate(_sequence(state.get("attached_collision_objects"), "robot_state.attached_collision_objects")):
        item = _mapping(item, f"robot_state.attached_collision_objects[{index}]")
        obj_id = (item.get("object") or {}).get("id", f"#{index}")
        warnings.append(f"attached object {obj_id!r} on link {item.get('link_name', '?')!r}: attached objects are not imported")
    start = _joint_state(state.get("joint_state"), "robot_state.joint_state", warnings)
    if start:
        imported.scene["start"] = start
    for key, what in (("allowed_collision_matrix", "the allowed-collision matrix (the robot's groups file decides)"),
                      ("link_padding", "link padding"), ("link_scale", "link scaling"),
                      ("object_colors", "object colours")):
        value = message.get(key)
        if value and (not isinstance(value, dict) or any(value.values())):
            warnings.append(f"{key}: {what} is not imported")
    if message.get("is_diff"):
        warnings.append("is_diff: the scene is a difference; it was imported as a whole scene")
    return imported


def scene_from_text(text: str, robot: str | None, mesh_prefix: str = "scene") -> ImportedScene:
    """MoveIt's ``.scene`` text format (both the format with object poses, MoveIt 1.1 and
    later, and the older one without)."""
    if not robot:
        raise SceneError(".scene file: the format names no robot; name the workbench robot (--robot)")
    lines = [line.strip() for line in text.splitlines()]
    reader = _Lines(lines)
    name = reader.next("scene name").rstrip("+").strip() or "moveit_scene"
    imported = ImportedScene({"version": 1, "name": name, "robot": {"urdf": robot}, "obstacles": []})
    new_format = None   # as MoveIt decides: the line after the first object's name holds spaces
    while not reader.done():
        line = reader.next("object")
        if line == ".":
            break
        if not line.startswith("*"):
            raise SceneError(f".scene line {reader.index}: expected '* object name', got {line!r}")
        obj_id = line[1:].strip()
        if new_format is None:
            new_format = " " in reader.peek()
        object_pose = _text_pose(reader, obj_id) if new_format else np.eye(4)
        count = reader.integer(f"object {obj_id!r}: number of shapes")
        parts = []
        for index in range(count):
            kind = reader.next(f"object {obj_id!r}: shape type").lower()
            where = f"object {obj_id!r} shape {index}"
            if kind == "box":
                part = {"shape": "box", "size": reader.numbers(3, f"{where}: box size")}
            elif kind == "sphere":
                part = {"shape": "sphere", "radius": reader.numbers(1, f"{where}: sphere radius")[0]}
            elif kind == "cylinder":
                radius, length = reader.numbers(2, f"{where}: cylinder radius and length")
                part = {"shape": "cylinder", "radius": radius, "length": length}
            elif kind == "cone":
                raise SceneError(f"{where}: cones are not supported by the workbench's collision checker; "
                                 "replace it by a cylinder or a mesh")
            elif kind == "mesh":
                vertices_count, triangles_count = reader.integers(2, f"{where}: mesh counts")
                vertices = np.array([reader.numbers(3, f"{where}: vertex") for _ in range(vertices_count)]).reshape(-1, 3)
                triangles = np.array([reader.integers(3, f"{where}: triangle") for _ in range(triangles_count)]).reshape(-1, 3)
                part = {"shape": "mesh", "mesh_data": _checked_mesh(vertices, triangles, where)}
            elif kind == "plane":
                reader.numbers(4, f"{where}: plane coefficients")
                part = None
                imported.warnings.append(f"{where}: planes are not imported (infinite half-spaces)")
            else:
                raise SceneError(f".scene line {reader.index}: {where}: unknown shape type {kind!r}")
            pose = object_pose @ _text_pose(reader, obj_id)
            reader.numbers(4, f"{where}: colour")
            if part is not None:
                parts.append((part, pose))
        if new_format:
            subframes = reader.integer(f"object {obj_id!r}: number of subframes")
            for _ in range(subframes):
                reader.next("subframe name")
                _text_pose(reader, obj_id)
            if subframes:
                imported.warnings.append(f"object {obj_id!r}: {subframes} subframe(s) not imported")
        _add_parts(imported, obj_id, parts, mesh_prefix)
    return imported


def apply_request(imported: ImportedScene, request: Any) -> None:
    """A ``moveit_msgs/MotionPlanRequest`` (or a MoveGroup goal holding one as ``request``):
    its start state, joint-goal constraints (several: a goal set), group, planning time."""
    request = _mapping(request, "motion plan request")
    if "request" in request and isinstance(request["request"], dict):
        request = request["request"]
    scene, warnings = imported.scene, imported.warnings
    state = _mapping(request.get("start_state") or {}, "start_state")
    start = _joint_state(state.get("joint_state"), "start_state.joint_state", warnings)
    if start:
        scene["start"] = {**scene.get("start", {}), **start}
    if _sequence(state.get("attached_collision_objects"), "start_state.attached_collision_objects"):
        warnings.append("start_state.attached_collision_objects: attached objects are not imported")
    goals = []
    for index, constraints in enumerate(_sequence(request.get("goal_constraints"), "goal_constraints")):
        constraints = _mapping(constraints, f"goal_constraints[{index}]")
        goal = {}
        for k, item in enumerate(_sequence(constraints.get("joint_constraints"), f"goal_constraints[{index}].joint_constraints")):
            item = _mapping(item, f"goal_constraints[{index}].joint_constraints[{k}]")
            if "joint_name" not in item or "position" not in item:
                raise SceneError(f"goal_constraints[{index}].joint_constraints[{k}]: needs joint_name and position")
            goal[str(item["joint_name"])] = _number(item["position"], f"joint constraint {item['joint_name']!r} position")
            if item.get("tolerance_above") or item.get("tolerance_below"):
                warnings.append(f"goal_constraints[{index}]: joint {item['joint_name']!r} tolerances are not imported "
                                "(the goal is the exact position)")
        for key in ("position_constraints", "orientation_constraints", "visibility_constraints"):
            if constraints.get(key):
                warnings.append(f"goal_constraints[{index}].{key}: only joint goals are imported")
        if goal:
            goals.append(goal)
    if len(goals) == 1:
        scene["goal"] = goals[0]
    elif goals:
        scene["goal_set"] = goals
    path_constraints = request.get("path_constraints") or {}
    if isinstance(path_constraints, dict) and any(path_constraints.get(k) for k in path_constraints if k != "name"):
        warnings.append("path_constraints: path constraints are not imported")
    if request.get("trajectory_constraints") and (request["trajectory_constraints"] or {}).get("constraints"):
        warnings.append("trajectory_constraints: trajectory constraints are not imported")
    if request.get("group_name"):
        scene["active_joints"] = str(request["group_name"])
    if request.get("allowed_planning_time"):
        scene["planner"] = {**scene.get("planner", {}),
                            "time_limit": _number(request["allowed_planning_time"], "allowed_planning_time")}
    if request.get("planner_id"):
        warnings.append(f"planner_id {request['planner_id']!r}: MoveIt planner names are not mapped; "
                        "the scene uses the workbench's default planner")


# ----------------------------------------------------------------------------- the robot
@dataclass(frozen=True)
class RobotModel:
    """What the import needs of a robot, read from its URDF as text (no geometry stack): its
    root link, the joints it plans with their limits, and the joints that follow another."""

    root_link: str
    limits: dict[str, tuple[float, float]]
    followers: dict[str, str]
    fixed: frozenset[str]


def robot_model(robot: str, folder: Path | None = None) -> RobotModel | None:
    """The :class:`RobotModel` of a built-in robot's name or a URDF path (None: not found)."""
    from xml.etree import ElementTree

    from workbench.paths import ROBOTS_DIR

    path = Path(robot) if robot.endswith(".urdf") else ROBOTS_DIR / robot / f"{robot}.urdf"
    if not path.is_absolute() and folder is not None and robot.endswith(".urdf"):
        path = folder / path
    try:
        root = ElementTree.parse(path).getroot()
    except (OSError, ElementTree.ParseError):
        return None
    children = {joint.find("child").get("link") for joint in root.iter("joint") if joint.find("child") is not None}
    links = [link.get("name") for link in root.iter("link")]
    limits, followers, fixed = {}, {}, set()
    for joint in root.iter("joint"):
        name, kind = joint.get("name"), joint.get("type")
        if joint.find("mimic") is not None:
            followers[name] = joint.find("mimic").get("joint")
        elif kind in ("revolute", "prismatic"):
            limit = joint.find("limit")
            lower = float(limit.get("lower", "-inf")) if limit is not None else -math.inf
            upper = float(limit.get("upper", "inf")) if limit is not None else math.inf
            limits[name] = (lower, upper)
        elif kind == "continuous":
            limits[name] = (-math.inf, math.inf)
        elif kind == "fixed":
            fixed.add(name)
    roots = [link for link in links if link not in children]
    return RobotModel(roots[0] if roots else "", limits, followers, frozenset(fixed))


def conform_to_robot(imported: ImportedScene) -> None:
    """Fit the scene's start, goal and goal set to its robot: joints that follow another (mimic)
    or are fixed are left out and values beyond a joint's limits are clamped to the limit, each
    named in a warning; a joint the robot does not have stays, for the scene's check to name.
    Joints a goal does not name keep the start's values, as in MoveIt.
    (A MoveIt joint state names every joint, the fingers' mimic joint included, and MoveIt keeps
    values a little beyond the URDF's limits.)"""
    scene = imported.scene
    model = robot_model(str(scene["robot"]["urdf"]))
    if model is None:
        return
    fields = [("start", scene.get("start")), ("goal", scene.get("goal"))]
    fields += [(f"goal_set[{i}]", goal) for i, goal in enumerate(scene.get("goal_set") or [])]
    for where, values in fields:
        if not isinstance(values, dict):
            continue
        for name in [name for name in values if name in model.followers or name in model.fixed]:
            reason = f"follows {model.followers[name]!r}" if name in model.followers else "a fixed joint"
            imported.warnings.append(f"{where}: joint {name!r} left out ({reason})")
            del values[name]
        for name, value in values.items():
            if name not in model.limits:
                continue            # not the robot's: the scene's check names it
            lower, upper = model.limits[name]
            clamped = min(max(value, lower), upper)
            if clamped != value:
                imported.warnings.append(f"{where}: joint {name!r} at {value:g} is beyond its limit; clamped to "
                                         f"{clamped:g}")
                values[name] = clamped
    start = scene.get("start")
    if isinstance(start, dict):   # MoveIt's joint goals leave the other joints where the start has them
        for where, values in fields[1:]:
            if isinstance(values, dict):
                for name, value in start.items():
                    values.setdefault(name, value)


# ----------------------------------------------------------------------------- objects
def _add_object(imported: ImportedScene, item: dict, frame_poses: dict[str, np.ndarray], mesh_prefix: str) -> None:
    obj_id = str(item.get("id") or "")
    if not obj_id:
        raise SceneError("collision object without an id")
    operation = item.get("operation", 0)
    operation = OPERATIONS.get(operation, operation) if not isinstance(operation, str) else operation.lower()
    if operation != "add":
        imported.warnings.append(f"object {obj_id!r}: operation {operation!r} is not applied (only ADD objects are imported)")
        return
    frame = str((item.get("header") or {}).get("frame_id", "") or "")
    if frame not in frame_poses:
        known = sorted(name for name in frame_poses if name)
        imported.warnings.append(f"object {obj_id!r} was not imported: its frame {frame!r} is unknown here (known: "
                                 f"{', '.join(known)}; name another planning frame with --root-link)")
        return
    object_pose = _pose(item.get("pose"), f"object {obj_id!r} pose", imported.warnings) \
        if item.get("pose") is not None else np.eye(4)
    frame_pose = frame_poses[frame]
    parts = []
    for index, (primitive, pose) in enumerate(_with_poses(item, obj_id, "primitives", "primitive_poses")):
        where = f"object {obj_id!r} primitive {index}"
        parts.append((_primitive(_mapping(primitive, where), where),
                      frame_pose @ object_pose @ _pose(pose, f"{where} pose", imported.warnings)))
    for index, (mesh, pose) in enumerate(_with_poses(item, obj_id, "meshes", "mesh_poses")):
        where = f"object {obj_id!r} mesh {index}"
        mesh = _mapping(mesh, where)
        vertices = np.array([[_number(v.get(k), f"{where} vertex") for k in "xyz"]
                             for v in _sequence(mesh.get("vertices"), f"{where} vertices")]).reshape(-1, 3)
        triangles = np.array([_mapping(t, f"{where} triangle").get("vertex_indices")
                              for t in _sequence(mesh.get("triangles"), f"{where} triangles")]).reshape(-1, 3)
        parts.append(({"shape": "mesh", "mesh_data": _checked_mesh(vertices, triangles, where)},
                      frame_pose @ object_pose @ _pose(pose, f"{where} pose", imported.warnings)))
    if item.get("planes"):
        imported.warnings.append(f"object {obj_id!r}: {len(item['planes'])} plane(s) not imported (infinite half-spaces)")
    if item.get("subframe_names"):
        imported.warnings.append(f"object {obj_id!r}: subframes {list(item['subframe_names'])} not imported")
    if not parts and not item.get("planes"):
        imported.warnings.append(f"object {obj_id!r}: no primitives or meshes; nothing imported")
    _add_parts(imported, obj_id, parts, mesh_prefix)


def _with_poses(item: dict, obj_id: str, parts_key: str, poses_key: str) -> list[tuple[Any, Any]]:
    """An object's parts (``primitives`` or ``meshes``) with their poses, which must pair up."""
    parts = _sequence(item.get(parts_key), f"object {obj_id!r} {parts_key}")
    poses = _sequence(item.get(poses_key), f"object {obj_id!r} {poses_key}")
    if len(poses) != len(parts):
        raise SceneError(f"object {obj_id!r}: {len(parts)} {parts_key} but {len(poses)} {poses_key}")
    return list(zip(parts, poses))


def _fixed_frames(message: dict, warnings: list[str]) -> dict[str, np.ndarray]:
    """The frames of ``fixed_frame_transforms`` given relative to the planning frame."""
    named = {}
    for index, item in enumerate(_sequence(message.get("fixed_frame_transforms"), "fixed_frame_transforms")):
        item = _mapping(item, f"fixed_frame_transforms[{index}]")
        parent = str((item.get("header") or {}).get("frame_id", "") or "")
        child = str(item.get("child_frame_id") or "")
        if parent not in WORLD_FRAMES or not child:
            warnings.append(f"fixed_frame_transforms[{index}]: {child!r} in {parent!r} is not relative to the "
                            "planning frame; not used")
            continue
        transform = _mapping(item.get("transform") or {}, f"fixed_frame_transforms[{index}].transform")
        pose = {"position": transform.get("translation") or {}, "orientation": transform.get("rotation") or {}}
        named[child] = _pose(pose, f"fixed frame {child!r}", warnings)
    return named


def _primitive(primitive: dict, where: str) -> dict:
    kind = primitive.get("type")
    kind = PRIMITIVE_TYPES.get(kind, kind) if not isinstance(kind, str) else kind.lower()
    dims = [_number(d, f"{where} dimensions") for d in _sequence(primitive.get("dimensions"), f"{where} dimensions")]
    needed = {"box": 3, "sphere": 1, "cylinder": 2, "cone": 2}
    if kind not in needed:
        raise SceneError(f"{where}: unknown primitive type {primitive.get('type')!r} (BOX=1, SPHERE=2, CYLINDER=3)")
    if kind == "cone":
        raise SceneError(f"{where}: cones are not supported by the workbench's collision checker; "
                         "replace it by a cylinder or a mesh")
    if len(dims) < needed[kind]:
        raise SceneError(f"{where}: a {kind} needs {needed[kind]} dimensions, got {len(dims)}")
    if kind == "box":
        return {"shape": "box", "size": dims[:3]}
    if kind == "sphere":
        return {"shape": "sphere", "radius": dims[0]}
    return {"shape": "cylinder", "length": dims[0], "radius": dims[1]}   # CYLINDER_HEIGHT = 0, CYLINDER_RADIUS = 1


def _add_parts(imported: ImportedScene, obj_id: str, parts: list[tuple[dict, np.ndarray]], mesh_prefix: str) -> None:
    for index, (part, pose) in enumerate(parts):
        name = obj_id if len(parts) == 1 else f"{obj_id}/{index}"
        part = dict(part)
        if "mesh_data" in part:
            file_name = f"{mesh_prefix}_{_file_safe(name)}.obj"
            imported.meshes[file_name] = part.pop("mesh_data")
            part["mesh"] = file_name
        position, rpy = pose_to_position_rpy(pose)
        imported.scene["obstacles"].append({"name": name, **part, "position": position, "rpy": rpy})


def _checked_mesh(vertices: np.ndarray, triangles: np.ndarray, where: str) -> tuple[np.ndarray, np.ndarray]:
    if len(triangles) == 0:
        raise SceneError(f"{where}: a mesh without triangles")
    if not np.all(np.isfinite(vertices)):
        raise SceneError(f"{where}: mesh vertices must be finite numbers")
    triangles = np.asarray(triangles)
    if not np.issubdtype(triangles.dtype, np.integer) or triangles.min() < 0 or triangles.max() >= len(vertices):
        raise SceneError(f"{where}: triangle vertex indices must be integers in 0..{len(vertices) - 1}")
    return vertices.astype(float), triangles.astype(np.int64)


# ----------------------------------------------------------------------------- poses
def pose_to_position_rpy(pose: np.ndarray) -> tuple[list[float], list[float]]:
    """Position and roll-pitch-yaw (fixed axes x, y, z, as
    :func:`~workbench.scenes.schema.pose_matrix` reads them) of a 4x4 pose."""
    R = pose[:3, :3]
    pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    if math.cos(pitch) > 1e-9:
        roll, yaw = math.atan2(R[2, 1], R[2, 2]), math.atan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: only roll - yaw (or roll + yaw) is determined; put it all in roll
        roll, yaw = math.atan2(-R[1, 2], R[1, 1]), 0.0
    return [float(v) for v in pose[:3, 3]], [roll, pitch, yaw]


def quaternion_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w), ROS order."""
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _as_mapping(value: Any, keys: str, where: str) -> dict:
    """A position or quaternion as a mapping; MotionBenchMaker writes them as lists."""
    if isinstance(value, (list, tuple)):
        if len(value) != len(keys):
            raise SceneError(f"{where}: a list of {len(keys)} numbers ({', '.join(keys)}), got {len(value)}")
        return dict(zip(keys, value))
    return _mapping(value or {}, where)


def _pose(message: Any, where: str, warnings: list[str]) -> np.ndarray:
    message = _mapping(message, where)
    position = _as_mapping(message.get("position"), "xyz", f"{where}.position")
    orientation = _as_mapping(message.get("orientation"), "xyzw", f"{where}.orientation")
    pose = np.eye(4)
    pose[:3, 3] = [_number(position.get(k, 0.0), f"{where}.position.{k}") for k in "xyz"]
    quaternion = np.array([_number(orientation.get(k, 1.0 if k == "w" else 0.0), f"{where}.orientation.{k}")
                           for k in "xyzw"])
    norm = float(np.linalg.norm(quaternion))
    if norm < 1e-9:
        warnings.append(f"{where}: empty quaternion taken as no rotation (as MoveIt does)")
        return pose
    pose[:3, :3] = quaternion_matrix(*(quaternion / norm))
    return pose


def _text_pose(reader: _Lines, obj_id: str) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = reader.numbers(3, f"object {obj_id!r}: position")
    quaternion = np.array(reader.numbers(4, f"object {obj_id!r}: orientation (x y z w)"))
    norm = float(np.linalg.norm(quaternion))
    if norm < 1e-9:
        raise SceneError(f".scene line {reader.index}: object {obj_id!r}: orientation is not a rotation (all zero)")
    pose[:3, :3] = quaternion_matrix(*(quaternion / norm))
    return pose


def _joint_state(message: Any, where: str, warnings: list[str]) -> dict[str, float]:
    if not message:
        return {}
    message = _mapping(message, where)
    names = [str(n) for n in _sequence(message.get("name"), f"{where}.name")]
    positions = [_number(p, f"{where}.position") for p in _sequence(message.get("position"), f"{where}.position")]
    if len(names) != len(positions):
        raise SceneError(f"{where}: {len(names)} names but {len(positions)} positions")
    if message.get("velocity") or message.get("effort"):
        warnings.append(f"{where}: velocities and efforts are not imported")
    return dict(zip(names, positions))


# ----------------------------------------------------------------------------- reading
class _Lines:
    def __init__(self, lines: list[str]):
        self.lines = lines
        self.index = 0

    def done(self) -> bool:
        while self.index < len(self.lines) and not self.lines[self.index]:
            self.index += 1
        return self.index >= len(self.lines)

    def peek(self) -> str:
        return "" if self.done() else self.lines[self.index]

    def next(self, what: str) -> str:
        if self.done():
            raise SceneError(f".scene file ends early: expected {what}")
        self.index += 1
        return self.lines[self.index - 1]

    def numbers(self, count: int, what: str) -> list[float]:
        line = self.next(what)
        try:
            values = [float(v) for v in line.split()]
        except ValueError:
            values = []
        if len(values) != count or not all(math.isfinite(v) for v in values):
            raise SceneError(f".scene line {self.index}: {what}: expected {count} finite numbers, got {line!r}")
        return values

    def integers(self, count: int, what: str) -> list[int]:
        line = self.next(what)
        values = line.split()
        if len(values) != count or not all(v.isdigit() for v in values):
            raise SceneError(f".scene line {self.index}: {what}: expected {count} indices, got {line!r}")
        return [int(v) for v in values]

    def integer(self, what: str) -> int:
        line = self.next(what)
        if not line.isdigit():
            raise SceneError(f".scene line {self.index}: {what}: expected a count, got {line!r}")
        return int(line)


def _read(path: Path) -> str:
    try:
        return path.read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise SceneError(f"cannot read {path}: {error}") from error


def _parse_document(text: str, path: Path) -> Any:
    try:
        return json.loads(text) if path.suffix == ".json" else yaml.load(text, Loader=_YAML_LOADER)
    except (ValueError, yaml.YAMLError) as error:
        raise SceneError(f"cannot parse {path.name}: {error}") from error


def _mapping(value: Any, where: str) -> dict:
    if not isinstance(value, dict):
        raise SceneError(f"{where}: expected a mapping, got {type(value).__name__}")
    return value


def _sequence(value: Any, where: str) -> list:
    if value is None:
        return []
    if not isinstance(value, (list, tuple)):
        raise SceneError(f"{where}: expected a list, got {type(value).__name__}")
    return list(value)


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SceneError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def _file_safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)


def _obj_text(vertices: np.ndarray, triangles: np.ndarray) -> str:
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in triangles]
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- writing
def planning_scene_message(scene: Scene, start: dict[str, float]) -> dict:
    """A ``moveit_msgs/PlanningScene`` of ``scene``'s obstacles and the robot at ``start``, as
    MotionBenchMaker writes it: positions and quaternions as lists, every obstacle one collision
    object in the robot's root link, the joint state naming the joints that follow another
    (mimic) too. Boxes, spheres and cylinders are written; other shapes are refused."""
    model = _written_robot(scene)
    objects = []
    for obstacle in scene.obstacles:
        position, orientation = _list_pose(obstacle.pose())
        objects.append({"header": {"frame_id": model.root_link}, "id": obstacle.name,
                        "pose": {"position": position, "orientation": orientation},
                        "primitives": [_primitive_message(obstacle)],
                        "primitive_poses": [{"position": [0.0, 0.0, 0.0], "orientation": [0.0, 0.0, 0.0, 1.0]}],
                        "operation": 0})
    return {"name": scene.name, "robot_model_name": scene.robot.urdf,
            "fixed_frame_transforms": [{"header": {"frame_id": "world"}, "child_frame_id": model.root_link,
                                        "transform": {"translation": [0.0, 0.0, 0.0],
                                                      "rotation": [0.0, 0.0, 0.0, 1.0]}}],
            "robot_state": {"joint_state": _joint_state_message(start, model)},
            "world": {"collision_objects": objects}, "is_diff": False}


def motion_plan_request_message(scene: Scene, start: dict[str, float], goal: dict[str, float], group: str,
                                planning_time: float) -> dict:
    """A ``moveit_msgs/MotionPlanRequest`` from ``start`` to the joint goal ``goal`` (the joints
    of ``group``), as MotionBenchMaker writes it."""
    model = _written_robot(scene)
    constraints = [{"joint_name": name, "position": float(value), "tolerance_above": 0.0, "tolerance_below": 0.0,
                    "weight": 1.0} for name, value in goal.items()]
    return {"group_name": group, "allowed_planning_time": float(planning_time), "num_planning_attempts": 1,
            "start_state": {"joint_state": _joint_state_message(start, model)},
            "goal_constraints": [{"joint_constraints": constraints}]}


def matrix_quaternion(R: np.ndarray) -> list[float]:
    """The unit quaternion (x, y, z, w), ROS order, of a rotation matrix (the inverse of
    :func:`quaternion_matrix`; Shepperd's method, stable for every rotation)."""
    R = np.asarray(R, dtype=float)
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4]
    elif R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s]
    elif R[1, 1] >= R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4, (R[1, 0] - R[0, 1]) / s]
    return [float(v) for v in q]


def _written_robot(scene: Scene) -> RobotModel:
    model = robot_model(scene.robot.urdf, Path(scene.folder) if scene.folder else None)
    if model is None:
        raise SceneError(f"robot {scene.robot.urdf!r}: its URDF cannot be read, so its root link is unknown")
    if any(scene.robot.base_position) or any(scene.robot.base_rpy):
        raise SceneError("a MoveIt planning scene places the robot at its root link: write scenes whose robot "
                         "base is at the origin (base_position and base_rpy zero)")
    return model


def _primitive_message(obstacle) -> dict:
    if obstacle.shape == "box":
        return {"type": "box", "dimensions": [float(s) for s in obstacle.size]}
    if obstacle.shape == "sphere":
        return {"type": "sphere", "dimensions": [float(obstacle.radius)]}
    if obstacle.shape == "cylinder":    # CYLINDER_HEIGHT = 0, CYLINDER_RADIUS = 1
        return {"type": "cylinder", "dimensions": [float(obstacle.length), float(obstacle.radius)]}
    raise SceneError(f"obstacle {obstacle.name!r}: a {obstacle.shape} is not written to a MoveIt planning scene "
                     "(boxes, spheres and cylinders are)")


def _list_pose(pose: np.ndarray) -> tuple[list[float], list[float]]:
    return [float(v) for v in pose[:3, 3]], matrix_quaternion(pose[:3, :3])


def _joint_state_message(values: dict[str, float], model: RobotModel) -> dict:
    """Every joint of ``values`` and each joint that follows one of them (as MoveIt names them)."""
    state = {name: float(value) for name, value in values.items()}
    for follower, leader in model.followers.items():
        if leader in state:
            state[follower] = state[leader]
    return {"name": list(state), "position": list(state.values())}
