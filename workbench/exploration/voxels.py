"""The exploration world model: a voxel grid over the cell, each voxel unknown, free or occupied.

The robot may move only through known-free space: unknown and occupied voxels are obstacles
for planning (the collision checker's voxel layer). Voxels that touch one of the scene's
known obstacles are marked occupied once, at the start, and flagged *static*: the exact
obstacle already stands for them in the collision world, so :meth:`VoxelMap.planning_states`
hands them to the checker as free (a voxel box around the robot's pedestal would otherwise
collide with the robot's own base).

The map covers a box (the scene's ``extensions.exploration.outer_box``, else the bounding
box of all its obstacles). Space outside that box is outside the cell the scene models and
counts as known and free (the exploration cells' open front side).
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numpy as np

from workbench.collision.checker import Obstacle
from workbench.exploration.budgets import MAX_VOXELS, check_box, check_voxels

UNKNOWN, FREE, OCCUPIED = 0, 1, 2
STATE_NAMES = {UNKNOWN: "unknown", FREE: "free", OCCUPIED: "occupied"}
DEFAULT_VOXEL_SIZE = 0.05   # metres
MAP_VERSION = 1


@dataclass(frozen=True)
class LogOddsModel:
    """Probabilistic fusion (the occupancy-grid update of Moravec & Elfes, in log-odds):
    every observation adds ``hit`` or ``miss`` to a voxel's log-odds, clamped to
    [``lower``, ``upper``]; the voxel's state is occupied above ``occupied``, free below
    ``free``, unknown in between."""

    hit: float = 0.85
    miss: float = -0.4
    lower: float = -2.0
    upper: float = 3.5
    occupied: float = 0.7
    free: float = -0.35


class VoxelMap:
    """A voxel grid: ``origin`` (3,) is the minimum corner, ``states`` (nx, ny, nz) uint8."""

    def __init__(self, origin, voxel_size: float, states: np.ndarray, static: np.ndarray | None = None,
                 log_odds: LogOddsModel | None = None):
        if not voxel_size > 0:
            raise ValueError(f"voxel_size must be a positive length in metres, got {voxel_size}")
        states = np.asarray(states)
        if states.ndim != 3 or min(states.shape) < 1:
            raise ValueError(f"voxel states must be a 3-D grid, got shape {states.shape}")
        if not np.isin(states, (UNKNOWN, FREE, OCCUPIED)).all():
            raise ValueError("voxel states must be 0 (unknown), 1 (free) or 2 (occupied)")
        self.origin = np.asarray(origin, dtype=float).reshape(3)
        self.voxel_size = float(voxel_size)
        self.states = np.ascontiguousarray(states, dtype=np.uint8)
        self.static = np.zeros(self.shape, dtype=bool) if static is None else np.asarray(static, dtype=bool)
        if self.static.shape != self.shape:
            raise ValueError(f"static mask has shape {self.static.shape}, the grid {self.shape}")
        self.log_odds_model = log_odds
        self.log_odds = None
        if log_odds is not None:
            self.log_odds = np.where(self.states == OCCUPIED, log_odds.upper,
                                     np.where(self.states == FREE, log_odds.lower, 0.0)).astype(np.float32)

    # ------------------------------------------------------------------ construction
    @classmethod
    def box(cls, lower, upper, voxel_size: float = DEFAULT_VOXEL_SIZE, state: int = UNKNOWN,
            log_odds: LogOddsModel | None = None, max_voxels: int = MAX_VOXELS) -> VoxelMap:
        """A grid covering the box ``lower``..``upper`` (rounded up to whole voxels); its size
        is checked against ``max_voxels`` (:mod:`workbench.exploration.budgets`) first."""
        lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        if lower.shape != (3,) or upper.shape != (3,):
            raise ValueError(f"map box corners must be [x, y, z], got {lower.tolist()} .. {upper.tolist()}")
        if not np.all(upper > lower):
            raise ValueError(f"map box must have upper > lower on every axis, got {lower} .. {upper}")
        check_voxels(lower.tolist(), upper.tolist(), float(voxel_size), max_voxels, "map box")
        dims = np.maximum(1, np.ceil((upper - lower) / voxel_size - 1e-9).astype(int))
        return cls(lower, voxel_size, np.full(tuple(dims), state, dtype=np.uint8), log_odds=log_odds)

    @property
    def shape(self) -> tuple[int, int, int]:
        return tuple(int(n) for n in self.states.shape)

    @property
    def upper(self) -> np.ndarray:
        return self.origin + self.voxel_size * np.array(self.shape)

    @property
    def voxel_volume(self) -> float:
        return self.voxel_size ** 3

    # ------------------------------------------------------------------ indexing
    def voxel_of(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Integer voxel indices (N, 3) of points (N, 3) and whether each lies in the grid."""
        index = np.floor((np.asarray(points, dtype=float) - self.origin) / self.voxel_size).astype(np.int64)
        inside = np.all((index >= 0) & (index < np.array(self.shape)), axis=-1)
        return index, inside

    def centres(self, index: np.ndarray | None = None) -> np.ndarray:
        """Centres (N, 3) of voxels given by integer indices (N, 3); all voxels when None."""
        if index is None:
            index = np.indices(self.shape).reshape(3, -1).T
        return self.origin + (np.asarray(index) + 0.5) * self.voxel_size

    def state_at(self, points: np.ndarray) -> np.ndarray:
        """The state of the voxel holding each point; FREE outside the grid (see module)."""
        index, inside = self.voxel_of(points)
        result = np.full(len(index), FREE, dtype=np.uint8)
        result[inside] = self.states[tuple(index[inside].T)]
        return result

    def fill_box(self, lower, upper, state: int) -> None:
        """Set every voxel whose centre lies in the box ``lower``..``upper``."""
        check_box([float(v) for v in np.ravel(lower)], [float(v) for v in np.ravel(upper)], "box")
        first = np.ceil((np.asarray(lower, dtype=float) - self.origin) / self.voxel_size - 0.5 - 1e-9).astype(int)
        last = np.floor((np.asarray(upper, dtype=float) - self.origin) / self.voxel_size - 0.5 + 1e-9).astype(int)
        first, last = np.maximum(first, 0), np.minimum(last, np.array(self.shape) - 1)
        if np.any(last < first):
            return
        self.states[first[0]:last[0] + 1, first[1]:last[1] + 1, first[2]:last[2] + 1] = state
        if self.log_odds is not None:
            self._reset_log_odds()

    def mark_static(self, obstacles: list[Obstacle]) -> None:
        """Flag (and mark occupied) the voxels that touch a known obstacle."""
        reach = 0.5 * math.sqrt(3.0) * self.voxel_size   # a voxel touches a shape if its centre is this close
        for obstacle in obstacles:
            low, high = obstacle_bounds(obstacle)
            first = np.maximum(np.floor((low - reach - self.origin) / self.voxel_size).astype(int), 0)
            last = np.minimum(np.ceil((high + reach - self.origin) / self.voxel_size).astype(int), np.array(self.shape))
            if np.any(last <= first):
                continue
            block = np.indices(tuple(last - first)).reshape(3, -1).T + first
            near = distance_to_obstacle(obstacle, self.centres(block)) <= reach
            self.static[tuple(block[near].T)] = True
        self.states[self.static] = OCCUPIED
        if self.log_odds is not None:
            self._reset_log_odds()

    def _reset_log_odds(self) -> None:
        model = self.log_odds_model
        self.log_odds[:] = np.where(self.states == OCCUPIED, model.upper,
                                    np.where(self.states == FREE, model.lower, 0.0))

    # ------------------------------------------------------------------ updates
    def integrate(self, observed: np.ndarray) -> np.ndarray:
        """Fuse one scan's observations (flat voxel index -> 1 seen free, 2 seen occupied;
        0 not seen) into the map; static voxels never change. Returns the flat indices of the
        voxels whose state changed.

        Ideal update: seen occupied becomes occupied, seen free becomes free unless already
        occupied (a grazing ray must not erase a surface another ray hit). With a
        :class:`LogOddsModel`, each seen voxel's log-odds moves once per scan instead."""
        flat_states = self.states.reshape(-1)
        seen = np.flatnonzero(observed.reshape(-1))
        seen = seen[~self.static.reshape(-1)[seen]]
        what = observed.reshape(-1)[seen]
        before = flat_states[seen].copy()
        if self.log_odds is None:
            flat_states[seen[what == OCCUPIED]] = OCCUPIED
            free = seen[what == FREE]
            flat_states[free[flat_states[free] != OCCUPIED]] = FREE
        else:
            model, odds = self.log_odds_model, self.log_odds.reshape(-1)
            odds[seen] = np.clip(odds[seen] + np.where(what == OCCUPIED, model.hit, model.miss), model.lower, model.upper)
            value = odds[seen]
            flat_states[seen] = np.where(value >= model.occupied, OCCUPIED, np.where(value <= model.free, FREE, UNKNOWN))
        return seen[flat_states[seen] != before]

    def planning_states(self) -> np.ndarray:
        """The grid the collision checker gets: static voxels free (their exact obstacles are
        in the collision world), the rest as mapped."""
        states = self.states.copy()
        states[self.static] = FREE
        return states

    # ------------------------------------------------------------------ measures
    def counts(self) -> dict[str, int]:
        counts = np.bincount(self.states.reshape(-1), minlength=3)
        return {STATE_NAMES[s]: int(counts[s]) for s in (UNKNOWN, FREE, OCCUPIED)}

    def known_volume(self) -> float:
        """Cubic metres of free or occupied voxels."""
        return float(np.count_nonzero(self.states != UNKNOWN)) * self.voxel_volume

    def unknown_volume(self) -> float:
        return float(np.count_nonzero(self.states == UNKNOWN)) * self.voxel_volume

    def summary(self) -> dict:
        counts = self.counts()
        return {"origin": self.origin.tolist(), "voxel_size": self.voxel_size, "shape": list(self.shape),
                "voxels": counts, "known_volume_m3": self.known_volume(), "unknown_volume_m3": self.unknown_volume()}

    # ------------------------------------------------------------------ files
    def to_bytes(self) -> bytes:
        """The map as a compressed ``.npz`` (version, origin, voxel size, states, static)."""
        buffer = io.BytesIO()
        np.savez_compressed(buffer, version=MAP_VERSION, origin=self.origin, voxel_size=self.voxel_size,
                            states=self.states, static=self.static)
        return buffer.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes) -> VoxelMap:
        with np.load(io.BytesIO(data)) as archive:
            if int(archive["version"]) != MAP_VERSION:
                raise ValueError(f"voxel map version {int(archive['version'])} is not {MAP_VERSION}")
            return cls(archive["origin"], float(archive["voxel_size"]), archive["states"], archive["static"])


