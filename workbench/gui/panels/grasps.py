"""Grasps tab: the scene's goal set (every grasp of an object), ghosted; the shown pose added as
a goal through the engine's validated scene edit; RDTPRM (planner ``rdtprm``, connect-all or
connect-break) run as a plan job on the open scene; each goal coloured by its fate from the
job's result, and the path to a reached goal played back."""

from __future__ import annotations

import json
import math
from collections.abc import Callable

import numpy as np

from workbench.gui.fields import Field, Invalid, Json
from workbench.gui.ghosts import GHOST_GREY
from workbench.gui.panels.ghosted import GhostedPlanPanel
from workbench.gui.plan_runs import PlanRun
from workbench.gui.state import EditError
from workbench.gui.wording import outcome

MODES = ("connect-break", "connect-all")
FATE_COLOURS = {"reached": (100, 220, 0), "dropped": (215, 40, 40), "not_reached": (240, 170, 0)}
FATE_WORDS = {"reached": "reached", "dropped": "dropped", "not_reached": "not reached"}
NO_GOALS = "(no goals)"


def goal_label(index: int, fate: dict | None) -> str:
    if fate is None:
        return f"goal {index}"
    return f"goal {index}: {FATE_WORDS[fate['fate']]}"


class Qualities:
    """The Goal qualities field's rule: nothing (every goal scores alike) or a JSON list of one
    finite number per goal of the open scene's goal set (``goals()`` counts them)."""

    unit = ""

    def __init__(self, goals: Callable[[], int]):
        self.goals, self.json = goals, Json(list, "[1.0, 0.4, 0.7]")

    def parse(self, text: str) -> list[float] | None:
        if not text.strip():
            return None
        values = self.json.parse(text)
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values):
            raise Invalid("every quality must be a finite number")
        count = self.goals()
        if len(values) != count:
            raise Invalid(f"{len(values)} qualities for {count} goal{'s' if count != 1 else ''}: give one per goal, "
                          "in the goals' order")
        return [float(v) for v in values]

    def show(self, value) -> str:
        return "" if value is None else json.dumps(value)


