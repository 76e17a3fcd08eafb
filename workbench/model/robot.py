"""Robot model: URDF kinematic tree, collision shapes, joint groups and batched forward kinematics.

Any URDF loads (revolute, continuous, prismatic, fixed and mimic joints; trees, not only
chains). The configuration vector holds the *planned* joints: actuated, not mimic, not locked.
Its order is the URDF's joint order unless the groups file gives ``joint_order``.

Groups file: ``<stem>.yaml`` next to the URDF, or ``<stem>.srdf`` as MoveIt writes it (see
:mod:`workbench.model.srdf`)::

    version: 1
    metric_unit: 0.01          # metres per unit of the C-space metric
    resolution: 5.0            # default edge-checking resolution, metric units
    joint_order: [a1, a2, ...] # optional
    locked_joints: {head_pan: 0.0}
    default_group: arm
    groups: {arm: [a1, a2, ...]}
    presets: [arm]
    collision_classes: {sensor: [sensor_head]}
    allowed_collisions: [[link_a, link_b]]
    named_configurations: {home: {a2: -1.57}}
    weights: {a1: 2.1}         # optional metric weights (metres per joint unit) overriding
                               # the automatic ones of workbench.planning.space
    joint_limits: {arm: {max_acceleration: 6.0, max_jerk: 60.0}}   # for trajectories, see
                               # workbench.model.joint_limits (velocities: the URDF's)
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import trimesh
import yaml
import yourdfpy

from workbench.model.joint_limits import JointLimitsError, moveit_joint_limits, read_joint_limits
from workbench.model.kinematics import KinematicArrays, KinematicsError, forward_kinematics, reference_fk
from workbench.model.shapes import LinkShape, Shape
from workbench.model.srdf import SrdfError, apply_srdf, passive_rest_values, read_srdf
from workbench.paths import ROBOTS_DIR


class RobotModelError(ValueError):
    """A robot description that cannot be loaded; the message names the offending part."""


# Bounds of every number a robot file holds (docs/security.md#numbers-that-enter): a NaN
# would make the collision filters' comparisons false, which reads as "no contact".
MAX_ROBOT_LENGTH = 1000.0     # m: joint and shape offsets, sizes, mesh vertices (after scaling)
MAX_JOINT_LIMIT = 1000.0      # rad or m
MAX_JOINT_VELOCITY = 1e6      # rad/s or m/s, as workbench.model.joint_limits.MAX_LIMIT
MAX_MESH_SCALE = 1000.0
MAX_LINKS = 500               # the kinematics walk chains recursively; no real robot comes close


def urdf_numbers(values, what: str, path: Path, high: float, positive: bool = False) -> np.ndarray:
    """The numbers of one URDF element as floats, each finite with magnitude at most ``high``
    (``positive``: also > 0); else a :class:`RobotModelError` naming the file, the element and
    the value."""
    try:
        numbers = np.array(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise RobotModelError(f"{path.name}: {what} is not a list of numbers ({values!r})") from None
    for number in numbers:
        if not math.isfinite(number) or abs(number) > high or (positive and number <= 0):
            rule = f" in (0, {high:g}]" if positive else (f" within +-{high:g}" if math.isfinite(high) else "")
            raise RobotModelError(f"{path.name}: {what} holds {float(number)!r}, not a finite number{rule}")
    return numbers


@dataclass(frozen=True)
class JointInfo:
    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    mimic: tuple[str, float, float] | None  # (source joint, multiplier, offset)
    velocity: float | None = None  # the URDF's <limit velocity> (None: missing or 0)


@dataclass
class Robot:
    """A kinematic tree with collision shapes; see the module docstring for the groups file."""

    name: str
    urdf_path: Path
    links: list[str]                       # topological order, root first
    joints: dict[str, JointInfo]           # by name, every URDF joint
    joint_names: list[str]                 # planned joints = configuration vector order
    lower: np.ndarray
    upper: np.ndarray
    shapes: list[LinkShape]
    groups: dict[str, list[str]] = field(default_factory=dict)
    presets: list[str] = field(default_factory=list)
    default_group: str | None = None
    locked_joints: dict[str, float] = field(default_factory=dict)
    collision_classes: dict[str, str] = field(default_factory=dict)  # link -> class
    allowed_collisions: set[frozenset[str]] = field(default_factory=set)
    named_configurations: dict[str, np.ndarray] = field(default_factory=dict)
    metric_unit: float = 0.01
    resolution: float = 1.0
    weight_overrides: dict[str, float] = field(default_factory=dict)
    # the groups file's joint_limits: {joint: {"velocity"?, "acceleration"?, "jerk"?}}, any moving joint
    motion_limits: dict[str, dict[str, float]] = field(default_factory=dict)
    groups_path: Path | None = None        # the groups YAML or SRDF read, if any
    end_effectors: dict[str, dict[str, str]] = field(default_factory=dict)   # SRDF end effectors
    tool_link: str | None = None           # the link IK and the GUI use as the tool (SRDF end effector)
    virtual_joint: dict[str, str] | None = None
    load_warnings: list[str] = field(default_factory=list)

    # ------------------------------------------------------------------ loading
    @classmethod
    def load(cls, name_or_path: str | Path) -> Robot:
        """Load a built-in robot by name (``robots/<name>/<name>.urdf``) or any URDF by path."""
        path = Path(name_or_path)
        if path.suffix.lower() != ".urdf":
            builtin = ROBOTS_DIR / str(name_or_path) / f"{name_or_path}.urdf"
            if not builtin.exists():
                known = sorted(p.name for p in ROBOTS_DIR.iterdir() if (p / f"{p.name}.urdf").exists())
                raise RobotModelError(f"unknown robot {str(name_or_path)!r}; built-in robots: {known}")
            path = builtin
        return cls.from_urdf(path)

    @classmethod
    def from_urdf(cls, path: str | Path, groups_path: str | Path | None = None) -> Robot:
        """Parse a URDF (and its groups YAML/SRDF, found next to it when not given)."""
        path = Path(path).resolve()
        if not path.is_file():
            raise RobotModelError(f"URDF not found: {path}")
        try:
            ElementTree.parse(path)
        except ElementTree.ParseError as error:
            raise RobotModelError(f"malformed URDF {path.name}: {error}") from error
        try:
            urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
        except Exception as error:  # yourdfpy raises plain ValueErrors and KeyErrors
            raise RobotModelError(f"malformed URDF {path.name}: {error}") from error
        if groups_path is None:
            for suffix in (".yaml", ".srdf"):
                candidate = path.with_suffix(suffix)
                if candidate.exists():
                    groups_path = candidate
                    break
        meta = _read_groups_file(Path(groups_path)) if groups_path else {}
        robot = _build_robot(urdf, path, meta)
        robot.groups_path = Path(groups_path).resolve() if groups_path else None
        return robot

    # ------------------------------------------------------------------ properties
    @property
    def dof(self) -> int:
        return len(self.joint_names)

    @cached_property
    def joint_index(self) -> dict[str, int]:
        return {name: i for i, name in enumerate(self.joint_names)}

    @cached_property
    def link_index(self) -> dict[str, int]:
        return {name: i for i, name in enumerate(self.links)}

    @cached_property
    def kinematics(self) -> KinematicArrays:
        try:
            return KinematicArrays.from_robot(self)
        except KinematicsError as error:
            raise RobotModelError(str(error)) from error

    def home(self) -> np.ndarray:
        """The zero configuration, clipped into the joint limits."""
        return np.clip(np.zeros(self.dof), self.lower, self.upper)

    def indices(self, joints: list[str] | str | None) -> np.ndarray:
        """Configuration indices of a group name, a list of joint names, or all joints."""
        if joints is None:
            return np.arange(self.dof)
        if isinstance(joints, str):
            if joints not in self.groups:
                raise RobotModelError(f"unknown joint group {joints!r} of robot {self.name}; groups: {sorted(self.groups)}")
            joints = self.groups[joints]
        unknown = [j for j in joints if j not in self.joint_index]
        if unknown:
            raise RobotModelError(f"unknown joint(s) {unknown} for robot {self.name}; planned joints: {self.joint_names}")
        return np.array([self.joint_index[j] for j in joints], dtype=np.int64)

    def configuration(self, values: dict[str, float] | None = None, base: np.ndarray | None = None) -> np.ndarray:
        """A configuration from joint values by name, starting from ``base`` (default home)."""
        q = self.home() if base is None else np.array(base, dtype=float)
        for joint, value in (values or {}).items():
            if joint not in self.joint_index:
                raise RobotModelError(f"unknown joint {joint!r} for robot {self.name}")
            q[self.joint_index[joint]] = value
        return q

    # ------------------------------------------------------------------ kinematics
    def fk(self, Q: np.ndarray, base_pose: np.ndarray | None = None) -> np.ndarray:
        """Poses of every link for a batch of configurations: (N, dof) -> (N, links, 4, 4)."""
        Q = np.ascontiguousarray(np.atleast_2d(Q), dtype=np.float64)
        if Q.shape[1] != self.dof:
            raise ValueError(f"configurations have {Q.shape[1]} values, robot {self.name} has {self.dof} joints")
        base = np.eye(4) if base_pose is None else np.asarray(base_pose, dtype=np.float64)
        return forward_kinematics(self.kinematics, Q, base)

    def fk_reference(self, q: np.ndarray, base_pose: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Plain-Python forward kinematics of one configuration, the reference for the tests."""
        base = np.eye(4) if base_pose is None else np.asarray(base_pose, dtype=float)
        return dict(zip(self.links, reference_fk(self.kinematics, q, base)))


