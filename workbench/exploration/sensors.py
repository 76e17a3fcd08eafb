"""Simulated sensors on the robot's sensor head, sensing a hidden ground truth.

The sensor frame is a link of the robot (the KR16's ``tool0``, the front of its sensor
head): x is the viewing direction, y left, z up. Three models:

- ``point``: the centre of view only: the state of the one voxel at ``point_distance`` along
  the view axis, as it truly is, without occlusion (an oracle for one point).
- ``ray``: one beam along the view axis up to ``max_range``; it sees occlusion: the voxels it
  crosses are free, the one where it meets a surface occupied.
- ``bundle``: a frustum of beams (a pinhole grid of ``resolution`` beams over ``fov``), each
  one a ``ray``. The defaults stand for a stereo head like the study's: 60 x 45 degrees,
  64 x 48 beams, 2 m range; at 2 m the beams are 3.6 cm apart, finer than a 5 cm voxel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from workbench.collision.checker import Obstacle
from workbench.exploration.raycast import SEEN_FREE, SEEN_OCCUPIED, first_hits, observe_rays
from workbench.exploration.voxels import DEFAULT_VOXEL_SIZE, VoxelMap, distance_to_obstacle, scene_map

SENSOR_MODELS = ("point", "ray", "bundle")


@dataclass(frozen=True)
class Sensor:
    """A sensor model (see the module docstring); angles in degrees, lengths in metres."""

    model: str = "bundle"
    max_range: float = 2.0
    fov: tuple[float, float] = (60.0, 45.0)
    resolution: tuple[int, int] = (64, 48)
    point_distance: float = 1.0
    link: str = "tool0"

    def __post_init__(self) -> None:
        if self.model not in SENSOR_MODELS:
            raise ValueError(f"unknown sensor model {self.model!r}; known: {list(SENSOR_MODELS)}")
        if not self.max_range > 0 or not self.point_distance > 0:
            raise ValueError("sensor max_range and point_distance must be positive lengths in metres")
        if len(self.fov) != 2 or not all(0 < angle < 180 for angle in self.fov):
            raise ValueError(f"sensor fov must be two angles in (0, 180) degrees, got {self.fov}")
        if len(self.resolution) != 2 or min(self.resolution) < 1:
            raise ValueError(f"sensor resolution must be two beam counts >= 1, got {self.resolution}")

    def local_directions(self) -> np.ndarray:
        """Unit beam directions (N, 3) in the sensor frame."""
        if self.model != "bundle":
            return np.array([[1.0, 0.0, 0.0]])
        (width, height), (nu, nv) = self.fov, self.resolution
        u = np.tan(math.radians(width) / 2) * _centred(nu)
        v = np.tan(math.radians(height) / 2) * _centred(nv)
        uu, vv = np.meshgrid(u, v, indexing="ij")
        rays = np.stack([np.ones(uu.size), uu.ravel(), vv.ravel()], axis=1)
        return rays / np.linalg.norm(rays, axis=1, keepdims=True)

    def rays(self, pose: np.ndarray, directions: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """World origins (N, 3) and unit directions (N, 3) of the beams at sensor ``pose``."""
        local = self.local_directions() if directions is None else directions
        world = local @ pose[:3, :3].T
        return np.broadcast_to(pose[:3, 3], world.shape).copy(), np.ascontiguousarray(world)

    def observe(self, pose: np.ndarray, truth: list[Obstacle], grid: VoxelMap) -> np.ndarray:
        """What one measurement at ``pose`` sees of the ground truth ``truth``: a flat uint8
        array over the grid's voxels (0 unseen, 1 seen free, 2 seen occupied)."""
        observed = np.zeros(grid.states.size, dtype=np.uint8)
        if self.model == "point":
            point = pose[:3, 3] + self.point_distance * pose[:3, 0]
            index, inside = grid.voxel_of(point[None, :])
            if inside[0]:
                centre = grid.centres(index)
                occupied = any(distance_to_obstacle(o, centre)[0] == 0.0 for o in truth)
                flat = np.ravel_multi_index(tuple(index[0]), grid.shape)
                observed[flat] = SEEN_OCCUPIED if occupied else SEEN_FREE
            return observed
        origins, directions = self.rays(pose)
        lengths, which = first_hits(origins, directions, truth, self.max_range)
        observe_rays(grid.origin, grid.voxel_size, np.array(grid.shape, dtype=np.int64), origins, directions,
                     lengths, which >= 0, observed)
        return observed

    def to_dict(self) -> dict:
        return {"model": self.model, "max_range": self.max_range, "fov": list(self.fov),
                "resolution": list(self.resolution), "point_distance": self.point_distance, "link": self.link}


def _centred(count: int) -> np.ndarray:
    """``count`` values evenly over [-1, 1] at pixel centres (0 for a single one)."""
    return (np.arange(count) + 0.5) / count * 2.0 - 1.0


def sensor_pose(robot, base_pose: np.ndarray, q: np.ndarray, link: str) -> np.ndarray:
    """World pose of the sensor frame at configuration ``q``."""
    if link not in robot.link_index:
        raise ValueError(f"sensor link {link!r} is not a link of robot {robot.name}")
    return robot.fk(np.asarray(q, dtype=float)[None, :], base_pose)[0, robot.link_index[link]]


def scan(grid: VoxelMap, sensor: Sensor, pose: np.ndarray, truth: list[Obstacle]) -> np.ndarray:
    """Measure at ``pose`` and fuse the result into ``grid``; the flat indices of the voxels
    whose state changed."""
    return grid.integrate(sensor.observe(pose, truth, grid))



def hidden_obstacles(world) -> list[Obstacle]:
    """The scene's ground truth that the planner does not know (``hidden_obstacles``)."""
    from workbench.scenes.world import obstacle_from_spec

    return [obstacle_from_spec(spec, world.scene.folder) for spec in world.scene.hidden_obstacles]


class MapSensing:
    """Measuring into a voxel map at configurations of a world's robot: the sensor senses the
    known and the hidden obstacles; the map starts as the scene's (see
    :func:`~workbench.exploration.voxels.scene_map`). Calling it with a configuration scans
    and returns ``{"changed": count}``; ``changed`` keeps the flat indices of the last scan."""

    def __init__(self, world, sensor: Sensor | None = None, voxel_size: float = DEFAULT_VOXEL_SIZE):
        known, hidden = world.checker.obstacles(), hidden_obstacles(world)
        self.world, self.sensor, self.truth = world, sensor or Sensor(), known + hidden
        self.grid = scene_map(world.scene, known, hidden, voxel_size)
        self.changed = np.empty(0, dtype=np.int64)

    def __call__(self, q: np.ndarray) -> dict:
        pose = sensor_pose(self.world.robot, self.world.base_pose, q, self.sensor.link)
        self.changed = scan(self.grid, self.sensor, pose, self.truth)
        return {"changed": len(self.changed)}
