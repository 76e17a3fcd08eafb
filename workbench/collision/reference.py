"""Plain python-fcl, no filters: the baseline of the checker benchmark and an independent
re-check of returned paths.

numpy FK, one manager-vs-manager collide per configuration for the obstacles, one for the
occupied voxels and one (for the blocked classes only) for the unknown voxels, each voxel
an explicit fcl box, and one fcl query per self pair.
"""

from __future__ import annotations

import fcl
import numpy as np

from workbench.collision.checker import CollisionChecker, fcl_geometry, transform
from workbench.collision.layers import OCCUPIED, UNKNOWN
from workbench.collision.robot_layout import shape_poses
from workbench.model.shapes import Shape


def _manager(objects: list) -> fcl.DynamicAABBTreeCollisionManager:
    manager = fcl.DynamicAABBTreeCollisionManager()
    manager.registerObjects(objects)
    manager.setup()
    return manager


class ReferenceChecker:
    """The world of ``checker`` (obstacles, voxels, self pairs) checked by python-fcl alone;
    ``padding`` replaces the checker's (0: what the robot must not touch, for configurations
    between those checked at the resolution)."""

    def __init__(self, checker: CollisionChecker, padding: float | None = None):
        self.robot = checker.robot
        padding = checker.padding if padding is None else float(padding)
        self.base_pose = checker.base_pose
        self._objects = [fcl.CollisionObject(fcl_geometry(s.shape), fcl.Transform()) for s in self.robot.shapes]
        world = checker.world_shapes
        self._world_objects = [self._objects[i] for i in world]
        obstacles = checker.obstacles()
        placed = [(fcl.CollisionObject(fcl_geometry(o.shape, padding), transform(o.pose)), o) for o in obstacles]
        self._padded_meshes = [(obj, padding) for obj, o in placed if o.shape.kind == "mesh" and padding > 0]
        # (manager of world objects, manager of blocking objects) pairs
        self._blocks = []
        if placed and self._world_objects:
            self._blocks.append((_manager(self._world_objects), _manager([obj for obj, _ in placed])))
        voxels = checker.voxels
        if voxels is not None:
            box = Shape("box", size=(voxels.voxel_size,) * 3)
            for state, prims in ((OCCUPIED, world), (UNKNOWN, checker.unknown_blocked_shapes())):
                boxes = [fcl.CollisionObject(fcl_geometry(box, padding), fcl.Transform(centre))
                         for centre in voxels.blocking_centres(state)]
                if boxes and prims:
                    self._blocks.append((_manager([self._objects[i] for i in prims]), _manager(boxes)))
        self._self_pairs = [(self._objects[i], self._objects[j]) for i, j in checker.self_pairs]

    def is_valid(self, q: np.ndarray) -> bool:
        q = np.asarray(q, dtype=float)
        if not np.isfinite(q).all():
            return False
        for obj, pose in zip(self._objects, shape_poses(self.robot, q, self.base_pose)):
            obj.setTransform(transform(pose))
        for robot_manager, blocking in self._blocks:
            robot_manager.update()
            data = fcl.CollisionData(request=fcl.CollisionRequest())
            robot_manager.collide(blocking, data, fcl.defaultCollisionCallback)
            if data.result.is_collision:
                return False
        for mesh, padding in self._padded_meshes:
            for obj in self._world_objects:
                if fcl.distance(obj, mesh, fcl.DistanceRequest(), fcl.DistanceResult()) < padding:
                    return False
        for a, b in self._self_pairs:
            if fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) > 0:
                return False
        return True

    def is_valid_batch(self, Q: np.ndarray) -> np.ndarray:
        return np.array([self.is_valid(q) for q in np.atleast_2d(Q)], dtype=bool)
