"""Collision shapes of robot links and obstacles: primitives and triangle meshes."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Shape:
    """A collision primitive in its own frame: box (size), sphere (radius), cylinder and
    capsule (radius, length, axis z), or mesh (vertices, faces)."""

    kind: str
    size: tuple[float, ...] = ()
    radius: float = 0.0
    length: float = 0.0
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    source: str = ""

    def bounding_radius(self) -> float:
        """Radius of the smallest origin-centred sphere containing the shape."""
        if self.kind == "box":
            return 0.5 * float(np.linalg.norm(self.size))
        if self.kind == "sphere":
            return self.radius
        if self.kind == "capsule":
            return 0.5 * self.length + self.radius
        if self.kind == "cylinder":
            return math.hypot(self.radius, 0.5 * self.length)
        return float(np.linalg.norm(self.vertices, axis=1).max())


@dataclass(frozen=True, eq=False)
class LinkShape:
    """A shape attached to a link at a fixed pose (``origin``: 4x4 in the link frame)."""

    link: str
    shape: Shape
    origin: np.ndarray
