"""Collision world: robot against obstacles, voxels and itself, checked in batches.

This is the module that imports python-fcl, the ground truth (besides the plain-fcl
reference, :mod:`workbench.collision.reference`). In front of it sit the compiled two-sided
filters of :mod:`workbench.collision.kernels`: outer bounds prove "free", inner witnesses
(or exact primitive tests) prove "in collision", and only the undecided pairs of the
undecided configurations reach fcl. The answers are python-fcl's answers.

The world is layered (:mod:`workbench.collision.layers`): static and movable obstacles,
which can be added, moved and removed one at a time, and an optional voxel occupancy grid.
Self-collision skips the pairs of the allowed-collision matrix (:mod:`workbench.collision.acm`).
"""

from __future__ import annotations

import weakref
from collections.abc import Collection, Iterable
from dataclasses import dataclass
from itertools import combinations

import fcl
import numpy as np

from workbench.collision import kernels as gk
from workbench.collision import line_kernels
from workbench.collision.acm import DEFAULT_MARGIN, allowed_collisions, rigid_bodies
from workbench.collision.layers import ObstacleLayers, RobotView, VoxelLayer
from workbench.collision.obstacles import Obstacle, checked_pose
from workbench.collision.robot_layout import (
    cover_spheres,
    kinematics_arrays,
    pair_joint_masks,
    prim_clusters,
    reach_spheres,
    robot_primitives,
    self_pair_arrays,
)
from workbench.collision.shapes import kernel_arrays
from workbench.model.kinematics import link_reach, pair_reach
from workbench.model.robot import Robot
from workbench.model.shapes import Shape

__all__ = ["CheckCounter", "CollisionChecker", "Obstacle", "fcl_geometry", "transform"]
_VOXEL_ROWS = 64   # first guess of undecided voxel pairs per exact check
_RECORD_ROWS = 64  # rows for undecided pairs in a batch's record, plus one per 4 configurations
# Self pairs beyond which clusters of links pay for their spheres (a humanoid: ~850 pairs; a
# 6-DoF arm: ~20, slower with clusters)
_CLUSTERED_PAIRS = 200


def fcl_geometry(shape: Shape, padding: float = 0.0):
    """The fcl geometry of ``shape`` grown like its kernel shape (meshes: not grown; their
    padding is a distance query)."""
    p = float(padding)
    if shape.kind == "box":
        return fcl.Box(*(np.asarray(shape.size, dtype=float) + 2 * p))
    if shape.kind == "sphere":
        return fcl.Sphere(shape.radius + p)
    if shape.kind == "capsule":
        return fcl.Capsule(shape.radius + p, shape.length)
    if shape.kind == "cylinder":
        return fcl.Cylinder(shape.radius + p, shape.length + 2 * p)
    if shape.kind == "mesh":
        model = fcl.BVHModel()
        model.beginModel(len(shape.vertices), len(shape.faces))
        model.addSubModel(shape.vertices, shape.faces)
        model.endModel()
        return model
    raise ValueError(f"unknown shape kind {shape.kind!r}")


def robot_geometries(robot: Robot) -> list:
    """The fcl geometry of each of ``robot``'s shapes, built once per robot model and shared by
    its checkers (each has its own collision objects; fcl only reads a geometry, and a mesh's
    bounding-volume tree is most of a new world's cost)."""
    key = id(robot)
    geometries = _ROBOT_GEOMETRIES.get(key)
    if geometries is None:
        geometries = _ROBOT_GEOMETRIES[key] = [fcl_geometry(s.shape) for s in robot.shapes]
        weakref.finalize(robot, _ROBOT_GEOMETRIES.pop, key, None)
    return geometries


_ROBOT_GEOMETRIES: dict[int, list] = {}   # by id of a live robot (a dataclass: unhashable), kept out of its pickle


def transform(pose: np.ndarray) -> fcl.Transform:
    return fcl.Transform(pose[:3, :3], pose[:3, 3])


