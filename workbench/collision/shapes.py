"""How the compiled filters see a shape: an outer primitive that contains it (proves
"free"), an inner one that it contains (proves "in contact"), whether the outer one is the
shape itself, and the radius of its bounding sphere. See :mod:`workbench.collision.kernels`
for the primitives. No collision library is imported here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from workbench.collision import kernels as gk
from workbench.collision.obstacles import Obstacle
from workbench.model.shapes import Shape

_IDENTITY = np.eye(4)
_IDENTITY.flags.writeable = False


@dataclass(frozen=True, eq=False)
class KernelShape:
    okind: int
    oparam: np.ndarray
    ikind: int
    iparam: np.ndarray
    exact: bool
    radius: float
    offset: np.ndarray  # kernel frame in the shape frame (non-identity for meshes only)
    padding_by_distance: float = 0.0  # meshes: padding applied as a distance query


def kernel_shape(shape: Shape, padding: float = 0.0) -> KernelShape:
    """The kernel view of ``shape`` grown by ``padding``.

    Padding grows spheres, capsules and cylinders by ``padding`` in radius (and cylinder
    length), and box half-extents by ``padding`` (a superset of the exact offset surface).
    """
    p = float(padding)
    if shape.kind == "box":
        half = np.asarray(shape.size, dtype=float) / 2 + p
        return KernelShape(gk.BOX, half, gk.BOX, half, True, float(np.linalg.norm(half)), _IDENTITY)
    if shape.kind == "sphere":
        r = shape.radius + p
        params = np.array([r, 0.0, 0.0])
        return KernelShape(gk.SWEPT_SPHERE, params, gk.SWEPT_SPHERE, params, True, r, _IDENTITY)
    if shape.kind == "capsule":
        r, h = shape.radius + p, shape.length / 2
        params = np.array([r, h, 0.0])
        return KernelShape(gk.SWEPT_SPHERE, params, gk.SWEPT_SPHERE, params, True, r + h, _IDENTITY)
    if shape.kind == "cylinder":
        r, h = shape.radius + p, shape.length / 2 + p
        core = np.array([r / math.sqrt(2.0), r / math.sqrt(2.0), h])
        return KernelShape(gk.CYLINDER_BOUND, np.array([r, r, h]), gk.CYLINDER_CORE, core, False, math.hypot(r, h),
                           _IDENTITY)
    if shape.kind == "mesh":
        low, high = shape.vertices.min(axis=0), shape.vertices.max(axis=0)
        offset = np.eye(4)
        offset[:3, 3] = (low + high) / 2
        half = (high - low) / 2 + p
        return KernelShape(gk.BOX, half, gk.NO_SHAPE, np.zeros(3), False, float(np.linalg.norm(half)), offset, p)
    raise ValueError(f"unknown shape kind {shape.kind!r}")


def witnesses(obstacle: Obstacle, padding: float) -> list[tuple[Shape, np.ndarray]]:
    """Exact shapes (already grown by ``padding``) with their world poses, inside an inexact
    obstacle, that prove contact where its own inner shape cannot: for a cylinder, the
    inscribed box turned by 45° (with the core's unturned box the two cover the end faces out
    to 0.92 of the radius). Sound by construction: whatever touches a witness touches the
    obstacle; a witness never proves anything free."""
    if obstacle.shape.kind != "cylinder":
        return []
    r, h = obstacle.shape.radius + padding, obstacle.shape.length / 2 + padding
    side = math.sqrt(2.0) * r
    turn = np.eye(4)
    turn[:2, :2] = [[math.sqrt(0.5), -math.sqrt(0.5)], [math.sqrt(0.5), math.sqrt(0.5)]]
    return [(Shape("box", size=(side, side, 2 * h)), obstacle.pose @ turn)]


def kernel_arrays(shapes: list[KernelShape]) -> tuple:
    """(outer kind, outer params, inner kind, inner params, exact, bounding radius) arrays."""
    n = len(shapes)
    return (
        np.array([p.okind for p in shapes], dtype=np.int64),
        np.array([p.oparam for p in shapes], dtype=np.float64).reshape(n, 3),
        np.array([p.ikind for p in shapes], dtype=np.int64),
        np.array([p.iparam for p in shapes], dtype=np.float64).reshape(n, 3),
        np.array([p.exact for p in shapes], dtype=np.bool_),
        np.array([p.radius for p in shapes], dtype=np.float64).reshape(n),
    )