class GraspsPanel(GhostedPlanPanel):
    title = "Grasps"
    icon = "hand-grab"

    def build(self) -> None:
        gui = self.server.gui
        self.summary = gui.add_markdown("")
        self.goal = gui.add_dropdown("Grasp goal", [NO_GOALS], initial_value=NO_GOALS)
        self.goal.on_update(self._on_goal)
        self.add_button = gui.add_button("Add shown pose as goal", icon="plus")
        self.add_button.on_click(self._on_add)
        self.remove_button = gui.add_button("Remove goal", icon="trash", color="red")
        self.remove_button.on_click(self._on_remove)
        self.mode = gui.add_dropdown("RDTPRM mode", list(MODES), initial_value=MODES[0])
        self.qualities = Field(gui, "Goal qualities (JSON)", None, Qualities(lambda: len(self.goals())),
                               hint="one score per goal, higher is better (rdtprm prefers the best reached "
                                    "goal); empty: all alike")
        self.run = PlanRun(self, "/grasps", "Run rdtprm", self._on_run, self._on_result, on_progress=self._on_progress,
                           settings_prefix="Grasp")
        self.counters = gui.add_markdown("")
        self.add_status()
        self.fates_text = gui.add_markdown("")
        self.run.add_player("Path to the chosen goal", "Grasp path position", "Play grasp path")
        self.fates: dict[int, dict] = {}
        self.follow_scene()

    # ------------------------------------------------------------------ the goal set
    def goals(self) -> np.ndarray:
        """The scene's goal set as configurations (n, dof)."""
        world = self.workspace.world
        specs = self.workspace.scene.goal_set or []
        return np.array([world.configuration(g, f"goal_set.{i}") for i, g in enumerate(specs)]).reshape(
            -1, world.robot.dof)

    def _on_opened(self) -> None:
        self.qualities.set(None)   # another scene's goals
        super()._on_opened()

    def on_scene(self) -> None:
        self.qualities.recheck()   # the goal set may have another size now
        if not self.run.running:
            self._forget_result()
        self._draw_goals()

    def _forget_result(self) -> None:
        self.fates = {}
        self.fates_text.content = self.counters.content = ""
        self.run.clear()

    def _draw_goals(self) -> None:
        goals = self.goals()
        colours = np.array([FATE_COLOURS[self.fates[i]["fate"]] if i in self.fates else GHOST_GREY
                            for i in range(len(goals))], dtype=np.uint8).reshape(-1, 3)
        self.ghosts.show(self.workspace.world, goals, self.workspace.start, colours)
        labels = [goal_label(i, self.fates.get(i)) for i in range(len(goals))] or [NO_GOALS]
        chosen = self.goal.value if self.goal.value in labels else labels[0]
        self.goal.options = labels
        self.goal.value = chosen
        self.summary.content = f"{len(goals)} goal(s) in scene {self.workspace.scene.name}"
        self.remove_button.disabled = not len(goals)

    def _chosen(self) -> int | None:
        value = self.goal.value
        return None if value == NO_GOALS else int(value.split(":")[0].removeprefix("goal "))

    def _on_goal(self, event) -> None:
        if event.client is None:
            return
        index = self._chosen()
        if index is None:
            return
        fate = self.fates.get(index)
        if fate is not None and fate["path"]:
            self.run.show_path(fate["path"])
        else:
            self.run.player.clear()
            self.workspace.set_pose(self.goals()[index])
        if fate is not None and fate["fate"] == "dropped":
            self.report(f"goal {index} was dropped: {fate['reason']}")

    def _on_add(self, event) -> None:
        names = self.workspace.world.robot.joint_names
        pose = dict(zip(names, map(float, self.workspace.q)))

        def add(data: dict) -> None:
            data["goal_set"] = list(data.get("goal_set") or []) + [pose]

        self._edit(add, event, f"goal {len(self.goals())} added (the shown pose)")

    def _on_remove(self, event) -> None:
        index = self._chosen()
        if index is None:
            return

        def remove(data: dict) -> None:
            goals = list(data.get("goal_set") or [])
            del goals[index]
            data["goal_set"] = goals or None
            if data["goal_set"] is None:
                del data["goal_set"]

        self._edit(remove, event, f"goal {index} removed")

    def _edit(self, change, event, done: str) -> None:
        if self.run.running:
            self.report("rdtprm is running: cancel it first", error=True, event=event)
            return
        try:
            self.workspace.edit(change)
        except EditError as error:
            self.report(str(error), error=True, event=event)
            return
        self.report(done)

    # ------------------------------------------------------------------ running rdtprm
    def _on_run(self, event) -> None:
        if not len(self.goals()):
            self.report("the scene has no goal set: add the shown pose as a goal first", error=True, event=event)
            return
        try:
            qualities = self.qualities.checked()
            options = {"mode": self.mode.value} | ({"qualities": qualities} if qualities is not None else {})
            params = {"planner": "rdtprm", "options": options, **self.run.settings()}
        except Invalid as error:
            self.report(f"not run: {error}", error=True, event=event)
            return
        if self.run.start(params, self.workspace.problem_data(), event, f"rdtprm {self.mode.value}"):
            self._forget_result()
            self._draw_goals()

    def _on_progress(self, progress: dict) -> None:
        self.counters.content = (f"vertices {progress.get('nodes', 0):,} · collision checks "
                                 f"{progress.get('checks', 0):,} · {progress.get('elapsed_s', 0):.2f} s")

    def _on_result(self, result: dict) -> None:
        self.fates = {goal["index"]: goal for goal in result["details"].get("goals", [])}
        self._draw_goals()
        self.fates_text.content = self._fate_table()
        chosen = result["goal_index"]
        self.counters.content = (f"**{result['status']}** in {result['planning_time_s']:.3f} s · "
                                 f"{result['collision_checks']:,} collision checks · chosen goal "
                                 f"{chosen if chosen >= 0 else 'none'}")
        self.report(f"rdtprm {result['details'].get('mode', '')} {outcome(result)}", error=result["status"] != "success")
        if chosen >= 0 and result["path"]:
            self.goal.value = goal_label(chosen, self.fates.get(chosen))
            self.run.show_path(result["path"])

    def _fate_table(self) -> str:
        return fate_table(self.fates)


def fate_table(fates: dict[int, dict]) -> str:
    """The goals' fates as a markdown table; the quality column only where the goals were given
    qualities (``options.qualities``: without them every goal scores 0, which says nothing)."""
    counts = {fate: sum(g["fate"] == fate for g in fates.values()) for fate in FATE_WORDS}
    scored = len({goal["quality"] for goal in fates.values()}) > 1
    rows = ["| goal | fate |" + (" quality |" if scored else "") + " reached after | why |",
            "| ---: | --- |" + (" ---: |" if scored else "") + " ---: | --- |"]
    for index in sorted(fates):
        goal = fates[index]
        after = "" if goal["reached_after_s"] is None else f"{goal['reached_after_s']:.3f} s"
        quality = f" {goal['quality']:g} |" if scored else ""
        rows.append(f"| {index} | {FATE_WORDS[goal['fate']]} |{quality} {after} | {goal['reason']} |")
    head = " · ".join(f"{counts[fate]} {word}" for fate, word in FATE_WORDS.items())
    return f"**Fates:** {head} (lime reached, red dropped, amber not reached)\n\n" + "\n".join(rows)
