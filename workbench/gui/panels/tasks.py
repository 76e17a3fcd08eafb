"""Tasks tab: the scene's tasks, their intermediate configurations (``via``) ghosted next to
start and goal, a task run as a plan job divided at its vias or undivided, and the result's
per-segment table (planner, joints, status, time, checks, path length) with the joined path
played back."""

from __future__ import annotations

import numpy as np

from workbench.gui.fields import Invalid
from workbench.gui.panels.ghosted import GhostedPlanPanel
from workbench.gui.plan_runs import PlanRun
from workbench.gui.wording import length_unit, outcome
from workbench.planning import catalog
from workbench.scenes.schema import SceneError
from workbench.tasks.subdivided import scene_tasks

SCENE_PLANNERS = "(the scene's, per segment)"
NO_TASKS = "(no tasks)"
START_COLOUR, VIA_COLOUR, GOAL_COLOUR = (40, 110, 230), (170, 60, 200), (235, 120, 20)


def segment_table(result: dict, metric_unit: float = 0.01) -> str:
    """The result's segments as a markdown table (one row for an undivided plan); path lengths
    in the planner's metric units of ``metric_unit`` metres."""
    details = result.get("details", {})
    rows = details.get("segments") or [{
        "name": "start → goal (undivided)", "planner": result["planner"], "dof": None,
        "status": result["status"], "planning_time_s": result["planning_time_s"],
        "planner_time_s": details.get("planner_time_s", result["planning_time_s"]),
        "collision_checks": result["collision_checks"], "path_length": result["path_length"],
        "waypoints": len(result["path"]), "message": result.get("message", "")}]
    lines = [f"| segment | planner | dof | status | time ms | planner ms | checks | length ({length_unit(metric_unit)}) |",
             "| --- | --- | ---: | --- | ---: | ---: | ---: | ---: |"]
    for row in rows:
        dof = "" if row.get("dof") is None else row["dof"]
        lines.append(f"| {row['name']} | {row['planner']} | {dof} | {row['status']} | "
                     f"{1000 * row['planning_time_s']:.1f} | {1000 * row['planner_time_s']:.1f} | "
                     f"{row['collision_checks']} | {row['path_length']:.2f} |")
    return "\n".join(lines)


class TasksPanel(GhostedPlanPanel):
    title = "Tasks"
    icon = "list-check"

    def build(self) -> None:
        gui = self.server.gui
        self.task = gui.add_dropdown("Task", [NO_TASKS], initial_value=NO_TASKS)
        self.task.on_update(self._on_task)
        self.description = gui.add_markdown("")
        self.show_ghosts = gui.add_checkbox("Show start, vias and goal", True)
        self.show_ghosts.on_update(lambda _: self._draw_ghosts())
        self.divided = gui.add_checkbox("Divided at the vias", True)
        self.planner = gui.add_dropdown("Task planner", [SCENE_PLANNERS, *catalog.planner_names()], initial_value=SCENE_PLANNERS)
        self.run = PlanRun(self, "/tasks", "Run task", self._on_run, self._on_result, cancel_label="Cancel task",
                           settings_prefix="Task")
        self.add_status()
        self.table = gui.add_markdown("")
        self.run.add_player("Task path", "Task path position", "Play task path")
        self.tasks: dict[str, dict] = {}
        self.follow_scene()

    def on_scene(self) -> None:
        try:
            self.tasks = {task["name"]: task for task in scene_tasks(self.workspace.world)}
        except SceneError as error:
            self.tasks = {}
            self.report(f"the scene's tasks cannot be planned: {error}", error=True)
        names = list(self.tasks) or [NO_TASKS]
        chosen = self.task.value if self.task.value in names else names[0]
        self.task.options = names
        self.task.value = chosen
        if not self.run.running:
            self._forget_result()
        self._describe()

    def _forget_result(self) -> None:
        self.table.content = ""
        self.run.clear()

    def _on_task(self, event) -> None:
        if event.client is None:
            return
        self._describe()
        task = self.tasks.get(self.task.value)
        if task is not None:
            self.workspace.set_pose(task["via"][0] if task["via"] else task["goal"])

    def _describe(self) -> None:
        task = self.tasks.get(self.task.value)
        if task is None:
            self.description.content = f"scene {self.workspace.scene.name} has no tasks"
            self.run.run_button.disabled = True
        else:
            lines = [task["description"] or task["name"], "",
                     f"{len(task['via'])} intermediate configuration(s); segments:"]
            lines += [f"- {s['name']}: {s['planner']}, {len(s['active_joints'])} joints" for s in task["segments"]]
            self.description.content = "\n".join(lines)
            self.run.run_button.disabled = self.run.running
        self._draw_ghosts()

    def _draw_ghosts(self) -> None:
        task = self.tasks.get(self.task.value)
        if task is None or not self.show_ghosts.value:
            self.ghosts.clear()
            return
        configurations = np.array([task["start"], *task["via"], task["goal"]])
        colours = np.array([START_COLOUR] + [VIA_COLOUR] * len(task["via"]) + [GOAL_COLOUR], dtype=np.uint8)
        self.ghosts.show(self.workspace.world, configurations, task["start"], colours)

    # ------------------------------------------------------------------ running
    def _on_run(self, event) -> None:
        name = self.task.value
        if name not in self.tasks:
            self.report("choose a task", error=True, event=event)
            return
        divided = bool(self.divided.value) and bool(self.tasks[name]["via"])
        try:
            params = {"task": name, "use_via": divided, **self.run.settings()}
        except Invalid as error:
            self.report(f"not run: {error}", error=True, event=event)
            return
        if self.planner.value != SCENE_PLANNERS:
            params["planner"] = self.planner.value
        if self.run.start(params, self.workspace.problem_data(), event,
                          f"task {name} {'divided' if divided else 'undivided'}"):
            self.table.content = ""

    def _on_result(self, result: dict) -> None:
        self.table.content = segment_table(result, self.workspace.world.robot.metric_unit)
        solved = result["status"] == "success"
        self.report(f"task {result.get('task')} {outcome(result)} ({result['collision_checks']:,} collision checks)",
                    error=not solved)
        if solved and result["path"]:
            self.run.show_path(result["path"])
