"""Plan tab: planner settings, Plan and Cancel, the tree(s) or roadmap growing live, counters,
the found path drawn and played back, and its trajectory played in real time and plotted. The
plan runs as an engine job on the open scene with the shown start, goal and joint subset (or one
of the scene's tasks); the GUI only draws its events."""

from __future__ import annotations

from workbench.gui.fields import Field, Invalid, Json, checked
from workbench.gui.panels.base import Panel
from workbench.gui.plan_runs import PlanRun, seed_rule, time_limit_rule
from workbench.gui.robot_view import tool_link
from workbench.gui.trajectory_view import TrajectoryView
from workbench.gui.wording import outcome, path_length
from workbench.planning import catalog

SHOWN_PROBLEM = "shown start and goal"
NO_PLAN = "no plan yet"


def planner_choices() -> list[str]:
    """The Plan tab's planners: every planner of the catalogue."""
    return list(catalog.planner_names())


def sampler_choices() -> list[str]:
    """The Plan tab's samplers: every sampler of the catalogue."""
    return list(catalog.sampler_names())


class PlanningPanel(Panel):
    title = "Plan"
    icon = "route"

    def build(self) -> None:
        gui = self.server.gui
        settings = self.workspace.scene.planner
        self.task = gui.add_dropdown("Problem", [SHOWN_PROBLEM], initial_value=SHOWN_PROBLEM)
        self.planner = gui.add_dropdown("Planner", planner_choices(), initial_value=settings.planner)
        self.sampler = gui.add_dropdown("Sampler", sampler_choices(), initial_value=settings.sampler)
        self.sampler_options = Field(gui, "Sampler parameters (JSON)", dict(settings.sampler_options),
                                     Json(dict, '{"per_axis": 3}', check=self._check_sampler_options),
                                     hint=catalog.describe_samplers())
        self.seed = Field(gui, "Seed", settings.seed, seed_rule())
        self.time_limit = Field(gui, "Time limit (s)", settings.time_limit, time_limit_rule(self.engine))
        self.bidirectional = gui.add_checkbox("Bidirectional", settings.bidirectional)
        self.options = Field(gui, "Planner options (JSON)", dict(settings.options),
                             Json(dict, '{"goal_bias": 0.1}', check=self._check_options))
        self.draw_link = gui.add_dropdown("Draw graph at link", ["(tool)"], initial_value="(tool)")
        self.draw_edges = gui.add_checkbox("Draw edges", True, hint="untick: vertices only, for large trees in a "
                                           "slow (software-rendering) browser")
        self.run = PlanRun(self, "/plan", "Plan", self._on_plan, self._on_result, on_progress=self._on_progress,
                           on_stopped=self._on_stopped)
        self.counters = gui.add_markdown(NO_PLAN)
        self.add_status()
        self.run.add_clear_button("Clear trees and path", self._on_clear)
        self.run.add_player("Path playback", "Path position", "Play path")
        self.trajectory = TrajectoryView(self)
        self.draw_edges.on_update(lambda event: self.run.show_edges(bool(event.target.value)))
        self.planner.on_update(lambda _: self.options.recheck())
        self.sampler.on_update(lambda _: self.sampler_options.recheck())
        self.workspace.on("opened", self._on_opened)
        self.workspace.on("scene", self._on_scene)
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
        self.seed.set(settings.seed)
        self.time_limit.set(settings.time_limit)
        self.bidirectional.value = settings.bidirectional
        self.options.set(dict(settings.options))
        self.sampler_options.set(dict(settings.sampler_options))
        self.counters.content = NO_PLAN

    # ------------------------------------------------------------------ checking the JSON fields
    def _check_options(self, options: dict) -> dict:
        """``options`` if the chosen planner has them all, of the right kinds (else ValueError)."""
        catalog.options_from_dict(self.planner.value, options)
        return options

    def _check_sampler_options(self, options: dict) -> dict:
        catalog.sampler_choice(self.sampler.value, options)
        return options

    def _on_scene(self) -> None:
        """The scene changed: the last result is another scene's (a running job's result still comes)."""
        if not self.run.running:
            self._on_clear()

    def _on_clear(self) -> None:
        self.run.clear()
        self.trajectory.clear()
        self.counters.content = NO_PLAN

    # ------------------------------------------------------------------ submitting
    def problem_data(self) -> dict:
        """The open scene with the shown start, the goal (locked joints at the start's values),
        the subset and these settings: what the plan job gets."""
        seed, time_limit, options, sampler_options = checked(self.seed, self.time_limit, self.options,
                                                             self.sampler_options)
        data = self.workspace.problem_data()
        data["planner"] = dict(data.get("planner", {}), planner=self.planner.value, sampler=self.sampler.value,
                               sampler_options=sampler_options, seed=seed, time_limit=float(time_limit),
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
            params = self.job_params(data)
        except Invalid as error:
            self.report(f"not planned: {error}", error=True, event=event)
            return
        if self.run.start(params, data, event, "plan", link=self.draw_link.value):
            self.counters.content = "waiting to start …"  # until its first progress: it may be queued

    # ------------------------------------------------------------------ following the job
    def _drawn(self) -> str:
        drawn = self.run.drawing
        return drawn.describe() if drawn else ""

    def _on_progress(self, counters: dict) -> None:
        drawn = self._drawn()
        self.counters.content = (f"vertices {counters.get('nodes', 0):,} · edges {counters.get('edges', 0):,} · "
                                 f"collision checks {counters.get('checks', 0):,} · {counters.get('elapsed_s', 0):.2f} s"
                                 + (f" · {drawn}" if drawn else ""))

    def _on_stopped(self, job: dict) -> None:
        drawn = self._drawn()
        self.counters.content = f"**{job['state']}**" + (f" · {drawn}" if drawn else "")
        self.trajectory.clear()

    def _on_result(self, result: dict) -> None:
        drawn = self._drawn()
        unit = self.workspace.world.robot.metric_unit
        path = (f"path length {path_length(result['path_length'], unit)} over {len(result['path'])} waypoints"
                if result["path"] else "no path")
        self.counters.content = (
            f"**{result['status']}** in {result['planning_time_s']:.3f} s · {result['graph_vertices']:,} vertices · "
            f"{result['graph_edges']:,} edges · {result['collision_checks']:,} collision checks · {path}"
            + (f" · {drawn}" if drawn else ""))
        self.report(f"plan {self.run.last_job['id'][:8]} {outcome(result)}", error=result["status"] != "success")
        if result["path"]:
            self.run.show_path(result["path"], self.draw_link.value)
            self.trajectory.show(self.run.last_job["id"])
        else:
            self.trajectory.clear()
