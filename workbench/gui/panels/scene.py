"""Scene tab: pick, save, save as and revert scenes; add, select, move, resize, duplicate and
delete obstacles. Obstacles that touch the robot in its shown pose are drawn red. Another scene
opens with nothing selected; an edited scene says so next to its name (a built-in's edits are
kept only by *Save as*)."""

from __future__ import annotations

import threading

import numpy as np
import viser.transforms as vtf

from workbench.gui.fields import Field, Invalid, Number, Vector
from workbench.gui.panels.base import Panel
from workbench.gui.shapes import GIZMO_LINE, OBSTACLE_COLOUR, SELECTED_COLOUR, TOUCHING_COLOUR, add_obstacle
from workbench.gui.state import EditError
from workbench.server.uploads import MESH_TYPES

NEW_SHAPES = {
    "box": {"shape": "box", "size": [0.2, 0.2, 0.2]},
    "sphere": {"shape": "sphere", "radius": 0.1},
    "cylinder": {"shape": "cylinder", "radius": 0.08, "length": 0.5},
    "capsule": {"shape": "capsule", "radius": 0.08, "length": 0.4},
}
NEW_POSITION = [0.9, -0.6, 0.4]
NO_SELECTION = "(none)"
GIZMO_PIXELS = 130.0  # the obstacle gizmo's arrows on screen (viser's fixed size, shapes.GIZMO_LINE)
XYZ, RPY = ("x", "y", "z"), ("roll", "pitch", "yaw")


