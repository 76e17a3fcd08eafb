"""The planning worlds an exploration builds from its voxel map, one per view-point method.

- ``M0``/``M1``: unknown and occupied voxels block the whole robot (it moves only through
  known-free space).
- ``M2``: separate collision classes: the sensor head may enter unknown space, the arm
  (class ``arm``) must stay in known-free space; occupied voxels block both.
- ``M3``: the wrist and the sensor head are replaced by one sphere about the wrist centre
  (the A5 axis; radius: the farthest point of the last links and the head), which may enter
  unknown space like M2's sensor, so any sweep about A4/A5/A6 at a view point stays clear of
  obstacles and occupied voxels; the real robot must also be valid by M2's rule.

A configuration is *known* when its whole body (every collision shape, unpadded) lies in
known space: it touches no unknown voxel. Space outside the map counts as known (see
:mod:`workbench.exploration.voxels`). Known configurations may be free or in collision.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Collection

import numpy as np

from workbench.collision.checker import CheckCounter, CollisionChecker, Obstacle
from workbench.exploration.body import BodyPoints, covered_voxels
from workbench.exploration.sensors import Sensor, sensor_pose
from workbench.exploration.voxels import FREE, UNKNOWN, VoxelMap, local_corners
from workbench.model.shapes import Shape
from workbench.planning.local_planner import LocalPlanner

METHODS = ("M0", "M1", "M2", "M3")
WRIST_LINKS = ("link_5", "link_6", "sensor_head")


class AllValid:
    """Checker-like conjunction: a configuration is valid when every checker says so. The
    first checker's counter counts the checks."""

    def __init__(self, *checkers: CollisionChecker):
        self.checkers = checkers
        self.counter = checkers[0].counter
        self.padding = checkers[0].padding

    def obstacles(self, layer=None):
        return self.checkers[0].obstacles(layer)

    def is_valid(self, q: np.ndarray) -> bool:
        return all(c.is_valid(q) for c in self.checkers)

    def is_valid_batch(self, Q: np.ndarray) -> np.ndarray:
        valid = self.checkers[0].is_valid_batch(Q)
        for checker in self.checkers[1:]:
            rows = np.flatnonzero(valid)
            if len(rows):
                valid[rows] = checker.is_valid_batch(Q[rows])
        return valid

    def first_invalid(self, Q: np.ndarray) -> int:
        first = -1
        for checker in self.checkers:
            index = checker.first_invalid(Q if first < 0 else Q[:first])
            if index >= 0:
                first = index
        return first


def wrist_sphere_robot(robot, base_pose: np.ndarray):
    """The robot with the shapes of :data:`WRIST_LINKS` replaced by one sphere on
    ``link_5`` about the wrist centre (class ``sensor``), and its radius."""
    home = robot.fk(robot.home()[None, :], base_pose)[0]
    centre = home[robot.link_index["link_5"]]
    radius = 0.0
    for s in robot.shapes:
        if s.link in WRIST_LINKS:
            local = np.linalg.inv(centre) @ home[robot.link_index[s.link]] @ s.origin
            corners = local_corners(Obstacle("part", s.shape, np.eye(4)))
            radius = max(radius, float(np.linalg.norm(corners @ local[:3, :3].T + local[:3, 3], axis=1).max()))
    shapes = [s for s in robot.shapes if s.link not in WRIST_LINKS]
    sphere = dataclasses.replace(next(s for s in robot.shapes if s.link == "link_5"),
                                 shape=Shape("sphere", radius=radius), origin=np.eye(4))
    classes = dict(robot.collision_classes, link_5="sensor")
    return dataclasses.replace(robot, shapes=shapes + [sphere], collision_classes=classes), radius


