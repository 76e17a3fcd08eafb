"""Which link touches what, for the collision indicator and the red obstacles.

The scene's :class:`~workbench.collision.checker.CollisionChecker` decides whether the shown
configuration is valid (with its padding); it answers yes or no. To name the pairs, this
module keeps trimesh collision managers of the robot's collision shapes and of the obstacles
and asks them for the touching pairs; when the checker refuses a configuration only because
of the padding, the nearest robot-obstacle pair is named.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh
from trimesh.collision import CollisionManager

from workbench.scenes.world import World


def _mesh(kind: str, size=(), radius: float = 0.0, length: float = 0.0, vertices=None, faces=None) -> trimesh.Trimesh:
    if kind == "box":
        return trimesh.creation.box(extents=size)
    if kind == "sphere":
        return trimesh.creation.icosphere(subdivisions=2, radius=radius)
    if kind == "cylinder":
        return trimesh.creation.cylinder(radius=radius, height=length, sections=24)
    if kind == "capsule":
        return trimesh.creation.capsule(height=length, radius=radius, count=[12, 12])
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)


@dataclass
class Contacts:
    """What the shown configuration touches."""

    valid: bool
    self_pairs: list[tuple[str, str]] = field(default_factory=list)       # (link, link)
    world_pairs: list[tuple[str, str]] = field(default_factory=list)      # (link, obstacle)
    within_padding: bool = False

    @property
    def obstacles(self) -> set[str]:
        return {obstacle for _, obstacle in self.world_pairs}

    def describe(self) -> str:
        if self.valid:
            return "free"
        parts = [f"{a} ↔ {b}" for a, b in self.self_pairs] + [f"{a} ↔ {b}" for a, b in self.world_pairs]
        if self.within_padding:
            return "in collision (within the padding): " + ", ".join(parts)
        return "in collision: " + (", ".join(parts) if parts else "(pair not resolved)")


class ContactFinder:
    """Names the colliding pairs of a world's robot in a configuration."""

    def __init__(self, world: World):
        self.world = world
        robot = world.robot
        self._robot = CollisionManager()
        self._shape_names = []
        for index, link_shape in enumerate(robot.shapes):
            shape = link_shape.shape
            name = f"{index}:{link_shape.link}"
            self._robot.add_object(name, _mesh(shape.kind, shape.size, shape.radius, shape.length,
                                               shape.vertices, shape.faces))
            self._shape_names.append(name)
        self._checked_self = {frozenset(pair) for pair in world.checker.link_pairs_checked()}
        self._obstacles = CollisionManager()
        self._obstacle_names: list[str] = []
        self.set_obstacles()

    def set_obstacles(self) -> None:
        """Follow the checker's obstacles (after an edit)."""
        for name in self._obstacle_names:
            self._obstacles.remove_object(name)
        self._obstacle_names = []
        for obstacle in self.world.checker.obstacles():
            shape = obstacle.shape
            self._obstacles.add_object(obstacle.name, _mesh(shape.kind, shape.size, shape.radius, shape.length,
                                                            shape.vertices, shape.faces), transform=obstacle.pose)
            self._obstacle_names.append(obstacle.name)

    def find(self, q: np.ndarray) -> Contacts:
        world = self.world
        if world.checker.is_valid(q):
            return Contacts(True)
        robot = world.robot
        links = robot.fk(np.asarray(q, dtype=float)[None, :], world.base_pose)[0]
        for name, link_shape in zip(self._shape_names, robot.shapes):
            self._robot.set_transform(name, links[robot.link_index[link_shape.link]] @ link_shape.origin)
        link = {name: name.split(":", 1)[1] for name in self._shape_names}
        self_pairs = set()
        hit, names = self._robot.in_collision_internal(return_names=True)
        if hit:
            for a, b in names:
                pair = frozenset((link[a], link[b]))
                if len(pair) == 2 and pair in self._checked_self:
                    self_pairs.add(tuple(sorted(pair)))
        world_pairs = set()
        if self._obstacle_names:
            hit, names = self._robot.in_collision_other(self._obstacles, return_names=True)
            if hit:
                world_pairs = {(link[a], b) for a, b in names}
        within_padding = False
        if not self_pairs and not world_pairs and self._obstacle_names:
            _, (a, b) = self._robot.min_distance_other(self._obstacles, return_names=True)
            world_pairs, within_padding = {(link[a], b)}, True
        return Contacts(False, sorted(self_pairs), sorted(world_pairs), within_padding)
