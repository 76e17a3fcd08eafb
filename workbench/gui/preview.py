"""The scene as it is shown while the planner is being prepared (a machine's first start
compiles for a minute or more, see docs/gui.md): the robot at its start configuration and the
obstacles, drawn without any compiled code (the reference forward kinematics), so a browser
sees the scene within seconds. :class:`~workbench.gui.app.WorkbenchGui` removes it when the
panels open."""

from __future__ import annotations

import numpy as np

from workbench.gui.robot_view import RobotView
from workbench.gui.shapes import add_obstacle
from workbench.scenes.world import load_robot, resolve_configuration
from workbench.server.engine import Engine

ROOT = "/preview"


class ScenePreview:
    """Draws scene ``scene_id`` of ``engine`` under ``/preview``."""

    def __init__(self, scene_api, engine: Engine, scene_id: str):
        scene = engine.load_scene(scene_id)
        robot = load_robot(scene)
        self.base_pose = scene.robot.base_pose()
        self.start = resolve_configuration(robot, scene.start, "start") if scene.start is not None else robot.home()
        self.robot_view = RobotView(scene_api, robot, self.base_pose, root=f"{ROOT}/robot", compiled_kinematics=False)
        self.robot_view.show(self.start)
        self.obstacles = [add_obstacle(scene_api, f"{ROOT}/obstacles/{spec.name}", spec, scene.folder)
                          for spec in scene.obstacles]

    def link_positions(self) -> np.ndarray:
        return self.robot_view.link_poses(self.start)[:, :3, 3]

    def remove(self) -> None:
        for node in self.obstacles:
            node.remove()
        self.robot_view.remove()