class ScenePanel(Panel):
    title = "Scene"
    icon = "box"

    def build(self) -> None:
        gui, workspace = self.server.gui, self.workspace
        self.selected: str | None = None
        self._nodes: dict[str, object] = {}
        self._shapes: dict[str, str] = {}
        self._gizmo = None
        self._draw_lock = threading.RLock()  # edits here and changes from the store draw from two threads
        self.picker = gui.add_dropdown("Scene", workspace.scene_ids(), initial_value=workspace.scene_id)
        self.picker.on_update(self._on_pick)
        self.info = gui.add_markdown("")
        with gui.add_folder("Save"):
            self.save_button = gui.add_button("Save", icon="device-floppy")
            self.save_button.on_click(self._on_save)
            self.revert_button = gui.add_button("Revert", icon="arrow-back-up")
            self.revert_button.on_click(self._on_revert)
            self.save_as_name = gui.add_text("Save as name", initial_value="")
            self.save_as_button = gui.add_button("Save as")
            self.save_as_button.on_click(self._on_save_as)
        with gui.add_folder("Obstacles"):
            self.new_shape = gui.add_dropdown("New shape", list(NEW_SHAPES), initial_value="box")
            gui.add_button("Add obstacle", icon="plus").on_click(self._on_add)
            self.mesh_upload = gui.add_upload_button("Add mesh obstacle (STL, OBJ, PLY)", icon="upload",
                                                     mime_type=",".join(MESH_TYPES))
            self.mesh_upload.on_upload(self._on_mesh_upload)
            self.choice = gui.add_dropdown("Obstacle", [NO_SELECTION], initial_value=NO_SELECTION)
            self.choice.on_update(self._on_choose)
            # the numbers are checked by the scene's validation (as the API's), the fields only parse them
            metres = Number(unit="m")
            self.position = Field(gui, "Position (m)", [0.0, 0.0, 0.0], Vector(XYZ, metres),
                                  on_change=self._edit_field("position"), hint="x, y, z")
            self.rpy = Field(gui, "Rotation rpy (rad)", [0.0, 0.0, 0.0], Vector(RPY, Number(unit="rad")),
                             on_change=self._edit_field("rpy"), hint="roll, pitch, yaw about the fixed x, y, z axes")
            self.size = Field(gui, "Size (m)", [0.1, 0.1, 0.1], Vector(XYZ, metres), on_change=self._edit_field("size"))
            self.radius = Field(gui, "Radius (m)", 0.1, metres, on_change=self._edit_field("radius"))
            self.length = Field(gui, "Length (m)", 0.1, metres, on_change=self._edit_field("length"))
            self.scale = Field(gui, "Mesh scale", 1.0, Number(), on_change=self._edit_field("scale"))
            gui.add_button("Duplicate", icon="copy").on_click(self._on_duplicate)
            gui.add_button("Delete", icon="trash", color="red").on_click(self._on_delete)
        self.add_status()
        workspace.on("opened", self._on_opened)
        workspace.on("scene", self._draw_obstacles)
        workspace.on("pose", self._colour_obstacles)
        for topic in ("scene", "problem", "saved"):
            workspace.on(topic, self._show_info)
        workspace.on("saved", self._list_scenes)
        workspace.on("catalogue", self._list_scenes)
        self._draw_obstacles()
        self._show_info()
        self._list_scenes()

    def _on_opened(self) -> None:
        """Another scene: nothing selected, no name typed for a copy."""
        self.selected = None
        self.save_as_name.value = ""

    # ------------------------------------------------------------------ scenes
    def _show_info(self) -> None:
        workspace = self.workspace
        read_only = workspace.builtin or workspace.shared_by
        origin = f"shared by {workspace.shared_by}" if workspace.shared_by else "built-in"
        if read_only and workspace.edited:
            kind = f"{origin}, **edited, not saved**: *Save as* keeps the edits in a copy, *Revert* drops them"
        elif read_only:
            kind = f"{origin}, read-only: *Save as* makes an editable copy" + (" of yours" if workspace.shared_by else "")
        elif workspace.detached:
            kind = "deleted from the store elsewhere: edits stay here until *Save* stores it again"
        else:
            kind = "your scene: every edit is stored at once; *Revert* returns to the last *Save*"
            if workspace.edited:
                kind += " · **changed since the last Save**"
        robot = workspace.world.robot
        self.info.content = f"**{workspace.scene_id}** ({kind}) · robot {robot.name}, {robot.dof} joints"
        self.save_button.disabled = workspace.builtin

    def _list_scenes(self) -> None:
        workspace = self.workspace
        options = workspace.scene_ids()
        if workspace.scene_id not in options:
            options.append(workspace.scene_id)  # deleted elsewhere, still open
        if list(self.picker.options) != options:
            self.picker.options = options
        if self.picker.value != workspace.scene_id:
            self.picker.value = workspace.scene_id

    def _on_pick(self, event) -> None:
        if event.client is None or self.picker.value == self.workspace.scene_id:
            return
        self._guard(lambda: self.workspace.open(self.picker.value), event, f"opened {self.picker.value}")

    def _on_save(self, event) -> None:
        self._guard(self.workspace.save, event, f"saved {self.workspace.scene_id}")

    def _on_revert(self, event) -> None:
        self._guard(self.workspace.revert, event, f"reverted {self.workspace.scene_id}")

    def _on_save_as(self, event) -> None:
        name = self.save_as_name.value.strip()
        if not name:
            self.report("Save as: type a name for the copy first", error=True, event=event)
            return
        self._guard(lambda: self.workspace.save_as(name), event, f"saved as {name}")

    def _guard(self, action, event, done: str, what: str = "") -> bool:
        try:
            action()
        except (EditError, ValueError, KeyError) as error:
            self.report(f"{what}: {error}" if what else str(error), error=True, event=event)
            self._show_selected()
            return False
        self.report(done)
        return True

    # ------------------------------------------------------------------ obstacles in 3D
    def _draw_obstacles(self) -> None:
        with self._draw_lock:
            self._redraw_obstacles()

    def _redraw_obstacles(self) -> None:
        """Add nodes for new or reshaped obstacles, move the others (a drag sends poses only)."""
        workspace = self.workspace
        with workspace.lock:
            specs = list(workspace.scene.obstacles)
            folder = workspace.scene.folder
        names = [spec.name for spec in specs]
        for name in list(self._nodes):
            if name not in names:
                self._nodes.pop(name).remove()
                self._shapes.pop(name, None)
        touching = workspace.contacts().obstacles
        for spec in specs:
            shape = spec.model_dump_json(exclude={"position", "rpy"})
            node = self._nodes.get(spec.name)
            if node is not None and self._shapes.get(spec.name) == shape:
                pose = spec.pose()
                node.wxyz, node.position = vtf.SO3.from_matrix(pose[:3, :3]).wxyz, pose[:3, 3]
                node.color = self._colour(spec.name, touching)
                continue
            node = add_obstacle(self.server.scene, f"/obstacles/{spec.name}", spec, folder,
                                self._colour(spec.name, touching))
            node.on_click(lambda event, name=spec.name: self._select(name, event))
            self._nodes[spec.name], self._shapes[spec.name] = node, shape
        if self.selected not in names:
            self.selected = None
        if list(self.choice.options) != [NO_SELECTION] + names:
            self.choice.options = [NO_SELECTION] + names
        self.choice.value = self.selected or NO_SELECTION
        self._show_selected()

    def _colour(self, name: str, touching: set[str]) -> tuple:
        if name in touching:
            return TOUCHING_COLOUR
        return SELECTED_COLOUR if name == self.selected else OBSTACLE_COLOUR

    def _colour_obstacles(self) -> None:
        touching = self.workspace.contacts().obstacles
        with self._draw_lock:
            for name, node in self._nodes.items():
                node.color = self._colour(name, touching)

    # ------------------------------------------------------------------ selection
    def _select(self, name: str | None, event=None) -> None:
        self.selected = name
        self.choice.value = name or NO_SELECTION
        self._colour_obstacles()
        self._show_selected()

    def _on_choose(self, event) -> None:
        if event.client is None:
            return
        value = self.choice.value
        self._select(None if value == NO_SELECTION else value)

    @property
    def _dimensions(self) -> tuple:
        return self.position, self.rpy, self.size, self.radius, self.length, self.scale

    def _show_selected(self) -> None:
        """The selected obstacle's numbers in the fields (blank and disabled without one)."""
        spec = self.workspace.obstacle(self.selected) if self.selected else None
        for field in self._dimensions:
            field.disabled = spec is None
        if spec is None:
            for field in self._dimensions:
                field.blank()
            if self._gizmo is not None:
                self._gizmo.visible = False
            return
        self.position.set(list(spec.position))
        self.rpy.set(list(spec.rpy))
        self.size.visible = spec.shape == "box"
        self.radius.visible = spec.shape in ("sphere", "cylinder", "capsule")
        self.length.visible = spec.shape in ("cylinder", "capsule")
        self.scale.visible = spec.shape == "mesh"
        self.scale.set(spec.scale)
        if spec.size:
            self.size.set(list(spec.size))
        if spec.radius:
            self.radius.set(spec.radius)
        if spec.length:
            self.length.set(spec.length)
        self._place_gizmo(spec)

    def _place_gizmo(self, spec) -> None:
        """One gizmo, moved to the selected obstacle (never re-created: a browser replaying the
        scene must not meet a removed and a new node of the same name)."""
        wxyz = vtf.SO3.from_matrix(spec.pose()[:3, :3]).wxyz
        if self._gizmo is None:
            self._gizmo = self.server.scene.add_transform_controls(
                "/obstacle_gizmo", scale=GIZMO_PIXELS, line_width=GIZMO_LINE, fixed=True, depth_test=False,
                wxyz=wxyz, position=spec.position)
            self._gizmo.on_update(self._on_gizmo)
        elif not self._dragging:
            self._gizmo.wxyz, self._gizmo.position = wxyz, tuple(spec.position)
        self._gizmo.visible = True

    _dragging = False

    # ------------------------------------------------------------------ edits
    def _edit_selected(self, change, event) -> bool:
        name = self.selected

        def apply(data: dict) -> None:
            for obstacle in data["obstacles"]:
                if obstacle["name"] == name:
                    change(obstacle)

        return self._guard(lambda: self.workspace.edit(apply), event, f"changed {name}", what=f"obstacle {name}")

    def _on_gizmo(self, event) -> None:
        if event.client is None or self.selected is None:
            return
        gizmo = event.target
        self._dragging = event.phase != "end"
        rpy = vtf.SO3(np.asarray(gizmo.wxyz)).as_rpy_radians()
        position = [round(float(v), 4) for v in gizmo.position]

        def move(obstacle: dict) -> None:
            obstacle["position"] = position
            obstacle["rpy"] = [round(float(rpy.roll), 5), round(float(rpy.pitch), 5), round(float(rpy.yaw), 5)]

        self._edit_selected(move, event)

    def _edit_field(self, key: str):
        """The ``on_change`` of a dimension field: set ``key`` of the selected obstacle through the
        scene's validation; a refusal raises (the field shows it and keeps the obstacle's value)."""

        def change(value) -> None:
            name = self.selected
            if name is None:
                raise Invalid("select an obstacle first")

            def apply(data: dict) -> None:
                for obstacle in data["obstacles"]:
                    if obstacle["name"] == name:
                        obstacle[key] = value

            try:
                self.workspace.edit(apply)
            except EditError as error:
                raise Invalid(f"obstacle {name}: {error}") from None
            self.report(f"changed {name}")

        return change

    def _on_add(self, event) -> None:
        kind = self.new_shape.value
        name = self.workspace.unique_name(kind)
        spec = {"name": name, **NEW_SHAPES[kind], "position": list(NEW_POSITION)}
        if self._guard(lambda: self.workspace.edit(lambda data: data["obstacles"].append(spec)), event, f"added {name}"):
            self._select(name)

    def _on_mesh_upload(self, event) -> None:
        upload = event.target.value
        try:
            name = self.workspace.add_mesh(upload.name, upload.content, NEW_POSITION)
        except EditError as error:
            self.report(str(error), error=True, event=event)
            return
        self._select(name)
        self.report(f"added {name} from {upload.name}")

    def _on_duplicate(self, event) -> None:
        spec = self.workspace.obstacle(self.selected) if self.selected else None
        if spec is None:
            self.report("Duplicate: select an obstacle first", error=True, event=event)
            return
        copy = spec.model_dump(mode="json", exclude_none=True)
        copy["name"] = self.workspace.unique_name(spec.name)
        copy["position"] = [copy["position"][0], copy["position"][1] + 0.25, copy["position"][2]]
        if self._guard(lambda: self.workspace.edit(lambda data: data["obstacles"].append(copy)), event,
                       f"duplicated {spec.name} as {copy['name']}"):
            self._select(copy["name"])

    def _on_delete(self, event) -> None:
        name = self.selected
        if name is None:
            self.report("Delete: select an obstacle first", error=True, event=event)
            return

        def delete(data: dict) -> None:
            data["obstacles"] = [o for o in data["obstacles"] if o["name"] != name]

        self.selected = None
        self._guard(lambda: self.workspace.edit(delete), event, f"deleted {name}")
