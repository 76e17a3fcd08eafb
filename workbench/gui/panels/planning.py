"""Plan tab: planner settings, Plan and Cancel, the tree(s) or roadmap growing live, counters,
and the found path drawn and played back. The plan runs as an engine job on the open scene
with the shown start, goal and joint subset (or one of the scene's tasks); the GUI only draws
its events."""

from __future__ import annotations

import json
import threading
import time

import numpy as np

from workbench.gui.growth import GrowthDrawing, client_backlog
from workbench.gui.jobs import JobFollower
from workbench.gui.panels.base import Panel
from workbench.gui.robot_view import tool_link
from workbench.planning.options import PLANNER_NAMES, SAMPLER_NAMES
from workbench.server.jobs import JobError

PLAYBACK_SECONDS = 4.0
PLAYBACK_FPS = 30.0
PATH_COLOUR = (220, 30, 30)
SHOWN_PROBLEM = "shown start and goal"
MAX_BACKLOG = 8  # messages a browser may lag behind before growth updates wait for it


def path_positions(path: np.ndarray, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Configurations along a waypoint path, evenly spaced by C-space distance, and the
    fraction of the way at each."""
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(steps)])
    total = along[-1] if along[-1] > 0 else 1.0
    fractions = np.linspace(0.0, 1.0, samples)
    configurations = np.array([np.interp(fractions * total, along, path[:, j]) for j in range(path.shape[1])]).T
    return configurations, fractions


class PlanningPanel(Panel):
    title = "Plan"
    icon = "route"

    def build(self) -> None:
        gui = self.server.gui
        settings = self.workspace.scene.planner
        self.task = gui.add_dropdown("Problem", [SHOWN_PROBLEM], initial_value=SHOWN_PROBLEM)
        self.planner = gui.add_dropdown("Planner", list(PLANNER_NAMES), initial_value=settings.planner)
        self.sampler = gui.add_dropdown("Sampler", list(SAMPLER_NAMES), initial_value=settings.sampler)
        self.seed = gui.add_number("Seed", settings.seed, step=1)
        self.time_limit = gui.add_number("Time limit (s)", settings.time_limit, step=0.5)
        self.bidirectional = gui.add_checkbox("Bidirectional", settings.bidirectional)
        self.options = gui.add_text("Planner options (JSON)", json.dumps(settings.options))
        self.draw_link = gui.add_dropdown("Draw graph at link", ["(tool)"], initial_value="(tool)")
        self.plan_button = gui.add_button("Plan", icon="player-play", color="green")
        self.plan_button.on_click(self._on_plan)
        self.cancel_button = gui.add_button("Cancel", icon="player-stop", color="red", disabled=True)
        self.cancel_button.on_click(self._on_cancel)
        self.progress = gui.add_progress_bar(0.0, animated=False)
        self.counters = gui.add_markdown("no plan yet")
        self.add_status()
        with gui.add_folder("Path playback"):
            self.position = gui.add_slider("Path position", min=0.0, max=1.0, step=0.001, initial_value=0.0,
                                           disabled=True)
            self.position.on_update(self._on_position)
            self.play_button = gui.add_button("Play path", icon="player-play", disabled=True)
            self.play_button.on_click(self._on_play)
        self.job_id: str | None = None
        self.follower: JobFollower | None = None
        self.drawing: GrowthDrawing | None = None
        self.path_nodes = []
        self.path = np.zeros((0, 0))
        self._playing = threading.Event()
        self._lock = threading.RLock()
        self.workspace.on("opened", self._on_opened)
        self.workspace.on("scene", self._clear_result)
        self._on_opened()

    def close(self) -> None:
        self._playing.clear()
        if self.follower is not None:
            self.follower.stop()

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

    # ------------------------------------------------------------------ submitting
    def problem_data(self) -> dict:
        """The open scene with the shown start, the goal (locked joints at the start's values),
        the subset and these settings: what the plan job gets."""
        data = self.workspace.problem_data()
        try:
            options = json.loads(self.options.value or "{}")
        except json.JSONDecodeError as error:
            raise ValueError(f"planner options: not JSON ({error.msg} at character {error.pos})") from None
        if not isinstance(options, dict):
            raise ValueError("planner options: expected a JSON object such as {\"goal_bias\": 0.1}")
        data["planner"] = dict(data.get("planner", {}), planner=self.planner.value, sampler=self.sampler.value,
                               seed=int(self.seed.value), time_limit=float(self.time_limit.value),
                               bidirectional=bool(self.bidirectional.value), options=options)
        return data

    def _on_plan(self, event) -> None:
        with self._lock:
            if self.job_id is not None:
                self.report("a plan is running: cancel it first", error=True, event=event)
                return
            try:
                data = self.problem_data()
                params = {key: data["planner"][key] for key in
                          ("planner", "sampler", "options", "seed", "time_limit", "bidirectional")}
                if self.task.value != SHOWN_PROBLEM:
                    params["task"] = self.task.value.removeprefix("task ")
                job = self.engine.submit("plan", params, scene=data)
            except (JobError, ValueError) as error:
                self.report(str(error), error=True, event=event)
                return
            self._clear_result()
            world = self.workspace.world
            self.drawing = GrowthDrawing(self.server.scene, world.robot, world.base_pose, self.draw_link.value)
            self.job_id = job["id"]
            self.plan_button.disabled, self.cancel_button.disabled = True, False
            self.progress.value = 0.0
            self.report(f"job {job['id'][:8]} {job['state']}")
            self.follower = JobFollower(self.engine, job["id"], self._on_events, self._on_end)

    def _on_cancel(self, event) -> None:
        job_id = self.job_id
        if job_id is None:
            return
        try:
            self.engine.cancel(job_id)
        except JobError as error:
            self.report(str(error), error=True, event=event)

    # ------------------------------------------------------------------ following the job
    def _on_events(self, events: list[dict]) -> None:
        drawing = self.drawing
        counters = None
        for event in events:
            if event["type"] == "growth" and drawing is not None:
                drawing.add(event["data"])
            elif event["type"] == "progress":
                counters = event["data"]
        if drawing is not None and client_backlog(self.server) <= MAX_BACKLOG:
            with self.server.atomic():
                drawing.flush()
        if counters is not None:
            if counters.get("fraction") is not None:
                self.progress.value = 100.0 * counters["fraction"]
            self.counters.content = self._format_counters(counters)

    def _format_counters(self, counters: dict) -> str:
        drawn = self.drawing
        shown = f" · drawn {drawn.vertex_count} vertices, {drawn.edge_count} edges" if drawn else ""
        return (f"vertices {counters.get('nodes', 0)} · edges {counters.get('edges', 0)} · "
                f"collision checks {counters.get('checks', 0)} · {counters.get('elapsed_s', 0):.2f} s{shown}")

    def _on_end(self, job: dict) -> None:
        with self._lock:
            self.job_id, self.follower = None, None
            self.plan_button.disabled, self.cancel_button.disabled = False, True
            self.progress.animated = False
        if self.drawing is not None:
            with self.server.atomic():
                self.drawing.flush()  # what waited for a slow browser
        if job["state"] != "succeeded":
            if self.drawing is not None:
                self.counters.content = (f"**{job['state']}** · drawn {self.drawing.vertex_count} vertices, "
                                         f"{self.drawing.edge_count} edges")
            self.report(f"plan {job['id'][:8]} {job['state']}" + (f": {job['error']}" if job.get("error") else ""),
                        error=job["state"] == "failed")
            return
        result = self.engine.result(job["id"])
        drawn = self.drawing
        self.counters.content = (
            f"**{result['status']}** in {result['planning_time_s']:.3f} s · {result['graph_vertices']} vertices · "
            f"{result['graph_edges']} edges · {result['collision_checks']} collision checks · path length "
            f"{result['path_length']:.1f} over {len(result['path'])} waypoints"
            + (f" · drawn {drawn.vertex_count} vertices, {drawn.edge_count} edges" if drawn else ""))
        self.progress.value = 100.0
        self.report(f"plan {job['id'][:8]} succeeded: {result['status']}"
                    + (f" ({result['message']})" if result.get("message") else ""))
        if result["path"]:
            self._show_path(np.asarray(result["path"], dtype=float))

    # ------------------------------------------------------------------ the path
    def _show_path(self, path: np.ndarray) -> None:
        world = self.workspace.world
        self.path = path
        dense, _ = path_positions(path, 240)
        link = world.robot.link_index[self.draw_link.value]
        points = world.robot.fk(dense, world.base_pose)[:, link, :3, 3]
        segments = np.stack([points[:-1], points[1:]], axis=1)
        self.path_nodes = [self.server.scene.add_line_segments("/plan/path", segments, PATH_COLOUR, thickness=5.0,
                                                               thickness_units="screen")]
        self.position.disabled = self.play_button.disabled = False
        self.position.value = 0.0
        self.workspace.set_pose(path[0])

    def _on_position(self, event) -> None:
        if event.client is None or len(self.path) == 0:
            return
        self._show_at(float(event.target.value))

    def _show_at(self, fraction: float) -> None:
        steps = np.linalg.norm(np.diff(self.path, axis=0), axis=1)
        along = np.concatenate([[0.0], np.cumsum(steps)])
        target = fraction * along[-1]
        q = np.array([np.interp(target, along, self.path[:, j]) for j in range(self.path.shape[1])])
        self.workspace.set_pose(q)

    def _on_play(self, event) -> None:
        if self._playing.is_set():
            self._playing.clear()
            return
        self._playing.set()
        threading.Thread(target=self._play, name="gui-path-playback", daemon=True).start()

    def _play(self) -> None:
        started = time.monotonic()
        while self._playing.is_set() and len(self.path):
            fraction = min(1.0, (time.monotonic() - started) / PLAYBACK_SECONDS)
            self.position.value = fraction
            self._show_at(fraction)
            if fraction >= 1.0:
                break
            time.sleep(1.0 / PLAYBACK_FPS)
        self._playing.clear()

    def _clear_result(self) -> None:
        if self.job_id is not None:
            return  # the running plan's graph stays; its result replaces it
        self._playing.clear()
        if self.drawing is not None:
            self.drawing.clear()
            self.drawing = None
        for node in self.path_nodes:
            node.remove()
        self.path_nodes, self.path = [], np.zeros((0, 0))
        self.position.disabled = self.play_button.disabled = True