# ---------------------------------------------------------------------- URDF parsing helpers
def _checked_origin(origin, what: str, path: Path) -> np.ndarray:
    """An element's 4x4 origin: finite, its offset within :data:`MAX_ROBOT_LENGTH`."""
    origin = np.array(origin if origin is not None else np.eye(4), dtype=float)
    urdf_numbers(origin[:3], f"{what} (xyz rpy)", path, math.inf)
    urdf_numbers(origin[:3, 3], f"{what} xyz", path, MAX_ROBOT_LENGTH)
    return origin


def _build_robot(urdf: yourdfpy.URDF, path: Path, meta: dict) -> Robot:
    if len(urdf.link_map) > MAX_LINKS:
        raise RobotModelError(f"{path.name} has {len(urdf.link_map)} links; the workbench takes at most "
                              f"MAX_LINKS={MAX_LINKS}")
    joints: dict[str, JointInfo] = {}
    for joint in urdf.robot.joints:
        if joint.type in ("floating", "planar"):
            raise RobotModelError(
                f"joint {joint.name!r} in {path.name} is {joint.type}; model a mobile base as prismatic x, y and a revolute yaw joint"
            )
        if joint.type not in ("fixed", "revolute", "continuous", "prismatic"):
            raise RobotModelError(f"joint {joint.name!r} in {path.name} has unknown type {joint.type!r}")
        if joint.parent not in urdf.link_map or joint.child not in urdf.link_map:
            missing = joint.parent if joint.parent not in urdf.link_map else joint.child
            raise RobotModelError(f"joint {joint.name!r} in {path.name} refers to unknown link {missing!r}")
        axis = urdf_numbers(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0),
                            f"joint {joint.name!r} <axis xyz>", path, 1e6)
        if joint.type != "fixed":
            norm = np.linalg.norm(axis)
            if norm < 1e-12:
                raise RobotModelError(f"joint {joint.name!r} in {path.name} has a zero axis")
            axis = axis / norm
        lower, upper = _limits(joint, path)
        mimic = None
        if joint.mimic is not None:
            if joint.mimic.joint not in urdf.joint_map:
                raise RobotModelError(f"joint {joint.name!r} in {path.name} mimics unknown joint {joint.mimic.joint!r}")
            multiplier, offset = urdf_numbers((joint.mimic.multiplier or 1.0, joint.mimic.offset or 0.0),
                                              f"joint {joint.name!r} <mimic multiplier offset>", path, MAX_JOINT_LIMIT)
            mimic = (joint.mimic.joint, float(multiplier), float(offset))
        origin = _checked_origin(joint.origin, f"joint {joint.name!r} <origin>", path)
        joints[joint.name] = JointInfo(joint.name, joint.type, joint.parent, joint.child, origin, axis, lower, upper, mimic,
                                       _velocity(joint, path))

    links = _topological_links(urdf, path)
    locked = {str(k): groups_file_number(v, f"locked joint {k!r}", path, -1e3, 1e3)
              for k, v in (meta.get("locked_joints") or {}).items()}
    for name in locked:
        if name not in joints:
            raise RobotModelError(f"locked joint {name!r} is not a joint of {path.name}")
    if "srdf" in meta:   # passive joints are not planned: they rest at zero, clipped into their limits
        try:
            locked.update({k: v for k, v in passive_rest_values(meta["srdf"], joints).items() if k not in locked})
        except SrdfError as error:
            raise RobotModelError(str(error)) from error
    planned = [j.name for j in urdf.robot.joints if j.type != "fixed" and j.mimic is None and j.name not in locked]
    order = meta.get("joint_order")
    if order:
        unknown = [j for j in order if j not in planned]
        if unknown:
            raise RobotModelError(f"joint_order names {unknown}, which are not planned joints of {path.name}")
        missing = [j for j in planned if j not in order]
        if missing:
            raise RobotModelError(f"joint_order of {path.name} misses planned joints {missing}")
        planned = list(order)

    robot = Robot(
        name=str(meta.get("name") or urdf.robot.name or path.stem),
        urdf_path=path,
        links=links,
        joints=joints,
        joint_names=planned,
        lower=np.array([joints[j].lower for j in planned]),
        upper=np.array([joints[j].upper for j in planned]),
        shapes=_collision_shapes(urdf, path),
        locked_joints=locked,
        metric_unit=groups_file_number(meta.get("metric_unit", 0.01), "metric_unit", path, 0.0, 1.0, above=True),
        resolution=groups_file_number(meta.get("resolution", 1.0), "resolution", path, 0.0, 1e3, above=True),
    )
    _apply_groups(robot, meta, path)
    return robot