def _undecided_rows(record: np.ndarray, start: np.ndarray, n: int) -> np.ndarray | None:
    """The undecided pairs of configuration n of a batch (rows of ``record``, see
    ``kernels.classify_batch``), or None when the record could not hold them."""
    return record[start[n]:start[n + 1]] if start[n + 1] <= len(record) else None


@dataclass
class CheckCounter:
    """How much checking was done: configurations, and how many of them needed fcl.

    ``decided`` counts the configurations whose validity a query settled, checked or proven
    free by a checked neighbour's clearance (:meth:`CollisionChecker.check_lines`; a sweep up
    to its first collision, a line in bisection order whole). For sweeps and single queries it
    does not depend on the route a line took, so a planner that shares its work by it (RDTPRM)
    plans the same whichever route its checker chose."""

    configurations: int = 0
    exact_configurations: int = 0
    exact_pair_queries: int = 0
    decided: int = 0

    def reset(self) -> None:
        self.configurations = self.exact_configurations = self.exact_pair_queries = self.decided = 0


class CollisionChecker:
    """Batched validity checks of configurations of ``robot`` in a layered world.

    ``obstacles`` form the ``static`` layer. ``classes`` limits which robot links (by
    collision class, see the groups file) are checked against obstacles and voxels, e.g.
    ``{"arm"}``. ``padding`` grows every obstacle and voxel (metres); ``base_pose`` places
    the robot's root link. A configuration holding NaN or infinity is never valid. Robot
    meshes are checked through their convex hull with surface witnesses
    (:mod:`workbench.collision.mesh_cover`); ``mesh_cover=False`` bounds each by one box
    instead (the comparison of the mesh benchmark).
    """

    def __init__(self, robot: Robot, obstacles: Iterable[Obstacle] = (), padding: float = 0.0,
                 self_collision: bool = True, classes: Collection[str] | None = None,
                 base_pose: np.ndarray | None = None, margin: float = DEFAULT_MARGIN,
                 counter: CheckCounter | None = None, mesh_cover: bool = True):
        if not np.isfinite(padding) or padding < 0:
            raise ValueError(f"padding must be a finite number >= 0, got {padding}")
        if not np.isfinite(margin) or margin <= 0:
            raise ValueError(f"margin must be a finite positive number, got {margin}")
        self.robot, self.padding, self.margin = robot, float(padding), float(margin)
        self.self_collision = self_collision
        self.classes = None if classes is None else set(classes)
        self.base_pose = checked_pose(np.eye(4) if base_pose is None else base_pose, "robot base pose")
        self.counter = CheckCounter() if counter is None else counter
        self._prims = robot_primitives(robot, cover_meshes=mesh_cover)
        self._robot_arrays = self._prims.arrays()
        self._shape_arrays = kernel_arrays(self._prims.shapes)
        self._kinematics = kinematics_arrays(robot, self.base_pose)
        self._fcl_robot = [fcl.CollisionObject(geometry, fcl.Transform()) for geometry in robot_geometries(robot)]
        self._shape_link_index = [robot.link_index[s.link] for s in robot.shapes]
        shape_classes = [robot.collision_classes.get(s.link, "body") for s in robot.shapes]
        self._prim_classes = [shape_classes[i] for i in self._prims.shape_of]
        self._world_shapes = [i for i, c in enumerate(shape_classes) if self.classes is None or c in self.classes]
        tested = set(self._world_shapes)
        self._world_prims = [p for p, i in enumerate(self._prims.shape_of)
                             if i in tested and not self._prims.witness_only[p]]
        self.allowed = allowed_collisions(robot) if self_collision else {}
        pairs = []
        if self_collision:
            for i, j in combinations(range(len(robot.shapes)), 2):
                a, b = robot.shapes[i].link, robot.shapes[j].link
                if a != b and frozenset((a, b)) not in self.allowed:
                    pairs.append((i, j))
        self._self_shape_pairs = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        of_shape = [np.flatnonzero(self._prims.shape_of == i) for i in range(len(robot.shapes))]
        self._self_pairs = np.array([(pa, pb) for i, j in pairs for pa in of_shape[i] for pb in of_shape[j]
                                     if self._useful_self_pair(pa, pb)], dtype=np.int64).reshape(-1, 2)
        self._self_arrays = self_pair_arrays(self._self_pairs, self._shape_arrays[5], self.margin,
                                             pair_joint_masks(robot, self._prims.link_of, self._self_pairs),
                                             prim_clusters(robot, self._prims, self._shape_arrays[5])
                                             if len(self._self_pairs) > _CLUSTERED_PAIRS else None)
        self._reach = self._line_reach()
        self._line_ledgers: dict[str, list[int]] = {}   # per purpose: points decided, points checked
        self._layers = ObstacleLayers(self._robot_view(), self.padding)
        self._fcl_obstacles: dict[str, list] = {}
        self._fcl_flat: list = []
        self._voxels: VoxelLayer | None = None
        self._voxel_arrays = None
        self._voxel_version = 0
        self._record, self._record_start = np.empty((0, 3), dtype=np.int64), np.empty(0, dtype=np.int64)
        self.set_obstacles(list(obstacles))

    def _useful_self_pair(self, a: int, b: int) -> bool:
        """A witness-only primitive is tested only against mesh hulls (its use)."""
        only, inner_kind = self._prims.witness_only, self._shape_arrays[2]
        if only[a] and only[b]:
            return False
        if only[a] or only[b]:
            return inner_kind[b if only[a] else a] == gk.WITNESS_POINTS
        return True

    def _line_reach(self) -> tuple:
        """For the line kernel: per link and planned joint, how far a unit of the joint moves
        the link's points; per self pair (rows of the kernel's pair array), how far it moves
        the pair's points relative to each other (only joints on one of the two chains count,
        :func:`pair_reach`); per primitive that is not witness-only, the rows of the spheres
        covering its shape (link frame; x, y, z, r)."""
        links = self._prims.link_of[self._self_arrays[0]].reshape(-1, 2)
        reach, pair = link_reach(self.robot), pair_reach(self.robot, links[:, 0], links[:, 1])
        start, rows = [0], []
        for p, shape_index in enumerate(self._prims.shape_of):
            if not self._prims.witness_only[p]:
                item = self.robot.shapes[shape_index]
                centres, radii = cover_spheres(item.shape)
                centres = centres @ item.origin[:3, :3].T + item.origin[:3, 3]
                rows += [(*c, r) for c, r in zip(centres, radii, strict=True)]
            start.append(len(rows))
        cover = np.ascontiguousarray(np.array(rows, dtype=np.float64).reshape(-1, 4))
        return (np.ascontiguousarray(reach.T), np.ascontiguousarray(pair.T), np.array(start, dtype=np.int64), cover)

    def _robot_view(self) -> RobotView:
        world = np.array(self._world_prims, dtype=np.int64)
        centres, radii = reach_spheres(self.robot, self.base_pose, self._prims)
        shape_of = self._prims.shape_of
        body = rigid_bodies(self.robot)
        root = body[self.robot.links[0]]
        static_rows = np.array([row for row, p in enumerate(world) if body[self.robot.shapes[shape_of[p]].link] == root],
                               dtype=np.int64)
        link_of, local = self._robot_arrays[:2]
        link_T = self.robot.fk(self.robot.home()[None, :], self.base_pose)[0]
        static_T = np.ascontiguousarray(link_T[link_of] @ local).reshape(-1, 4, 4)
        return RobotView(world, centres[world].reshape(-1, 3), radii[world], static_rows, static_T,
                         self._shape_arrays, self._prims.points, self.margin)

    # -- world editing
    def set_obstacles(self, obstacles: Iterable[Obstacle], layer: str = "static") -> None:
        """Make ``obstacles`` the whole content of ``layer`` (a full rebuild of that layer)."""
        obstacles = list(obstacles)
        gone = [o.name for o in self._layers.obstacles(layer)]
        self._layers.replace(obstacles, layer)
        for name in gone:
            del self._fcl_obstacles[name]
        for obstacle in obstacles:
            self._fcl_obstacles[obstacle.name] = self._exact_objects(obstacle.name)
        self._flatten_exact()

    def add_obstacle(self, obstacle: Obstacle, layer: str = "movable") -> None:
        """Add one obstacle to ``layer`` (``static`` or ``movable``); names are unique."""
        self._layers.add(obstacle, layer)
        self._fcl_obstacles[obstacle.name] = self._exact_objects(obstacle.name)
        self._flatten_exact()

    def move_obstacle(self, name: str, pose: np.ndarray) -> None:
        """Place obstacle ``name`` at ``pose`` (4x4); only that obstacle is recomputed."""
        self._layers.move(name, pose)
        for obj, (_, placed, _) in zip(self._fcl_obstacles[name], self._layers.placements(name)):
            obj.setTransform(transform(placed))
        self._world_arrays = self._layers.world

    def remove_obstacle(self, name: str) -> Obstacle:
        obstacle = self._layers.remove(name)
        del self._fcl_obstacles[name]
        self._flatten_exact()
        return obstacle

    def obstacles(self, layer: str | None = None) -> list[Obstacle]:
        """The obstacles of ``layer`` (``static``, ``movable``; None: both), in insertion order."""
        return self._layers.obstacles(layer)

    def version(self, layer: str) -> int:
        """A counter that changes whenever ``layer`` (``static``, ``movable``, ``voxels``) changes."""
        return self._voxel_version if layer == "voxels" else self._layers.version[layer]

    def set_voxels(self, origin, voxel_size: float, states: np.ndarray,
                   unknown_blocks: Collection[str] | None = None) -> None:
        """An occupancy grid (states uint8: 0 unknown, 1 free, 2 occupied; see
        :class:`~workbench.collision.layers.VoxelLayer`). Unknown voxels block the collision
        classes in ``unknown_blocks`` (None: every class), occupied ones every class."""
        self._voxels = VoxelLayer(origin, voxel_size, states, unknown_blocks, self._prim_classes, self.padding)
        self._voxel_fcl = fcl.CollisionObject(fcl.Box(*([2 * self._voxels.geometry[5]] * 3)), fcl.Transform())
        v = self._voxels
        self._voxel_arrays = (v.states, v.coarse, v.geometry, v.unknown_prims,
                              np.array(self._world_prims, dtype=np.int64))
        self._voxel_version += 1

    def update_voxels(self, states: np.ndarray) -> None:
        """New states for the grid of :meth:`set_voxels` (same shape); nothing is rebuilt."""
        if self._voxels is None:
            raise ValueError("update_voxels needs a grid: call set_voxels first")
        self._voxels.update(states)
        self._voxel_version += 1

    def clear_voxels(self) -> None:
        self._voxels, self._voxel_arrays = None, None
        self._voxel_version += 1

    @property
    def voxels(self) -> VoxelLayer | None:
        return self._voxels

    def _exact_objects(self, name: str) -> list:
        return [fcl.CollisionObject(fcl_geometry(shape, padding), transform(pose))
                for shape, pose, padding in self._layers.placements(name)]

    def _flatten_exact(self) -> None:
        """After adding or removing: the exact objects in kernel order, the kernels' arrays."""
        self._fcl_flat = [obj for name in self._layers.names() for obj in self._fcl_obstacles[name]]
        self._obstacle_arrays, self._world_arrays = self._layers.arrays, self._layers.world

    # -- queries
    def is_valid(self, q: np.ndarray) -> bool:
        Q = self._as_batch(np.asarray(q, dtype=float)[None, :])
        status = np.empty(1, dtype=np.int64)
        _, record, start = self._classify(Q, status, stop_at_first=False)
        self.counter.configurations += 1
        self.counter.decided += 1
        if status[0] == gk.UNDECIDED:
            return not self._exact_in_collision(Q[0], _undecided_rows(record, start, 0))
        return bool(status[0] == gk.FREE)

    def is_valid_batch(self, Q: np.ndarray) -> np.ndarray:
        """Validity of every configuration of Q (N, dof) -> bool (N,)."""
        Q = self._as_batch(Q)
        status = np.empty(len(Q), dtype=np.int64)
        _, record, start = self._classify(Q, status, stop_at_first=False)
        undecided = np.flatnonzero(status == gk.UNDECIDED)
        for n in undecided:
            status[n] = gk.HIT if self._exact_in_collision(Q[n], _undecided_rows(record, start, n)) else gk.FREE
        self.counter.configurations += len(Q)
        self.counter.decided += len(Q)
        return status == gk.FREE

    def first_invalid(self, Q: np.ndarray) -> int:
        """Index of the first invalid configuration of Q in the given order, or -1.

        Stops at the first collision, so only the configurations up to it are counted.
        """
        Q = self._as_batch(Q)
        count = len(Q)
        status = np.empty(count, dtype=np.int64)
        start = 0
        while start < count:
            rest, out = (Q, status) if start == 0 else (Q[start:], status[start:])
            evaluated, record, record_start = self._classify(rest, out, stop_at_first=True)
            self.counter.configurations += evaluated
            self.counter.decided += evaluated
            last = start + evaluated - 1
            result = int(status[last])
            if result == gk.FREE:
                return -1
            if result == gk.HIT or self._exact_in_collision(Q[last], _undecided_rows(record, record_start, evaluated - 1)):
                return last
            start = last + 1
        return -1

    @property
    def checks_lines(self) -> bool:
        """Whether :meth:`check_lines` can certify clearance here (not with a voxel grid,
        whose voxels have no bounding spheres in the line kernel)."""
        return self._voxels is None

    def reset_line_ledgers(self) -> None:
        """Forget what :meth:`certified_lines_pay` has learnt: ``solve`` starts every request
        with fresh ledgers, so that the checks it counts do not depend on the requests the
        checker served before (the answers never do)."""
        self._line_ledgers.clear()

    def certified_lines_pay(self, ledger: str = "lines") -> bool:
        """Whether :meth:`check_lines` has skipped enough points on the lines of ``ledger``
        (one purpose: a planner's extensions, the connections of goal trees, a shortcut's final
        check) to pay for its bounds: a point it checks costs several points of a batch, so it
        is worth it while those lines hold at least twice the points it checked (a sweep's
        line up to its first collision); judged after the first 256 points. On the 43-DoF
        humanoid's grasp scenes the trees' sweeps out of tight pockets do not pay, the long
        connections found free by probes do."""
        decided, checked = self._line_ledgers.get(ledger, (0, 0))
        return decided < 256 or decided >= 2 * checked

    def check_lines(self, A: np.ndarray, B: np.ndarray, steps: np.ndarray, sweep: bool = False,
                    ledger: str = "lines") -> np.ndarray:
        """Per line A[k] -> B[k] of ``steps[k]`` steps, the index (1..n) of an invalid point
        among a + (i / n)(b - a), i = 1..n, or -1 when every one is valid; with ``sweep`` the
        first invalid one. Points proven free by the clearance of a checked neighbour are not
        checked (:mod:`workbench.collision.line_kernels`); only checked points are counted,
        and both go to ``ledger`` (:meth:`certified_lines_pay`)."""
        # called once per planner edge: the checks are the cheap ones (see _as_batch)
        if self._voxels is not None:
            raise ValueError("check_lines needs a world without a voxel grid")
        A, B = self._as_batch(A), self._as_batch(B)
        if not (type(steps) is np.ndarray and steps.dtype == np.int64 and steps.flags.c_contiguous):
            steps = np.ascontiguousarray(steps, dtype=np.int64)
        if len(A) != len(B) or steps.shape != (len(A),):
            raise ValueError("check_lines needs as many end points as starts and one step count per line")
        first, pending, pending_start, checked, decided = line_kernels.check_lines(
            A, B, steps, self._reach, sweep, self._kinematics, self._robot_arrays, self._obstacle_arrays,
            self._world_arrays, self._self_arrays, self.margin)
        if decided < 0:
            raise ValueError("check_lines needs finite end points and a step count >= 1 per line")
        self.counter.configurations += checked
        entry = self._line_ledgers.setdefault(ledger, [0, 0])
        entry[0] += decided
        entry[1] += checked
        if pending_start[-1]:              # some points were left undecided: fcl settles them
            self._settle_pending(A, B, steps, sweep, first, pending, pending_start)
        self.counter.decided += int(np.where(first > 0, first, steps).sum()) if sweep else int(steps.sum())
        return first

    def _settle_pending(self, A, B, steps, sweep, first, pending, pending_start) -> None:
        """Send the undecided points of :meth:`check_lines` to fcl, in each line's order, until
        one collides (``first`` updated in place)."""
        for k in np.flatnonzero(pending_start[1:] > pending_start[:-1]):
            if first[k] >= 0 and not sweep:
                continue                   # already blocked: its undecided points do not matter
            a, b, n = A[k], B[k], steps[k]
            for i in pending[pending_start[k]:pending_start[k + 1]]:
                if self._exact_in_collision(a + (i / n) * (b - a)):
                    first[k] = i
                    break

    def _as_batch(self, Q: np.ndarray) -> np.ndarray:
        # the planners' batches are already C-contiguous float64 rows: test that before copying
        # (the per-call cost in Python counts on small batches, see docs/algorithms.md)
        if not (type(Q) is np.ndarray and Q.ndim == 2 and Q.dtype == np.float64 and Q.flags.c_contiguous):
            Q = np.ascontiguousarray(np.atleast_2d(Q), dtype=np.float64)
        if Q.shape[1] != self.robot.dof:
            raise ValueError(f"configurations have {Q.shape[1]} values, robot {self.robot.name} has {self.robot.dof} joints")
        return Q

    def _classify(self, Q: np.ndarray, out: np.ndarray, stop_at_first: bool) -> tuple[int, np.ndarray, np.ndarray]:
        """Classify Q into ``out``: (configurations evaluated, record, record starts) as
        ``kernels.classify_batch`` fills them (in buffers kept for the next batch)."""
        count = len(Q)
        if len(self._record_start) <= count or len(self._record) < _RECORD_ROWS + count // 4:
            self._record = np.empty((_RECORD_ROWS + count // 4, 3), dtype=np.int64)
            self._record_start = np.zeros(count + 1, dtype=np.int64)
        if count == 0:
            return 0, self._record, self._record_start
        if self._voxels is None:    # without the grid's arrays: fewer to pass in on every call
            evaluated = gk.classify_batch(Q, self._kinematics, self._robot_arrays, self._obstacle_arrays,
                                          self._world_arrays, self._self_arrays, self.margin, stop_at_first, out,
                                          self._record, self._record_start)
        else:
            evaluated = gk.classify_batch_in_grid(Q, self._kinematics, self._robot_arrays, self._obstacle_arrays,
                                                  self._world_arrays, self._self_arrays, self._voxel_arrays,
                                                  self.margin, stop_at_first, out, self._record, self._record_start)
        return evaluated, self._record, self._record_start

    def undecided_pairs(self, q: np.ndarray) -> tuple[int, np.ndarray]:
        """What the compiled filters make of configuration ``q`` (nothing is counted): its
        status (``kernels.FREE``, ``HIT`` or ``UNDECIDED``) and the pairs they leave to
        python-fcl, rows (kind, a, b): kind 0 robot primitive a and obstacle b, 1 robot
        primitives a and b, 2 primitive a and voxel b (a flat index)."""
        q = np.ascontiguousarray(q, dtype=np.float64)
        capacity = _VOXEL_ROWS
        while True:
            if self._voxels is None:
                status, rows, count = gk.undecided_pairs(q, self._kinematics, self._robot_arrays, self._obstacle_arrays,
                                                         self._world_arrays, self._self_arrays, self.margin, capacity)
            else:
                status, rows, count = gk.undecided_pairs_in_grid(
                    q, self._kinematics, self._robot_arrays, self._obstacle_arrays, self._world_arrays,
                    self._self_arrays, self._voxel_arrays, self.margin, capacity)
            if count <= len(rows):
                return int(status), rows
            capacity = count

    def _exact_in_collision(self, q: np.ndarray, rows: np.ndarray | None = None) -> bool:
        """Send the undecided pairs of one configuration (``rows`` of the batch; None: found
        here) to python-fcl."""
        self.counter.exact_configurations += 1
        layers = self._layers
        if rows is None:
            status, rows = self.undecided_pairs(q)
            if status == gk.HIT:
                return True
        link_poses = self.robot.fk(q[None, :], self.base_pose)[0]

        def pose(shape: int) -> fcl.Transform:
            return transform(link_poses[self._shape_link_index[shape]] @ self.robot.shapes[shape].origin)

        shape_of = self._prims.shape_of
        queries = {(int(kind), int(shape_of[a]), int(shape_of[b]) if kind == 1 else int(b)) for kind, a, b in rows}
        for kind, a, b in sorted(queries):
            self.counter.exact_pair_queries += 1
            robot_object = self._fcl_robot[a]
            robot_object.setTransform(pose(a))
            padding = 0.0
            if kind == 1:
                other = self._fcl_robot[b]
                other.setTransform(pose(b))
            elif kind == 2:
                other = self._voxel_fcl
                other.setTransform(fcl.Transform(self._voxels.centre(b)))
            else:
                other = self._fcl_flat[b]
                padding = layers.padding_by_distance[b]
            if fcl.collide(robot_object, other, fcl.CollisionRequest(), fcl.CollisionResult()) > 0:
                return True
            if padding > 0.0 and fcl.distance(robot_object, other, fcl.DistanceRequest(), fcl.DistanceResult()) < padding:
                return True
        return False

    # -- introspection
    @property
    def self_pair_count(self) -> int:
        """Robot shape pairs tested for self-collision."""
        return len(self._self_shape_pairs)

    @property
    def primitive_count(self) -> int:
        """Kernel primitives of the robot (a mesh counts its hull and its inner spheres)."""
        return len(self._prims.shapes)

    @property
    def world_shapes(self) -> list[int]:
        """Robot shapes tested against obstacles and voxels (by collision class)."""
        return list(self._world_shapes)

    @property
    def self_pairs(self) -> np.ndarray:
        """Robot shape pairs tested for self-collision, (n, 2)."""
        return self._self_shape_pairs.copy()

    def unknown_blocked_shapes(self) -> list[int]:
        """World shapes that unknown voxels block (all of them without a grid)."""
        if self._voxels is None:
            return self.world_shapes
        blocked = {int(self._prims.shape_of[p]) for p in self._world_prims if self._voxels.unknown_prims[p]}
        return sorted(blocked)

    def link_pairs_checked(self) -> list[tuple[str, str]]:
        names = {(self.robot.shapes[i].link, self.robot.shapes[j].link) for i, j in self._self_shape_pairs}
        return sorted(names)