# ---------------------------------------------------------------------- shapes as point sets
def obstacle_bounds(obstacle: Obstacle) -> tuple[np.ndarray, np.ndarray]:
    """World axis-aligned bounds of an obstacle (lower, upper)."""
    corners = local_corners(obstacle)
    world = corners @ obstacle.pose[:3, :3].T + obstacle.pose[:3, 3]
    return world.min(axis=0), world.max(axis=0)


def local_corners(obstacle: Obstacle) -> np.ndarray:
    """The corners (8, 3) of a box around the shape in its own frame."""
    shape = obstacle.shape
    if shape.kind == "box":
        half = np.asarray(shape.size, dtype=float) / 2
    elif shape.kind == "sphere":
        half = np.full(3, shape.radius)
    elif shape.kind in ("cylinder", "capsule"):
        extra = shape.radius if shape.kind == "capsule" else 0.0
        half = np.array([shape.radius, shape.radius, shape.length / 2 + extra])
    else:
        low, high = shape.vertices.min(axis=0), shape.vertices.max(axis=0)
        return np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])])
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    return signs * half


def distance_to_obstacle(obstacle: Obstacle, points: np.ndarray) -> np.ndarray:
    """Euclidean distance from each point (N, 3) to the obstacle (0 inside). Meshes count as
    their bounding box."""
    pose = obstacle.pose
    local = (np.asarray(points, dtype=float) - pose[:3, 3]) @ pose[:3, :3]
    shape = obstacle.shape
    if shape.kind == "sphere":
        return np.maximum(np.linalg.norm(local, axis=1) - shape.radius, 0.0)
    if shape.kind == "cylinder":
        radial = np.maximum(np.hypot(local[:, 0], local[:, 1]) - shape.radius, 0.0)
        axial = np.maximum(np.abs(local[:, 2]) - shape.length / 2, 0.0)
        return np.hypot(radial, axial)
    if shape.kind == "capsule":
        z = np.clip(local[:, 2], -shape.length / 2, shape.length / 2)
        return np.maximum(np.linalg.norm(local - np.c_[np.zeros((len(z), 2)), z], axis=1) - shape.radius, 0.0)
    corners = local_corners(obstacle)
    centre, half = (corners.max(axis=0) + corners.min(axis=0)) / 2, (corners.max(axis=0) - corners.min(axis=0)) / 2
    return np.linalg.norm(np.maximum(np.abs(local - centre) - half, 0.0), axis=1)


