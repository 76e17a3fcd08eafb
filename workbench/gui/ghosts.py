"""Configurations shown without moving the robot: each one as a thin skeleton of the tool's
chain (a line from each link's origin to its parent's, from the tool up to the first link that
moves) and a marker at the tool link, all of them in one line-segment node and one point cloud,
so a set of fifty goals costs two scene nodes. Links that sit where they sit in the reference
pose (the base, an arm the goals do not move) are left out: they would only hide the rest."""

from __future__ import annotations

import numpy as np

from workbench.gui.robot_view import tool_link
from workbench.model.robot import Robot

GHOST_GREY = (150, 150, 160)


def tool_chain(robot: Robot, tool: str) -> np.ndarray:
    """(m, 2) link indices (parent, child) from the root down to ``tool``."""
    index = robot.link_index
    parent_of = {j.child: j.parent for j in robot.joints.values() if j.parent in index and j.child in index}
    pairs, link = [], tool
    while link in parent_of:
        pairs.append((index[parent_of[link]], index[link]))
        link = parent_of[link]
    return np.array(pairs[::-1], dtype=np.int64).reshape(-1, 2)


class Ghosts:
    """Skeletons and tool markers of configurations under ``root`` (``/<panel>/ghosts``)."""

    def __init__(self, scene, root: str, point_size: float = 0.05):
        self.scene, self.root, self.point_size = scene, root, point_size
        self._nodes: list = []

    def show(self, world, configurations: np.ndarray, reference: np.ndarray, colours: np.ndarray | None = None,
             tool: str | None = None) -> np.ndarray:
        """Draw ``configurations`` (n, dof) of ``world``'s robot at its base pose, each in its
        colour (n, 3) uint8 (default grey), the chain of ``tool`` (default: the tool link) where
        its links are elsewhere than in ``reference`` (dof,); returns the tool positions (n, 3)."""
        self.clear()
        robot, base_pose = world.robot, world.base_pose
        tool = tool or tool_link(robot)
        configurations = np.asarray(configurations, dtype=float).reshape(-1, robot.dof)
        if not len(configurations):
            return np.zeros((0, 3))
        if colours is None:
            colours = np.tile(np.array(GHOST_GREY, dtype=np.uint8), (len(configurations), 1))
        colours = np.asarray(colours, dtype=np.uint8)
        origins = robot.fk(configurations, base_pose)[:, :, :3, 3]          # (n, links, 3)
        still = robot.fk(np.asarray(reference, dtype=float)[None, :], base_pose)[0, :, :3, 3]
        tools = origins[:, robot.link_index[tool]]
        pairs = tool_chain(robot, tool)
        moved = np.abs(origins - still).max(axis=(0, 2)) > 1e-6                # (links,)
        if moved.any():
            first = int(np.argmax(moved[pairs[:, 1]]))                       # the first bone whose child moves
            pairs = pairs[first:]
        bones = origins[:, pairs]                                           # (n, m, 2, 3)
        bone_colours = np.broadcast_to(colours[:, None, None, :], bones.shape[:3] + (3,))
        self._nodes = [
            self.scene.add_line_segments(f"{self.root}/skeletons", bones.reshape(-1, 2, 3).astype(np.float32),
                                         bone_colours.reshape(-1, 2, 3), thickness=3.0, thickness_units="screen"),
            self.scene.add_point_cloud(f"{self.root}/tools", tools.astype(np.float32), colours,
                                       point_size=self.point_size, point_shape="circle"),
        ]
        return tools

    def clear(self) -> None:
        for node in self._nodes:
            node.remove()
        self._nodes = []