class MappedWorld:
    """A scene's world whose collision checkers follow a voxel map.

    ``world`` is the scene's world (left as it is: the map's checkers are new ones with its
    obstacles and padding); ``truth`` the obstacles the sensor senses (known and hidden);
    ``methods`` the view-point methods whose planning worlds are kept. :meth:`refresh` hands
    the map's current states to those checkers and the known-C checker (``update_voxels``: no
    fcl objects rebuilt).
    """

    def __init__(self, world, grid: VoxelMap, truth: list[Obstacle], sensor: Sensor, clear_start: bool = True,
                 methods: Collection[str] = METHODS):
        unknown = sorted(set(methods) - set(METHODS))
        if unknown:
            raise ValueError(f"unknown view-point method(s) {unknown}; known: {list(METHODS)}")
        self.world, self.grid, self.truth, self.sensor = world, grid, list(truth), sensor
        robot, base = world.robot, world.base_pose
        self.body = BodyPoints(robot, base, spacing=grid.voxel_size / 2)
        self.coarse_body = BodyPoints(robot, base, spacing=grid.voxel_size)   # MER's volumes: 6x fewer points
        self.start = world.configuration(world.scene.start if world.scene.start is not None else "home", "start")
        if clear_start:
            self.clear_body(self.start)
        self.counter = CheckCounter()
        obstacles, padding = world.checker.obstacles(), world.checker.padding
        origin, size, planning = grid.origin, grid.voxel_size, grid.planning_states()

        def follower(checker_robot, unknown_blocks, counter, self_collision=True):
            checker = CollisionChecker(checker_robot, obstacles, padding=padding, self_collision=self_collision,
                                       base_pose=base, counter=counter)
            checker.set_voxels(origin, size, planning, unknown_blocks)
            return checker

        self._followers, self.checkers, self.wrist_radius = [], {}, None
        if {"M0", "M1"} & set(methods):
            planning_checker = follower(robot, None, self.counter)
            self._followers.append(planning_checker)
            self.checkers.update({m: planning_checker for m in ("M0", "M1") if m in methods})
        if {"M2", "M3"} & set(methods):
            sensor_may_enter = follower(robot, {"arm"}, self.counter)
            self._followers.append(sensor_may_enter)
            if "M2" in methods:
                self.checkers["M2"] = sensor_may_enter
            if "M3" in methods:
                sphere_robot, self.wrist_radius = wrist_sphere_robot(robot, base)
                sphere = follower(sphere_robot, {"arm"}, CheckCounter(), self_collision=False)
                self._followers.append(sphere)
                self.checkers["M3"] = AllValid(sensor_may_enter, sphere)
        self.known = CollisionChecker(robot, [], padding=0.0, self_collision=False, base_pose=base)
        self.known.set_voxels(origin, size, self._known_states(), None)
        # the simulation's contact stop: M2/M3 let the sensor head into unknown space, where a
        # hidden obstacle may be; a motion that would touch one is not executed
        self.contact = CollisionChecker(robot, self.truth, padding=0.0, self_collision=False, base_pose=base,
                                        counter=CheckCounter())
        self.local = {method: LocalPlanner(world.space, checker) for method, checker in self.checkers.items()}

    def _known_states(self) -> np.ndarray:
        return np.where(self.grid.states == UNKNOWN, UNKNOWN, FREE).astype(np.uint8)

    def clear_body(self, q: np.ndarray) -> None:
        """The robot stands at ``q``: the unknown voxels its body (and half a voxel around
        it) occupies are free."""
        voxels = covered_voxels(self.grid, self.body.world(q[None, :])[0], grow=1)
        flat = self.grid.states.reshape(-1)
        voxels = voxels[(flat[voxels] == UNKNOWN) & ~self.grid.static.reshape(-1)[voxels]]
        flat[voxels] = FREE

    def refresh(self) -> None:
        planning = self.grid.planning_states()
        for checker in self._followers:
            checker.update_voxels(planning)
        self.known.update_voxels(self._known_states())

    def checker(self, method: str):
        if method not in self.checkers:
            if method not in METHODS:
                raise ValueError(f"unknown view-point method {method!r}; known: {list(METHODS)}")
            raise ValueError(f"this map keeps the planning worlds of {sorted(self.checkers)} only, not {method}")
        return self.checkers[method]

    def sense(self, q: np.ndarray) -> np.ndarray:
        """Measure at configuration ``q``, fuse into the map, refresh the checkers; the flat
        indices of the voxels that changed."""
        pose = sensor_pose(self.world.robot, self.world.base_pose, q, self.sensor.link)
        changed = self.grid.integrate(self.sensor.observe(pose, self.truth, self.grid))
        if len(changed):
            self.refresh()
        return changed

    def touches_truth(self, path: np.ndarray) -> bool:
        """Whether moving along ``path`` (densified at the resolution) touches the real world."""
        return self.contact.first_invalid(self.world.local.densify(path)) >= 0

    def is_known(self, Q: np.ndarray) -> np.ndarray:
        return self.known.is_valid_batch(Q)
