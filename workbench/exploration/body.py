"""The robot's body as points, to find the voxels it covers in many configurations at once.

Each collision shape becomes the points of a regular grid over its box (spacing at most
``spacing``) that lie inside it, plus the outside grid points moved onto its surface, so thin
parts and curved rims are covered too. With ``spacing`` at most half a voxel, every voxel the
body cuts holds a point of it or is a neighbour of a voxel that does (a point of the body is
within 0.43 voxels of a sample): :func:`covered_voxels` with ``grow=1`` is a superset of the
voxels the body touches, and of those within half a voxel of it.
"""

from __future__ import annotations

import math

import numpy as np

from workbench.collision.checker import Obstacle
from workbench.exploration.voxels import VoxelMap, local_corners


def _closest_points(obstacle: Obstacle, local: np.ndarray) -> np.ndarray:
    """The closest point of the shape to each local point (the point itself when inside)."""
    shape = obstacle.shape
    if shape.kind == "sphere":
        norm = np.maximum(np.linalg.norm(local, axis=1, keepdims=True), 1e-12)
        return np.where(norm > shape.radius, local * (shape.radius / norm), local)
    if shape.kind in ("cylinder", "capsule"):
        half = shape.length / 2
        if shape.kind == "capsule":
            axis = np.c_[np.zeros((len(local), 2)), np.clip(local[:, 2], -half, half)]
            offset = local - axis
            norm = np.maximum(np.linalg.norm(offset, axis=1, keepdims=True), 1e-12)
            return axis + np.where(norm > shape.radius, offset * (shape.radius / norm), offset)
        radial = np.maximum(np.hypot(local[:, 0], local[:, 1]), 1e-12)
        scale = np.minimum(1.0, shape.radius / radial)
        return np.c_[local[:, 0] * scale, local[:, 1] * scale, np.clip(local[:, 2], -half, half)]
    corners = local_corners(obstacle)
    return np.clip(local, corners.min(axis=0), corners.max(axis=0))


def shape_points(obstacle: Obstacle, spacing: float) -> np.ndarray:
    """Points (N, 3) in the shape's own frame covering it at ``spacing`` (see the module)."""
    corners = local_corners(obstacle)
    low, high = corners.min(axis=0), corners.max(axis=0)
    axes = [np.linspace(a, b, max(2, math.ceil((b - a) / spacing) + 1)) for a, b in zip(low, high)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return np.unique(np.round(_closest_points(obstacle, grid), 12), axis=0)


class BodyPoints:
    """The points of every collision shape of ``robot`` (optionally of some links only)."""

    def __init__(self, robot, base_pose: np.ndarray, spacing: float, links: set[str] | None = None):
        self.robot, self.base_pose = robot, np.asarray(base_pose, dtype=float)
        shapes = [s for s in robot.shapes if links is None or s.link in links]
        clouds = [shape_points(Obstacle("shape", s.shape, np.eye(4)), spacing) for s in shapes]
        # homogeneous points in their link's frame, grouped by link for one FK product each
        self._by_link = {}
        for s, cloud in zip(shapes, clouds):
            points = cloud @ s.origin[:3, :3].T + s.origin[:3, 3]
            self._by_link.setdefault(robot.link_index[s.link], []).append(points)
        self._by_link = {link: np.concatenate(p) for link, p in self._by_link.items()}
        self.count = int(sum(len(p) for p in self._by_link.values()))

    def world(self, Q: np.ndarray) -> np.ndarray:
        """World points (S, N, 3) of the body in configurations Q (S, dof)."""
        poses = self.robot.fk(np.atleast_2d(Q), self.base_pose)
        parts = [np.einsum("sij,nj->sni", poses[:, link, :3, :3], points) + poses[:, link, None, :3, 3]
                 for link, points in self._by_link.items()]
        return np.concatenate(parts, axis=1)


def covered_voxels(grid: VoxelMap, points: np.ndarray, grow: int = 0) -> np.ndarray:
    """Sorted unique flat indices of the grid voxels holding any of ``points`` (N, 3),
    grown by ``grow`` voxels in every direction (26-neighbourhood steps)."""
    index, inside = grid.voxel_of(points.reshape(-1, 3))
    if grow > 0:
        steps = np.arange(-grow, grow + 1)
        offsets = np.stack(np.meshgrid(steps, steps, steps, indexing="ij"), axis=-1).reshape(-1, 3)
        index = np.unique(index, axis=0)
        index = (index[:, None, :] + offsets[None, :, :]).reshape(-1, 3)
        inside = np.all((index >= 0) & (index < np.array(grid.shape)), axis=1)
    index = index[inside]
    return np.unique(np.ravel_multi_index(tuple(index.T), grid.shape))


def covered_per_configuration(grid: VoxelMap, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For body points (S, N, 3) of S configurations: (configuration, flat voxel) pairs, each
    voxel once per configuration; voxels outside the grid are left out."""
    S, N, _ = points.shape
    index, inside = grid.voxel_of(points.reshape(-1, 3))
    flat = np.where(inside, np.ravel_multi_index(tuple(np.where(inside[:, None], index, 0).T), grid.shape), -1)
    flat = np.sort(flat.reshape(S, N), axis=1)
    first = np.ones_like(flat, dtype=bool)
    first[:, 1:] = flat[:, 1:] != flat[:, :-1]
    keep = first & (flat >= 0)
    configuration = np.broadcast_to(np.arange(S)[:, None], flat.shape)[keep]
    return configuration, flat[keep]
