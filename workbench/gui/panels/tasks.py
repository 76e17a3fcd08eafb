"""Tasks tab: the scene's tasks, their intermediate configurations (``via``) ghosted next to
start and goal, a task run as a plan job divided at its vias or undivided, and the result's
per-segment table (planner, joints, status, time, checks, path length) with the joined path
played back."""

from __future__ import annotations

import copy

import numpy as np

from workbench.gui.ghosts import Ghosts
from workbench.gui.panels.base import Panel
from workbench.gui.plan_runs import PlanRun
from workbench.gui.playback import PathPlayer
from workbench.gui.robot_view import tool_link
from workbench.planning.options import PLANNER_NAMES
from workbench.scenes.request import TASK_SEGMENTS
from workbench.scenes.schema import SceneError
from workbench.tasks.subdivided import scene_tasks

SCENE_PLANNERS = "(the scene's, per segment)"
NO_TASKS = "(no tasks)"
START_COLOUR, VIA_COLOUR, GOAL_COLOUR = (40, 110, 230), (170, 60, 200), (235, 120, 20)


def undivided(data: dict, task: str) -> dict:
    """Scene data in which ``task`` has no intermediate configurations (nor per-segment
    settings): the plan job then plans it start to goal in one search."""
    data = copy.deepcopy(data)
    for spec in data.get("tasks", []):
        if spec["name"] == task:
            spec.pop("via", None)
    segments = data.get("extensions", {}).get(TASK_SEGMENTS)
    if isinstance(segments, dict):
        segments.pop(task, None)
    return data


def segment_table(result: dict) -> str:
    """The result's segments as a markdown table (one row for an undivided plan)."""
    details = result.get("details", {})
    rows = details.get("segments") or [{
        "name": "start → goal (undivided)", "planner": result["planner"], "dof": None,
        "status": result["status"], "planning_time_s": result["planning_time_s"],
        "planner_time_s": details.get("planner_time_s", result["planning_time_s"]),
        "collision_checks": result["collision_checks"], "path_length": result["path_length"],
        "waypoints": len(result["path"]), "message": result.get("message", "")}]
    lines = ["| segment | planner | dof | status | time ms | planner ms | checks | length |",
             "| --- | --- | ---: | --- | ---: | ---: | ---: | ---: |"]
    for row in rows:
        dof = "" if row.get("dof") is None else row["dof"]
        lines.append(f"| {row['name']} | {row['planner']} | {dof} | {row['status']} | "
                     f"{1000 * row['planning_time_s']:.1f} | {1000 * row['planner_time_s']:.1f} | "
                     f"{row['collision_checks']} | {row['path_length']:.2f} |")
    return "\n".join(lines)


class TasksPanel(Panel):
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
        self.planner = gui.add_dropdown("Task planner", [SCENE_PLANNERS, *PLANNER_NAMES], initial_value=SCENE_PLANNERS)
        self.seed = gui.add_number("Task seed", 0, step=1)
        self.time_limit = gui.add_number("Task time limit (s)", 20.0, step=1.0)
        self.run_button = gui.add_button("Run task", icon="player-play", color="green")
        self.run_button.on_click(self._on_run)
        cancel_button = gui.add_button("Cancel task", icon="player-stop", color="red", disabled=True)
        progress = gui.add_progress_bar(0.0, animated=False)
        self.add_status()
        self.table = gui.add_markdown("")
        with gui.add_folder("Task path"):
            self.player = PathPlayer(self, "/tasks/path", "Task path position", "Play task path")
        self.ghosts = Ghosts(self.server.scene, "/tasks/ghosts")
        self.tasks: dict[str, dict] = {}
        self.run = PlanRun(self, "/tasks/graph", self.run_button, cancel_button, progress, self._on_result)
        self.workspace.on("opened", self._on_opened)
        self.workspace.on("scene", self._on_scene)
        self._on_opened()

    def close(self) -> None:
        self.player.close()
        self.run.close()

    def _on_opened(self) -> None:
        self.seed.value = self.workspace.scene.planner.seed
        self.time_limit.value = min(float(self.workspace.scene.planner.time_limit), 20.0)
        self._on_scene()

    def _on_scene(self) -> None:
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
        self.player.clear()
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
            self.run_button.disabled = True
        else:
            lines = [task["description"] or task["name"], "",
                     f"{len(task['via'])} intermediate configuration(s); segments:"]
            lines += [f"- {s['name']}: {s['planner']}, {len(s['active_joints'])} joints" for s in task["segments"]]
            self.description.content = "\n".join(lines)
            self.run_button.disabled = self.run.running
        self._draw_ghosts()

    def _draw_ghosts(self) -> None:
        task = self.tasks.get(self.task.value)
        if task is None or not self.show_ghosts.value:
            self.ghosts.clear()
            return
        configurations = np.array([task["start"], *task["via"], task["goal"]])
        colours = np.array([START_COLOUR] + [VIA_COLOUR] * len(task["via"]) + [GOAL_COLOUR], dtype=np.uint8)
        robot = self.workspace.world.robot
        self.ghosts.show(robot, self.workspace.world.base_pose, configurations, tool_link(robot), task["start"],
                         colours)

    # ------------------------------------------------------------------ running
    def _on_run(self, event) -> None:
        name = self.task.value
        if name not in self.tasks:
            self.report("choose a task", error=True, event=event)
            return
        params = {"task": name, "seed": int(self.seed.value), "time_limit": float(self.time_limit.value)}
        if self.planner.value != SCENE_PLANNERS:
            params["planner"] = self.planner.value
        data = self.workspace.problem_data()
        divided = bool(self.divided.value) and bool(self.tasks[name]["via"])
        if not divided:
            data = undivided(data, name)
        if self.run.start(params, data, event, f"task {name} {'divided' if divided else 'undivided'}"):
            self.table.content = ""
            self.player.clear()

    def _on_result(self, result: dict) -> None:
        self.table.content = segment_table(result)
        solved = result["status"] == "success"
        self.report(f"task {result.get('task')} {result['status']} in {1000 * result['planning_time_s']:.1f} ms, "
                    f"{result['collision_checks']} checks" + (f": {result['message']}" if result.get("message") else ""),
                    error=not solved)
        if solved and result["path"]:
            self.player.show(np.asarray(result["path"], dtype=float), tool_link(self.workspace.world.robot))
