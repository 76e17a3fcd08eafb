"""The panels of the 3D workbench, one module each, in the order of their tabs.

Adding a feature's panel: write a module here with a :class:`Panel` subclass (``title``, and
``build`` adding its GUI elements and scene nodes), import it below and list it in
:data:`PANELS`. ``docs/gui.md`` describes what a panel gets.
"""

from __future__ import annotations

from workbench.gui.panels.analysis import AnalysisPanel
from workbench.gui.panels.base import Panel
from workbench.gui.panels.explore import ExplorePanel
from workbench.gui.panels.grasps import GraspsPanel
from workbench.gui.panels.joints import JointSubsetPanel
from workbench.gui.panels.planning import PlanningPanel
from workbench.gui.panels.roadmaps import RoadmapsPanel
from workbench.gui.panels.robot import RobotPanel
from workbench.gui.panels.scene import ScenePanel
from workbench.gui.panels.tasks import TasksPanel

PANELS: list[type[Panel]] = [ScenePanel, RobotPanel, JointSubsetPanel, PlanningPanel, GraspsPanel, TasksPanel,
                             RoadmapsPanel, AnalysisPanel, ExplorePanel]

__all__ = ["PANELS", "Panel"]
