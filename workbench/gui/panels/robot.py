"""Robot tab: the robot in 3D, joint sliders grouped by the robot's groups, an end-effector
gizmo with inverse kinematics (active joints only), start/goal and named configurations, and
the collision indicator naming the touching pairs."""

from __future__ import annotations

import numpy as np
import viser.transforms as vtf

from workbench.gui.fields import Invalid, Number
from workbench.gui.panels.base import Panel
from workbench.gui.robot_view import RobotView, tool_link
from workbench.gui.shapes import GIZMO_LINE, wxyz_position
from workbench.model.ik import Target, solve_ik

IK_AXIS_WEIGHT = 0.3  # metres per unit of axis misalignment: position first, orientation after
GIZMO_PIXELS = 100.0  # the end effector's gizmo, a little smaller than an obstacle's


def joint_folders(robot) -> dict[str, list[str]]:
    """Each joint under the smallest of the robot's groups that holds it (``other`` if none)."""
    groups = sorted(robot.groups.items(), key=lambda item: len(item[1]))
    folders: dict[str, list[str]] = {}
    for joint in robot.joint_names:
        group = next((name for name, joints in groups if joint in joints), "other")
        folders.setdefault(group, []).append(joint)
    return folders


class RobotPanel(Panel):
    title = "Robot"
    icon = "robot"

    def build(self) -> None:
        gui = self.server.gui
        self.view: RobotView | None = None
        self._views = 0
        self.sliders: dict[str, object] = {}
        self.joint_notes: dict[str, object] = {}   # a refused typed value's reason, under its slider
        self.indicator = gui.add_markdown("")
        self.collision_toggle = gui.add_checkbox("Show collision geometry", False)
        self.collision_toggle.on_update(lambda _: self.view and self.view.show_collision(self.collision_toggle.value))
        with gui.add_folder("Start and goal"):
            gui.add_button("Set as start").on_click(lambda e: self._set("start", e))
            gui.add_button("Set as goal").on_click(lambda e: self._set("goal", e))
            gui.add_button("Go to start").on_click(lambda e: self.workspace.set_pose(self.workspace.start))
            gui.add_button("Go to goal").on_click(lambda e: self.workspace.set_pose(self.workspace.goal))
            self.named = gui.add_dropdown("Named configuration", ["(none)"], initial_value="(none)")
            gui.add_button("Go to named configuration").on_click(self._go_named)
        self.ik_enabled = gui.add_checkbox("End-effector gizmo (IK)", True)
        self.ik_enabled.on_update(lambda _: self._place_gizmo())
        self.add_status()
        self.joints_folder = None
        self._gizmo = None
        self._dragging = False
        self.workspace.on("opened", self._rebuild)
        self.workspace.on("pose", self._show_pose)
        self.workspace.on("problem", self._lock_sliders)
        self.workspace.on("scene", self._show_indicator)
        self._rebuild()

    # ------------------------------------------------------------------ building per robot
    def _rebuild(self) -> None:
        world = self.workspace.world
        robot = world.robot
        if self.view is not None:
            self.view.remove()
        self._views += 1  # a fresh root: no node name is removed and added again
        self.view = RobotView(self.server.scene, robot, world.base_pose, root=f"/robot_{self._views}")
        self.view.show_collision(self.collision_toggle.value)
        self.tool = tool_link(robot)
        self.named.options = ["(none)"] + sorted(robot.named_configurations)
        if self.joints_folder is not None:
            self.joints_folder.remove()
        with self.in_tab():
            self.joints_folder = self.server.gui.add_folder("Joints")
        self.sliders, self.joint_notes = {}, {}
        with self.joints_folder:
            for group, joints in joint_folders(robot).items():
                with self.server.gui.add_folder(group, expand_by_default=len(joints) <= 7):
                    for name in joints:
                        i = robot.joint_index[name]
                        slider = self.server.gui.add_slider(
                            name, min=float(robot.lower[i]), max=float(robot.upper[i]),
                            step=0.001, initial_value=float(self.workspace.q[i]))
                        slider.on_update(lambda event, name=name: self._on_slider(name, event))
                        self.sliders[name] = slider
                        self.joint_notes[name] = self.server.gui.add_markdown("", visible=False)
        self._lock_sliders()
        self._show_pose()

    def _lock_sliders(self) -> None:
        active = set(self.workspace.active)
        for name, slider in self.sliders.items():
            slider.disabled = name not in active

    # ------------------------------------------------------------------ pose
    def _on_slider(self, name: str, event) -> None:
        if event.client is None:
            return
        robot = self.workspace.world.robot
        i = robot.joint_index[name]
        unit = "m" if robot.joints[name].type == "prismatic" else "rad"
        try:  # a value typed into the slider's box may lie outside the limits: refused, never clamped
            value = Number(minimum=float(robot.lower[i]), maximum=float(robot.upper[i]), unit=unit).check(
                float(event.target.value))
        except Invalid as error:
            current = float(self.workspace.q[i])
            event.target.value = current
            reason = f"{name} {error} (its limits are {robot.lower[i]:.4g} to {robot.upper[i]:.4g} {unit})"
            note = self.joint_notes[name]   # under the slider; the browser that typed it also gets a pop-up
            note.content, note.visible = f"**Not applied:** {reason}; still {current:.4g} {unit}", True
            event.client.add_notification("Not applied", reason, color="red", auto_close_seconds=8.0)
            return
        self.joint_notes[name].visible = False
        self.workspace.set_joint(name, value)

    def _show_pose(self) -> None:
        q = self.workspace.q
        robot = self.workspace.world.robot
        with self.server.atomic():
            self.view.show(q)
            for name, slider in self.sliders.items():
                value = float(q[robot.joint_index[name]])
                if abs(slider.value - value) > 1e-6:
                    slider.value = value
        self._show_indicator()
        if not self._dragging:
            self._place_gizmo()

    def _show_indicator(self) -> None:
        contacts = self.workspace.contacts()
        self.indicator.content = f"**Shown pose: {contacts.describe()}**"

    def _set(self, which: str, event) -> None:
        q = self.workspace.q
        (self.workspace.set_start if which == "start" else self.workspace.set_goal)(q)
        contacts = self.workspace.contacts()
        note = "" if contacts.valid else f" (warning: {contacts.describe()})"
        self.report(f"{which} set to the shown pose{note}")

    def _go_named(self, event) -> None:
        name = self.named.value
        robot = self.workspace.world.robot
        if name not in robot.named_configurations:
            self.report("choose a named configuration first", error=True, event=event)
            return
        self.workspace.set_pose(robot.named_configurations[name])

    # ------------------------------------------------------------------ end-effector gizmo
    def _place_gizmo(self) -> None:
        if not self.ik_enabled.value:
            if self._gizmo is not None:
                self._gizmo.visible = False
            return
        pose = self.view.link_poses(self.workspace.q)[self.workspace.world.robot.link_index[self.tool]]
        wxyz, position = wxyz_position(pose)
        if self._gizmo is None:
            self._gizmo = self.server.scene.add_transform_controls(  # fixed: a constant size on screen, see scene.py
                "/end_effector_gizmo", scale=GIZMO_PIXELS, line_width=GIZMO_LINE, fixed=True, depth_test=False,
                wxyz=wxyz, position=position)
            self._gizmo.on_update(self._on_gizmo)
        else:
            self._gizmo.wxyz, self._gizmo.position = wxyz, position
            self._gizmo.visible = True

    def _on_gizmo(self, event) -> None:
        if event.client is None:
            return
        self._dragging = event.phase != "end"
        workspace = self.workspace
        world = workspace.world
        rotation = vtf.SO3(np.asarray(event.target.wxyz)).as_matrix()
        axes = [((1.0, 0.0, 0.0), rotation[:, 0], IK_AXIS_WEIGHT), ((0.0, 0.0, 1.0), rotation[:, 2], IK_AXIS_WEIGHT)]
        target = Target(self.tool, tuple(float(v) for v in event.target.position), axes=axes)
        result = solve_ik(world.robot, target, workspace.q, joints=list(workspace.active),
                          base_pose=world.base_pose, attempts=1, tolerance=5e-3)
        workspace.set_pose(result.configuration)
        if not result.ok:
            self.report(f"IK: target out of reach with the active joints (residual {result.residual:.3f})")
        if event.phase == "end":
            self._place_gizmo()