# ---------------------------------------------------------------------- a scene's map
def scene_map(scene, known_obstacles: list[Obstacle], hidden: list[Obstacle] = (),
              voxel_size: float = DEFAULT_VOXEL_SIZE, log_odds: LogOddsModel | None = None) -> VoxelMap:
    """The initial map of a scene.

    With ``extensions.exploration`` (the exploration cells): the grid covers its
    ``outer_box``, the ``known_free_box`` is free, the ``unknown_boxes`` unknown. Without it
    (e.g. the scan cells): the grid covers every obstacle, known and hidden, and starts
    unknown. Either way the voxels touching known obstacles are static (see the module)."""
    region = scene.extensions.get("exploration")
    if region is not None:
        try:
            outer = region["outer_box"]
            grid = VoxelMap.box(outer["min"], outer["max"], voxel_size, UNKNOWN, log_odds)
            known = region["known_free_box"]
            grid.fill_box(known["min"], known["max"], FREE)
            for box in region.get("unknown_boxes", []):
                grid.fill_box(box["min"], box["max"], UNKNOWN)
        except (KeyError, TypeError) as error:
            raise ValueError(f"scene {scene.name}: extensions.exploration needs outer_box and known_free_box "
                             f"with min and max ({error!r} missing)") from None
    else:
        everything = list(known_obstacles) + list(hidden)
        if not everything:
            raise ValueError(f"scene {scene.name}: no exploration region and no obstacles to bound a map")
        bounds = [obstacle_bounds(o) for o in everything]
        grid = VoxelMap.box(np.min([b[0] for b in bounds], axis=0), np.max([b[1] for b in bounds], axis=0),
                            voxel_size, UNKNOWN, log_odds)
    grid.mark_static(list(known_obstacles))
    return grid
