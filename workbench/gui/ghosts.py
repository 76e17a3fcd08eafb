"""Configurations shown without moving the robot: each one as a thin skeleton (a line from every
link's origin to its parent's) and a marker at the tool link, all of them in one line-segment
node and one point cloud, so a set of fifty goals costs two scene nodes."""

from __future__ import annotations

import numpy as np

from workbench.model.robot import Robot

GHOST_GREY = (150, 150, 160)


def link_pairs(robot: Robot) -> np.ndarray:
    """(m, 2) link indices (parent, child) of the robot's joints, for skeletons."""
    index = robot.link_index
    return np.array([(index[j.parent], index[j.child]) for j in robot.joints.values()
                     if j.parent in index and j.child in index], dtype=np.int64).reshape(-1, 2)


class Ghosts:
    """Skeletons and tool markers of configurations under ``root`` (``/<panel>/ghosts``)."""

    def __init__(self, scene, root: str, point_size: float = 0.035):
        self.scene, self.root, self.point_size = scene, root, point_size
        self._nodes: list = []

    def show(self, robot: Robot, base_pose: np.ndarray, configurations: np.ndarray, tool: str,
             colours: np.ndarray | None = None) -> np.ndarray:
        """Draw ``configurations`` (n, dof), each in its colour (n, 3) uint8 (default grey);
        returns the tool positions (n, 3)."""
        self.clear()
        configurations = np.asarray(configurations, dtype=float).reshape(-1, robot.dof)
        if not len(configurations):
            return np.zeros((0, 3))
        if colours is None:
            colours = np.tile(np.array(GHOST_GREY, dtype=np.uint8), (len(configurations), 1))
        colours = np.asarray(colours, dtype=np.uint8)
        origins = robot.fk(configurations, base_pose)[:, :, :3, 3]          # (n, links, 3)
        tools = origins[:, robot.link_index[tool]]
        pairs = link_pairs(robot)
        bones = origins[:, pairs]                                           # (n, m, 2, 3)
        bone_colours = np.broadcast_to(colours[:, None, None, :], bones.shape[:3] + (3,))
        self._nodes = [
            self.scene.add_line_segments(f"{self.root}/skeletons", bones.reshape(-1, 2, 3).astype(np.float32),
                                         bone_colours.reshape(-1, 2, 3), thickness=2.0, thickness_units="screen"),
            self.scene.add_point_cloud(f"{self.root}/tools", tools.astype(np.float32), colours,
                                       point_size=self.point_size, point_shape="circle"),
        ]
        return tools

    def clear(self) -> None:
        for node in self._nodes:
            node.remove()
        self._nodes = []
