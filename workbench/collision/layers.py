"""The collision world in layers: ``static`` obstacles (the invariant scene), ``movable``
ones (dragged in the GUI, placed by tasks) and a ``voxels`` occupancy grid (exploration).

Obstacles are kept one entry per name with their kernel shapes, frames and the column of
robot primitives that can reach them, so adding, moving or removing one obstacle recomputes
only that obstacle's column and then regroups the pair list with a few vectorised numpy
operations; nothing else is rebuilt. The voxel grid is handed to the compiled filter as is
(a byte per voxel, plus a coarse grid of 4x4x4 blocks that says which blocks hold anything
that blocks), so a map update only copies the states and recomputes the coarse grid.
No collision library is imported here; the checker keeps the exact objects in step.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

import numpy as np

from workbench.collision import kernels as gk
from workbench.collision.obstacles import Obstacle
from workbench.collision.shapes import KernelShape, kernel_arrays, kernel_shape, witnesses
from workbench.model.shapes import Shape

LAYERS = ("static", "movable")
UNKNOWN, FREE_VOXEL, OCCUPIED = 0, 1, 2
VOXEL_BLOCK = 4


@dataclass(frozen=True)
class RobotView:
    """What the obstacle layers need to know of the robot side.

    ``world_prims``: robot primitives tested against obstacles (ascending); ``reach_centres``
    and ``reach_radii``: their reach spheres over all configurations (rows as world_prims);
    ``static_rows``: rows of primitives no joint moves, posed once in ``static_T`` (frames of
    all primitives at home); ``shapes``: the robot's kernel arrays (kind, param, inner kind,
    inner, exact, radius); ``points``: the hull vertices and witness points of meshes."""

    world_prims: np.ndarray
    reach_centres: np.ndarray
    reach_radii: np.ndarray
    static_rows: np.ndarray
    static_T: np.ndarray
    shapes: tuple
    points: np.ndarray
    margin: float


@dataclass
class _Entry:
    obstacle: Obstacle
    layer: str
    placements: list[tuple[Shape, np.ndarray, float]]   # exact shapes: shape, pose, padding
    shapes: list[KernelShape]
    arrays: tuple                                       # kernel_arrays(shapes)
    T: np.ndarray                                       # kernel frames (k, 4, 4)
    candidates: np.ndarray                              # (world prims, k) bool: pair is tested


class ObstacleLayers:
    """The static and movable obstacles, laid out for the compiled filters."""

    def __init__(self, view: RobotView, padding: float):
        self.view, self.padding = view, float(padding)
        self._entries: dict[str, _Entry] = {}
        self._slots: dict[str, slice] = {}
        self.version = {layer: 0 for layer in LAYERS}
        self._rebuild()

    # -- editing
    def add(self, obstacle: Obstacle, layer: str = "movable") -> None:
        if layer not in LAYERS:
            raise ValueError(f"unknown obstacle layer {layer!r}; layers: {list(LAYERS)} (voxels: set_voxels)")
        if not isinstance(obstacle, Obstacle):
            raise TypeError(f"expected an Obstacle, got {type(obstacle).__name__}")
        if obstacle.name in self._entries:
            raise ValueError(f"an obstacle named {obstacle.name!r} already exists "
                             f"(layer {self._entries[obstacle.name].layer})")
        self._entries[obstacle.name] = self._entry(obstacle, layer)
        self.version[layer] += 1
        self._rebuild()

    def move(self, name: str, pose: np.ndarray) -> None:
        entry = self._entry_named(name)
        fresh = self._entry(entry.obstacle.moved(pose), entry.layer, entry.shapes, entry.arrays)
        self._entries[name] = fresh
        slot = self._slots[name]
        self.obstacle_T[slot] = fresh.T
        self._candidates[:, slot] = fresh.candidates
        self.version[entry.layer] += 1
        self._layout()

    def remove(self, name: str) -> Obstacle:
        entry = self._entries.pop(self._entry_named(name).obstacle.name)
        self.version[entry.layer] += 1
        self._rebuild()
        return entry.obstacle

    def replace(self, obstacles: list[Obstacle], layer: str) -> None:
        """Make ``obstacles`` the whole content of ``layer``."""
        if layer not in LAYERS:
            raise ValueError(f"unknown obstacle layer {layer!r}; layers: {list(LAYERS)}")
        names = [o.name for o in obstacles]
        repeated = {n for n in names if names.count(n) > 1}
        others = {n for n, e in self._entries.items() if e.layer != layer}
        if repeated or others & set(names):
            raise ValueError(f"obstacle names must be unique; repeated: {sorted(repeated | (others & set(names)))}")
        kept = {n: e for n, e in self._entries.items() if e.layer != layer}
        self._entries = {**kept, **{o.name: self._entry(o, layer) for o in obstacles}}
        self.version[layer] += 1
        self._rebuild()

    # -- reading
    def obstacles(self, layer: str | None = None) -> list[Obstacle]:
        if layer is not None and layer not in LAYERS:
            raise ValueError(f"unknown obstacle layer {layer!r}; layers: {list(LAYERS)}")
        return [e.obstacle for e in self._entries.values() if layer is None or e.layer == layer]

    def layer_of(self, name: str) -> str:
        return self._entry_named(name).layer

    def placements(self, name: str) -> list[tuple[Shape, np.ndarray, float]]:
        """The exact shapes of an obstacle, in the order of its kernel slots."""
        return self._entry_named(name).placements

    def slot(self, name: str) -> slice:
        return self._slots[name]

    def names(self) -> list[str]:
        return list(self._entries)

    # -- internals
    def _entry_named(self, name: str) -> _Entry:
        try:
            return self._entries[name]
        except KeyError:
            raise KeyError(f"no obstacle named {name!r}; obstacles: {sorted(self._entries)}") from None

    def _entry(self, obstacle: Obstacle, layer: str, shapes: list[KernelShape] | None = None,
               arrays: tuple | None = None) -> _Entry:
        """An obstacle's entry; ``shapes`` and ``arrays`` of the same obstacle at another
        pose are reused (they do not depend on the pose)."""
        placements = [(obstacle.shape, obstacle.pose, self.padding)]
        placements += [(shape, pose, 0.0) for shape, pose in witnesses(obstacle, self.padding)]
        if shapes is None:
            shapes = [kernel_shape(shape, padding) for shape, _, padding in placements]
            arrays = kernel_arrays(shapes)
        T = np.ascontiguousarray(np.array([pose @ s.offset for (_, pose, _), s in zip(placements, shapes)]))
        return _Entry(obstacle, layer, placements, shapes, arrays, T, self._column(arrays, T))

    def _column(self, arrays: tuple, T: np.ndarray) -> np.ndarray:
        """Which world primitives can reach which kernel shape of one obstacle: reach spheres
        that overlap its bounding sphere, minus the pairs of never-moving primitives that the
        filter proves free once here."""
        v = self.view
        distance = np.linalg.norm(v.reach_centres[:, None, :] - T[None, :, :3, 3], axis=2)
        column = distance <= v.reach_radii[:, None] + arrays[5][None, :] + v.margin
        for row in v.static_rows:
            p = v.world_prims[row]
            for o in np.flatnonzero(column[row]):
                if gk.classify_pair(*v.shapes[:5], v.static_T, p, *arrays[:5], T, o, v.margin, v.points) == gk.FREE:
                    column[row, o] = False
        return column

    def _rebuild(self) -> None:
        entries = list(self._entries.values())
        self._slots, start = {}, 0
        for entry in entries:
            self._slots[entry.obstacle.name] = slice(start, start + len(entry.shapes))
            start += len(entry.shapes)
        if entries:
            parts = [np.concatenate([e.arrays[i] for e in entries]) for i in range(6)]
            self.obstacle_T = np.ascontiguousarray(np.concatenate([e.T for e in entries]))
            self._candidates = np.concatenate([e.candidates for e in entries], axis=1)
        else:
            parts = list(kernel_arrays([]))
            self.obstacle_T = np.zeros((0, 4, 4))
            self._candidates = np.zeros((len(self.view.world_prims), 0), dtype=bool)
        self.arrays = (*(np.ascontiguousarray(a) for a in parts), self.obstacle_T)
        self.padding_by_distance = np.array([s.padding_by_distance for e in entries for s in e.shapes])
        self._layout()

    def _layout(self) -> None:
        """The tested pairs grouped by robot primitive, each obstacle's centre and squared
        reach next to it (the kernels' contiguous sphere pass, see kernels.py)."""
        rows, obstacle = np.nonzero(self._candidates)
        prims = self.view.world_prims[rows]
        starts = np.flatnonzero(np.diff(prims, prepend=-1))
        sphere = np.empty((4, len(prims)))
        sphere[:3] = self.obstacle_T[obstacle, :3, 3].T
        sphere[3] = (self.view.shapes[5][prims] + self.arrays[5][obstacle] + self.view.margin) ** 2
        self.world = (prims[starts].astype(np.int64), np.append(starts, len(prims)).astype(np.int64),
                      np.ascontiguousarray(obstacle, dtype=np.int64), sphere)


class VoxelLayer:
    """An occupancy grid: ``states[i, j, k]`` is 0 unknown, 1 free or 2 occupied for the cube
    of side ``voxel_size`` whose lowest corner is ``origin + voxel_size * (i, j, k)``.

    Occupied voxels block every tested robot primitive, unknown ones only the primitives of
    the collision classes in ``unknown_blocks`` (None: all). Space outside the grid is not
    part of this layer. Voxels are grown by the checker's padding like obstacles.
    """

    def __init__(self, origin, voxel_size: float, states: np.ndarray, unknown_blocks: Collection[str] | None,
                 prim_classes: list[str], padding: float):
        origin = np.asarray(origin, dtype=float)
        if origin.shape != (3,) or not np.isfinite(origin).all():
            raise ValueError(f"voxel origin must be three finite numbers, got {origin.tolist()}")
        if not np.isfinite(voxel_size) or voxel_size <= 0:
            raise ValueError(f"voxel size must be a finite positive number, got {voxel_size}")
        states = np.asarray(states)
        if states.ndim != 3 or min(states.shape) < 1:
            raise ValueError(f"voxel states must be a non-empty 3-D array, got shape {states.shape}")
        if isinstance(unknown_blocks, str):
            raise TypeError("unknown_blocks is a collection of class names, not one string")
        self.origin, self.voxel_size = origin, float(voxel_size)
        self.unknown_blocks = None if unknown_blocks is None else frozenset(unknown_blocks)
        self.states = np.empty(states.shape, dtype=np.uint8)
        coarse_shape = tuple(-(-n // VOXEL_BLOCK) for n in states.shape)
        self.coarse = np.zeros(coarse_shape, dtype=np.uint8)
        self._padded = np.full(tuple(VOXEL_BLOCK * n for n in coarse_shape), FREE_VOXEL, dtype=np.uint8)
        half = 0.5 * self.voxel_size + padding
        self.geometry = np.array([*origin, self.voxel_size, float(VOXEL_BLOCK), half])
        self.unknown_prims = np.array([self.unknown_blocks is None or c in self.unknown_blocks for c in prim_classes],
                                      dtype=np.bool_)
        self.update(states)

    def update(self, states: np.ndarray) -> None:
        """New states for the same grid: copies them and recomputes the coarse grid."""
        states = np.asarray(states)
        if states.shape != self.states.shape:
            raise ValueError(f"voxel states have shape {states.shape}, the grid has {self.states.shape}")
        if states.dtype != np.uint8:
            if not np.issubdtype(states.dtype, np.integer):
                raise ValueError(f"voxel states must be integers 0/1/2, got dtype {states.dtype}")
            if states.size and (states.min() < 0 or states.max() > OCCUPIED):
                raise ValueError("voxel states must be 0 (unknown), 1 (free) or 2 (occupied)")
        elif states.size and states.max() > OCCUPIED:
            raise ValueError("voxel states must be 0 (unknown), 1 (free) or 2 (occupied)")
        np.copyto(self.states, states, casting="unsafe")
        nx, ny, nz = self.states.shape
        self._padded[:nx, :ny, :nz] = self.states
        b = VOXEL_BLOCK
        blocks = self._padded.reshape(self.coarse.shape[0], b, self.coarse.shape[1], b, self.coarse.shape[2], b)
        occupied = (blocks == OCCUPIED).any(axis=(1, 3, 5))
        unknown = (blocks == UNKNOWN).any(axis=(1, 3, 5))
        self.coarse[...] = occupied * gk.VOXEL_OCCUPIED_BIT + unknown * gk.VOXEL_UNKNOWN_BIT

    def centre(self, index: int) -> np.ndarray:
        """World centre of the voxel with flat (C-order) index ``index``."""
        return self.origin + self.voxel_size * (np.array(np.unravel_index(index, self.states.shape)) + 0.5)

    def blocking_centres(self, state: int) -> np.ndarray:
        """Centres of every voxel in ``state``, (n, 3)."""
        return self.origin + self.voxel_size * (np.argwhere(self.states == state) + 0.5)
