"""Joints tab: the kinematic subset of the next plan, a checkbox per joint grouped like the
sliders, and the robot's presets in one drop-down. Joints outside the subset keep the start's
values; their sliders are locked."""

from __future__ import annotations

from workbench.gui.panels.base import Panel
from workbench.gui.panels.robot import joint_folders
from workbench.gui.state import EditError

CUSTOM = "(custom)"


def preset_options(robot) -> list[str]:
    """The robot's presets first (Justin: the study's five), then its other groups."""
    others = [name for name in robot.groups if name not in robot.presets]
    return list(robot.presets) + others


class JointSubsetPanel(Panel):
    title = "Joints"
    icon = "list-check"

    def build(self) -> None:
        gui = self.server.gui
        self.preset = gui.add_dropdown("Preset", [CUSTOM], initial_value=CUSTOM)
        self.preset.on_update(self._on_preset)
        self.summary = gui.add_markdown("")
        self.add_status()
        self.folder = None
        self.boxes: dict[str, object] = {}
        self.workspace.on("opened", self._rebuild)
        self.workspace.on("problem", self._show)
        self._rebuild()

    def _rebuild(self) -> None:
        robot = self.workspace.world.robot
        self.preset.options = [CUSTOM] + preset_options(robot)
        if self.folder is not None:
            self.folder.remove()
        with self.in_tab():
            self.folder = self.server.gui.add_folder("Active joints")
        self.boxes = {}
        with self.folder:
            for group, joints in joint_folders(robot).items():
                with self.server.gui.add_folder(group, expand_by_default=len(joints) <= 7):
                    for name in joints:
                        box = self.server.gui.add_checkbox(f"move {name}", name in self.workspace.active)
                        box.on_update(self._on_box)
                        self.boxes[name] = box
        self._show()

    def _show(self) -> None:
        robot = self.workspace.world.robot
        active = set(self.workspace.active)
        for name, box in self.boxes.items():
            if box.value != (name in active):
                box.value = name in active
        match = next((name for name in preset_options(robot) if set(robot.groups[name]) == active), CUSTOM)
        if self.preset.value != match:
            self.preset.value = match
        locked = len(robot.joint_names) - len(active)
        self.summary.content = (f"**{len(active)} of {robot.dof} joints move** in the next plan"
                                + (f"; {locked} locked at the start's values" if locked else ""))

    def _on_box(self, event) -> None:
        if event.client is None:
            return
        chosen = [name for name, box in self.boxes.items() if box.value]
        self._apply(chosen, event)

    def _on_preset(self, event) -> None:
        if event.client is None or self.preset.value == CUSTOM:
            return
        self._apply(list(self.workspace.world.robot.groups[self.preset.value]), event)

    def _apply(self, joints: list[str], event) -> None:
        try:
            self.workspace.set_active(joints)
        except EditError as error:
            self.report(str(error), error=True, event=event)
            self._show()
            return
        self.report(f"subset: {len(self.workspace.active)} joints")