def _limits(joint, path: Path) -> tuple[float, float]:
    if joint.type == "fixed":
        return 0.0, 0.0
    if joint.type == "continuous":
        return -math.pi, math.pi
    if joint.limit is None or joint.limit.lower is None or joint.limit.upper is None:
        if joint.mimic is not None:
            return -math.inf, math.inf
        raise RobotModelError(f"joint {joint.name!r} in {path.name} has no <limit lower upper>")
    lower, upper = (float(v) for v in urdf_numbers((joint.limit.lower, joint.limit.upper),
                                                    f"joint {joint.name!r} <limit lower upper>", path, MAX_JOINT_LIMIT))
    if lower > upper:
        raise RobotModelError(f"joint {joint.name!r} in {path.name} has lower limit {lower} > upper limit {upper}")
    return lower, upper


def _velocity(joint, path: Path) -> float | None:
    """The URDF's velocity limit of a moving joint; None where it is missing or 0 (URDFs
    write 0 for "unknown"), which a trajectory then asks for."""
    if joint.type == "fixed" or joint.limit is None or joint.limit.velocity in (None, 0, 0.0):
        return None
    return float(urdf_numbers((joint.limit.velocity,), f"joint {joint.name!r} <limit velocity>", path,
                              MAX_JOINT_VELOCITY, positive=True)[0])


