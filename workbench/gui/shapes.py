"""Primitive shapes (box, sphere, cylinder, capsule, mesh) as viser scene nodes."""

from __future__ import annotations

import numpy as np
import trimesh
import viser.transforms as vtf

OBSTACLE_COLOUR = (120, 144, 168)
TOUCHING_COLOUR = (220, 40, 40)
SELECTED_COLOUR = (240, 190, 60)
# Transform gizmos are drawn at a fixed size on screen (viser's ``fixed``): in world units an
# obstacle's gizmo of 0.35 m was some 30 pixels across at the default view, its handles 4-5
# pixels wide, and a press beside a handle orbits the camera instead of dragging.
GIZMO_LINE = 4.0


def wxyz_position(pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A 4x4 pose as viser's (quaternion wxyz, position)."""
    return vtf.SO3.from_matrix(pose[:3, :3]).wxyz, pose[:3, 3]


def add_shape(scene, name: str, kind: str, *, size=None, radius: float = 0.0, length: float = 0.0,
              vertices=None, faces=None, colour=OBSTACLE_COLOUR, opacity: float | None = None,
              pose: np.ndarray | None = None, wireframe: bool = False):
    """One scene node for a primitive; cylinders and capsules lie along local z as in URDF."""
    wxyz, position = wxyz_position(np.eye(4) if pose is None else pose)
    common = {"wxyz": wxyz, "position": position, "opacity": opacity, "wireframe": wireframe}
    if kind == "box":
        return scene.add_box(name, color=colour, dimensions=tuple(float(s) for s in size), **common)
    if kind == "sphere":
        return scene.add_icosphere(name, radius=float(radius), color=colour, subdivisions=2, **common)
    if kind == "cylinder":
        return scene.add_cylinder(name, radius=float(radius), height=float(length), color=colour,
                                  radial_segments=24, **common)
    if kind == "capsule":
        mesh = trimesh.creation.capsule(height=float(length), radius=float(radius), count=[12, 12])
        return scene.add_mesh_simple(name, mesh.vertices, mesh.faces, color=colour, **common)
    if kind == "mesh":
        return scene.add_mesh_simple(name, np.asarray(vertices, dtype=np.float32), np.asarray(faces, dtype=np.uint32),
                                     color=colour, **common)
    raise ValueError(f"cannot draw a shape of kind {kind!r}")


def add_obstacle(scene, name: str, spec, folder, colour=OBSTACLE_COLOUR):
    """The node of an obstacle spec of the scene (``workbench.scenes.schema.ObstacleSpec``)."""
    vertices = faces = None
    if spec.shape == "mesh":
        from workbench.scenes.world import obstacle_from_spec

        shape = obstacle_from_spec(spec, folder).shape
        vertices, faces = shape.vertices, shape.faces
    return add_shape(scene, name, spec.shape, size=spec.size, radius=spec.radius or 0.0, length=spec.length or 0.0,
                     vertices=vertices, faces=faces, colour=colour, pose=spec.pose())
