"""The robot in the 3D scene: one frame per link, moved by forward kinematics; under it the
URDF's visual geometry (meshes where the URDF has them, primitives otherwise) and, hidden
until asked for, the collision shapes the checker uses."""

from __future__ import annotations

import numpy as np
import trimesh
import yourdfpy

from workbench.gui.shapes import add_shape, wxyz_position
from workbench.model.robot import Robot

ROBOT_COLOUR = (200, 200, 205)
COLLISION_COLOUR = (60, 200, 120)


def _material_colours(urdf: yourdfpy.URDF) -> dict[str, tuple[int, int, int]]:
    colours = {}
    for material in urdf.robot.materials:
        if material.color is not None:
            colours[material.name] = tuple(int(255 * c) for c in material.color.rgba[:3])
    return colours


def _visual_colour(visual, named: dict) -> tuple[int, int, int]:
    material = visual.material
    if material is None:
        return ROBOT_COLOUR
    if material.color is not None:
        return tuple(int(255 * c) for c in material.color.rgba[:3])
    return named.get(material.name, ROBOT_COLOUR)


class RobotView:
    """Draws ``robot`` under ``root`` and follows the configurations it is given."""

    def __init__(self, scene, robot: Robot, base_pose: np.ndarray, root: str = "/robot",
                 compiled_kinematics: bool = True):
        """``compiled_kinematics=False``: poses from the plain-Python reference (for the scene
        shown before the compiled kernels are ready, :mod:`workbench.gui.preview`)."""
        self.scene, self.robot, self.base_pose, self.root = scene, robot, base_pose, root
        self.compiled_kinematics = compiled_kinematics
        self._frames = {}
        self._visuals, self._collisions = [], []
        for link in robot.links:
            self._frames[link] = scene.add_frame(f"{root}/{link}", show_axes=False)
        self._add_visuals()
        for index, link_shape in enumerate(robot.shapes):
            shape = link_shape.shape
            self._collisions.append(add_shape(
                scene, f"{root}/{link_shape.link}/collision_{index}", shape.kind, size=shape.size,
                radius=shape.radius, length=shape.length, vertices=shape.vertices, faces=shape.faces,
                colour=COLLISION_COLOUR, opacity=0.6, pose=link_shape.origin))
        self.show_collision(False)

    def _add_visuals(self) -> None:
        urdf = yourdfpy.URDF.load(str(self.robot.urdf_path), load_meshes=False, build_scene_graph=False)
        named = _material_colours(urdf)
        folder = self.robot.urdf_path.parent
        for link in self.robot.links:
            for index, visual in enumerate(urdf.link_map[link].visuals):
                origin = np.eye(4) if visual.origin is None else visual.origin
                geometry, colour = visual.geometry, _visual_colour(visual, named)
                name = f"{self.root}/{link}/visual_{index}"
                if geometry.box is not None:
                    node = add_shape(self.scene, name, "box", size=geometry.box.size, colour=colour, pose=origin)
                elif geometry.sphere is not None:
                    node = add_shape(self.scene, name, "sphere", radius=geometry.sphere.radius, colour=colour, pose=origin)
                elif geometry.cylinder is not None:
                    node = add_shape(self.scene, name, "cylinder", radius=geometry.cylinder.radius,
                                     length=geometry.cylinder.length, colour=colour, pose=origin)
                elif geometry.mesh is not None:
                    node = self._add_mesh(name, geometry.mesh, folder, colour, origin)
                else:
                    continue
                if node is not None:
                    self._visuals.append(node)

    def _add_mesh(self, name: str, mesh_spec, folder, colour, origin):
        filename = mesh_spec.filename.removeprefix("file://")
        path = folder / filename if not filename.startswith("/") else filename
        try:
            mesh = trimesh.load(str(path), force="mesh")
        except (OSError, ValueError):
            return None  # the collision shapes still show the link
        scale = mesh_spec.scale if mesh_spec.scale is not None else 1.0
        return self.scene.add_mesh_simple(name, np.asarray(mesh.vertices) * scale, np.asarray(mesh.faces),
                                          color=colour, wxyz=wxyz_position(origin)[0], position=origin[:3, 3])

    def show_collision(self, collision: bool) -> None:
        """Collision shapes instead of the visual geometry (or back)."""
        for node in self._collisions:
            node.visible = collision
        for node in self._visuals:
            node.visible = not collision

    def link_poses(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if not self.compiled_kinematics:
            poses = self.robot.fk_reference(q, self.base_pose)
            return np.array([poses[link] for link in self.robot.links])
        return self.robot.fk(q[None, :], self.base_pose)[0]

    def show(self, q: np.ndarray) -> None:
        poses = self.link_poses(q)
        for index, link in enumerate(self.robot.links):
            wxyz, position = wxyz_position(poses[self.robot.link_index[link]])
            frame = self._frames[link]
            frame.wxyz, frame.position = wxyz, position

    def remove(self) -> None:
        for frame in self._frames.values():   # with the visual and collision nodes under them
            frame.remove()


def link_depths(robot: Robot) -> dict[str, int]:
    """Joints between the root and each link."""
    parent = {joint.child: joint.parent for joint in robot.joints.values()}
    depths = {}
    for link in robot.links:
        depth, current = 0, link
        while current in parent:
            current, depth = parent[current], depth + 1
        depths[link] = depth
    return depths


def tool_link(robot: Robot) -> str:
    """The link whose position stands for the robot's reach: a tool, sensor or hand link if
    there is one (the deepest), else the deepest link."""
    depths = link_depths(robot)
    for word in ("tool", "sensor", "hand"):
        named = [link for link in robot.links if word in link]
        if named:
            return max(named, key=lambda link: depths[link])
    return max(robot.links, key=lambda link: depths[link])
