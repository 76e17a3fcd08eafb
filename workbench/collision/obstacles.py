"""Obstacles: named shapes placed in the world, validated when made.

Importing this module loads no collision library. Every number of an obstacle must be
finite, sizes positive and the pose a rigid transform: a NaN size or position would make
the filters' comparisons false, which reads as "no contact" and would switch checking off
for that obstacle, so such an obstacle is refused with an error that names it. No coordinate
or size may exceed :data:`MAX_WORLD_EXTENT` either (a triangle with legs of 1e38 m overflows
the kernels' arithmetic). The same checks guard the robot's own shapes and joint offsets
(:func:`check_robot_geometry`) when a collision world is built, a second line of defence
behind the checks of the files they come from (docs/security.md#numbers-that-enter).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.model.shapes import Shape

_ROTATION_TOLERANCE = 1e-6
MAX_WORLD_EXTENT = 1e6  # m: the farthest coordinate and the largest size the collision world takes


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A shape placed in the world (``pose``: 4x4) under a unique name."""

    name: str
    shape: Shape
    pose: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "pose", checked_pose(self.pose, f"obstacle {self.name!r}"))
        check_shape(self.shape, f"obstacle {self.name!r}")

    def moved(self, pose: np.ndarray) -> Obstacle:
        """The same obstacle at another pose."""
        return Obstacle(self.name, self.shape, pose)

    @classmethod
    def box(cls, name: str, size, position, rotation=None) -> Obstacle:
        return cls(name, Shape("box", size=tuple(float(s) for s in size)), pose_of(position, rotation))

    @classmethod
    def sphere(cls, name: str, radius: float, position) -> Obstacle:
        return cls(name, Shape("sphere", radius=float(radius)), pose_of(position))

    @classmethod
    def cylinder(cls, name: str, radius: float, length: float, position, rotation=None) -> Obstacle:
        return cls(name, Shape("cylinder", radius=float(radius), length=float(length)), pose_of(position, rotation))

    @classmethod
    def capsule(cls, name: str, radius: float, length: float, position, rotation=None) -> Obstacle:
        return cls(name, Shape("capsule", radius=float(radius), length=float(length)), pose_of(position, rotation))


def pose_of(position, rotation=None) -> np.ndarray:
    """A 4x4 pose from a position and an optional 3x3 rotation."""
    pose = np.eye(4)
    pose[:3, 3] = position
    if rotation is not None:
        pose[:3, :3] = rotation
    return pose


def checked_pose(pose, what: str) -> np.ndarray:
    """``pose`` as a float 4x4 rigid transform, or a ValueError naming ``what``."""
    try:
        pose = np.array(pose, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{what}: pose is not a 4x4 matrix of numbers ({error})") from None
    if pose.shape != (4, 4):
        raise ValueError(f"{what}: pose must be 4x4, got shape {pose.shape}")
    if not np.isfinite(pose).all():
        raise ValueError(f"{what}: pose holds a non-finite number (NaN or infinity)")
    if np.abs(pose[:3, 3]).max() > MAX_WORLD_EXTENT:
        raise ValueError(f"{what}: position {pose[:3, 3].tolist()} lies beyond MAX_WORLD_EXTENT={MAX_WORLD_EXTENT:g} m")
    rotation = pose[:3, :3]
    (a, b, c), (d, e, f), (g, h, i) = rotation.tolist()
    handedness = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)   # the determinant
    if (np.abs(rotation.T @ rotation - np.eye(3)).max() > _ROTATION_TOLERANCE or handedness < 0
            or np.abs(pose[3] - (0.0, 0.0, 0.0, 1.0)).max() > 0):
        raise ValueError(f"{what}: pose is not a rigid transform (rotation part not orthonormal)")
    return pose


def check_shape(shape: Shape, what: str) -> None:
    """A ValueError naming ``what`` unless every size of ``shape`` is finite and positive."""
    def positive(label: str, *values: float, allow_zero: bool = False) -> None:
        for value in values:
            if not np.isfinite(value) or value < 0 or (value == 0 and not allow_zero) or value > MAX_WORLD_EXTENT:
                raise ValueError(f"{what} ({shape.kind}): {label} must be a finite positive number up to "
                                 f"MAX_WORLD_EXTENT={MAX_WORLD_EXTENT:g} m, got {value}")

    if shape.kind == "box":
        if len(shape.size) != 3:
            raise ValueError(f"{what} (box): size must be three lengths, got {shape.size}")
        positive("size", *shape.size)
    elif shape.kind == "sphere":
        positive("radius", shape.radius)
    elif shape.kind == "cylinder":
        positive("radius", shape.radius)
        positive("length", shape.length)
    elif shape.kind == "capsule":
        positive("radius", shape.radius)
        positive("length", shape.length, allow_zero=True)
    elif shape.kind == "mesh":
        if shape.vertices is None or shape.faces is None or len(shape.faces) == 0:
            raise ValueError(f"{what} (mesh): no triangles")
        if not np.isfinite(shape.vertices).all():
            raise ValueError(f"{what} (mesh): a vertex holds a non-finite number")
        if len(shape.vertices) and np.abs(shape.vertices).max() > MAX_WORLD_EXTENT:
            raise ValueError(f"{what} (mesh): a vertex lies beyond MAX_WORLD_EXTENT={MAX_WORLD_EXTENT:g} m")
    else:
        raise ValueError(f"{what}: unknown shape kind {shape.kind!r}")


def check_robot_geometry(robot) -> None:
    """A ValueError naming the link or joint unless every shape, shape origin and joint offset
    and axis of ``robot`` (a :class:`~workbench.model.robot.Robot`) is finite and within
    :data:`MAX_WORLD_EXTENT`."""
    for link_shape in robot.shapes:
        what = f"robot {robot.name}: link {link_shape.link!r}"
        checked_pose(link_shape.origin, what)
        check_shape(link_shape.shape, what)
    for joint in robot.joints.values():
        what = f"robot {robot.name}: joint {joint.name!r}"
        checked_pose(joint.origin, what)
        if not np.isfinite(joint.axis).all():
            raise ValueError(f"{what}: the axis holds a non-finite number")
        if joint.mimic is not None and not np.isfinite(joint.mimic[1:]).all():
            raise ValueError(f"{what}: the mimic multiplier or offset is not finite")