def _topological_links(urdf: yourdfpy.URDF, path: Path) -> list[str]:
    children: dict[str, list[str]] = {name: [] for name in urdf.link_map}
    has_parent: set[str] = set()
    for joint in urdf.robot.joints:
        if joint.child in has_parent:
            raise RobotModelError(f"link {joint.child!r} in {path.name} has more than one parent joint")
        has_parent.add(joint.child)
        children[joint.parent].append(joint.child)
    roots = [name for name in urdf.link_map if name not in has_parent]
    if len(roots) != 1:
        raise RobotModelError(f"{path.name} must have exactly one root link, found {roots}")
    order, stack = [], [roots[0]]
    while stack:
        link = stack.pop()
        order.append(link)
        stack.extend(reversed(children[link]))
    if len(order) != len(urdf.link_map):
        raise RobotModelError(f"{path.name} has links not connected to the root {roots[0]!r}")
    return order


def _resolve_mesh(filename: str, urdf_path: Path, link: str) -> Path:
    """package://, file:// and relative mesh paths; a clear error names a missing mesh.

    ``package://pkg/rel`` is looked up in every folder above the URDF that is named ``pkg``
    or contains ``pkg``, then in ``ROS_PACKAGE_PATH``, then as any trailing part of ``rel``
    below the URDF's folder (a robot copied out of its ROS package with its meshes).
    """
    tried: list[Path] = []
    if filename.startswith("package://"):
        package, _, relative = filename[len("package://"):].partition("/")
        folders = [urdf_path.parent, *urdf_path.parents]
        folders += [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
        for folder in folders:
            if folder.name == package:
                tried.append(folder / relative)
            tried.append(folder / package / relative)
        parts = Path(relative).parts
        tried += [urdf_path.parent.joinpath(*parts[i:]) for i in range(1, len(parts))]
    elif filename.startswith("file://"):
        tried.append(Path(filename[len("file://"):]))
    else:
        candidate = Path(filename)
        tried.append(candidate if candidate.is_absolute() else urdf_path.parent / candidate)
    for candidate in tried:
        if candidate.is_file():
            return candidate
    raise RobotModelError(
        f"mesh {filename!r} of link {link!r} in {urdf_path.name} not found (looked at {[str(p) for p in tried[:3]]})"
    )


def _collision_shapes(urdf: yourdfpy.URDF, path: Path) -> list[LinkShape]:
    shapes: list[LinkShape] = []
    for link in urdf.robot.links:
        found: list[LinkShape] = []
        for collision in link.collisions:
            geometry = collision.geometry
            where = f"link {link.name!r} <collision>"
            origin = _checked_origin(collision.origin, f"{where} <origin>", path)

            def lengths(what, *values, where=where):
                return [float(v) for v in urdf_numbers(values, f"{where} {what}", path, MAX_ROBOT_LENGTH, positive=True)]

            if geometry.box is not None:
                shape = Shape("box", size=tuple(lengths("<box size>", *geometry.box.size)))
            elif geometry.sphere is not None:
                shape = Shape("sphere", radius=lengths("<sphere radius>", geometry.sphere.radius)[0])
            elif geometry.cylinder is not None:
                radius, length = lengths("<cylinder radius length>", geometry.cylinder.radius, geometry.cylinder.length)
                shape = Shape("cylinder", radius=radius, length=length)
            elif geometry.mesh is not None:
                mesh_path = _resolve_mesh(geometry.mesh.filename, path, link.name)
                try:
                    mesh = trimesh.load(str(mesh_path), force="mesh")
                except Exception as error:
                    raise RobotModelError(f"mesh {mesh_path} of link {link.name!r} cannot be read: {error}") from error
                if len(mesh.faces) == 0:
                    raise RobotModelError(f"mesh {mesh_path} of link {link.name!r} has no faces")
                scale = np.ones(3) if geometry.mesh.scale is None else np.broadcast_to(
                    urdf_numbers(geometry.mesh.scale, f"{where} <mesh scale>", path, MAX_MESH_SCALE), 3)
                if np.any(scale == 0):
                    raise RobotModelError(f"{path.name}: {where} <mesh scale> holds a zero, which flattens the mesh")
                vertices = np.asarray(mesh.vertices, dtype=float) * scale
                worst = _worst_vertex(vertices)
                if worst is not None:
                    raise RobotModelError(f"{path.name}: {where}: mesh {mesh_path.name} has a vertex at {worst!r} "
                                          f"(after scaling), not a finite number within +-{MAX_ROBOT_LENGTH:g} m")
                shape = Shape("mesh", vertices=vertices, faces=np.asarray(mesh.faces, dtype=np.int32), source=str(mesh_path))
            else:
                raise RobotModelError(f"link {link.name!r} in {path.name} has a collision element without geometry")
            found.append(LinkShape(link.name, shape, origin))
        shapes.extend(fuse_capsules(found))
    return shapes


def _worst_vertex(vertices: np.ndarray, bound: float = MAX_ROBOT_LENGTH) -> float | None:
    """The first coordinate of ``vertices`` that is not finite or beyond ``bound``, or None."""
    bad = ~np.isfinite(vertices) | (np.abs(vertices) > bound)
    return float(vertices[bad][0]) if bad.any() else None


def fuse_capsules(shapes: list[LinkShape], tolerance: float = 1e-6) -> list[LinkShape]:
    """Replace a cylinder plus two equal spheres at its axis ends by one exact capsule.

    URDF has no capsule; writing one as cylinder + end spheres is the usual convention, and
    the union of the three is exactly the capsule, which is much cheaper to check.
    """
    remaining = list(shapes)
    fused: list[LinkShape] = []
    for item in shapes:
        if item.shape.kind != "cylinder" or item not in remaining:
            continue
        half = 0.5 * item.shape.length
        ends = [item.origin[:3, :3] @ np.array([0.0, 0.0, s * half]) + item.origin[:3, 3] for s in (-1.0, 1.0)]
        caps = []
        for end in ends:
            match = next(
                (
                    other for other in remaining
                    if other.shape.kind == "sphere" and other not in caps
                    and abs(other.shape.radius - item.shape.radius) < tolerance
                    and np.linalg.norm(other.origin[:3, 3] - end) < tolerance
                ),
                None,
            )
            caps.append(match)
        if all(cap is not None for cap in caps):
            for piece in (item, *caps):
                remaining.remove(piece)
            fused.append(LinkShape(item.link, Shape("capsule", radius=item.shape.radius, length=item.shape.length), item.origin))
    return fused + remaining


def _read_groups_file(path: Path) -> dict:
    if not path.is_file():
        raise RobotModelError(f"groups file not found: {path}")
    if path.suffix.lower() == ".srdf":
        try:
            return {"srdf": read_srdf(path)}
        except SrdfError as error:
            raise RobotModelError(str(error)) from error
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as error:
        raise RobotModelError(f"malformed groups file {path.name}: {error}") from error
    if not isinstance(data, dict):
        raise RobotModelError(f"groups file {path.name} must be a mapping")
    if data.get("version", 1) != 1:
        raise RobotModelError(f"groups file {path.name} has unsupported version {data.get('version')!r}")
    return data


def _apply_groups(robot: Robot, meta: dict, path: Path) -> None:
    if "srdf" in meta:
        try:
            robot.load_warnings.extend(apply_srdf(robot, meta["srdf"]))
        except SrdfError as error:
            raise RobotModelError(str(error)) from error
    for name, joints in (meta.get("groups") or {}).items():
        if not isinstance(joints, list):
            raise RobotModelError(f"group {name!r} in the groups file of {path.name} must be a list of joint names")
        unknown = [j for j in joints if j not in robot.joint_index]
        if unknown:
            raise RobotModelError(f"group {name!r} names unknown joint(s) {unknown} (robot {robot.name}; planned joints: {robot.joint_names})")
        robot.groups[str(name)] = list(joints)
    robot.groups.setdefault("all", list(robot.joint_names))
    robot.presets = [p for p in (meta.get("presets") or []) if _known_group(robot, p, "preset")]
    default = meta.get("default_group")
    robot.default_group = default if default is None or _known_group(robot, default, "default_group") else None
    for collision_class, links in (meta.get("collision_classes") or {}).items():
        for link in links:
            if link not in robot.link_index:
                raise RobotModelError(f"collision class {collision_class!r} names unknown link {link!r}")
            robot.collision_classes[link] = str(collision_class)
    for pair in meta.get("allowed_collisions") or []:
        for link in pair:
            if link not in robot.link_index:
                raise RobotModelError(f"allowed collision pair {pair} names unknown link {link!r}")
        robot.allowed_collisions.add(frozenset(pair))
    for joint, weight in (meta.get("weights") or {}).items():
        if joint not in robot.joint_index:
            raise RobotModelError(f"weights of {path.name} name unknown joint {joint!r}")
        robot.weight_overrides[joint] = groups_file_number(weight, f"weight of joint {joint!r}", path, 0.0, 1e3)
    for name, values in (meta.get("named_configurations") or {}).items():
        if not isinstance(values, dict):
            raise RobotModelError(f"named configuration {name!r} in {path.name} must map joint names to values")
        values = {joint: groups_file_number(value, f"named configuration {name!r}: joint {joint!r}", path, -1e3, 1e3)
                  for joint, value in (values or {}).items()}
        robot.named_configurations[str(name)] = robot.configuration(values)
    moving = {name for name, joint in robot.joints.items() if joint.type != "fixed"}
    try:
        if "srdf" in meta:
            section, source = moveit_joint_limits(meta["srdf"].path), f"joint_limits.yaml next to {meta['srdf'].path.name}"
        else:
            section, source = meta.get("joint_limits"), f"the groups file of {path.name}"
        robot.motion_limits = read_joint_limits(section, moving, robot.groups, source)
    except JointLimitsError as error:
        raise RobotModelError(str(error)) from error


def groups_file_number(value, what: str, path: Path, low: float, high: float, above: bool = False) -> float:
    """A number of a groups file or SRDF: finite and within [low, high] (``above``: greater
    than ``low``). A NaN would pass every comparison later on, so it is refused here."""
    number = value if isinstance(value, (int, float)) and not isinstance(value, bool) else math.nan
    inside = math.isfinite(number) and (number > low if above else number >= low) and number <= high
    if not inside:
        bound = f"{'(' if above else '['}{low:g}, {high:g}]"
        raise RobotModelError(f"{what} in {path.name} must be a finite number in {bound}, got {value!r}")
    return float(number)


def _known_group(robot: Robot, name: str, what: str) -> bool:
    if name not in robot.groups:
        raise RobotModelError(f"{what} {name!r} of robot {robot.name} is not a group; groups: {sorted(robot.groups)}")
    return True
