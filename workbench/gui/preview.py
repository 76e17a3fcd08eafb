"""The scene as it is shown while the planner is being prepared (a machine's first start
compiles for a minute or more, see docs/gui.md): the robot at its start configuration and the
obstacles, drawn without any compiled code (the reference forward kinematics), so a browser
sees the scene within seconds. :class:`~workbench.gui.app.WorkbenchGui` removes it when the
panels open."""

from __future__ import annotations

import numpy as np

from workbench.gui.camera import obstacle_boxes, view
from workbench.gui.robot_view import RobotView
from workbench.gui.shapes import add_obstacle
from workbench.scenes.world import load_robot, resolve_configuration
from workbench.server.engine import Engine

ROOT = "/preview"


class ScenePreview:
    """Draws scene ``scene_id`` of ``engine`` under ``/preview``."""

    def __init__(self, scene_api, engine: Engine, scene_id: str):
        self.scene = scene = engine.load_scene(scene_id)
        robot = load_robot(scene)
        self.base_pose = scene.robot.base_pose()
        self.start = resolve_configuration(robot, scene.start, "start") if scene.start is not None else robot.home()
        self.robot_view = RobotView(scene_api, robot, self.base_pose, root=f"{ROOT}/robot", compiled_kinematics=False)
        self.robot_view.show(self.start)
        self.obstacles = [add_obstacle(scene_api, f"{ROOT}/obstacles/{spec.name}", spec, scene.folder)
                          for spec in scene.obstacles]

    def camera(self) -> tuple[np.ndarray, np.ndarray]:
        """Where to look from and at (:func:`workbench.gui.camera.view`), without compiled code."""
        robot = self.robot_view.robot
        links = sorted({robot.link_index[shape.link] for shape in robot.shapes}) or list(range(len(robot.links)))
        return view(self.robot_view.link_poses(self.start)[links, :3, 3], obstacle_boxes(self.scene, self.scene.folder))

    def remove(self) -> None:
        for node in self.obstacles:
            node.remove()
        self.robot_view.remove()
