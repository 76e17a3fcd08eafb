"""What the Grasps and Tasks tabs share: a :class:`~workbench.gui.plan_runs.PlanRun` whose
seed and time limit follow the open scene, and configurations ghosted and redrawn when the
scene changes."""

from __future__ import annotations

import abc

from workbench.gui.ghosts import Ghosts
from workbench.gui.panels.base import Panel
from workbench.gui.plan_runs import PlanRun


class GhostedPlanPanel(Panel):
    """A tab with one :class:`PlanRun` (``self.run``, made in ``build``) whose configurations
    are ghosted (``self.ghosts``, under ``<root>/ghosts``) and redrawn when the scene changes:
    ``build`` ends with :meth:`follow_scene`; a subclass implements :meth:`on_scene`."""

    run: PlanRun

    def follow_scene(self) -> None:
        self.ghosts = Ghosts(self.server.scene, f"{self.run.root}/ghosts")
        self.workspace.on("opened", self._on_opened)
        self.workspace.on("scene", self.on_scene)
        self._on_opened()

    @abc.abstractmethod
    def on_scene(self) -> None:
        """The scene changed (also after another scene was opened): redraw, forget old results."""

    def close(self) -> None:
        self.run.close()

    def _on_opened(self) -> None:
        self.run.reset_settings()
        self.on_scene()
