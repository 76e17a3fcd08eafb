"""Plan tab: planner settings, Plan and Cancel, the tree(s) or roadmap growing live, counters,
the found path drawn and played back, and its trajectory played in real time and plotted. The
plan runs as an engine job on the open scene with the shown start, goal and joint subset (or one
of the scene's tasks); the GUI only draws its events."""

from __future__ import annotations

import json

from workbench.gui.panels.base import Panel
from workbench.gui.plan_runs import PlanRun
from workbench.gui.robot_view import tool_link
from workbench.gui.trajectory_view import TrajectoryView
from workbench.planning import catalog

SHOWN_PROBLEM = "shown start and goal"


def planner_choices() -> list[str]:
    """The Plan tab's planners: every planner of the catalogue."""
    return list(catalog.planner_names())


def sampler_choices() -> list[str]:
    """The Plan tab's samplers: every sampler of the catalogue."""
    return list(catalog.sampler_names())


def _json_object(text: str, label: str, example: str) -> dict:
    try:
        value = json.loads(text or "{}")
    except json.JSONDecodeError as error:
        raise ValueError(f"{label}: not JSON ({error.msg} at character {error.pos})") from None
    if isinstance(value, dict):
        return value
    raise ValueError(f"{label}: expected a JSON object such as {example}")


class PlanningPanel(Panel):
    title = "Plan"
    icon = "route"

    def build(self) -> None:
        gui = self.server.gui
        settings = self.workspace.scene.planner
        self.task = gui.add_dropdown("Problem", [SHOWN_PROBLEM], initial_value=SHOWN_PROBLEM)
        self.planner = gui.add_dropdown("Planner", planner_choices(), initial_value=settings.planner)
        self.sampler = gui.add_dropdown("Sampler", sampler_choices(), initial_value=settings.sampler)
        self.sampler_options = gui.add_text("Sampler parameters (JSON)", json.dumps(settings.sampler_options),
                                            hint=catalog.describe_samplers())
        self.seed = gui.add_number("Seed", settings.seed, step=1)
        self.time_limit = gui.add_number("Time limit (s)", settings.time_limit, step=0.5)
        self.bidirectional = gui.add_checkbox("Bidirectional", settings.bidirectional)
        self.options = gui.add_text("Planner options (JSON)", json.dumps(settings.options))
        self.draw_link = gui.add_dropdown("Draw graph at link", ["(tool)"], initial_value="(tool)")
        self.draw_edges = gui.add_checkbox("Draw edges", True, hint="untick: vertices only, for large trees in a "
                                           "slow (software-rendering) browser")
        self.run = PlanRun(self, "/plan", "Plan", self._on_plan, self._on_result, on_progress=self._on_progress,
                           on_stopped=self._on_stopped)
        self.counters = gui.add_markdown("no plan yet")
        self.add_status()
        self.run.add_player("Path playback", "Path position", "Play path")
        self.trajectory = TrajectoryView(self)
        self.draw_edges.on_update(lambda event: self.run.show_edges(bool(event.target.value)))
        self.workspace.on("opened", self._on_opened)
        self.workspace.on("scene", self.run.clear)
        self.workspace.on("scene", self.trajectory.clear)
        self._on_opened()

    def close(self) -> None:
        self.run.close()
        self.trajectory.close()

    def _on_opened(self) -> None:
        robot = self.workspace.world.robot
        self.draw_link.options = list(robot.links)
        self.draw_link.value = tool_link(robot)
        settings = self.workspace.scene.planner
        self.task.options = [SHOWN_PROBLEM] + [f"task {t.name}" for t in self.workspace.scene.tasks]
        self.task.value = SHOWN_PROBLEM
        self.planner.value, self.sampler.value = settings.planner, settings.sampler
        self.seed.value, self.time_limit.value = settings.seed, settings.time_limit
        self.bidirectional.value = settings.bidirectional
        self.options.value = json.dumps(settings.options)
        self.sampler_options.value = json.dumps(settings.sampler_options)

    # ------------------------------------------------------------------ submitting
    def problem_data(self) -> dict:
        """The open scene with the shown start, the goal (locked joints at the start's values),
        the subset and these settings: what the plan job gets."""
        data = self.workspace.problem_data()
        options = _json_object(self.options.value, "planner options", '{"goal_bias": 0.1}')
        sampler_options = _json_object(self.sampler_options.value, "sampler parameters", '{"per_axis": 3}')
        data["planner"] = dict(data.get("planner", {}), planner=self.planner.value, sampler=self.sampler.value,
                               sampler_options=sampler_options, seed=int(self.seed.value),
                               time_limit=float(self.time_limit.value),
                               bidirectional=bool(self.bidirectional.value), options=options)
        return data

    def job_params(self, data: dict) -> dict:
        """The plan job's parameters for ``problem_data()``: these settings and the task."""
        params = {key: data["planner"][key] for key in
                  ("planner", "sampler", "sampler_options", "options", "seed", "time_limit", "bidirectional")}
        if self.task.value != SHOWN_PROBLEM:
            params["task"] = self.task.value.removeprefix("task ")
        return {**params, **self.trajectory.job_params()}

    def _on_plan(self, event) -> None:
        try:
            data = self.problem_data()
        except ValueError as error:
            self.report(str(error), error=True, event=event)
            return
        if self.run.start(self.job_params(data), data, event, "plan", link=self.draw_link.value):
            self.counters.content = "planning …"

    # ------------------------------------------------------------------ following the job
    def _drawn(self) -> str:
        drawn = self.run.drawing
        return f"drawn {drawn.vertex_count} vertices, {drawn.edge_count} edges" if drawn else ""

    def _on_progress(self, counters: dict) -> None:
        drawn = self._drawn()
        self.counters.content = (f"vertices {counters.get('nodes', 0)} · edges {counters.get('edges', 0)} · "
                                 f"collision checks {counters.get('checks', 0)} · {counters.get('elapsed_s', 0):.2f} s"
                                 + (f" · {drawn}" if drawn else ""))

    def _on_stopped(self, job: dict) -> None:
        self.counters.content = f"**{job['state']}** · {self._drawn()}"
        self.trajectory.clear()

    def _on_result(self, result: dict) -> None:
        drawn = self._drawn()
        self.counters.content = (
            f"**{result['status']}** in {result['planning_time_s']:.3f} s · {result['graph_vertices']} vertices · "
            f"{result['graph_edges']} edges · {result['collision_checks']} collision checks · path length "
            f"{result['path_length']:.1f} over {len(result['path'])} waypoints" + (f" · {drawn}" if drawn else ""))
        self.report(f"plan {self.run.last_job['id'][:8]} succeeded: {result['status']}"
                    + (f" ({result['message']})" if result.get("message") else ""))
        if result["path"]:
            self.run.show_path(result["path"], self.draw_link.value)
            self.trajectory.show(self.run.last_job["id"])
        else:
            self.trajectory.clear()
